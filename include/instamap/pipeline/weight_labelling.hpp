#pragma once
/// Training data for the learned photometric weight (seed paper: frames
/// split "based on camera pose ground truth and trajectory estimation using
/// only photometric error"): the map is built at the ground-truth poses; each
/// frame is tracked against the previous frame's model prediction with the
/// photometric term only, from the previous ground-truth pose, and labelled 1
/// when the relative pose agrees with the ground truth within thresholds.
#include <functional>
#include <string>
#include <vector>

#include "instamap/core/pose.hpp"
#include "instamap/io/sequence.hpp"
#include "instamap/pipeline/config.hpp"

namespace instamap::pipeline {

struct WeightLabelConfig {
  double max_translation_error = 0.01;  ///< metres
  double max_rotation_error_deg = 1.0;
};

struct LabelledFrame {
  std::size_t index = 0;
  std::vector<double> features;  ///< tracking::rgbFeatureNames() order
  int label = 0;                 ///< 1: photometric-only tracking agreed with the ground truth
  double translation_error = 0.0, rotation_error_deg = 0.0;
  bool lost = false;
};

/// Ground-truth pose of each frame (nearest ground-truth timestamp within
/// max_dt). Throws InputError naming the ground-truth file when a frame has none.
std::vector<Pose> groundTruthPerFrame(const io::Sequence& sequence, const Trajectory& gt,
                                      const std::filesystem::path& gt_file, double max_dt = 0.02);

/// Labels frames 1..n-1 (frame 0 has no previous model). `progress` is
/// called after each frame with (done, total) when given.
std::vector<LabelledFrame> labelFrames(const io::Sequence& sequence, const std::vector<Pose>& gt_poses,
                                       const MapperConfig& config, const WeightLabelConfig& labels,
                                       const std::function<void(std::size_t, std::size_t)>& progress = {});

}  // namespace instamap::pipeline
