#include <gtest/gtest.h>

#include <random>

#include "instamap/core/error.hpp"
#include "instamap/eval/trajectory_metrics.hpp"
#include "instamap/eval/trajectory_plot.hpp"
#include "support/test_support.hpp"

using namespace instamap;
using namespace instamap::eval;

namespace {

Trajectory helix(int n, double dt = 1.0 / 30.0) {
  Trajectory t;
  for (int i = 0; i < n; ++i) {
    const double s = i * dt;
    Pose p = Pose::Identity();
    p.translation() = Eigen::Vector3d(std::cos(s), std::sin(s), 0.2 * s);
    p.linear() = Eigen::AngleAxisd(0.3 * s, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    t.push_back({100.0 + s, p});
  }
  return t;
}

Pose someRigid() {
  Pose T = Pose::Identity();
  T.linear() = Eigen::AngleAxisd(0.7, Eigen::Vector3d(0.2, -0.5, 1).normalized()).toRotationMatrix();
  T.translation() = Eigen::Vector3d(1.5, -2.0, 0.3);
  return T;
}

}  // namespace

TEST(Horn, RecoversKnownRigidTransform) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-1, 1);
  Eigen::Matrix3Xd m(3, 20);
  for (int i = 0; i < 20; ++i) m.col(i) = Eigen::Vector3d(u(rng), u(rng), u(rng));
  const Pose T = someRigid();
  const Pose est = hornAlign(m, T * m);
  EXPECT_TRUE(est.matrix().isApprox(T.matrix(), 1e-10));
  EXPECT_GT(est.linear().determinant(), 0.0);
}

TEST(Ate, ZeroForRigidlyMovedCopy) {
  const Trajectory gt = helix(100);
  Trajectory est = gt;
  for (auto& sp : est) sp.pose = someRigid() * sp.pose;
  const auto r = computeAte(gt, est);
  EXPECT_EQ(r.pairs, 100u);
  EXPECT_LT(r.rmse, 1e-9);
}

TEST(Ate, KnownPerturbation) {
  // Alternating +-d offsets along a fixed axis orthogonal to the plane of
  // motion: alignment cannot remove them (mean zero), so RMSE = d.
  const Trajectory gt = helix(200);
  Trajectory est = gt;
  const double d = 0.01;
  for (std::size_t i = 0; i < est.size(); ++i) est[i].pose.translation().z() += (i % 2 ? d : -d);
  const auto r = computeAte(gt, est);
  EXPECT_NEAR(r.rmse, d, 2e-4);
  EXPECT_NEAR(r.max, d, 5e-4);
}

TEST(Ate, AssociationWindowAndTooFewPairs) {
  // 10 Hz, so that a shifted stamp has no other pose within the window.
  const Trajectory gt = helix(50, 0.1);
  Trajectory est = helix(50, 0.1);
  for (auto& sp : est) sp.timestamp += 0.015;  // within 0.02
  EXPECT_EQ(computeAte(gt, est).pairs, 50u);
  for (auto& sp : est) sp.timestamp += 0.01;  // now 0.025 apart
  EXPECT_THROW(computeAte(gt, est), std::invalid_argument);
  AteOptions o;
  o.offset = -0.025;
  EXPECT_EQ(computeAte(gt, est, o).pairs, 50u);
  EXPECT_THROW(computeAte(gt, Trajectory(est.begin(), est.begin() + 2), o), std::invalid_argument);
}

TEST(Rpe, ZeroForRigidlyMovedCopyAndKnownDrift) {
  const Trajectory gt = helix(90);
  Trajectory est = gt;
  for (auto& sp : est) sp.pose = someRigid() * sp.pose;  // RPE is invariant to this
  auto r = computeRpe(gt, est, {});
  EXPECT_GT(r.pairs, 50u);
  EXPECT_LT(r.trans_rmse, 1e-9);
  EXPECT_LT(r.rot_rmse_deg, 1e-5);
  // Scale the estimate's motion by 1.1 (position drift): relative errors are
  // 10% of the relative motion.
  est = gt;
  for (auto& sp : est) sp.pose.translation() *= 1.1;
  RpeOptions frames;
  frames.unit = DeltaUnit::Frames;
  frames.delta = 1;
  r = computeRpe(gt, est, frames);
  EXPECT_EQ(r.pairs, 88u);  // pairs (i, i+1) except the one ending at the last pose
  const double step = (gt[1].pose.translation() - gt[0].pose.translation()).norm();
  EXPECT_NEAR(r.trans_rmse, 0.1 * step, 0.02 * step);
}

TEST(Median, EvenAndOdd) {
  EXPECT_DOUBLE_EQ(median({3, 1, 2}), 2.0);
  EXPECT_DOUBLE_EQ(median({4, 1, 2, 3}), 2.5);
}

TEST(Plot, WritesPng) {
  test::TempDir tmp;
  const Trajectory gt = helix(60);
  Trajectory est = gt;
  for (auto& sp : est) sp.pose.translation().x() += 0.01 * std::sin(sp.timestamp * 10);
  plotAte(computeAte(gt, est), tmp / "p.png", "test");
  EXPECT_GT(std::filesystem::file_size(tmp / "p.png"), 1000u);
  EXPECT_THROW(plotAte(computeAte(gt, est), tmp / "no" / "dir" / "p.png"), InputError);
}
