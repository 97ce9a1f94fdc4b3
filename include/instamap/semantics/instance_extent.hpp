#pragma once
/// What each instance will cover in the image, not only what is rendered of
/// it so far (issue 10). Every labelled surfel of an instance is projected at
/// the tracked pose with no visibility test, so an object's far side, first
/// seen when the camera comes round, falls inside the footprint its near
/// side casts. Per cell of a coarse grid the footprint keeps the instance's
/// depth range, so that a detection counts for an instance only where the
/// measured depth lies within that range (an occluded object behind the
/// detected one does not).
#include <map>
#include <vector>

#include <opencv2/core.hpp>

#include "instamap/core/camera.hpp"
#include "instamap/core/pose.hpp"
#include "instamap/map/surfel_map.hpp"

namespace instamap::semantics {

struct ExtentConfig {
  int cell_px = 8;             ///< footprint grid cell edge (pixels); valid 1..64
  double depth_margin = 0.05;  ///< metres beyond an instance's depth range that still count
};

/// One instance's footprint in one cell: its surfels' depth range there.
struct FootprintEntry {
  int id = 0;
  float z_min = 0.0f, z_max = 0.0f;
};

/// The grid cell of pixel (u, v), or -1 outside the grid.
inline int footprintCell(double u, double v, int cell_px, cv::Size grid) {
  if (!(u >= 0.0 && v >= 0.0)) return -1;
  const int cu = static_cast<int>(u) / cell_px, cv_ = static_cast<int>(v) / cell_px;
  return cu < grid.width && cv_ < grid.height ? cv_ * grid.width + cu : -1;
}

/// Whether measured depth z is consistent with an entry's depth range.
inline bool depthWithin(const FootprintEntry& e, float z, float margin) {
  return z >= e.z_min - margin && z <= e.z_max + margin;
}

class InstanceFootprints {
public:
  /// Projects every object surfel (SurfelMap::objectInstance != 0) seen
  /// from `camera_to_world`; the footprint is dilated by one cell.
  static InstanceFootprints project(const map::SurfelMap& map, const Pose& camera_to_world, const Intrinsics& K,
                                    cv::Size image, const ExtentConfig& config = {});

  /// Per instance: the share of the mask's valid-depth pixels (CV_8UC1 mask,
  /// CV_32F depth in metres, 0 = invalid) that lie in its footprint at a
  /// consistent depth. Instances with no such pixel are absent.
  std::map<int, double> explained(const cv::Mat& mask, const cv::Mat& depth) const;
  /// Per instance: the share of its footprint cells (in view) that the mask
  /// covers for at least half of the cell's pixels.
  std::map<int, double> inside(const cv::Mat& mask) const;

  cv::Size grid() const { return grid_; }
  const std::vector<FootprintEntry>& cell(int index) const { return cells_[static_cast<std::size_t>(index)]; }

private:
  ExtentConfig config_;
  cv::Size grid_;
  std::vector<std::vector<FootprintEntry>> cells_;
  std::map<int, std::size_t> cell_count_;  // id -> footprint cells in view
};

}  // namespace instamap::semantics
