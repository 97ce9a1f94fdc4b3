#include <gtest/gtest.h>

#include <random>

#include "instamap/preprocess/frame_preprocessor.hpp"

using namespace instamap;
using namespace instamap::preprocess;

TEST(Preprocess, DepthToMetresGatesRange) {
  cv::Mat raw(1, 4, CV_16UC1);
  raw.at<std::uint16_t>(0, 0) = 0;
  raw.at<std::uint16_t>(0, 1) = 1000;   // 0.2 m: too close
  raw.at<std::uint16_t>(0, 2) = 5000;   // 1 m
  raw.at<std::uint16_t>(0, 3) = 20000;  // 4 m: beyond the cutoff
  const cv::Mat d = depthToMetres(raw, 5000.0, 0.3, 3.0);
  EXPECT_EQ(d.at<float>(0, 0), 0.0f);
  EXPECT_EQ(d.at<float>(0, 1), 0.0f);
  EXPECT_FLOAT_EQ(d.at<float>(0, 2), 1.0f);
  EXPECT_EQ(d.at<float>(0, 3), 0.0f);
}

TEST(Preprocess, BilateralSmoothsNoiseButKeepsSteps) {
  cv::Mat d(40, 40, CV_32F);
  std::mt19937 rng(3);
  std::normal_distribution<float> n(0.0f, 0.003f);
  for (int v = 0; v < 40; ++v)
    for (int u = 0; u < 40; ++u) d.at<float>(v, u) = (u < 20 ? 1.0f : 1.5f) + n(rng);
  d.at<float>(10, 10) = 0.0f;  // a hole stays a hole
  PreprocessConfig c;
  const cv::Mat f = bilateralFilterDepth(d, c);
  EXPECT_EQ(f.at<float>(10, 10), 0.0f);
  double raw_var = 0, filt_var = 0;
  for (int v = 5; v < 35; ++v)
    for (int u = 2; u < 17; ++u) {
      raw_var += (d.at<float>(v, u) - 1.0) * (d.at<float>(v, u) - 1.0);
      if (f.at<float>(v, u) > 0) filt_var += (f.at<float>(v, u) - 1.0) * (f.at<float>(v, u) - 1.0);
    }
  EXPECT_LT(filt_var, 0.3 * raw_var);
  // Next to the 0.5 m step the far side does not leak in.
  EXPECT_NEAR(f.at<float>(20, 19), 1.0f, 0.01f);
  EXPECT_NEAR(f.at<float>(20, 20), 1.5f, 0.01f);
  // The fast interior path agrees with the per-pixel kernel.
  const float inv_2ss = static_cast<float>(1.0 / (2 * c.bilateral_sigma_space * c.bilateral_sigma_space));
  const float inv_2sd = static_cast<float>(1.0 / (2 * c.bilateral_sigma_depth * c.bilateral_sigma_depth));
  EXPECT_NEAR(f.at<float>(15, 15), bilateralDepthAt(d, 15, 15, c.bilateral_radius, inv_2ss, inv_2sd), 1e-6f);
}

TEST(Preprocess, DownsampleDepthGatesAcrossEdges) {
  cv::Mat d = (cv::Mat_<float>(2, 4) << 1.0f, 1.02f, 0.0f, 0.0f, 1.01f, 2.0f, 0.0f, 3.0f);
  const cv::Mat h = downsampleDepth(d, 0.03f);
  EXPECT_NEAR(h.at<float>(0, 0), (1.0f + 1.02f + 1.01f) / 3.0f, 1e-6f);  // 2.0 dropped
  EXPECT_FLOAT_EQ(h.at<float>(0, 1), 3.0f);
}

