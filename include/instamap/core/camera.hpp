#pragma once
/// Pinhole camera model shared by every module.
#include <Eigen/Core>
#include <string>

namespace instamap {

/// Image sides instamap accepts: the 3-level pyramid (1/4 size at the top)
/// and the bilateral and splat windows need at least 16 pixels; beyond 8192
/// a frame's planes no longer fit in a sensible amount of memory.
inline constexpr int kMinImageSide = 16;
inline constexpr int kMaxImageSide = 8192;
/// "" when width x height is within those bounds, else the problem.
std::string imageSizeProblem(int width, int height);

/// Pinhole intrinsics in pixels (TUM convention: pixel centres at integer coordinates).
struct Intrinsics {
  double fx = 525.0;
  double fy = 525.0;
  double cx = 319.5;
  double cy = 239.5;

  /// Projects a camera-frame point (z forward) to pixel coordinates.
  Eigen::Vector2d project(const Eigen::Vector3d& p) const {
    return {fx * p.x() / p.z() + cx, fy * p.y() / p.z() + cy};
  }
  /// Back-projects pixel (u, v) at depth z (metres) to a camera-frame point.
  Eigen::Vector3d backproject(double u, double v, double z) const {
    return {(u - cx) * z / fx, (v - cy) * z / fy, z};
  }
  /// Intrinsics of the image downsampled by 2^level (pixel-centre preserving).
  Intrinsics scaled(int level) const;
  /// Empty when usable for an image of width x height, else what is wrong.
  std::string problem(int width, int height) const;
};

/// Intrinsics plus the depth image's units.
struct CameraModel {
  Intrinsics K;
  double depth_units_per_metre = 5000.0;
  std::string source;  ///< where the values came from, for the log
};

}  // namespace instamap
