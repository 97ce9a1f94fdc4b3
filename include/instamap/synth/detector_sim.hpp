#pragma once
/// A simulated instance segmenter that makes the errors Mask R-CNN makes:
/// soft, under-confident and blobby boundaries, missed detections, class
/// confusions and occasional false positives.
#include <cstdint>
#include <vector>

#include <opencv2/core.hpp>

#include "instamap/io/predictions.hpp"

namespace instamap::synth {

struct DetectorSimConfig {
  double min_area_fraction = 0.0015;  ///< instances smaller than this share of the image are not detected
  double miss_probability = 0.08;     ///< of a clearly visible instance
  double small_miss_probability = 0.3;  ///< of an instance under 4x the minimum area
  double confusion_probability = 0.12;  ///< arg-max class is wrong
  double false_positive_rate = 0.06;  ///< expected false positives per frame
  /// Depth inside the object where p reaches 0.5·p_max: > 0 under-segments,
  /// < 0 bleeds outwards (p reaches 0.5 that many pixels outside the object).
  double boundary_offset_px = 3.0;
  double boundary_softness_px = 2.0;  ///< logistic scale of the boundary ramp
  double boundary_wobble_px = 1.5;    ///< amplitude of the smooth boundary perturbation
  /// Mask R-CNN's mask head: when > 0, the soft mask is computed at this many
  /// cells square inside the object's box and upsampled bilinearly (28 in
  /// Mask R-CNN), which gives its blobby outlines; 0 = full resolution.
  int coarse_mask_size = 0;
};

/// The detector error models of the benchmarks: "under" (the default:
/// under-segmenting soft masks), "bleed" (masks that spill 3 px outwards),
/// "coarse" (Mask R-CNN-like 28x28 masks upsampled to the box). Throws
/// std::invalid_argument for another name.
DetectorSimConfig detectorModel(const std::string& name);

/// Soft object probability of pixels at signed distance d (pixels, > 0
/// inside) from the true boundary: p_max · logistic((d - offset) / softness).
float softMaskValue(float signed_distance, float offset, float softness, float p_max);

/// Simulated detections for one frame. `labels` is CV_16UC1 (0 = background),
/// instance_class maps id -> class index into `classes`.
io::FramePredictions simulateDetections(const cv::Mat& labels, const std::vector<int>& instance_class,
                                        const std::vector<std::string>& classes,
                                        const DetectorSimConfig& config, std::uint64_t seed);

}  // namespace instamap::synth
