#pragma once
/// The predictions format: per-frame instance segmentation output of any
/// detector (docs/formats.md).
///   <dir>/<stem>.json : {"classes": [...], "weight": w (optional),
///                        "instances": [{"mask": "<stem>_<k>.png",
///                                       "class_probs": [...], "score": s}, ...]}
///   <dir>/<stem>_<k>.png : 8-bit soft mask, value = round(255 p).
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

namespace instamap::io {

/// How far a class-probability vector's sum may be from 1.
inline constexpr double kClassProbSumTolerance = 1e-3;

struct PredictedInstance {
  cv::Mat mask;                     ///< CV_8UC1 soft mask, 255 = certain object
  std::vector<double> class_probs;  ///< over FramePredictions::classes
  double score = 1.0;
  std::string mask_file;            ///< file name inside the predictions folder
};

struct FramePredictions {
  std::vector<std::string> classes;  ///< classes[0] = background
  std::optional<double> weight;      ///< the frame's photometric weight, if given
  std::vector<PredictedInstance> instances;
};

/// Writes <dir>/<stem>.json and the masks (names assigned as <stem>_<k>.png).
void writePredictions(const std::filesystem::path& dir, const std::string& stem,
                      const FramePredictions& predictions);

/// Reads and validates one frame. nullopt when <stem>.json does not exist
/// (no detections). Throws InputError naming the file for broken JSON, a
/// missing or unreadable mask, a mask of the wrong size, a class vector of
/// the wrong length or one that does not sum to 1 (tolerance 1e-3).
std::optional<FramePredictions> readPredictions(const std::filesystem::path& dir,
                                                const std::string& stem, cv::Size image_size);

/// Only the frame's "weight" (no masks read); nullopt without a JSON file or
/// without the field. Throws InputError for broken JSON or a bad weight.
std::optional<double> readPredictedWeight(const std::filesystem::path& dir, const std::string& stem);

}  // namespace instamap::io
