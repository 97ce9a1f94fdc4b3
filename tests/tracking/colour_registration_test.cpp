// The colour registration test: colour edges at the depth edges (registered)
// or beside them (colour from another camera), and the weight factor.
#include <gtest/gtest.h>

#include <random>

#include "instamap/tracking/colour_registration.hpp"

using namespace instamap;
using tracking::ColourRegistration;
using tracking::ColourRegistrationConfig;

namespace {

constexpr int kW = 160, kH = 120;

/// Depth: discs 0.5 m in front of a wall at 2 m, one per quadrant. Colour
/// gradients: the discs' outlines moved by (dx, dy) pixels, plus texture
/// noise everywhere.
struct Frame {
  cv::Mat gx, gy, depth;
};
Frame discs(int dx, int dy, unsigned seed, double noise = 0.05) {
  Frame f;
  f.depth = cv::Mat(kH, kW, CV_32F, cv::Scalar(2.0f));
  cv::Mat intensity(kH, kW, CV_32F, cv::Scalar(0.3f));
  const cv::Point centres[] = {{40, 30}, {120, 30}, {40, 90}, {120, 90}};
  for (const cv::Point& c : centres) {
    cv::circle(f.depth, c, 18, cv::Scalar(1.5f), cv::FILLED);
    cv::circle(intensity, c + cv::Point(dx, dy), 18, cv::Scalar(0.8f), cv::FILLED);
  }
  std::mt19937 rng(seed);
  std::normal_distribution<float> n(0.0f, static_cast<float>(noise));
  for (int v = 0; v < kH; ++v)
    for (int u = 0; u < kW; ++u) intensity.at<float>(v, u) += n(rng);
  f.gx = cv::Mat::zeros(kH, kW, CV_32F);
  f.gy = cv::Mat::zeros(kH, kW, CV_32F);
  for (int v = 1; v < kH - 1; ++v)
    for (int u = 1; u < kW - 1; ++u) {
      f.gx.at<float>(v, u) = 0.5f * (intensity.at<float>(v, u + 1) - intensity.at<float>(v, u - 1));
      f.gy.at<float>(v, u) = 0.5f * (intensity.at<float>(v + 1, u) - intensity.at<float>(v - 1, u));
    }
  return f;
}

tracking::RegistrationTest test(const Frame& f) { return tracking::registrationTest(f.gx, f.gy, f.depth, {}); }

}  // namespace

TEST(ColourRegistration, RegisteredColourScoresOneAndShiftedColourLess) {
  const auto registered = test(discs(0, 0, 1));
  ASSERT_TRUE(registered.evidence);
  EXPECT_EQ(registered.quadrants, 4);
  EXPECT_NEAR(registered.score, 1.0, 1e-9);
  for (const auto& [dx, dy] : {std::pair{6, 0}, std::pair{0, -5}, std::pair{4, 4}}) {
    const auto shifted = test(discs(dx, dy, 2));
    ASSERT_TRUE(shifted.evidence) << dx << "," << dy;
    EXPECT_LT(shifted.score, 0.7) << dx << "," << dy;  // the outline lies beside the depth edge
  }
}

TEST(ColourRegistration, NoTextureOrNoDepthEdgesIsNoEvidence) {
  Frame flat = discs(0, 0, 3);
  flat.gx.setTo(0.0f);
  flat.gy.setTo(0.0f);
  EXPECT_FALSE(test(flat).evidence);
  Frame wall = discs(0, 0, 4);
  wall.depth.setTo(2.0f);
  EXPECT_FALSE(test(wall).evidence);
  // Gradients of noise alone have no peak either.
  Frame noise = discs(0, 0, 5, 0.2);
  cv::randn(noise.gx, 0.0, 0.2);
  cv::randn(noise.gy, 0.0, 0.2);
  EXPECT_FALSE(test(noise).evidence);
}

TEST(ColourRegistration, TheFactorFollowsTheRunningMedian) {
  ColourRegistrationConfig c;  // 0.7 .. 0.85, 3 tests, window 9
  EXPECT_EQ(tracking::registrationFactor(0.9, c), 1.0);
  EXPECT_EQ(tracking::registrationFactor(0.6, c), 0.0);
  EXPECT_NEAR(tracking::registrationFactor(0.775, c), 0.5, 1e-12);
  ColourRegistration check(c);
  tracking::RegistrationTest bad;
  bad.evidence = true;
  bad.score = 0.5;
  check.add(bad);
  check.add(bad);
  EXPECT_EQ(check.factor(), 1.0);  // too few tests
  tracking::RegistrationTest none;  // no evidence: not counted
  check.add(none);
  EXPECT_EQ(check.tests(), 2u);
  check.add(bad);
  EXPECT_EQ(check.factor(), 0.0);
  // The median of the last 9: one good test among bad ones changes nothing,
  // a majority of good ones restores the weight.
  tracking::RegistrationTest good = bad;
  good.score = 0.98;
  check.add(good);
  EXPECT_EQ(check.factor(), 0.0);
  for (int i = 0; i < 5; ++i) check.add(good);
  EXPECT_EQ(check.factor(), 1.0);
  EXPECT_TRUE(check.due(0));
  EXPECT_FALSE(check.due(5));
  EXPECT_TRUE(check.due(10));
  c.enabled = false;
  ColourRegistration off(c);
  for (int i = 0; i < 5; ++i) off.add(bad);
  EXPECT_EQ(off.factor(), 1.0);
  EXPECT_FALSE(off.due(0));
}
