#include <gtest/gtest.h>

#include <algorithm>
#include <limits>

#include <Eigen/Eigenvalues>

#include "instamap/core/se3.hpp"
#include "instamap/map/splat_renderer.hpp"
#include "instamap/map/surfel_fusion.hpp"
#include "instamap/preprocess/frame_preprocessor.hpp"
#include "instamap/synth/camera_path.hpp"
#include "instamap/synth/renderer.hpp"
#include "instamap/synth/sequence_writer.hpp"
#include "instamap/tracking/joint_tracker.hpp"

using namespace instamap;

namespace {

/// A map fused from a few noiseless frames at their true poses, and the
/// frame to track.
struct Scenario {
  Intrinsics K = synth::syntheticIntrinsics(320, 240);
  preprocess::PreprocessConfig pc;
  map::MapConfig mc;
  map::SurfelMap surfels{mc};
  map::SplatRenderer renderer{map::RenderConfig{}, K, 320, 240};
  Pose last, target;
  preprocess::FramePyramid frame;

  explicit Scenario(double gap_frames) {
    const synth::Scene scene = synth::makeDefaultScene();
    synth::RenderConfig rc;
    rc.width = 320;
    rc.height = 240;
    rc.K = K;
    rc.noise = false;
    preprocess::FramePreprocessor pre(pc, K, 5000.0);
    map::SurfelFusion fusion;
    for (int i = 0; i < 24; ++i) {  // 24 alpha > c_stable over most of the image
      last = synth::cameraPose({}, 1.0 + 0.001 * i);
      const auto f = synth::render(scene, last, rc, 1);
      const auto index = renderer.renderPoints(surfels, last, map::SurfelFilter::Active, i);
      fusion.fuse(surfels, pre.process(f.rgb, f.depth), index, last, i);
    }
    target = synth::cameraPose({}, 1.011 + gap_frames / 30.0);
    const auto f = synth::render(scene, target, rc, 2);
    frame = pre.process(f.rgb, f.depth);
  }
};

double translationError(const Pose& a, const Pose& b) { return (a.translation() - b.translation()).norm(); }

}  // namespace

class JointTrackerConverges : public ::testing::TestWithParam<double> {};

TEST_P(JointTrackerConverges, RecoversTheTruePose) {
  const double w_rgb = GetParam();
  Scenario s(3.0);  // three frames of motion at 30 Hz
  const auto model = s.renderer.render(s.surfels, s.last, map::SurfelFilter::StableActive, 24, true);
  ASSERT_GT(cv::countNonZero(model.levels[0].depth > 0), 20000);
  tracking::JointTracker tracker;
  const double start_err = translationError(s.last, s.target);
  ASSERT_GT(start_err, 0.01);
  const auto r = tracker.track(s.frame, model, s.last, w_rgb);
  EXPECT_FALSE(r.lost) << r.reason;
  // From ~29 mm off. Measured floors at 320x240 on this map: ~3 mm with ICP
  // alone (normals blended at depth edges, surfel discretisation), ~1 mm
  // with the photometric term.
  EXPECT_LT(translationError(r.pose, s.target), w_rgb > 0 ? 0.002 : 0.004);
  EXPECT_LT(rotationAngle(r.pose.inverse() * s.target), 0.2 * M_PI / 180);
  EXPECT_GT(r.icp_inliers, 10000u);
  if (w_rgb > 0) {
    EXPECT_GT(r.rgb_inliers, 1000u);
  }
}

INSTANTIATE_TEST_SUITE_P(IcpAndJoint, JointTrackerConverges, ::testing::Values(0.0, 0.01));

TEST(JointTracker, ALevelStopsWhenConvergedOrLevelledOff) {
  tracking::TrackerConfig c;
  c.convergence = 1e-4;
  c.stall_ratio = 0.9;
  c.stall_below = 5e-4;
  const double first = std::numeric_limits<double>::infinity();
  EXPECT_TRUE(tracking::levelStops(0.9e-4, first, c));  // converged
  EXPECT_FALSE(tracking::levelStops(2e-4, first, c));   // a level's first update is never a stall
  EXPECT_FALSE(tracking::levelStops(2e-4, 3e-4, c));    // still shrinking (0.67x)
  EXPECT_TRUE(tracking::levelStops(2e-4, 2.1e-4, c));   // 0.95x: levelled off
  EXPECT_TRUE(tracking::levelStops(2.5e-4, 2e-4, c));   // grew
  EXPECT_FALSE(tracking::levelStops(6e-4, 6e-4, c));    // levelled off, but far from converged
  c.stall_ratio = 0.0;                                   // the rule off: convergence only
  EXPECT_FALSE(tracking::levelStops(2.5e-4, 2e-4, c));
  EXPECT_FALSE(tracking::levelStops(2e-4, first, c));
  EXPECT_TRUE(tracking::levelStops(0.5e-4, 2e-4, c));
}

