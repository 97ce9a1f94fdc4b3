#pragma once
/// Per-frame image features that say whether the colour image can help
/// registration (input of the learned photometric weight, seed paper
/// Sec. "Adaptive weight"): gradient statistics per pyramid level, blur,
/// exposure, histogram entropy, valid depth, and their change from the
/// previous frame. A few milliseconds at 640x480.
#include <array>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

namespace instamap::tracking {

struct RgbFeatureConfig {
  double min_gradient = 0.004;  ///< intensity/pixel, as the tracker's rgb_min_gradient (share of pixels above)
  int saturated_level = 250;    ///< 8-bit grey at or above: saturated
  int dark_level = 5;           ///< 8-bit grey at or below: dark
};

/// The features' names, in the order of frameFeatures' output.
const std::vector<std::string>& rgbFeatureNames();

/// Features of one frame without the change terms (those need the previous
/// frame: see withChanges). rgb CV_8UC3, depth CV_16UC1 (0 = invalid, may be empty).
std::vector<double> frameFeatures(const cv::Mat& rgb, const cv::Mat& depth, const RgbFeatureConfig& config = {});

/// Appends the change from the previous frame's features (zero for the first
/// frame: pass an empty `previous`).
std::vector<double> withChanges(const std::vector<double>& current, const std::vector<double>& previous);

/// Shannon entropy (bits) of a 256-bin histogram of 8-bit grey values.
double histogramEntropy(const cv::Mat& grey);

}  // namespace instamap::tracking
