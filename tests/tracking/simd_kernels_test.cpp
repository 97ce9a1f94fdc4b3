// The SIMD Gauss-Newton rows against the double reference, on every Highway
// target this build compiled and this CPU runs (util/simd.hpp).
#include <cstring>

#include <gtest/gtest.h>

#include <hwy/targets.h>

#include "instamap/core/se3.hpp"
#include "instamap/map/splat_renderer.hpp"
#include "instamap/map/surfel_fusion.hpp"
#include "instamap/preprocess/frame_preprocessor.hpp"
#include "instamap/synth/camera_path.hpp"
#include "instamap/synth/renderer.hpp"
#include "instamap/synth/sequence_writer.hpp"
#include "instamap/tracking/joint_tracker.hpp"
#include "instamap/util/simd.hpp"
#include "../../lib/tracking/gauss_newton_kernel.hpp"

using namespace instamap;

namespace {

struct System {
  Eigen::Matrix<double, 6, 6> A;
  Eigen::Matrix<double, 6, 1> b;
  std::size_t icp_n = 0, rgb_n = 0;
  double icp_sq = 0, rgb_sq = 0;
};

/// A map fused from noisy frames and a later frame to track (so that
/// residuals, Huber weights and rejections all occur).
struct Scenario {
  Intrinsics K = synth::syntheticIntrinsics(320, 240);
  map::MapConfig mc;
  map::SurfelMap surfels{mc};
  map::SplatRenderer renderer{map::RenderConfig{}, K, 320, 240};
  Pose last;
  preprocess::FramePyramid frame;
  map::RenderedModel model;

  Scenario() {
    const synth::Scene scene = synth::makeDefaultScene();
    synth::RenderConfig rc;
    rc.width = 320;
    rc.height = 240;
    rc.K = K;
    preprocess::FramePreprocessor pre({}, K, 5000.0);
    map::SurfelFusion fusion;
    for (int i = 0; i < 12; ++i) {
      last = synth::cameraPose({}, 1.0 + 0.002 * i);
      const auto f = synth::render(scene, last, rc, static_cast<std::uint32_t>(i + 1));
      const auto index = renderer.renderPoints(surfels, last, map::SurfelFilter::Active, i);
      fusion.fuse(surfels, pre.process(f.rgb, f.depth), index, last, i);
    }
    const auto f = synth::render(scene, synth::cameraPose({}, 1.1), rc, 99);
    frame = pre.process(f.rgb, f.depth);
    model = renderer.render(surfels, last, map::SurfelFilter::Active, 12, true);
  }
};

System build(const preprocess::Level& live, const map::ModelLevel& model, const Pose& model_pose, const Pose& T,
             double w_rgb, bool simd) {
  tracking::TrackerConfig c;
  c.simd = simd;
  System s;
  tracking::JointTracker(c).buildSystem(live, model, model_pose, T, w_rgb, 0.03, s.A, s.b, s.icp_n, s.rgb_n, s.icp_sq,
                                        s.rgb_sq);
  return s;
}

/// Float lanes against double: sums agree to about 1e-5 relative (measured
/// 1e-7 to 4e-6 on AVX3, AVX2, SSE4, SSSE3 and SCALAR); a few
/// pixels at a rejection threshold (distance, angle, rounding to the nearest
/// model pixel) may go either way, each moving a sum by at most one term.
void expectClose(const System& simd, const System& ref, const std::string& what) {
  SCOPED_TRACE(what);
  ASSERT_GT(ref.icp_n, 1000u);
  const double tol_n = 2e-3;
  EXPECT_NEAR(static_cast<double>(simd.icp_n), static_cast<double>(ref.icp_n), tol_n * static_cast<double>(ref.icp_n));
  EXPECT_NEAR(static_cast<double>(simd.rgb_n), static_cast<double>(ref.rgb_n), tol_n * static_cast<double>(ref.rgb_n) + 1);
  EXPECT_LT((simd.A - ref.A).norm(), 1e-4 * ref.A.norm());
  EXPECT_LT((simd.b - ref.b).norm(), 1e-4 * ref.b.norm() + 1e-9);
  EXPECT_NEAR(simd.icp_sq, ref.icp_sq, 1e-4 * ref.icp_sq);
  EXPECT_NEAR(simd.rgb_sq, ref.rgb_sq, 1e-4 * ref.rgb_sq + 1e-12);
  // The step both systems take agrees far better than the tracker's convergence test (1e-4).
  const Eigen::Matrix<double, 6, 1> xs = simd.A.ldlt().solve(-simd.b), xr = ref.A.ldlt().solve(-ref.b);
  EXPECT_LT((xs - xr).norm(), 1e-6 + 1e-3 * xr.norm());
}

class SimdTargets : public ::testing::Test {
protected:
  void TearDown() override { hwy::SetSupportedTargetsForTest(0); }
};

}  // namespace

