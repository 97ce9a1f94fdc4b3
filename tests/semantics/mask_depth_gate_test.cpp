// Reprojected masks checked against the frame's measured depth: a disc that
// overhangs an object's silhouette loses the pixels where the frame sees
// what lies behind it.
#include <gtest/gtest.h>

#include <opencv2/imgcodecs.hpp>

#include "instamap/core/camera.hpp"
#include "instamap/io/sequence.hpp"
#include "instamap/pipeline/mapper.hpp"
#include "instamap/semantics/instance_export.hpp"
#include "instamap/semantics/mask_depth_gate.hpp"
#include "support/test_support.hpp"

using namespace instamap;

namespace {

/// A 40 x 20 scene: an object (label 1) at 1 m over columns [0, edge), the
/// table (label 0) at 2 m beyond.
cv::Mat stepDepth(int edge, float near_z = 1.0f, float far_z = 2.0f) {
  cv::Mat d(20, 40, CV_32F, cv::Scalar(far_z));
  d.colRange(0, edge).setTo(near_z);
  return d;
}

/// A depth image in metres recorded as a sensor with 5000 units per metre
/// delivers it, edges found on the same depth.
semantics::DepthEdges record(const cv::Mat& metres, const semantics::MaskDepthGateConfig& c) {
  cv::Mat units;
  metres.convertTo(units, CV_16U, 5000.0);
  return semantics::recordDepthEdges(units, 5000.0, metres, c);
}

/// The recorded pixels and their depths, in row order.
std::vector<std::pair<std::uint32_t, float>> recorded(const semantics::DepthEdges& e) {
  std::vector<std::pair<std::uint32_t, float>> out;
  e.forEach([&](std::uint32_t p, float z) { out.emplace_back(p, z); });
  return out;
}

cv::Mat stepMask(int edge) {
  cv::Mat m(20, 40, CV_16U, cv::Scalar(0));
  m.colRange(0, edge).setTo(1);
  return m;
}

}  // namespace

TEST(MaskDepthGate, DepthsAgreeWithinTheSensorNoise) {
  const float s = semantics::axialDepthSigma(1.0f);
  EXPECT_NEAR(s, 0.0012f + 0.0019f * 0.36f, 1e-7f);
  EXPECT_GT(semantics::axialDepthSigma(3.0f), 5.0f * s);  // grows with z^2
  EXPECT_TRUE(semantics::depthsAgree(1.0f, 1.0f + 2.9f * s, 3.0f));
  EXPECT_FALSE(semantics::depthsAgree(1.0f, 1.0f + 3.1f * s, 3.0f));
  EXPECT_FALSE(semantics::depthsAgree(1.0f + 3.1f * s, 1.0f, 3.0f));
}

