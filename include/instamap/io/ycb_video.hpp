#pragma once
/// YCB-Video frames (Xiang et al., PoseCNN): NNNNNN-color.png, -depth.png,
/// -label.png (uint8 YCB class index per pixel) and -meta.mat (MATLAB v5:
/// intrinsic_matrix, factor_depth, cls_indexes, poses), read as a sequence
/// with labels.
#include <filesystem>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include "instamap/core/camera.hpp"

namespace instamap::io {

struct YcbMeta {
  Intrinsics K;
  double factor_depth = 0.0;  ///< depth units per metre
  std::vector<int> cls_indexes;  ///< YCB class index (1-based) of each object in the frame
  std::vector<Eigen::Matrix<double, 3, 4>> poses;  ///< object-to-camera [R | t] per object
};

/// Reads and checks a meta.mat file; throws InputError naming the file and
/// the missing or malformed variable.
YcbMeta readYcbMeta(const std::filesystem::path& file);

struct YcbFrame {
  std::string stem;  ///< "NNNNNN"
  cv::Mat rgb;       ///< CV_8UC3 BGR
  cv::Mat depth;     ///< CV_16UC1 raw units (meta.factor_depth per metre)
  cv::Mat labels;    ///< CV_16UC1 YCB class index, 0 = background
  YcbMeta meta;
};

class YcbSequence {
public:
  /// The frames of a folder (by NNNNNN-color.png, sorted). Throws InputError
  /// when the folder is missing or holds no frames.
  static YcbSequence open(const std::filesystem::path& dir);
  std::size_t size() const { return stems_.size(); }
  const std::string& stem(std::size_t i) const { return stems_.at(i); }
  const std::filesystem::path& dir() const { return dir_; }
  /// Loads one frame and checks every file (existence, type, size agreement,
  /// that every label value is listed in cls_indexes). Throws InputError.
  YcbFrame load(std::size_t i) const;

private:
  std::filesystem::path dir_;
  std::vector<std::string> stems_;
};

}  // namespace instamap::io
