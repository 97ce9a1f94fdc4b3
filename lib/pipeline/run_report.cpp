#include "instamap/pipeline/run_report.hpp"

#include <algorithm>
#include <fstream>

#include <sys/resource.h>

#include "instamap/core/error.hpp"
#include "instamap/util/atomic_file.hpp"
#include "instamap/eval/trajectory_metrics.hpp"
#include "instamap/util/simd.hpp"

namespace instamap::pipeline {
namespace {

/// (a, b) pairs as an array of {first_name: a, second_name: b} objects.
template <typename A, typename B>
json::Array pairsJson(const std::vector<std::pair<A, B>>& pairs, const char* first_name, const char* second_name) {
  json::Array out;
  for (const auto& [a, b] : pairs) {
    json::Value e;
    e.set(first_name, a);
    e.set(second_name, b);
    out.push_back(e);
  }
  return out;
}

}  // namespace

long peakRssBytes() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return u.ru_maxrss * 1024L;  // Linux reports KiB
}

void RunReport::addLoopApplied(const loop::LoopApplied& x) {
  for (auto it = loop_attempts_.rbegin(); it != loop_attempts_.rend(); ++it) {
    if (it->frame == x.frame && it->accepted) {
      if (x.solve_deferred) {
        it->error_before = x.error_before;
        it->error_after = x.error_after;
        it->solve_ms = x.solve_ms;
      }
      if (!x.rejected.empty()) {  // refused by the deferred optimisation's check
        it->accepted = false;
        it->reason = x.rejected;
        return;
      }
      it->applied_at = x.applied_at;
      it->apply_ms = x.ms;
      it->surfels_deformed = x.surfels_deformed;
      it->surfels_merged = x.surfels_merged;
      it->surfels_reactivated = x.surfels_reactivated;
      return;
    }
  }
}

void RunReport::add(const FrameResult& r, double input_wait_ms) {
  times_.push_back(r.times);
  input_wait_ms_.push_back(input_wait_ms);
  w_rgb_.push_back(r.w_rgb);
  w_rgb_nominal_.push_back(r.w_rgb_nominal);
  colour_registration_.push_back(r.colour_registration);
  if (r.lost) lost_.emplace_back(r.index, r.lost_reason);
  if (r.relocalised_after >= 0) relocalisations_.push_back({r.relocalised_after, r.index, r.relocalised_keyframe});
  if (r.time_gap > 0.0) time_gaps_.emplace_back(r.index, r.time_gap);
  if (r.loop_closure) loop_attempts_.push_back(*r.loop_closure);
  if (r.loop_applied) addLoopApplied(*r.loop_applied);
  if (r.predicted_from_unstable) ++fallback_predictions_;
  if (r.map_reordered) ++map_reorders_;
  detections_ += static_cast<std::size_t>(r.semantics.detections);
  matched_ += static_cast<std::size_t>(r.semantics.matched);
  created_ += static_cast<std::size_t>(r.semantics.created);
  merged_ += static_cast<std::size_t>(r.semantics.merged);
  refined_ += r.semantics.refinement.assigned;
  refine_resets_ += r.semantics.refinement.reset;
}

json::Value RunReport::semanticsJson(const Mapper& mapper, std::size_t skipped_frames) const {
  json::Value j;
  const auto& table = mapper.instances();
  std::size_t object_surfels = 0;
  const auto& m = mapper.map();
  for (std::size_t i = 0; i < m.slots(); ++i) object_surfels += m.alive[i] && m.objectInstance(i) != 0;
  j.set("instances", table.size());
  j.set("classes", table.classes().size());
  j.set("object_surfels", object_surfels);
  j.set("detections", detections_);
  j.set("detections_matched", matched_);
  j.set("detections_new_instance", created_);
  j.set("instances_merged", merged_);
  j.set("frames_with_skipped_detections", skipped_frames);
  j.set("refinement_assigned", refined_);
  j.set("refinement_resets", refine_resets_);
  j.set("island_labels_cleared", mapper.islandLabelsCleared());
  std::vector<double> sem;
  for (const auto& x : times_) sem.push_back(x.semantics);
  j.set("semantics_ms", stats(sem));
  j.set("detection_input_ms", stats(detection_input_ms_));
  // One class vector per instance versus one per surfel (surfels x classes x 4 bytes).
  const std::size_t per_instance = table.classProbabilityBytes();
  const std::size_t per_surfel = m.size() * table.classes().size() * sizeof(float);
  json::Value mem;
  mem.set("per_instance_bytes", per_instance);
  mem.set("per_surfel_equivalent_bytes", per_surfel);
  mem.set("ratio", per_surfel ? static_cast<double>(per_instance) / static_cast<double>(per_surfel) : 0.0);
  j.set("class_probability_memory", mem);
  return j;
}

