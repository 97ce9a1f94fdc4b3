#pragma once
/// 2D instance IoU of masks reprojected from the map and of single-frame
/// predictions against ground-truth instance labels (Hoang et al., Table of
/// 2D segmentation). Map instances are matched one-to-one to ground-truth
/// instances by the Hungarian method on total overlap over the sequence.
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core.hpp>

namespace instamap::eval {

/// Maximum-weight one-to-one assignment (Hungarian / Kuhn-Munkres, O(n^3)):
/// result[r] = column of row r, or -1. Pairs of weight <= 0 are left out.
std::vector<int> hungarianMaximize(const Eigen::MatrixXd& weight);

/// Joint pixel counts of two label images (CV_16UC1 or CV_32S): count of
/// (a, b) over pixels, for all label pairs including 0.
std::map<std::pair<int, int>, std::size_t> jointLabelCounts(const cv::Mat& a, const cv::Mat& b);

/// IoU = |A ∩ B| / |A ∪ B| from counts (0 when both are empty).
inline double iouFromCounts(std::size_t intersection, std::size_t area_a, std::size_t area_b) {
  const std::size_t uni = area_a + area_b - intersection;
  return uni == 0 ? 0.0 : static_cast<double>(intersection) / static_cast<double>(uni);
}

struct ObjectIou {
  int gt_id = 0;
  std::string gt_class;
  int map_id = 0;             ///< matched map instance, 0 = none
  int frames = 0;             ///< frames where the object is visible
  double single_frame = 0.0;  ///< mean over those frames
  double map = 0.0;
  /// Pixel totals over all frames of the matched map instance: precision =
  /// |map ∩ gt| / |map|, recall = |map ∩ gt| / |gt| (0 when unmatched).
  double map_precision = 0.0, map_recall = 0.0;
  int map_instances = 0;      ///< map instances whose largest overlap is this object (1 = not split)
  double area_fraction = 0.0;  ///< mean share of the image the object covers where visible
};

struct IouResult {
  double single_frame = 0.0, map = 0.0;  ///< mean over (frame, visible object) pairs
  std::size_t pairs = 0, frames = 0;
  std::vector<ObjectIou> objects;
};

struct IouOptions {
  std::filesystem::path predictions;  ///< default SEQUENCE/predictions
  double mask_threshold = 0.5;
  std::size_t min_gt_pixels = 1;      ///< objects covering fewer pixels in a frame do not count there
};

/// Evaluates a run: ground truth SEQUENCE/labels/<stem>.png with
/// SEQUENCE/instances.json, map masks RUN_DIR/masks/<stem>.png (frames
/// without a map mask are skipped), predictions as in docs/formats.md.
/// Throws InputError naming the file for missing or invalid input.
IouResult evaluateIou(const std::filesystem::path& sequence, const std::filesystem::path& run_dir,
                      const IouOptions& options = {});

}  // namespace instamap::eval
