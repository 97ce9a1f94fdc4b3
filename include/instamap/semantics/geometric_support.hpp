#pragma once
/// Cutting a detection mask at the geometry (issue 10): the part of a binary
/// mask that its core reaches over a continuous surface. A step between
/// 4-neighbours is allowed when their depths differ by less than a window that
/// grows with depth and their normals by less than a crease angle; so a mask
/// that bleeds over an object's silhouette (depth jump) or down onto the table
/// it stands on (concave crease) is cut there.
#include <algorithm>
#include <cmath>

#include <opencv2/core.hpp>

namespace instamap::semantics {

struct GeometricSupportConfig {
  bool enabled = false;          ///< off: masks are used as detected
  double depth_step = 0.01;      ///< metres at 1 m between neighbours, times z^2 beyond
  double crease_deg = 35.0;      ///< largest normal change between neighbours
  int core_erosion_px = 3;       ///< the seed: the mask eroded by this much (the mask itself if that is empty)
};

/// Whether two neighbouring pixels lie on one continuous surface.
inline bool continuousSurface(float z1, float z2, const cv::Vec3f& n1, const cv::Vec3f& n2, float depth_step,
                              float cos_crease) {
  if (!(z1 > 0.0f) || !(z2 > 0.0f) || std::isnan(n1[0]) || std::isnan(n2[0])) return false;
  const float zm = 0.5f * (z1 + z2);
  const float window = depth_step * std::max(1.0f, zm * zm);
  return std::abs(z1 - z2) < window && n1.dot(n2) > cos_crease;
}

/// The mask's pixels (CV_8UC1, non-zero = in) reached from its core, as CV_8UC1
/// 255/0. `depth` CV_32F metres (0 = invalid), `normal` CV_32FC3 (NaN = invalid).
cv::Mat geometricSupport(const cv::Mat& mask, const cv::Mat& depth, const cv::Mat& normal,
                         const GeometricSupportConfig& config);

}  // namespace instamap::semantics