json::Value RunReport::stats(std::vector<double> v) {
  json::Value s;
  if (v.empty()) return s;
  std::sort(v.begin(), v.end());
  s.set("median", eval::median(v));
  s.set("p95", v[std::min(v.size() - 1, static_cast<std::size_t>(0.95 * static_cast<double>(v.size())))]);
  return s;
}

double RunReport::medianTrackFuseMs() const {
  std::vector<double> v;
  for (const auto& t : times_) v.push_back(t.track + t.fuse);
  return eval::median(v);
}

double RunReport::totalSeconds() const {
  double s = 0;
  for (const auto& t : times_) s += t.total;
  return s / 1000.0;
}

void RunReport::writeFrameTimes(const std::filesystem::path& csv) const {
  util::AtomicFile file(csv);
  std::ostream& out = file.stream();
  out << "frame,preprocess_ms,predict_ms,track_ms,fuse_ms,semantics_ms,loop_ms,total_ms,w_rgb,w_rgb_nominal,colour_registration,input_wait_ms\n";
  for (std::size_t i = 0; i < times_.size(); ++i) {
    const auto& t = times_[i];
    out << i << ',' << t.preprocess << ',' << t.predict << ',' << t.track << ',' << t.fuse << ',' << t.semantics << ','
        << t.loop << ',' << t.total << ',' << w_rgb_[i] << ',' << w_rgb_nominal_[i] << ',' << colour_registration_[i] << ','
        << input_wait_ms_[i] << '\n';
  }
  file.commit();
}

