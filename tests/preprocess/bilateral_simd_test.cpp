// The SIMD bilateral filter against its scalar reference on every Highway
// target this build compiled and this CPU runs (util/simd.hpp).
#include <gtest/gtest.h>

#include <hwy/targets.h>

#include "instamap/preprocess/frame_preprocessor.hpp"
#include "support/test_support.hpp"

using namespace instamap;

namespace {

cv::Mat testDepth() { return test::noisySteppedDepth(97, 40, 7); }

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
