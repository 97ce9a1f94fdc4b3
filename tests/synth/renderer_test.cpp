#include <gtest/gtest.h>

#include <cmath>

#include "instamap/synth/camera_path.hpp"
#include "instamap/synth/renderer.hpp"
#include "instamap/synth/sequence_writer.hpp"

using namespace instamap;
using namespace instamap::synth;

namespace {

RenderConfig smallConfig(bool noise) {
  RenderConfig c;
  c.width = 160;
  c.height = 120;
  c.K = syntheticIntrinsics(160, 120);
  c.noise = noise;
  return c;
}

}  // namespace

TEST(Renderer, LabelledPixelsBackProjectOntoTheirObject) {
  const Scene scene = makeDefaultScene();
  const RenderConfig cfg = smallConfig(false);
  const Pose T = cameraPose(CameraPathConfig{}, 1.0);
  const RenderedFrame f = render(scene, T, cfg, 1);
  int checked = 0;
  for (int v = 0; v < cfg.height; ++v)
    for (int u = 0; u < cfg.width; ++u) {
      const int id = f.labels.at<std::uint16_t>(v, u);
      if (!id) continue;
      const Primitive* prim = nullptr;
      for (const auto& p : scene.primitives)
        if (p.instance == id) prim = &p;
      ASSERT_NE(prim, nullptr);
      const double z = f.depth_true.at<float>(v, u);
      const Eigen::Vector3d pw = T * cfg.K.backproject(u, v, z);
      // Distance-based check: the point is within float precision of the
      // surface (signed implicit for boxes/cylinders/ellipsoids ~ 1).
      Hit h;
      const Eigen::Vector3d dir = (pw - T.translation()).normalized();
      ASSERT_TRUE(intersect(*prim, T.translation(), dir, 1e-6, h));
      EXPECT_NEAR(h.t, (pw - T.translation()).norm(), 1e-5);
      ++checked;
    }
  EXPECT_GT(checked, 200);
}

TEST(Renderer, NoiselessDepthIsQuantisedTruth) {
  const RenderConfig cfg = smallConfig(false);
  const RenderedFrame f = render(makeDefaultScene(), cameraPose(CameraPathConfig{}, 0.0), cfg, 1);
  for (int v = 0; v < cfg.height; v += 7)
    for (int u = 0; u < cfg.width; u += 7) {
      const double z = f.depth_true.at<float>(v, u);
      // depth_true is stored as float: rounding may differ by one unit.
      EXPECT_LE(std::abs(f.depth.at<std::uint16_t>(v, u) - quantiseDepth(z, 5000.0)), 1);
    }
}

TEST(Renderer, DeterministicPerSeed) {
  const RenderConfig cfg = smallConfig(true);
  const Scene s = makeDefaultScene();
  const Pose T = cameraPose(CameraPathConfig{}, 2.0);
  const RenderedFrame a = render(s, T, cfg, 42), b = render(s, T, cfg, 42), c = render(s, T, cfg, 43);
  EXPECT_EQ(cv::norm(a.depth, b.depth, cv::NORM_INF), 0.0);
  EXPECT_EQ(cv::norm(a.rgb, b.rgb, cv::NORM_INF), 0.0);
  EXPECT_GT(cv::norm(a.depth, c.depth, cv::NORM_L1), 0.0);
  EXPECT_EQ(cv::norm(a.labels, c.labels, cv::NORM_INF), 0.0);  // labels are noiseless
}

TEST(Renderer, KinectNoiseMatchesTheModel) {
  const RenderConfig cfg = smallConfig(true);
  const Scene s = makeDefaultScene();
  const Pose T = cameraPose(CameraPathConfig{}, 0.5);
  // Pool (noisy - true) / sigma(z) over several renders of the same view.
  double sum = 0, sum2 = 0;
  int n = 0, dropped = 0, valid_truth = 0;
  for (std::uint64_t seed = 0; seed < 4; ++seed) {
    const RenderedFrame f = render(s, T, cfg, seed);
    for (int v = 0; v < cfg.height; ++v)
      for (int u = 0; u < cfg.width; ++u) {
        const double z = f.depth_true.at<float>(v, u);
        if (z < 0.5 || z > 4.5) continue;
        ++valid_truth;
        const int d = f.depth.at<std::uint16_t>(v, u);
        if (!d) {
          ++dropped;
          continue;
        }
        const double r = (d / 5000.0 - z) / depthSigma(cfg.kinect, z);
        sum += r;
        sum2 += r * r;
        ++n;
      }
  }
  ASSERT_GT(n, 1000);
  const double mean = sum / n, sd = std::sqrt(sum2 / n - mean * mean);
  EXPECT_NEAR(mean, 0.0, 0.1);
  EXPECT_NEAR(sd, 1.0, 0.15);  // quantisation (0.2 mm) adds little at these depths
  const double drop_rate = static_cast<double>(dropped) / valid_truth;
  EXPECT_GT(drop_rate, cfg.kinect.random_dropout * 0.5);
  EXPECT_LT(drop_rate, 0.2);
}

TEST(SensorNoise, SigmaGrowsQuadraticallyAndGrazingDropsOut) {
  KinectNoiseConfig c;
  EXPECT_NEAR(depthSigma(c, 0.4), c.sigma_base, 1e-12);
  EXPECT_NEAR(depthSigma(c, 2.4) - c.sigma_base, 4 * (depthSigma(c, 1.4) - c.sigma_base), 1e-12);
  EXPECT_DOUBLE_EQ(dropoutProbability(c, 10), c.random_dropout);
  EXPECT_DOUBLE_EQ(dropoutProbability(c, 85), 1.0);
  EXPECT_GT(dropoutProbability(c, 78), dropoutProbability(c, 72));
  std::mt19937_64 rng(1);
  EXPECT_EQ(noisyDepth(c, 2.0, std::cos(85.0 * M_PI / 180.0), rng), 0.0);
  EXPECT_EQ(quantiseDepth(1.0, 5000.0), 5000);
  EXPECT_EQ(quantiseDepth(0.0, 5000.0), 0);
  EXPECT_EQ(quantiseDepth(20.0, 5000.0), 0);  // beyond uint16
}
