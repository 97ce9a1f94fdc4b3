// The pyramid's SIMD vertex and normal maps against their scalar references
// (vertexMap and normalAt) on every Highway target this build compiled and
// this CPU runs: the same float operations, so the maps must agree bit for
// bit, NaNs of invalid pixels included.
#include <gtest/gtest.h>

#include <cstring>

#include <hwy/targets.h>

#include "instamap/preprocess/frame_preprocessor.hpp"
#include "support/test_support.hpp"

using namespace instamap;

namespace {

cv::Mat testDepth() { return test::noisySteppedDepth(61, 20, 11); }

/// Whether two CV_32FC3 maps hold the same bits (NaN = NaN of the same pattern).
int bitsDiffer(const cv::Mat& a, const cv::Mat& b) {
  int n = 0;
  for (int v = 0; v < a.rows; ++v)
    for (int u = 0; u < a.cols; ++u) n += std::memcmp(a.ptr<cv::Vec3f>(v) + u, b.ptr<cv::Vec3f>(v) + u, sizeof(cv::Vec3f)) != 0;
  return n;
}

}  // namespace

TEST(PyramidSimd, VertexAndNormalMapsMatchTheReferenceOnEveryTarget) {
  const cv::Mat depth = testDepth();
  const Intrinsics K{520.0, 515.0, 321.3, 30.7};
  const cv::Mat ref_vertex = preprocess::vertexMap(depth, K, false);
  const cv::Mat ref_normal = preprocess::normalMap(ref_vertex, false);
  int valid = 0;
  for (int v = 0; v < depth.rows; ++v)
    for (int u = 0; u < depth.cols; ++u) valid += !std::isnan(ref_normal.at<cv::Vec3f>(v, u)[0]);
  ASSERT_GT(valid, 15000);  // most pixels have a normal, and the holes leave many without
  ASSERT_LT(valid, 61 * 643 - 5000);
  for (const std::int64_t target : hwy::SupportedAndGeneratedTargets()) {
    hwy::SetSupportedTargetsForTest(target);
    const cv::Mat vertex = preprocess::vertexMap(depth, K, true);
    EXPECT_EQ(bitsDiffer(vertex, ref_vertex), 0) << hwy::TargetName(target);
    EXPECT_EQ(bitsDiffer(preprocess::normalMap(vertex, true), ref_normal), 0) << hwy::TargetName(target);
  }
  hwy::SetSupportedTargetsForTest(0);
}

TEST(PyramidSimd, NormalsOfATiltedPlaneFaceTheCamera) {
  // A plane z = 1 + 0.5 x seen head-on: every inner normal is the plane's,
  // pointing towards the camera, on the SIMD path as on the reference.
  const Intrinsics K{100.0, 100.0, 32.0, 24.0};
  cv::Mat depth(48, 64, CV_32F);
  for (int v = 0; v < 48; ++v)
    for (int u = 0; u < 64; ++u) {
      const double rx = (u - K.cx) / K.fx;  // z = 1 + 0.5 rx z
      depth.at<float>(v, u) = static_cast<float>(1.0 / (1.0 - 0.5 * rx));
    }
  const cv::Vec3f expected = cv::normalize(cv::Vec3f(0.5f, 0.0f, -1.0f));
  for (const bool simd : {false, true}) {
    const cv::Mat n = preprocess::normalMap(preprocess::vertexMap(depth, K, simd), simd);
    for (int v = 1; v < 47; ++v)
      for (int u = 1; u < 63; ++u) {
        const cv::Vec3f& x = n.at<cv::Vec3f>(v, u);
        ASSERT_NEAR(x.dot(expected), 1.0, 1e-4) << u << "," << v << (simd ? " SIMD" : " reference");
      }
    EXPECT_TRUE(std::isnan(n.at<cv::Vec3f>(0, 5)[0]));  // the border has no central difference
  }
}
