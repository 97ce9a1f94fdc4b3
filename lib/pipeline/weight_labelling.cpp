#include "instamap/pipeline/weight_labelling.hpp"

#include <algorithm>
#include <cmath>

#include "instamap/core/error.hpp"
#include "instamap/core/se3.hpp"
#include "instamap/map/splat_renderer.hpp"
#include "instamap/map/surfel_fusion.hpp"
#include "instamap/map/surfel_map.hpp"
#include "instamap/preprocess/frame_preprocessor.hpp"
#include "instamap/tracking/joint_tracker.hpp"
#include "instamap/tracking/rgb_features.hpp"

namespace instamap::pipeline {

std::vector<Pose> groundTruthPerFrame(const io::Sequence& seq, const Trajectory& gt, const std::filesystem::path& gt_file,
                                      double max_dt) {
  if (gt.empty()) throw InputError(gt_file, "no ground-truth poses");
  std::vector<Pose> out;
  for (std::size_t i = 0; i < seq.size(); ++i) {
    const double t = seq.info(i).timestamp;
    const auto it = std::lower_bound(gt.begin(), gt.end(), t, [](const StampedPose& p, double x) { return p.timestamp < x; });
    const StampedPose* best = nullptr;
    if (it != gt.end()) best = &*it;
    if (it != gt.begin() && (!best || std::abs(std::prev(it)->timestamp - t) < std::abs(best->timestamp - t))) best = &*std::prev(it);
    if (!best || std::abs(best->timestamp - t) > max_dt) {
      throw InputError(gt_file, "no pose within " + std::to_string(max_dt) + " s of frame " + std::to_string(i) + " (" +
                                    seq.info(i).stamp_text + ")");
    }
    out.push_back(best->pose);
  }
  return out;
}

std::vector<LabelledFrame> labelFrames(const io::Sequence& seq, const std::vector<Pose>& gt, const MapperConfig& cfg,
                                       const WeightLabelConfig& lc,
                                       const std::function<void(std::size_t, std::size_t)>& progress) {
  const CameraModel& cam = seq.camera();
  const io::Frame first = seq.load(0);
  preprocess::FramePreprocessor pre(cfg.preprocess, cam.K, cam.depth_units_per_metre);
  map::SurfelMap map(cfg.map);
  map::SplatRenderer renderer(cfg.render, cam.K, first.rgb.cols, first.rgb.rows);
  tracking::JointTracker tracker(cfg.tracker);
  map::SurfelFusion fusion(cfg.fusion);
  std::vector<LabelledFrame> out;
  std::vector<double> previous;
  io::FrameStream stream(seq, 0, seq.size());
  while (std::optional<io::Frame> f = stream.next()) {
    const std::size_t i = f->index;
    const preprocess::FramePyramid frame = pre.process(f->rgb, f->depth);
    const std::vector<double> base = tracking::frameFeatures(f->rgb, f->depth);
    if (i > 0) {
      const map::RenderedModel model = renderer.render(map, gt[i - 1], map::SurfelFilter::Active, static_cast<int>(i), true);
      const tracking::TrackResult r = tracker.track(frame, model, gt[i - 1], 1.0, 0.0);  // photometric term only
      const Pose err = (gt[i - 1].inverse() * r.pose).inverse() * (gt[i - 1].inverse() * gt[i]);
      LabelledFrame l;
      l.index = i;
      l.features = tracking::withChanges(base, previous);
      l.lost = r.lost;
      l.translation_error = err.translation().norm();
      l.rotation_error_deg = rotationAngle(err) * 180.0 / M_PI;
      l.label = !r.lost && l.translation_error <= lc.max_translation_error && l.rotation_error_deg <= lc.max_rotation_error_deg;
      out.push_back(std::move(l));
    }
    previous = base;
    const map::RenderedModel index = renderer.renderPoints(map, gt[i], map::SurfelFilter::Active, static_cast<int>(i));
    fusion.fuse(map, frame, index, gt[i], static_cast<int>(i));
    if (progress) progress(i + 1, seq.size());
  }
  return out;
}

}  // namespace instamap::pipeline