TEST(MaskDepthGate, RecordsOnlyThePixelsNearADepthEdge) {
  semantics::MaskDepthGateConfig c;
  c.radius_px = 2;
  const semantics::DepthEdges e = record(stepDepth(20), c);
  EXPECT_EQ(e.width, 40);
  EXPECT_EQ(e.height, 20);
  // 1/z bends at columns 19 and 20; columns 17..22 lie within 2 pixels of
  // them: one run of 6 pixels per row, 2.5 bytes a pixel.
  const auto px = recorded(e);
  ASSERT_EQ(px.size(), 6u * 20u);
  EXPECT_EQ(e.pixels(), px.size());
  EXPECT_EQ(e.run_start.size(), 20u);
  EXPECT_LE(e.bytes(), 20u * 6u + 2u * px.size());
  for (std::size_t k = 0; k < px.size(); ++k) {
    const int u = static_cast<int>(px[k].first % 40);
    EXPECT_TRUE(u >= 17 && u <= 22) << u;
    EXPECT_FLOAT_EQ(px[k].second, u < 20 ? 1.0f : 2.0f);
    if (k > 0) {
      EXPECT_LT(px[k - 1].first, px[k].first);
    }
  }
  // A plane seen at a grazing angle (depth growing 2-5 cm per pixel, affine
  // in 1/z), with noise as the bilateral filter leaves it and single pixels
  // without depth (a sensor's dropouts), is no edge.
  const Intrinsics K{50.0, 50.0, 19.5, 9.5};
  cv::Mat plane(20, 40, CV_32F);
  cv::Mat noise(20, 40, CV_32F);
  cv::randn(noise, 0.0, 1.0);
  for (int v = 0; v < 20; ++v)
    for (int u = 0; u < 40; ++u) {
      // The plane z = 1 m + 2 Y (camera frame): z = 1 / (1 - 2 y) along the ray (x, y, 1).
      const float z = 1.0f / (1.0f - 2.0f * static_cast<float>((v - K.cy) / K.fy));
      plane.at<float>(v, u) = z + 0.5f * semantics::axialDepthSigma(z) * noise.at<float>(v, u);
    }
  ASSERT_GT(plane.at<float>(19, 20) - plane.at<float>(0, 20), 0.2f);
  for (int v = 2; v < 20; v += 5) plane.at<float>(v, 7 + v) = 0.0f;
  EXPECT_EQ(record(plane, c).pixels(), 0u);
  // A hole two pixels wide is an edge: what lies there is unknown.
  plane.colRange(30, 32).setTo(0.0f);
  const auto hole = recorded(record(plane, c));
  ASSERT_FALSE(hole.empty());
  for (const auto& [p, z] : hole) EXPECT_NEAR(static_cast<int>(p % 40), 30.5, 3.5);
}

TEST(MaskDepthGate, AnOverhangingDiscLosesThePixelsWhereTheFrameSeesBehindIt) {
  semantics::MaskDepthGateConfig c;
  // The map's object overhangs its silhouette (column 20) by two pixels: the
  // render shows it at 1 m over columns 20 and 21, where the frame measured
  // the table at 2 m.
  cv::Mat mask = stepMask(22), rendered = stepDepth(22);
  const semantics::DepthEdges measured = record(stepDepth(20), c);
  EXPECT_EQ(semantics::gateMaskByDepth(mask, rendered, measured, c), 2u * 20u);
  EXPECT_EQ(cv::countNonZero(mask != stepMask(20)), 0);

  // Where the frame saw nothing the map knows (a wall 4 m away, beyond the
  // map), the pixel is background: no rendered neighbour agrees.
  cv::Mat mask2 = stepMask(22);
  cv::Mat far = stepDepth(20, 1.0f, 4.0f);
  EXPECT_EQ(semantics::gateMaskByDepth(mask2, rendered, record(far, c), c), 40u);
  EXPECT_EQ(cv::countNonZero(mask2 != stepMask(20)), 0);
}

TEST(MaskDepthGate, AnObjectTheMapRendersShortOfItsSilhouetteIsExtended) {
  // The other way round: the render stops a pixel short of where the frame
  // measured the object; the measured pixel takes the object's label from its
  // neighbour, whose rendered depth agrees with it.
  semantics::MaskDepthGateConfig c;
  cv::Mat mask = stepMask(19), rendered = stepDepth(19);
  EXPECT_EQ(semantics::gateMaskByDepth(mask, rendered, record(stepDepth(20), c), c), 20u);
  EXPECT_EQ(cv::countNonZero(mask != stepMask(20)), 0);
}

TEST(MaskDepthGate, PixelsWithoutARenderedSurfaceOrWithTheMeasuredOneAreKept) {
  semantics::MaskDepthGateConfig c;
  cv::Mat mask = stepMask(20), rendered = stepDepth(20);
  rendered.colRange(30, 40).setTo(0.0f);  // the map has nothing there
  mask.colRange(30, 40).setTo(0);
  const cv::Mat before = mask.clone();
  EXPECT_EQ(semantics::gateMaskByDepth(mask, rendered, record(stepDepth(20), c), c), 0u);
  EXPECT_EQ(cv::countNonZero(mask != before), 0);
  EXPECT_EQ(semantics::gateMaskByDepth(mask, rendered, semantics::DepthEdges{}, c), 0u);
}

