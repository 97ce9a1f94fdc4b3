#include "instamap/core/camera.hpp"

#include <cmath>
#include <sstream>

#include "instamap/core/pose.hpp"

namespace instamap {

Intrinsics Intrinsics::scaled(int level) const {
  const double s = std::ldexp(1.0, -level);
  // Pixel (i, j) at level l covers full-resolution pixels [2^l i, 2^l (i+1)).
  return {fx * s, fy * s, (cx + 0.5) * s - 0.5, (cy + 0.5) * s - 0.5};
}

std::string imageSizeProblem(int width, int height) {
  if (width >= kMinImageSide && height >= kMinImageSide && width <= kMaxImageSide && height <= kMaxImageSide) return "";
  std::ostringstream ss;
  ss << "image is " << width << "x" << height << "; instamap needs " << kMinImageSide << " to " << kMaxImageSide
     << " pixels per side (the 3-level pyramid needs at least " << kMinImageSide << ")";
  return ss.str();
}

std::string Intrinsics::problem(int width, int height) const {
  std::ostringstream ss;
  if (!(std::isfinite(fx) && std::isfinite(fy) && std::isfinite(cx) && std::isfinite(cy))) {
    ss << "intrinsics are not finite";
  } else if (fx <= 0.0 || fy <= 0.0) {
    ss << "focal lengths must be positive (fx=" << fx << ", fy=" << fy << ")";
  } else if (width > 0 && height > 0 &&
             (cx < 0.0 || cy < 0.0 || cx > width - 1.0 || cy > height - 1.0)) {
    ss << "principal point (" << cx << ", " << cy << ") lies outside the " << width << "x"
       << height << " image";
  }
  return ss.str();
}

bool isValidPose(const Pose& pose, double tolerance) {
  if (!pose.matrix().allFinite()) return false;
  const Eigen::Matrix3d R = pose.linear();
  return (R.transpose() * R - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff() < tolerance &&
         R.determinant() > 0.0;
}

}  // namespace instamap
