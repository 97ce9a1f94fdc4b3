#pragma once
/// Keyframe codes from randomized ferns (Glocker et al., "Real-Time RGB-D
/// Camera Relocalization via Randomized Ferns for Keyframe Encoding", 2015):
/// each fern tests one pixel of a downsampled RGB-D image against a threshold
/// per channel (R, G, B, depth), giving a 4-bit code; a frame's code is one
/// value per fern. Two frames differ by the block-wise Hamming distance, the
/// share of ferns whose codes differ (Eq. 3 there). The database keeps, per
/// fern and code value, the keyframes that have it, so that a query costs one
/// pass over the ferns and their keyframe lists.
#include <cstdint>
#include <vector>

#include <opencv2/core.hpp>

namespace instamap::loop {

struct FernConfig {
  int ferns = 500;                 ///< number of ferns, [1, 100000]
  int width = 80, height = 60;     ///< the downsampled image the tests read
  double min_depth = 0.3, max_depth = 4.0;  ///< range of the depth thresholds (metres)
  int seed = 1;                    ///< fern positions and thresholds
};

using FernCode = std::vector<std::uint8_t>;  ///< one 4-bit code per fern

class FernDatabase {
public:
  explicit FernDatabase(const FernConfig& config = {});

  /// The code of a frame: bgr CV_8UC3 and depth CV_32F metres (0 = invalid),
  /// of the same size (any; both are downsampled to width x height).
  FernCode encode(const cv::Mat& bgr, const cv::Mat& depth) const;

  /// Block-wise Hamming distance in [0, 1]: 0 for equal codes.
  static double dissimilarity(const FernCode& a, const FernCode& b);

  struct Match {
    int id = -1;                 ///< keyframe id (order of add)
    double dissimilarity = 1.0;
  };
  /// The k stored codes nearest to `code`, nearest first (ties: older first).
  std::vector<Match> nearest(const FernCode& code, std::size_t k) const;

  /// Stores a code; returns its id.
  int add(const FernCode& code);
  std::size_t size() const { return count_; }
  const FernConfig& config() const { return config_; }

private:
  struct Fern {
    int u = 0, v = 0;
    std::uint8_t r = 0, g = 0, b = 0;
    float depth = 0.0f;
  };
  FernConfig config_;
  std::vector<Fern> ferns_;
  std::vector<std::vector<int>> table_;  ///< [fern * 16 + code] -> keyframe ids
  std::size_t count_ = 0;
};

}  // namespace instamap::loop
