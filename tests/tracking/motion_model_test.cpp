#include "instamap/tracking/motion_model.hpp"

#include <gtest/gtest.h>

namespace instamap {
namespace {

Pose at(double x, double y, double z, double yaw) {
  Pose T = Pose::Identity();
  T.linear() = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  T.translation() = Eigen::Vector3d(x, y, z);
  return T;
}

TEST(Se3, LogIsTheInverseOfExp) {
  for (const Vector6d& xi : {Vector6d((Vector6d() << 0.1, -0.2, 0.3, 0.0, 0.0, 0.0).finished()),
                            Vector6d((Vector6d() << 0.1, -0.2, 0.3, 0.2, -0.1, 0.4).finished()),
                            Vector6d((Vector6d() << 0.0, 0.0, 0.0, 1e-12, 0.0, 0.0).finished())}) {
    EXPECT_LT((logSE3(expSE3(xi)) - xi).norm(), 1e-9) << xi.transpose();
  }
}

TEST(MotionModel, WithoutThePriorItIsTheConstantVelocity) {
  const Pose a = at(1, 2, 0.5, 0.3), b = at(1.02, 2.01, 0.5, 0.32);
  const Matrix6d A = Matrix6d::Identity() * 1e4;
  EXPECT_LT((tracking::dampedMotion(a, b, A, 0.0).matrix() - (a.inverse() * b).matrix()).norm(), 1e-12);
}

TEST(MotionModel, WellHeldDirectionsKeepTheirMotionWeakOnesLoseIt) {
  // A motion with a part in every direction.
  const Pose a = at(1, 2, 0.5, 0.3);
  const Pose b = expSE3((Vector6d() << 0.02, 0.01, -0.01, 0.01, -0.02, 0.02).finished()) * a;
  const double eps = 0.1;
  // Information of the same strength in every direction: the whole motion
  // shrinks by 1 / (1 + eps).
  const Matrix6d even = Matrix6d::Identity() * 1e4;
  const Vector6d xi = logSE3(b * a.inverse());
  const Pose m = tracking::dampedMotion(a, b, even, eps);
  EXPECT_LT((logSE3(b * m * b.inverse()) - xi / (1 + eps)).norm(), 1e-9);
  // World x translation barely held (a camera facing a plane along x): its
  // part of the motion is not extrapolated, the rest almost fully.
  Matrix6d weak = even;
  weak(0, 0) = 1.0;
  const Vector6d d = logSE3(b * tracking::dampedMotion(a, b, weak, eps) * b.inverse());
  const double mean_t = weak.topLeftCorner<3, 3>().trace() / 3.0;
  EXPECT_NEAR(d(0), xi(0) * 1.0 / (1.0 + eps * mean_t), 1e-9);
  EXPECT_LT(std::abs(d(0)), 0.01 * std::abs(xi(0)));
  for (int k = 1; k < 6; ++k) {
    const double strength = weak(k, k), prior = eps * (k < 3 ? mean_t : 1e4);
    EXPECT_NEAR(d(k), xi(k) * strength / (strength + prior), 1e-9) << k;
    EXPECT_GT(std::abs(d(k)), 0.85 * std::abs(xi(k))) << k;
  }
}

TEST(MotionModel, WithoutInformationTheMotionIsKept) {
  // A zero information matrix (nothing tracked) leaves the plain motion: the
  // prior has no scale to be relative to.
  const Pose a = at(0, 0, 0, 0), b = at(0.01, 0, 0, 0.01);
  EXPECT_LT((tracking::dampedMotion(a, b, Matrix6d::Zero(), 0.1).matrix() - (a.inverse() * b).matrix()).norm(), 1e-12);
}

}  // namespace
}  // namespace instamap
