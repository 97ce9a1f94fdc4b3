// The semantic step's SIMD rows against their scalar references on every
// Highway target this build compiled and this CPU runs: the depth-edge seeds
// (the same float operations, so the same seeds) and the masks' per-pixel
// maximum (integers: the same instances and probabilities).
#include <gtest/gtest.h>

#include <random>

#include <hwy/targets.h>

#include "instamap/semantics/instance_fusion.hpp"
#include "instamap/semantics/mask_depth_gate.hpp"
#include "support/test_support.hpp"

using namespace instamap;

namespace {

int differing(const cv::Mat& a, const cv::Mat& b) {
  cv::Mat ne;
  cv::compare(a.reshape(1), b.reshape(1), ne, cv::CMP_NE);
  return cv::countNonZero(ne);
}

/// Soft masks of a 61 x 643 image: blobs of random bytes in boxes that
/// overlap, one covering the whole width (rows wider than any lane count).
std::vector<cv::Mat> softMasks(unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_int_distribution<int> byte(0, 255);
  const cv::Rect boxes[] = {{0, 0, 643, 61}, {5, 3, 300, 40}, {250, 10, 393, 51}, {301, 20, 17, 9}};
  std::vector<cv::Mat> masks;
  for (const cv::Rect& box : boxes) {
    cv::Mat m = cv::Mat::zeros(61, 643, CV_8UC1);
    for (int v = box.y; v < box.y + box.height; ++v)
      for (int u = box.x; u < box.x + box.width; ++u) m.at<std::uint8_t>(v, u) = static_cast<std::uint8_t>(byte(rng));
    masks.push_back(m);
  }
  return masks;
}

}  // namespace

TEST(SemanticSimd, DepthEdgeSeedsMatchTheReferenceOnEveryTarget) {
  // Noisy depth with a 0.4 m step, single-pixel dropouts and a 19-pixel hole:
  // seeds of bends, of wide holes and of bridged dropouts.
  const cv::Mat depth = test::noisySteppedDepth(61, 20, 11);
  for (const double sigmas : {6.0, 2.0}) {  // few seeds; seeds at most pixels
    const cv::Mat ref = semantics::depthEdgeSeeds(depth, sigmas, false);
    const int seeds = cv::countNonZero(ref);
    ASSERT_GT(seeds, 500) << sigmas;                    // the step, the hole's sides, noise
    ASSERT_LT(seeds, depth.rows * depth.cols * 9 / 10) << sigmas;  // not everything
    for (const std::int64_t target : hwy::SupportedAndGeneratedTargets()) {
      hwy::SetSupportedTargetsForTest(target);
      const cv::Mat s = semantics::depthEdgeSeeds(depth, sigmas, true);
      EXPECT_EQ(differing(s, ref), 0) << hwy::TargetName(target) << " " << sigmas;
      double hi = 0.0;
      cv::minMaxLoc(s, nullptr, &hi);
      EXPECT_LE(hi, 1.0) << hwy::TargetName(target);  // no undecided pixel left
    }
    hwy::SetSupportedTargetsForTest(0);
  }
}

TEST(SemanticSimd, DepthEdgesOfARecordedFrameDoNotDependOnTheSimdPath) {
  const cv::Mat metres = test::noisySteppedDepth(61, 20, 5);
  cv::Mat units;
  metres.convertTo(units, CV_16U, 5000.0);
  semantics::MaskDepthGateConfig c;
  c.simd = false;
  const semantics::DepthEdges ref = semantics::recordDepthEdges(units, 5000.0, metres, c);
  c.simd = true;
  const semantics::DepthEdges e = semantics::recordDepthEdges(units, 5000.0, metres, c);
  ASSERT_GT(ref.pixels(), 1000u);
  EXPECT_EQ(e.run_start, ref.run_start);
  EXPECT_EQ(e.run_length, ref.run_length);
  EXPECT_EQ(e.depth, ref.depth);
}

TEST(SemanticSimd, MaskMaximumMatchesTheReferenceOnEveryTarget) {
  const std::vector<cv::Mat> masks = softMasks(3);
  const std::vector<int> ids = {3, 0, 5, 7};  // the second mask counts for p_object only
  const cv::Size size(643, 61);
  for (const double threshold : {0.0, 0.5, 0.999, 1.0}) {
    const map::PixelSemantics ref = semantics::pixelSemantics(masks, ids, threshold, size, nullptr, false);
    if (threshold <= 0.5) {
      ASSERT_GT(cv::countNonZero(ref.instance == 7), 10) << threshold;
      ASSERT_GT(cv::countNonZero(ref.instance == 3), 10) << threshold;
    } else if (threshold < 1.0) {
      ASSERT_GT(cv::countNonZero(ref.instance), 10) << threshold;  // bytes of 255 only
    } else {
      ASSERT_EQ(cv::countNonZero(ref.instance), 0);  // no byte exceeds 255
    }
    for (const std::int64_t target : hwy::SupportedAndGeneratedTargets()) {
      hwy::SetSupportedTargetsForTest(target);
      const map::PixelSemantics s = semantics::pixelSemantics(masks, ids, threshold, size, nullptr, true);
      EXPECT_EQ(differing(s.instance, ref.instance), 0) << hwy::TargetName(target) << " " << threshold;
      EXPECT_EQ(differing(s.p_object, ref.p_object), 0) << hwy::TargetName(target) << " " << threshold;
    }
    hwy::SetSupportedTargetsForTest(0);
  }
}

TEST(SemanticSimd, MaskMaximumIsThePerPixelRule) {
  // The reference against the rule written out per pixel: p_object the
  // largest byte / 255, instance the id of the first mask (in order) holding
  // that largest byte when it exceeds the cut, among masks with an id.
  const std::vector<cv::Mat> masks = softMasks(4);
  const std::vector<int> ids = {3, 0, 5, 7};
  const map::PixelSemantics s = semantics::pixelSemantics(masks, ids, 0.5, cv::Size(643, 61), nullptr, false);
  for (int v = 0; v < 61; ++v)
    for (int u = 0; u < 643; ++u) {
      int best = 0, id = 0;
      for (std::size_t k = 0; k < masks.size(); ++k) {
        const int m = masks[k].at<std::uint8_t>(v, u);
        if (ids[k] != 0 && m > 127 && m > best) id = ids[k];
        best = std::max(best, m);
      }
      ASSERT_EQ(s.instance.at<std::int32_t>(v, u), id) << u << "," << v;
      ASSERT_FLOAT_EQ(s.p_object.at<float>(v, u), static_cast<float>(best) / 255.0f) << u << "," << v;
    }
}
