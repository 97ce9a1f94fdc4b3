#include <gtest/gtest.h>

#include <random>

#include "instamap/core/se3.hpp"
#include "instamap/tracking/residuals.hpp"

using namespace instamap;
using namespace instamap::tracking;

namespace {

Vector6d unit(int k, double h) {
  Vector6d xi = Vector6d::Zero();
  xi[k] = h;
  return xi;
}

/// A smooth synthetic "model image" so the photometric residual has an
/// analytic gradient: I(x, y) = sin(0.05 x) + cos(0.07 y).
double image(double x, double y) { return std::sin(0.05 * x) + std::cos(0.07 * y); }
double imageGx(double x, double) { return 0.05 * std::cos(0.05 * x); }
double imageGy(double, double y) { return -0.07 * std::sin(0.07 * y); }

}  // namespace

TEST(Se3, ExpIsAProperRigidTransform) {
  Vector6d xi;
  xi << 0.1, -0.2, 0.3, 0.4, -0.1, 0.25;
  const Pose T = expSE3(xi);
  EXPECT_TRUE(isValidPose(T, 1e-12));
  EXPECT_NEAR(rotationAngle(T), xi.tail<3>().norm(), 1e-12);
  EXPECT_TRUE(expSE3(Vector6d::Zero()).isApprox(Pose::Identity()));
  // Small xi: first order p -> p + rho + phi x p.
  const Eigen::Vector3d p(0.3, -0.4, 1.2);
  const Vector6d s = 1e-6 * xi;
  EXPECT_TRUE(((expSE3(s) * p) - (p + s.head<3>() + s.tail<3>().cross(p))).norm() < 1e-11);
}

TEST(Residuals, IcpJacobianMatchesFiniteDifferences) {
  std::mt19937 rng(1);
  std::uniform_real_distribution<double> u(-1, 1);
  for (int trial = 0; trial < 20; ++trial) {
    const Eigen::Vector3d p(u(rng), u(rng), 2 + u(rng)), vm(u(rng), u(rng), 2 + u(rng));
    const Eigen::Vector3d nm = Eigen::Vector3d(u(rng), u(rng), u(rng)).normalized();
    Jacobian J;
    const double r0 = icpResidual(p, vm, nm, J);
    EXPECT_NEAR(r0, nm.dot(p - vm), 1e-15);
    const double h = 1e-6;
    for (int k = 0; k < 6; ++k) {
      Jacobian unused;
      const double rp = icpResidual(expSE3(unit(k, h)) * p, vm, nm, unused);
      const double rm = icpResidual(expSE3(unit(k, -h)) * p, vm, nm, unused);
      EXPECT_NEAR(J[k], (rp - rm) / (2 * h), 1e-7) << "component " << k;
    }
  }
}

TEST(Residuals, PhotometricJacobianMatchesFiniteDifferences) {
  const Intrinsics K{525, 525, 319.5, 239.5};
  Pose model = Pose::Identity();  // camera-to-world of the model view
  model.linear() = Eigen::AngleAxisd(0.3, Eigen::Vector3d(1, 2, 0.5).normalized()).toRotationMatrix();
  model.translation() = Eigen::Vector3d(0.2, -0.1, 0.4);
  const Eigen::Matrix3d R_cw = model.linear().transpose();
  const Eigen::Vector3d t_cw = -R_cw * model.translation();
  auto residual = [&](const Eigen::Vector3d& p) {
    const Eigen::Vector3d pc = R_cw * p + t_cw;
    const Eigen::Vector2d uv = K.project(pc);
    return image(uv.x(), uv.y()) - 0.3;  // live intensity 0.3
  };
  std::mt19937 rng(2);
  std::uniform_real_distribution<double> u(-0.5, 0.5);
  for (int trial = 0; trial < 20; ++trial) {
    const Eigen::Vector3d p = model * Eigen::Vector3d(u(rng), u(rng), 1.5 + u(rng));
    const Eigen::Vector2d uv = K.project(R_cw * p + t_cw);
    const Jacobian J = photometricJacobian(p, R_cw, t_cw, K, imageGx(uv.x(), uv.y()), imageGy(uv.x(), uv.y()));
    const double h = 1e-6;
    for (int k = 0; k < 6; ++k) {
      const double fd = (residual(expSE3(unit(k, h)) * p) - residual(expSE3(unit(k, -h)) * p)) / (2 * h);
      EXPECT_NEAR(J[k], fd, 1e-5 * std::max(1.0, std::abs(fd))) << "component " << k;
    }
  }
}

TEST(Residuals, HuberWeight) {
  EXPECT_DOUBLE_EQ(huberWeight(0.5, 1.0), 1.0);
  EXPECT_DOUBLE_EQ(huberWeight(-4.0, 1.0), 0.25);
}

#include "instamap/tracking/rgb_weight.hpp"

TEST(RgbWeight, ConstantAndPredicted) {
  tracking::ConstantRgbWeight c(0.02);
  tracking::WeightContext ctx;
  EXPECT_DOUBLE_EQ(c.weight(ctx), 0.02);
  ctx.predicted_weight = 0.9;
  EXPECT_DOUBLE_EQ(c.weight(ctx), 0.02);  // ignores predictions
  tracking::PredictedRgbWeight p(0.01, 0.005);
  EXPECT_DOUBLE_EQ(p.weight(ctx), 0.009);  // p * w_max
  ctx.predicted_weight.reset();
  EXPECT_DOUBLE_EQ(p.weight(ctx), 0.005);  // no weight for this frame: fallback
  EXPECT_EQ(c.describe(), "const:0.02");
}
