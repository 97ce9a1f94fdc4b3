// The SIMD bilateral filter against its scalar reference on every Highway
// target this build compiled and this CPU runs (util/simd.hpp).
#include <gtest/gtest.h>

#include <random>

#include <hwy/targets.h>

#include "instamap/preprocess/frame_preprocessor.hpp"

using namespace instamap;

namespace {

/// Noisy depth with holes, steps and a slanted plane; width 643 leaves a
/// tail on every lane count.
cv::Mat testDepth() {
  cv::Mat d(97, 643, CV_32F);
  std::mt19937 rng(7);
  std::normal_distribution<float> noise(0.0f, 0.004f);
  std::uniform_real_distribution<float> hole(0.0f, 1.0f);
  for (int v = 0; v < d.rows; ++v)
    for (int u = 0; u < d.cols; ++u) {
      float z = 1.0f + 0.002f * static_cast<float>(u) + (u > 300 && v > 40 ? -0.4f : 0.0f);
      z += noise(rng);
      d.at<float>(v, u) = hole(rng) < 0.08f || (u > 500 && u < 520) ? 0.0f : z;
    }
  return d;
}

}  // namespace

TEST(BilateralSimd, MatchesTheReferenceOnEveryTarget) {
  const cv::Mat depth = testDepth();
  for (const int radius : {1, 2, 3}) {
    preprocess::PreprocessConfig ref_cfg;
    ref_cfg.bilateral_radius = radius;
    ref_cfg.simd = false;
    preprocess::PreprocessConfig simd_cfg = ref_cfg;
    simd_cfg.simd = true;
    const cv::Mat ref = preprocess::bilateralFilterDepth(depth, ref_cfg);
    for (const std::int64_t target : hwy::SupportedAndGeneratedTargets()) {
      hwy::SetSupportedTargetsForTest(target);
      const cv::Mat out = preprocess::bilateralFilterDepth(depth, simd_cfg);
      int worse = 0;
      double max_rel = 0.0;
      for (int v = 0; v < depth.rows; ++v)
        for (int u = 0; u < depth.cols; ++u) {
          const float a = out.at<float>(v, u), b = ref.at<float>(v, u);
          ASSERT_EQ(a > 0.0f, b > 0.0f) << hwy::TargetName(target) << " at " << u << "," << v;
          if (b <= 0.0f) continue;
          const double rel = std::abs(static_cast<double>(a) - b) / b;
          max_rel = std::max(max_rel, rel);
          if (rel > 2e-6) ++worse;  // a few float ulps: exp within 1 ulp, one division less per tap
        }
      EXPECT_EQ(worse, 0) << hwy::TargetName(target) << " radius " << radius << " max relative " << max_rel;
    }
    hwy::SetSupportedTargetsForTest(0);
  }
}