json::Value RunReport::toJson(const Mapper& mapper, bool interrupted) const {
  const auto& m = mapper.map();
  std::size_t stable = 0, active = 0;
  for (std::size_t i = 0; i < m.slots(); ++i) {
    if (!m.alive[i]) continue;
    stable += m.isStable(i);
    active += m.isActive(i, mapper.frames() - 1);
  }
  json::Value j;
  j.set("interrupted", interrupted);
  j.set("frames_processed", times_.size());
  j.set("frames_lost", lost_.size());
  j.set("lost", pairsJson(lost_, "frame", "reason"));
  j.set("predictions_from_unstable_surfels", fallback_predictions_);
  j.set("map_reorders", map_reorders_);
  json::Array relocs;
  for (const auto& x : relocalisations_) {
    json::Value e;
    e.set("lost_from", x.lost_from);
    e.set("resumed_at", x.resumed_at);
    e.set("frames_lost", x.resumed_at - x.lost_from);
    e.set("from", x.keyframe >= 0 ? "keyframe " + std::to_string(x.keyframe)
                  : x.keyframe == loop::Relocaliser::kLastTrackedFrame ? std::string("features of the last tracked frame")
                                                                      : std::string("last tracked pose"));
    relocs.push_back(e);
  }
  j.set("relocalisations", relocs);
  // Frames whose timestamps followed a gap: relocalised rather than tracked.
  j.set("time_gaps", pairsJson(time_gaps_, "frame", "seconds"));
  j.set("keyframes", mapper.relocaliser().keyframes().size());
  // Every loop-closure attempt (a local one is counted only when the inactive map was in view).
  json::Value lc;
  json::Array attempts;
  std::size_t accepted = 0, local = 0, global = 0;
  for (const auto& x : loop_attempts_) {
    json::Value e;
    e.set("frame", x.frame);
    e.set("kind", x.global ? "global" : "local");
    if (x.global) e.set("keyframe", x.keyframe);
    e.set("accepted", x.accepted);
    if (!x.accepted) e.set("reason", x.reason);
    e.set("inactive_coverage", x.inactive_coverage);
    e.set("correction_m", x.correction_m);
    e.set("correction_deg", x.correction_deg);
    e.set("rmse_before_m", x.rmse_before);
    e.set("rmse_after_m", x.rmse_after);
    e.set("displacement_m", x.displacement);
    if (x.constraints > 0) {  // the registration passed: the graph was built and solved
      e.set("constraints", x.constraints);
      e.set("nodes", x.nodes);
      e.set("error_before_m", x.error_before);
      e.set("error_after_m", x.error_after);
      e.set("register_ms", x.register_ms);
      e.set("solve_ms", x.solve_ms);
      e.set("apply_ms", x.apply_ms);
    }
    if (x.accepted) {
      e.set("applied_at_frame", x.applied_at);
      e.set("surfels_deformed", x.surfels_deformed);
      e.set("surfels_merged", x.surfels_merged);
      e.set("surfels_reactivated", x.surfels_reactivated);
    }
    e.set("ms", x.ms);
    attempts.push_back(e);
    accepted += x.accepted;
    (x.global ? global : local) += x.accepted;
  }
  lc.set("enabled", mapper.config().loop_closure.enabled);
  lc.set("attempts", loop_attempts_.size());
  lc.set("accepted", accepted);
  lc.set("accepted_local", local);
  lc.set("accepted_global", global);
  lc.set("list", attempts);
  j.set("loop_closure", lc);
  // Frames still lost at the end: tracking never came back after the last loss.
  j.set("lost_at_end", mapper.relocalising());
  json::Value s;
  s.set("total", m.size());
  s.set("stable", stable);
  s.set("active", active);
  s.set("capacity", m.capacity());
  s.set("dropped_at_capacity", m.droppedForCapacity());
  j.set("surfels", s);
  j.set("bytes_per_surfel", map::SurfelMap::bytesPerSurfel());
  j.set("surfel_memory_bytes", m.slots() * map::SurfelMap::bytesPerSurfel());
  j.set("reorder_scratch_bytes", m.reorderScratchBytes());
  j.set("peak_resident_bytes", peakRssBytes());
  json::Value t;
  std::vector<double> pre, pred, track, fuse, sem, tf, total, loop;
  for (const auto& x : times_) {
    pre.push_back(x.preprocess);
    pred.push_back(x.predict);
    track.push_back(x.track);
    fuse.push_back(x.fuse);
    sem.push_back(x.semantics);
    loop.push_back(x.loop);
    tf.push_back(x.track + x.fuse);
    total.push_back(x.total);
  }
  t.set("preprocess", stats(pre));
  t.set("predict", stats(pred));
  t.set("track", stats(track));
  t.set("fuse", stats(fuse));
  t.set("semantics", stats(sem));
  t.set("loop", stats(loop));
  t.set("track_plus_fuse", stats(tf));
  t.set("total", stats(total));
  t.set("input_wait", stats(input_wait_ms_));
  j.set("time_per_frame_ms", t);
  // The SIMD target the kernels dispatched to on this CPU (util/simd.hpp).
  json::Value simd;
  simd.set("target", simd::dispatchedTarget());
  simd.set("compiled", simd::compiledTargets());
  simd.set("tracker", mapper.config().tracker.simd && simd::enabled());
  simd.set("bilateral_filter", mapper.config().preprocess.simd && simd::enabled());
  simd.set("pyramid", mapper.config().preprocess.simd && simd::enabled());
  simd.set("fusion_association", mapper.config().fusion.simd && simd::enabled());
  simd.set("splat", mapper.config().render.simd && simd::enabled());
  simd.set("point_projection", mapper.config().render.simd && simd::enabled());
  simd.set("pixel_semantics", mapper.config().semantics.association.simd && simd::enabled());
  simd.set("depth_edges", mapper.config().semantics.mask_gate.simd && simd::enabled());
  j.set("simd", simd);
  j.set("rgb_weight", mapper.rgbWeight().describe());
  // Whether the colour was found registered to the depth (tracking/colour_registration.hpp).
  json::Value cc;
  const tracking::ColourRegistration& check = mapper.colourCheck();
  cc.set("enabled", check.config().enabled);
  cc.set("tests", check.tests());
  cc.set("median_score", check.median());
  cc.set("factor", check.factor());
  j.set("colour_check", cc);
  j.set("config", configToJson(mapper.config()));
  return j;
}

}  // namespace instamap::pipeline
