// Issue 10: masks cut at depth edges and creases.
#include <gtest/gtest.h>

#include "instamap/semantics/geometric_support.hpp"

using namespace instamap::semantics;

namespace {

cv::Mat filled(cv::Size s, cv::Vec3f n) { return cv::Mat(s, CV_32FC3, cv::Scalar(n[0], n[1], n[2])); }

}  // namespace

TEST(GeometricSupport, ContinuousSurfaceRule) {
  const cv::Vec3f front(0, 0, -1), up(0, -1, 0);
  EXPECT_TRUE(continuousSurface(1.0f, 1.005f, front, front, 0.01f, 0.82f));
  EXPECT_FALSE(continuousSurface(1.0f, 1.3f, front, front, 0.01f, 0.82f)) << "depth jump";
  EXPECT_FALSE(continuousSurface(1.0f, 1.0f, front, up, 0.01f, 0.82f)) << "crease";
  EXPECT_FALSE(continuousSurface(0.0f, 1.0f, front, front, 0.01f, 0.82f)) << "invalid depth";
  EXPECT_TRUE(continuousSurface(3.0f, 3.05f, front, front, 0.01f, 0.82f)) << "the window grows with z^2";
}

TEST(GeometricSupport, ABleedingMaskIsCutAtTheSilhouetteAndTheCrease) {
  const cv::Size size(60, 40);
  cv::Mat depth(size, CV_32F, cv::Scalar(1.3f));  // the wall behind
  cv::Mat normal = filled(size, {0, 0, -1});
  depth(cv::Rect(20, 10, 20, 20)).setTo(1.0f);   // the object, 30 cm in front
  normal(cv::Rect(20, 30, 20, 10)).setTo(cv::Scalar(0, -1, 0));  // the table below it: same depth rows, a crease
  depth(cv::Rect(20, 30, 20, 10)).setTo(1.0f);
  cv::Mat mask = cv::Mat::zeros(size, CV_8UC1);
  mask(cv::Rect(17, 7, 26, 26)).setTo(255);  // bleeds 3 px all round, onto the wall and the table
  GeometricSupportConfig c;
  c.enabled = true;
  const cv::Mat keep = geometricSupport(mask, depth, normal, c);
  EXPECT_EQ(cv::countNonZero(keep), 20 * 20) << "exactly the object";
  EXPECT_EQ(cv::countNonZero(keep(cv::Rect(20, 10, 20, 20))), 400);
  // Without geometry to stop it, the whole mask is kept.
  const cv::Mat flat(size, CV_32F, cv::Scalar(1.0f));
  EXPECT_EQ(cv::countNonZero(geometricSupport(mask, flat, filled(size, {0, 0, -1}), c)), 26 * 26);
}