TEST(Preprocess, PlaneGivesItsNormalAndPyramidIntrinsicsAgree) {
  // Plane z = 2 + 0.5 x seen by a 64x48 camera.
  const Intrinsics K{60, 60, 31.5, 23.5};
  cv::Mat d(48, 64, CV_32F);
  for (int v = 0; v < 48; ++v)
    for (int u = 0; u < 64; ++u) {
      const double x = (u - K.cx) / K.fx, z = 2.0 / (1.0 - 0.5 * x);
      d.at<float>(v, u) = static_cast<float>(z);
    }
  const cv::Mat V = vertexMap(d, K), N = normalMap(V);
  const Eigen::Vector3f expected = Eigen::Vector3f(0.5f, 0.0f, -1.0f).normalized();
  const cv::Vec3f n = N.at<cv::Vec3f>(20, 30);
  EXPECT_NEAR(n[0], expected.x(), 1e-3);
  EXPECT_NEAR(n[2], expected.z(), 1e-3);
  EXPECT_TRUE(std::isnan(N.at<cv::Vec3f>(0, 0)[0]));  // border
  // A 2x2 block's mean pixel back-projects with the scaled intrinsics.
  const cv::Mat d1 = downsampleDepth(d, 1.0f);
  const Intrinsics K1 = K.scaled(1);
  const Eigen::Vector3d p1 = K1.backproject(10, 8, d1.at<float>(8, 10));
  const Eigen::Vector3d p0 = K.backproject(20.5, 16.5, d1.at<float>(8, 10));
  EXPECT_LT((p1 - p0).norm(), 1e-9);
}

TEST(Preprocess, GradientsOfARamp) {
  cv::Mat I(10, 10, CV_32F);
  for (int v = 0; v < 10; ++v)
    for (int u = 0; u < 10; ++u) I.at<float>(v, u) = 0.1f * static_cast<float>(u) + 0.02f * static_cast<float>(v);
  cv::Mat gx, gy;
  gradients(I, gx, gy);
  EXPECT_NEAR(gx.at<float>(5, 5), 0.1f, 1e-6f);
  EXPECT_NEAR(gy.at<float>(5, 5), 0.02f, 1e-6f);
}

TEST(Preprocess, FramePyramidHasThreeLevels) {
  const Intrinsics K{525, 525, 319.5, 239.5};
  FramePreprocessor pre(PreprocessConfig{}, K, 5000.0);
  const cv::Mat rgb(480, 640, CV_8UC3, cv::Scalar(10, 100, 200));
  const cv::Mat depth(480, 640, CV_16UC1, cv::Scalar(7500));
  const FramePyramid f = pre.process(rgb, depth);
  EXPECT_EQ(f.levels[2].depth.cols, 160);
  EXPECT_DOUBLE_EQ(f.levels[2].K.fx, 525.0 / 4);
  EXPECT_NEAR(f.levels[1].depth.at<float>(100, 100), 1.5f, 1e-6f);
  EXPECT_NEAR(f.levels[0].intensity.at<float>(0, 0), luma(cv::Vec3b(10, 100, 200)), 1e-6f);
  const cv::Vec3f n = f.levels[0].normal.at<cv::Vec3f>(240, 320);
  EXPECT_NEAR(n[2], -1.0f, 1e-5f);  // a wall facing the camera
}

TEST(Preprocess, BilateralKeepsSlantedPlanesInPlace) {
  // A floor seen at a grazing angle: depth is far from affine in pixels.
  const Intrinsics K{100, 100, 39.5, 29.5};
  cv::Mat d(60, 80, CV_32F);
  for (int v = 0; v < 60; ++v)
    for (int u = 0; u < 80; ++u) {
      const double y = (v - K.cy) / K.fy;
      d.at<float>(v, u) = static_cast<float>(1.0 / (0.3 + 0.6 * y + 0.4));  // 1/z affine in y
    }
  const cv::Mat f = bilateralFilterDepth(d, PreprocessConfig{});
  double worst = 0;
  for (int v = 3; v < 57; ++v)
    for (int u = 3; u < 77; ++u)
      if (d.at<float>(v, u) < 3.0f) worst = std::max(worst, std::abs(static_cast<double>(f.at<float>(v, u) - d.at<float>(v, u))));
  EXPECT_LT(worst, 2e-5);
}