TEST(MaskDepthGate, TheExportedMasksOfTheSmallSceneGainPrecisionAndKeepTheirRecall) {
  // The mapper's record of each frame's depth edges, used as the run's
  // masks use it, against the frame's ground-truth labels.
  test::SmallSemanticRun run;
  const int W = run.width, H = run.height;
  const auto& seq = run.seq;
  const auto& cfg = run.cfg;
  const auto& cams = run.cams;
  pipeline::Mapper& mapper = run.mapper;
  const auto& tmp = run.tmp;
  mapper.flush();
  ASSERT_NE(mapper.depthEdges(0), nullptr);
  ASSERT_NE(mapper.depthEdges(seq.size() - 1), nullptr);
  EXPECT_EQ(mapper.depthEdges(seq.size()), nullptr);
  // Object pixels of the map against the scene's, over the frames from the
  // middle on (the first ones' surfaces are the most fused), as precision and recall.
  long tp_plain = 0, fp_plain = 0, tp_gated = 0, fp_gated = 0, truth = 0;
  std::size_t recorded_px = 0;
  for (std::size_t i = seq.size() / 3; i < seq.size(); i += 3) {
    const semantics::DepthEdges* edges = mapper.depthEdges(i);
    recorded_px += edges->pixels();
    const cv::Mat plain = semantics::renderInstanceMask(mapper.renderer(), mapper.map(), cams[i], mapper.frames());
    const cv::Mat gated = semantics::renderInstanceMask(mapper.renderer(), mapper.map(), cams[i], mapper.frames(),
                                                        semantics::OutputInstances::all(), edges, mapper.maskGate());
    const cv::Mat labels = cv::imread((tmp / "seq" / "labels" / (seq.info(i).stem + ".png")).string(), cv::IMREAD_UNCHANGED);
    ASSERT_FALSE(labels.empty());
    for (int v = 0; v < H; ++v)
      for (int u = 0; u < W; ++u) {
        const bool object = labels.at<std::uint16_t>(v, u) != 0;
        truth += object;
        if (plain.at<std::uint16_t>(v, u) != 0) (object ? tp_plain : fp_plain) += 1;
        if (gated.at<std::uint16_t>(v, u) != 0) (object ? tp_gated : fp_gated) += 1;
      }
  }
  // Only bands along the depth edges are kept: at this small size (the bands
  // are 2 radius_px + 2 pixels wide at any size) 14 % of each frame.
  EXPECT_LT(recorded_px, static_cast<std::size_t>(W * H) * 20 / 100 * ((seq.size() - seq.size() / 3 + 2) / 3));
  ASSERT_GT(truth, 0);
  const double p_plain = static_cast<double>(tp_plain) / static_cast<double>(tp_plain + fp_plain);
  const double p_gated = static_cast<double>(tp_gated) / static_cast<double>(tp_gated + fp_gated);
  const double r_plain = static_cast<double>(tp_plain) / static_cast<double>(truth);
  const double r_gated = static_cast<double>(tp_gated) / static_cast<double>(truth);
  EXPECT_LT(fp_gated, fp_plain * 2 / 3) << "precision " << p_plain << " -> " << p_gated;
  EXPECT_GE(r_gated, r_plain - 0.005) << "recall " << r_plain << " -> " << r_gated;
  EXPECT_GT(mapper.depthEdgeBytes(), 0u);

  // A mapper that will write no masks keeps no records.
  pipeline::Mapper bare(cfg, seq.camera(), W, H, std::make_unique<tracking::ConstantRgbWeight>(cfg.pipeline.rgb_weight));
  bare.keepDepthEdges(false);
  bare.enableSemantics();
  const auto f = seq.load(0);
  bare.process(f.rgb, f.depth, std::nullopt, nullptr);
  EXPECT_EQ(bare.depthEdges(0), nullptr);
  EXPECT_EQ(bare.depthEdgeBytes(), 0u);
}