TEST(JointTracker, TheStallRuleKeepsThePose) {
  // On noiseless frames the updates shrink until they converge: the rule
  // changes nothing here (on 7-Scenes it ends a finest level after 4.3
  // instead of 5.5 iterations on average).
  Scenario s(3.0);
  const auto model = s.renderer.render(s.surfels, s.last, map::SurfelFilter::StableActive, 24, true);
  tracking::TrackerConfig off;
  off.stall_ratio = 0.0;
  const tracking::TrackerConfig on;
  ASSERT_GT(on.stall_ratio, 0.0);
  for (const double w_rgb : {0.0, 0.01}) {
    SCOPED_TRACE(w_rgb);
    const auto a = tracking::JointTracker(off).track(s.frame, model, s.last, w_rgb);
    const auto b = tracking::JointTracker(on).track(s.frame, model, s.last, w_rgb);
    ASSERT_FALSE(a.lost) << a.reason;
    ASSERT_FALSE(b.lost) << b.reason;
    EXPECT_LE(b.iterations, a.iterations);
    EXPECT_LT(translationError(a.pose, b.pose), 5e-4);
    EXPECT_LT(rotationAngle(a.pose.inverse() * b.pose), 0.02 * M_PI / 180);
  }
}

/// The free-space check of the result (free_space.hpp) on a rendered map:
/// at the true pose few live points lie behind the model; with the camera
/// taken for 10 cm nearer the scene than it is, those beyond the margin (5 %
/// of their depth) do, well above what the lost-frame test allows by default
/// (4x the recent share and at least 5 %); taken for farther away, they lie
/// in front, not behind.
TEST(JointTracker, ReportsTheLivePointsBehindTheModel) {
  Scenario s(3.0);
  const auto model = s.renderer.render(s.surfels, s.last, map::SurfelFilter::StableActive, 24, true);
  const tracking::JointTracker tracker;
  const auto r = tracker.track(s.frame, model, s.last, 0.01);
  ASSERT_FALSE(r.lost) << r.reason;
  const float margin = static_cast<float>(tracker.config().behind_margin);
  const auto at = [&](const Pose& p) { return tracking::countBehindModel(s.frame.levels[1], model.levels[1], model.pose, p, margin); };
  EXPECT_DOUBLE_EQ(r.behind_model, at(r.pose).fraction());
  EXPECT_GT(at(s.target).compared, 5000u);  // of the 160x120 pixels of level 1
  EXPECT_LT(at(s.target).fraction(), 0.02);
  Pose nearer = s.target, farther = s.target;
  nearer.translation() += 0.1 * s.target.linear().col(2);  // 10 cm along the viewing direction
  farther.translation() -= 0.1 * s.target.linear().col(2);
  EXPECT_GT(at(nearer).fraction(), std::max(0.05, 4.0 * at(s.target).fraction()));
  EXPECT_LT(at(farther).fraction(), 0.02);
}

TEST(JointTracker, EmptyModelIsLostAndKeepsTheGuess) {
  Scenario s(1.0);
  map::SurfelMap empty;
  const auto model = s.renderer.render(empty, s.last, map::SurfelFilter::StableActive, 24, true);
  tracking::JointTracker tracker;
  const auto r = tracker.track(s.frame, model, s.last, 0.01);
  EXPECT_TRUE(r.lost);
  EXPECT_FALSE(r.reason.empty());
  EXPECT_TRUE(r.pose.isApprox(s.last));
}

TEST(JointTracker, ImplausibleJumpIsLost) {
  Scenario s(1.0);
  const auto model = s.renderer.render(s.surfels, s.last, map::SurfelFilter::StableActive, 24, true);
  tracking::TrackerConfig c;
  c.max_translation = 1e-4;  // any real motion is now "implausible"
  const auto r = tracking::JointTracker(c).track(s.frame, model, s.last, 0.0);
  EXPECT_TRUE(r.lost);
  EXPECT_EQ(r.reason, "implausible jump");
}

TEST(JointTracker, NormalEquationsAreSymmetricPositiveAndZeroAtTheSolution) {
  Scenario s(0.0);
  const auto model = s.renderer.render(s.surfels, s.last, map::SurfelFilter::StableActive, 24, true);
  tracking::JointTracker tracker;
  Eigen::Matrix<double, 6, 6> A;
  Eigen::Matrix<double, 6, 1> b;
  std::size_t ni, nr;
  double si, sr;
  tracker.buildSystem(s.frame.levels[0], model.levels[0], model.pose, s.target, 0.0, 0.05, A, b, ni, nr, si, sr);
  EXPECT_TRUE(A.isApprox(A.transpose()));
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, 6, 6>> eig(A);
  EXPECT_GT(eig.eigenvalues().minCoeff(), 0.0);
  // The residuals at the true pose are small, and clearly smaller than 1 cm / 1 degree away.
  const double at_truth = std::sqrt(si / static_cast<double>(ni));
  EXPECT_LT(at_truth, 3e-3);
  Pose off = s.target;
  off.translation() += Eigen::Vector3d(0.01, 0, 0);
  off.linear() = off.linear() * Eigen::AngleAxisd(M_PI / 180, Eigen::Vector3d::UnitY()).toRotationMatrix();
  tracker.buildSystem(s.frame.levels[0], model.levels[0], model.pose, off, 0.0, 0.05, A, b, ni, nr, si, sr);
  EXPECT_LT(at_truth, 0.5 * std::sqrt(si / static_cast<double>(ni)));
}
