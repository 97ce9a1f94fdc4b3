#pragma once
/// Small SE(3) helpers for Gauss-Newton on poses.
#include <Eigen/Geometry>

#include "instamap/core/pose.hpp"

namespace instamap {

using Vector6d = Eigen::Matrix<double, 6, 1>;
using Matrix6d = Eigen::Matrix<double, 6, 6>;

/// Skew-symmetric matrix [v]x with [v]x w = v x w.
inline Eigen::Matrix3d skew(const Eigen::Vector3d& v) {
  Eigen::Matrix3d m;
  m << 0, -v.z(), v.y(), v.z(), 0, -v.x(), -v.y(), v.x(), 0;
  return m;
}

/// Exponential map of xi = (rho, phi): rotation exp([phi]x) and translation
/// V(phi) rho, the exact SE(3) exponential.
inline Pose expSE3(const Vector6d& xi) {
  const Eigen::Vector3d rho = xi.head<3>(), phi = xi.tail<3>();
  const double theta = phi.norm();
  const Eigen::Matrix3d W = skew(phi);
  Eigen::Matrix3d R, V;
  if (theta < 1e-10) {
    R = Eigen::Matrix3d::Identity() + W;
    V = Eigen::Matrix3d::Identity() + 0.5 * W;
  } else {
    const double s = std::sin(theta), c = std::cos(theta), t2 = theta * theta;
    R = Eigen::Matrix3d::Identity() + (s / theta) * W + ((1 - c) / t2) * W * W;
    V = Eigen::Matrix3d::Identity() + ((1 - c) / t2) * W + ((theta - s) / (t2 * theta)) * W * W;
  }
  Pose T = Pose::Identity();
  T.linear() = R;
  T.translation() = V * rho;
  return T;
}

/// Logarithm of a rigid transform: the xi with expSE3(xi) = T (|phi| < pi).
inline Vector6d logSE3(const Pose& T) {
  const Eigen::AngleAxisd aa(T.linear());
  const double theta = aa.angle();
  const Eigen::Vector3d phi = theta * aa.axis();
  const Eigen::Matrix3d W = skew(phi);
  Eigen::Matrix3d Vinv = Eigen::Matrix3d::Identity() - 0.5 * W;
  if (theta > 1e-10) {
    const double t2 = theta * theta;
    Vinv += (1.0 / t2) * (1.0 - theta * std::sin(theta) / (2.0 * (1.0 - std::cos(theta)))) * W * W;
  }
  Vector6d xi;
  xi.head<3>() = Vinv * T.translation();
  xi.tail<3>() = phi;
  return xi;
}

/// The nearest proper rigid transform: rotation re-projected onto SO(3).
/// Compositions drift otherwise, and Isometry's transpose-inverse compounds it.
inline Pose orthonormalized(const Pose& T) {
  Pose out = Pose::Identity();
  out.linear() = Eigen::Quaterniond(T.linear()).normalized().toRotationMatrix();
  out.translation() = T.translation();
  return out;
}

/// Rotation angle (radians) and translation length of a relative pose.
inline double rotationAngle(const Pose& T) { return Eigen::AngleAxisd(T.linear()).angle(); }

}  // namespace instamap
