#include "run_report.hpp"

#include <algorithm>
#include <fstream>

#include <sys/resource.h>

#include "instamap/core/error.hpp"
#include "instamap/eval/trajectory_metrics.hpp"

namespace instamap::cli {

long peakRssBytes() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return u.ru_maxrss * 1024L;  // Linux reports KiB
}

void RunReport::add(const pipeline::FrameResult& r) {
  times_.push_back(r.times);
  if (r.lost) lost_.emplace_back(r.index, r.lost_reason);
  if (r.predicted_from_unstable) ++fallback_predictions_;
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
  std::ofstream out(csv, std::ios::trunc);
  if (!out) throw InputError(csv, "cannot open for writing");
  out << "frame,preprocess_ms,predict_ms,track_ms,fuse_ms,semantics_ms,total_ms\n";
  for (std::size_t i = 0; i < times_.size(); ++i) {
    const auto& t = times_[i];
    out << i << ',' << t.preprocess << ',' << t.predict << ',' << t.track << ',' << t.fuse << ',' << t.semantics << ','
        << t.total << '\n';
  }
  if (!out) throw InputError(csv, "write failed");
}

json::Value RunReport::toJson(const pipeline::Mapper& mapper, bool interrupted) const {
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
  json::Array lost;
  for (const auto& [i, why] : lost_) {
    json::Value e;
    e.set("frame", i);
    e.set("reason", why);
    lost.push_back(e);
  }
  j.set("lost", lost);
  j.set("predictions_from_unstable_surfels", fallback_predictions_);
  json::Value s;
  s.set("total", m.size());
  s.set("stable", stable);
  s.set("active", active);
  s.set("capacity", m.capacity());
  s.set("dropped_at_capacity", m.droppedForCapacity());
  j.set("surfels", s);
  j.set("bytes_per_surfel", map::SurfelMap::bytesPerSurfel());
  j.set("surfel_memory_bytes", m.slots() * map::SurfelMap::bytesPerSurfel());
  j.set("peak_resident_bytes", peakRssBytes());
  json::Value t;
  std::vector<double> pre, pred, track, fuse, sem, tf, total;
  for (const auto& x : times_) {
    pre.push_back(x.preprocess);
    pred.push_back(x.predict);
    track.push_back(x.track);
    fuse.push_back(x.fuse);
    sem.push_back(x.semantics);
    tf.push_back(x.track + x.fuse);
    total.push_back(x.total);
  }
  t.set("preprocess", stats(pre));
  t.set("predict", stats(pred));
  t.set("track", stats(track));
  t.set("fuse", stats(fuse));
  t.set("semantics", stats(sem));
  t.set("track_plus_fuse", stats(tf));
  t.set("total", stats(total));
  j.set("time_per_frame_ms", t);
  j.set("rgb_weight", mapper.rgbWeight().describe());
  j.set("config", pipeline::configToJson(mapper.config()));
  return j;
}

}  // namespace instamap::cli
