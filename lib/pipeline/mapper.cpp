#include "instamap/pipeline/mapper.hpp"

#include <chrono>

#include "instamap/core/error.hpp"
#include "instamap/core/se3.hpp"
#include "instamap/tracking/motion_model.hpp"
#include "instamap/util/simd.hpp"

namespace instamap::pipeline {
namespace {

using Clock = std::chrono::steady_clock;
double ms(Clock::time_point a, Clock::time_point b) { return std::chrono::duration<double, std::milli>(b - a).count(); }

double coverage(const map::RenderedModel& m) {
  // Rendered depth is 0 where empty, positive elsewhere.
  return static_cast<double>(cv::countNonZero(m.levels[0].depth)) / static_cast<double>(m.levels[0].depth.total());
}

}  // namespace

namespace {

const MapperConfig& checkedConfig(const MapperConfig& config, int width, int height) {
  validateConfig(config);
  simd::enabled();  // reads INSTAMAP_SIMD: an unknown value fails here, before any frame
  if (const std::string p = imageSizeProblem(width, height); !p.empty()) throw InputError("Mapper: " + p);
  return config;
}

}  // namespace

Mapper::Mapper(const MapperConfig& config, const CameraModel& camera, int width, int height,
               std::unique_ptr<tracking::RgbWeightProvider> rgb_weight)
    : config_(checkedConfig(config, width, height)),
      preprocessor_(config.preprocess, camera.K, camera.depth_units_per_metre),
      map_(config.map),
      renderer_(config.render, camera.K, width, height),
      tracker_(config.tracker),
      colour_check_(config.pipeline.colour_check),
      fusion_(config.fusion),
      rgb_weight_(std::move(rgb_weight)),
      depth_units_per_metre_(camera.depth_units_per_metre),
      instance_fusion_(config.semantics.association),
      refiner_(config.semantics.refinement),
      relocaliser_(config.relocalisation, camera.K),
      history_(config.relocalisation.history),
      loop_closer_(config.loop_closure, renderer_),
      reloc_tracker_([&] {
        tracking::TrackerConfig t = config.tracker;
        t.max_translation = 1e9;
        t.max_rotation_deg = 1e9;
        return t;
      }()),
      time_gaps_(config.relocalisation.max_time_gap, static_cast<std::size_t>(config.relocalisation.history)) {}

FrameResult Mapper::process(const cv::Mat& rgb, const cv::Mat& depth, std::optional<double> predicted_weight) {
  return process(rgb, depth, predicted_weight, nullptr);
}

FrameResult Mapper::process(const cv::Mat& rgb, const cv::Mat& depth, std::optional<double> predicted_weight,
                            const semantics::FrameSegmentation* detections, std::optional<double> timestamp) {
  FrameResult r;
  r.index = frame_;
  const auto t0 = Clock::now();
  const preprocess::FramePyramid frame = preprocessor_.process(rgb, depth);
  // Every frame goes to the weight provider (a learned one tracks changes between frames).
  tracking::WeightContext ctx;
  ctx.frame_index = static_cast<std::size_t>(frame_);
  ctx.rgb = &rgb;
  ctx.depth = &depth;
  ctx.predicted_weight = predicted_weight;
  r.w_rgb_nominal = rgb_weight_->weight(ctx);
  if (colour_check_.due(frame_)) {
    // Is the colour registered to the depth? (A property of the sensor: tested every few frames.)
    const auto& L = frame.levels[static_cast<std::size_t>(std::clamp(colour_check_.config().level, 0, preprocess::kLevels - 1))];
    const tracking::RegistrationTest t = tracking::registrationTest(L.grad_x, L.grad_y, L.depth, colour_check_.config());
    if (t.evidence) r.colour_registration = t.score;
    colour_check_.add(t);
  }
  r.w_rgb = r.w_rgb_nominal * colour_check_.factor();
  const auto t1 = Clock::now();
  r.times.preprocess = ms(t0, t1);  // including the weight's image features

  const bool relocalise = config_.relocalisation.enabled;
  std::optional<loop::FernCode> code;  // this frame's fern code, computed once when needed
  auto fernCode = [&]() -> const loop::FernCode& {
    if (!code) code = relocaliser_.encode(frame.colour, frame.raw_depth);
    return *code;
  };
  double loop_ms = 0.0;
  const std::size_t valid = relocalise ? static_cast<std::size_t>(cv::countNonZero(frame.levels[0].depth)) : 0;
  if (timestamp) {
    // Frames went missing before this one: the camera may be anywhere, so it
    // is found from the keyframes rather than tracked from the guess.
    const std::optional<double> gap = time_gaps_.observe(*timestamp);
    if (gap && relocalise && frame_ > 0) {
      r.time_gap = *gap;
      if (lost_since_ < 0) lost_since_ = frame_;
      motion_ = Pose::Identity();
    }
  }
  const bool relocalising = frame_ > 0 && lost_since_ >= 0;
  if (relocalising) {
    // Relocalisation: register the frame to the map from the poses its
    // nearest keyframes' features give, and from the last tracked pose.
    const auto l0 = Clock::now();
    const loop::Relocaliser::Outcome o = relocaliser_.relocalise(
        fernCode(), frame.colour, frame.raw_depth, pose_, valid, history_, [&](const Pose& guess) {
          // The confirmed (stable) map, active or not, as tracking predicts
          // from stable surfels; all of them where too few are stable there.
          map::RenderedModel model = renderer_.render(map_, guess, map::SurfelFilter::Stable, frame_, true);
          if (coverage(model) < config_.pipeline.min_stable_coverage) {
            model = renderer_.render(map_, guess, map::SurfelFilter::All, frame_, true);
          }
          return reloc_tracker_.track(frame, model, guess, r.w_rgb);
        });
    r.track = o.track;
    if (o.accepted) {
      pose_ = orthonormalized(o.track.pose);
      motion_ = Pose::Identity();
      history_.add(o.track, valid);
      r.relocalised_after = lost_since_;
      r.relocalised_keyframe = o.source;
      lost_since_ = -1;
    } else {
      r.lost = true;
      r.lost_reason = "relocalising: " + o.problem;
    }
    loop_ms = ms(l0, Clock::now());
  } else if (frame_ > 0) {
    // Model prediction at the last pose (stable, active surfels).
    map::RenderedModel model = renderer_.render(map_, pose_, map::SurfelFilter::StableActive, frame_, true);
    if (coverage(model) < config_.pipeline.min_stable_coverage) {
      model = renderer_.render(map_, pose_, map::SurfelFilter::Active, frame_, true);
      r.predicted_from_unstable = true;
    }
    const auto t2 = Clock::now();
    r.times.predict = ms(t1, t2);
    const Pose guess = config_.pipeline.constant_velocity ? orthonormalized(pose_ * motion_) : pose_;
    r.track = tracker_.track(frame, model, guess, r.w_rgb);
    r.lost = r.track.lost;
    r.lost_reason = r.track.reason;
    if (relocalise && !r.lost) {
      // A frame tracked to a wrong pose (e.g. after a gap) is lost too.
      const std::string problem = loop::registrationProblem(r.track, valid, history_, config_.relocalisation, false);
      if (!problem.empty()) {
        r.lost = true;
        r.lost_reason = problem;
      } else {
        history_.add(r.track, valid);
      }
    }
    const auto t3 = Clock::now();
    r.times.track = ms(t2, t3);
    const Pose next = r.track.pose;
    if (!r.lost) {
      motion_ = tracking::dampedMotion(pose_, next, r.track.information, config_.pipeline.motion_prior);
      pose_ = orthonormalized(next);
    } else if (relocalise) {
      // Keep the last tracked pose (the guess would fly on) and relocalise from the next frame.
      lost_since_ = frame_;
      motion_ = Pose::Identity();
    } else {
      pose_ = orthonormalized(next);
    }
  }
  r.pose = pose_;
  const auto t4 = Clock::now();
  double semantics_ms = 0.0;
  if (semantic_ && keep_depth_edges_ && config_.semantics.mask_gate.enabled) {
    // Every frame's depth edges, lost ones too: the masks are rendered for every frame.
    const auto e0 = Clock::now();
    depth_edges_.resize(static_cast<std::size_t>(frame_));
    // The sensor's depth as it is, beyond the mapped range too: a wall 4 m
    // behind an object's silhouette still shows the object is not there.
    depth_edges_.push_back(
        semantics::recordDepthEdges(depth, depth_units_per_metre_, frame.filtered_depth, maskGate()));
    semantics_ms += ms(e0, Clock::now());
  }
  if (!r.lost) {
    // A lost frame is not fused: a wrong pose would corrupt the map.
    const map::RenderedModel index = renderer_.renderPoints(
        map_, pose_, map::SurfelFilter::Active, frame_, config_.fusion.merge_layers ? config_.fusion.layer_check_interval : 0);
    if (semantic_) {
      // Detections meet the map built up to the previous frame, seen from the tracked pose.
      const auto s0 = Clock::now();
      const semantics::FrameSegmentation none;
      const semantics::FrameSegmentation& d = detections ? *detections : none;
      semantics::InstanceFusionResult sem;
      const auto& ac = config_.semantics.association;
      if (d.instances.empty()) {
        sem.pixels.p_object = cv::Mat::zeros(index.index.size(), CV_32F);
        sem.pixels.instance = cv::Mat::zeros(index.index.size(), CV_32S);
        if (ac.skip_missed_frames) sem.pixels.detected = semantics::detectedInstances({}, instances_, ac.skip_missed_after);
      } else {
        std::optional<semantics::InstanceFootprints> footprints;
        if (ac.extent_association) {
          footprints = semantics::InstanceFootprints::project(map_, pose_, renderer_.intrinsics(),
                                                              index.index.size(), ac.extent);
        }
        if (ac.outline.enabled) {
          std::vector<cv::Mat> masks;
          for (const auto& det : d.instances) masks.push_back(det.mask);
          semantics::surfaceGeometry(map_, index, pose_, frame.levels[0].vertex, frame.levels[0].normal,
                                     static_cast<float>(ac.outline.depth_step),
                                     semantics::outlineRegion(masks, ac.mask_threshold, ac.outline), surface_);
        }
        sem = instance_fusion_.apply(d, semantics::labelIndexMap(map_, index), frame_, instances_,
                                     footprints ? &*footprints : nullptr, &frame.levels[0].depth,
                                     &surface_.normal, &surface_.vertex);
        for (const auto& [from, into] : sem.merges) map_.relabelInstance(from, into);
        r.semantics.merged = static_cast<int>(sem.merges.size());
      }
      r.semantics.detections = static_cast<int>(d.instances.size());
      r.semantics.matched = sem.matched;
      r.semantics.created = sem.created;
      const auto s1 = Clock::now();
      r.fusion = fusion_.fuse(map_, frame, index, pose_, frame_, &sem.pixels);
      const auto s2 = Clock::now();
      r.semantics.refinement = refiner_.apply(map_, index, sem.pixels);
      const auto& ic = config_.semantics.islands;
      if (ic.enabled && (frame_ + 1) % ic.interval == 0) {
        r.semantics.islands = semantics::clearLabelIslands(map_, ic);
        island_labels_cleared_ += r.semantics.islands.cleared;
        islands_clean_at_ = frame_ + 1;
      }
      semantics_ms += ms(s0, s1) + ms(s2, Clock::now());
    } else {
      r.fusion = fusion_.fuse(map_, frame, index, pose_, frame_);
    }
  }
  const int reorder = config_.map.reorder_interval;
  // Not while a closure is pending: its deformation passes hold slots. Nor
  // in a frame that relocalised (a feature search and a registration, up to
  // about 150 ms): the layout waits a frame rather than add its own to it.
  if (reorder > 0 && !loop_closer_.pending() && !relocalising) {
    if (config_.map.reorder_incremental) {
      // A share of the slots per frame, in turn: the whole map once per interval.
      const std::size_t share = (map_.slots() + static_cast<std::size_t>(reorder) - 1) / static_cast<std::size_t>(reorder);
      reorder_cursor_ = map_.reorderRange(reorder_cursor_, share);
      if (reorder_cursor_ >= map_.slots()) {
        reorder_cursor_ = 0;  // a pass over the map is complete
        r.map_reordered = true;
      }
    } else if (frame_ - reordered_at_ >= reorder) {
      map_.reorder();
      reordered_at_ = frame_;
      r.map_reordered = true;
    }
  }
  const auto t5 = Clock::now();
  r.times.semantics = semantics_ms;
  r.times.fuse = ms(t4, t5) - semantics_ms;
  if (loop_closer_.pending()) {
    // The closure accepted at an earlier frame: a pass of its deformation now,
    // after this frame was tracked against and fused into the map as it was.
    const auto l0 = Clock::now();
    r.loop_applied = loop_closer_.applyPending(map_, frame_, relocalise ? &relocaliser_ : nullptr, pose_, trajectory_);
    loop_ms += ms(l0, Clock::now());
  } else if (!r.lost && frame_ > 0 && r.relocalised_after < 0 && config_.loop_closure.enabled) {
    // Loops: the frame just fused against the inactive map (local) or an old keyframe (global).
    const auto l0 = Clock::now();
    loop::LoopCloser::FrameInput in;
    in.frame = &frame;
    in.w_rgb = r.w_rgb;
    in.now = frame_;
    in.recent = &history_;
    if (relocalise) {
      in.code = &fernCode();
      in.relocaliser = &relocaliser_;
    }
    r.loop_closure = loop_closer_.attempt(map_, tracker_, reloc_tracker_, in, pose_, trajectory_);
    loop_ms += ms(l0, Clock::now());
  }
  trajectory_.push_back(pose_);
  if (relocalise && !r.lost) {
    // A tracked frame unlike every keyframe becomes one.
    const auto k0 = Clock::now();
    r.keyframe = relocaliser_.offerKeyframe(fernCode(), frame.colour, frame.raw_depth, pose_, frame_);
    relocaliser_.rememberTrackedFrame(frame.colour, frame.raw_depth, pose_, frame_);
    loop_ms += ms(k0, Clock::now());
  }
  r.times.loop = loop_ms;
  const auto t6 = Clock::now();
  r.times.total = ms(t0, t6);
  ++frame_;
  return r;
}

std::optional<loop::LoopApplied> Mapper::flush() {
  std::optional<loop::LoopApplied> applied;
  // The last frame's pose is both pose_ and trajectory_.back(): each is
  // deformed once, bound at that frame, so they stay equal.
  while (frame_ > 0 && loop_closer_.pending() && !applied) {
    applied = loop_closer_.applyPending(map_, frame_ - 1, config_.relocalisation.enabled ? &relocaliser_ : nullptr,
                                        pose_, trajectory_);
  }
  // Callers flush before every read of the map (the Python API does): a
  // pass is needed only when frames were fused, or a closure moved surfels,
  // since the last one.
  if (semantic_ && (islands_clean_at_ != frame_ || applied)) {
    island_labels_cleared_ += semantics::clearLabelIslands(map_, config_.semantics.islands).cleared;
    islands_clean_at_ = frame_;
  }
  return applied;
}

}  // namespace instamap::pipeline