TEST_F(SimdTargets, GaussNewtonRowsMatchTheReferenceOnEveryTarget) {
  Scenario s;
  Pose T = s.last;  // 5 mm and half a degree off the model pose
  T.translation() += Eigen::Vector3d(0.004, -0.003, 0.001);
  T.linear() = T.linear() * Eigen::AngleAxisd(0.5 * M_PI / 180, Eigen::Vector3d(0.3, 1, 0.2).normalized()).toRotationMatrix();
  const auto targets = hwy::SupportedAndGeneratedTargets();
  ASSERT_FALSE(targets.empty());
  for (const std::int64_t target : targets) {
    hwy::SetSupportedTargetsForTest(target);
    for (int l = 0; l < preprocess::kLevels; ++l) {
      const auto L = static_cast<std::size_t>(l);
      for (const double w_rgb : {0.0, 0.01}) {
        const std::string what = std::string(hwy::TargetName(target)) + " level " + std::to_string(l) + " w_rgb " +
                                 std::to_string(w_rgb);
        const System ref = build(s.frame.levels[L], s.model.levels[L], s.model.pose, T, w_rgb, false);
        const System vec = build(s.frame.levels[L], s.model.levels[L], s.model.pose, T, w_rgb, true);
        if (l == 2 && ref.icp_n <= 1000u) continue;
        expectClose(vec, ref, what);
        if (w_rgb > 0) {
          EXPECT_GT(ref.rgb_n, 100u) << what;
        }
      }
    }
  }
}

// The rows load a run of consecutive model pixels contiguously instead of
// gathering it: the sums must be the gathered ones bit for bit, row by row,
// on every target and level, with and without the photometric term (with the
// scenario's small motion most lane groups are such runs).
TEST_F(SimdTargets, ContiguousRunsGiveTheGatheredSumsBitForBit) {
  Scenario s;
  Pose T = s.last;
  T.translation() += Eigen::Vector3d(0.004, -0.003, 0.001);
  T.linear() = T.linear() * Eigen::AngleAxisd(0.5 * M_PI / 180, Eigen::Vector3d(0.3, 1, 0.2).normalized()).toRotationMatrix();
  for (const std::int64_t target : hwy::SupportedAndGeneratedTargets()) {
    hwy::SetSupportedTargetsForTest(target);
    for (int l = 0; l < preprocess::kLevels; ++l) {
      const auto L = static_cast<std::size_t>(l);
      for (const double w_rgb : {0.0, 0.01}) {
        SCOPED_TRACE(std::string(hwy::TargetName(target)) + " level " + std::to_string(l) + " w_rgb " +
                     std::to_string(w_rgb));
        tracking::detail::GaussNewtonInputs in = tracking::detail::gaussNewtonInputs(
            tracking::TrackerConfig{}, s.frame.levels[L], s.model.levels[L], s.model.pose, T, w_rgb, 0.03, 1.0);
        double pairs = 0;
        for (int v = 0; v < in.height; ++v) {
          double runs[tracking::detail::kAcc] = {0}, gathered[tracking::detail::kAcc] = {0};
          in.gather_only = false;
          const int n = tracking::detail::accumulateRowSimd(in, v, runs);
          in.gather_only = true;
          ASSERT_EQ(tracking::detail::accumulateRowSimd(in, v, gathered), n);
          ASSERT_EQ(std::memcmp(runs, gathered, sizeof runs), 0) << "row " << v;
          pairs += runs[tracking::detail::kIcpN];
        }
        EXPECT_GT(pairs, 100.0);
      }
    }
  }
}

TEST_F(SimdTargets, RowsWhoseWidthIsNoMultipleOfTheLanesAreComplete) {
  Scenario s;
  // 317 columns: every target leaves a tail for the reference to add.
  preprocess::Level live = s.frame.levels[0];
  const cv::Rect roi(0, 0, 317, 240);
  live.vertex = live.vertex(roi).clone();
  live.normal = live.normal(roi).clone();
  live.intensity = live.intensity(roi).clone();
  for (const std::int64_t target : hwy::SupportedAndGeneratedTargets()) {
    hwy::SetSupportedTargetsForTest(target);
    const System ref = build(live, s.model.levels[0], s.model.pose, s.last, 0.01, false);
    const System vec = build(live, s.model.levels[0], s.model.pose, s.last, 0.01, true);
    expectClose(vec, ref, hwy::TargetName(target));
  }
}

TEST_F(SimdTargets, TrackedPosesAgreeWithTheReference) {
  Scenario s;
  for (const double w_rgb : {0.0, 0.01}) {
    tracking::TrackerConfig c;
    c.simd = false;
    const auto ref = tracking::JointTracker(c).track(s.frame, s.model, s.last, w_rgb);
    c.simd = true;
    const auto vec = tracking::JointTracker(c).track(s.frame, s.model, s.last, w_rgb);
    ASSERT_FALSE(ref.lost) << ref.reason;
    ASSERT_FALSE(vec.lost) << vec.reason;
    // Both stop once |xi| < convergence (1e-4: 0.1 mm, 1e-4 rad), so they can
    // differ by up to one such step; float rounding alone moves them far less.
    const double tol = c.convergence;
    EXPECT_LT((vec.pose.translation() - ref.pose.translation()).norm(), tol) << w_rgb;
    EXPECT_LT(rotationAngle(vec.pose.inverse() * ref.pose), tol) << w_rgb;
    EXPECT_NEAR(static_cast<double>(vec.icp_inliers), static_cast<double>(ref.icp_inliers), 2e-3 * static_cast<double>(ref.icp_inliers));
  }
}

TEST(Simd, NamesTheDispatchedTarget) {
  const std::string target = simd::dispatchedTarget();
  EXPECT_FALSE(target.empty());
  EXPECT_NE(simd::compiledTargets().find(simd::enabled() ? target : std::string(" ")), std::string::npos);
}
