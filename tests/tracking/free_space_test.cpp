#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "instamap/tracking/free_space.hpp"

namespace instamap {
namespace {

constexpr int kW = 40, kH = 30;

/// A live level seeing a fronto-parallel plane at depth z (NaN where `hole`).
preprocess::Level livePlane(float z, bool hole_in_the_middle = false) {
  preprocess::Level l;
  l.K = Intrinsics{40.0, 40.0, 20.0, 15.0};
  l.vertex.create(kH, kW, CV_32FC3);
  const float nan = std::numeric_limits<float>::quiet_NaN();
  for (int v = 0; v < kH; ++v)
    for (int u = 0; u < kW; ++u) {
      const bool hole = hole_in_the_middle && u >= 10 && u < 30 && v >= 10 && v < 20;
      l.vertex.at<cv::Vec3f>(v, u) = hole ? cv::Vec3f(nan, nan, nan)
                                          : cv::Vec3f(static_cast<float>((u - 20.0) / 40.0) * z,
                                                      static_cast<float>((v - 15.0) / 40.0) * z, z);
    }
  return l;
}

/// A model level with depth z, empty in the left half when `half`.
map::ModelLevel modelPlane(float z, bool half = false) {
  map::ModelLevel m;
  m.depth = cv::Mat(kH, kW, CV_32F, cv::Scalar(z));
  if (half) m.depth.colRange(0, kW / 2).setTo(0.0f);
  return m;
}

Pose translated(double z) {
  Pose p = Pose::Identity();
  p.translation() = Eigen::Vector3d(0, 0, z);
  return p;
}

TEST(FreeSpace, BehindMeansFartherThanTheMarginOfTheModelDepth) {
  EXPECT_FALSE(tracking::behindSurface(1.0f, 1.0f, 0.05f));
  EXPECT_FALSE(tracking::behindSurface(1.04f, 1.0f, 0.05f));
  EXPECT_TRUE(tracking::behindSurface(1.06f, 1.0f, 0.05f));
  EXPECT_TRUE(tracking::behindSurface(3.2f, 3.0f, 0.05f));
  EXPECT_FALSE(tracking::behindSurface(3.1f, 3.0f, 0.05f));  // the margin grows with depth
  EXPECT_FALSE(tracking::behindSurface(0.5f, 1.0f, 0.05f));  // in front: something new in the way
}

TEST(FreeSpace, CountsLivePointsBehindTheModelSurface) {
  const map::ModelLevel model = modelPlane(1.0f);
  const Pose I = Pose::Identity();
  const auto on = tracking::countBehindModel(livePlane(1.0f), model, I, I, 0.05f);
  EXPECT_EQ(on.compared, static_cast<std::size_t>(kW * kH));
  EXPECT_EQ(on.behind, 0u);
  EXPECT_EQ(on.fraction(), 0.0);
  EXPECT_EQ(tracking::countBehindModel(livePlane(1.2f), model, I, I, 0.05f).fraction(), 1.0);
  EXPECT_EQ(tracking::countBehindModel(livePlane(0.8f), model, I, I, 0.05f).fraction(), 0.0);
  EXPECT_EQ(tracking::countBehindModel(livePlane(1.04f), model, I, I, 0.05f).fraction(), 0.0);
  EXPECT_EQ(tracking::countBehindModel(livePlane(1.04f), model, I, I, 0.03f).fraction(), 1.0);
}

TEST(FreeSpace, OnlyPointsMeetingAModelSurfaceAreCompared) {
  const Pose I = Pose::Identity();
  const auto c = tracking::countBehindModel(livePlane(1.2f, true), modelPlane(1.0f, true), I, I, 0.05f);
  // The right half has model depth; the hole covers 10 of its columns in 10 rows.
  EXPECT_EQ(c.compared, static_cast<std::size_t>(kW / 2 * kH - 10 * 10));
  EXPECT_EQ(c.behind, c.compared);
  const auto none = tracking::countBehindModel(livePlane(1.0f), modelPlane(0.0f), I, I, 0.05f);
  EXPECT_EQ(none.compared, 0u);
  EXPECT_EQ(none.fraction(), 0.0);
}

TEST(FreeSpace, ThePosesPlaceTheLivePointsInTheModelCamera) {
  const map::ModelLevel model = modelPlane(1.0f);
  // The live camera 0.2 m behind the model camera sees the plane at 1.2 m:
  // at the right pose its points lie on the model surface.
  EXPECT_EQ(tracking::countBehindModel(livePlane(1.2f), model, Pose::Identity(), translated(-0.2), 0.05f).fraction(), 0.0);
  // Taken for the model camera's pose, they lie 0.2 m behind it.
  EXPECT_EQ(tracking::countBehindModel(livePlane(1.2f), model, Pose::Identity(), Pose::Identity(), 0.05f).fraction(), 1.0);
  // Only the relative pose counts.
  EXPECT_EQ(tracking::countBehindModel(livePlane(1.2f), model, translated(0.5), translated(0.3), 0.05f).fraction(), 0.0);
}

}  // namespace
}  // namespace instamap
