#include <gtest/gtest.h>

#include <random>

#include <opencv2/imgproc.hpp>

#include "instamap/core/error.hpp"
#include "instamap/synth/photometric_stretches.hpp"
#include "instamap/tracking/rgb_features.hpp"
#include "instamap/tracking/rgb_weight.hpp"
#include "support/test_support.hpp"

using namespace instamap;
using namespace instamap::tracking;

namespace {

cv::Mat texture(int w = 160, int h = 120) {
  cv::Mat m(h, w, CV_8UC3);
  cv::RNG rng(4);
  rng.fill(m, cv::RNG::UNIFORM, 40, 210);
  cv::GaussianBlur(m, m, {5, 5}, 1.2);
  return m;
}

double feature(const std::vector<double>& f, const std::string& name) {
  const auto& n = rgbFeatureNames();
  return f.at(static_cast<std::size_t>(std::find(n.begin(), n.end(), name) - n.begin()));
}

}  // namespace

TEST(RgbFeatures, NamesAndLengthsAgree) {
  const cv::Mat rgb = texture();
  const auto base = frameFeatures(rgb, cv::Mat());
  EXPECT_EQ(withChanges(base, {}).size(), rgbFeatureNames().size());
  for (double x : withChanges(base, base)) EXPECT_TRUE(std::isfinite(x));
}

TEST(RgbFeatures, RespondToBlurExposureAndTexture) {
  const cv::Mat rgb = texture();
  const auto f = withChanges(frameFeatures(rgb, cv::Mat()), {});
  cv::Mat blurred = rgb.clone();
  synth::applyStretch(blurred, synth::Stretch::Blur, 1);
  const auto fb = withChanges(frameFeatures(blurred, cv::Mat()), {});
  EXPECT_LT(feature(fb, "laplacian_var"), 0.5 * feature(f, "laplacian_var"));
  EXPECT_LT(feature(fb, "grad_mean_l0"), feature(f, "grad_mean_l0"));
  cv::Mat flat = rgb.clone();
  synth::applyStretch(flat, synth::Stretch::LowTexture, 1);
  const auto ff = frameFeatures(flat, cv::Mat());
  EXPECT_LT(feature(ff, "grad_share_l0"), 0.2 * feature(f, "grad_share_l0"));
  EXPECT_LT(feature(ff, "entropy"), feature(f, "entropy") - 2.0);
  cv::Mat bright;
  rgb.convertTo(bright, CV_8UC3, 2.5);
  const auto base = frameFeatures(rgb, cv::Mat());
  const auto fe = withChanges(frameFeatures(bright, cv::Mat()), base);
  EXPECT_GT(feature(fe, "saturated_share"), 0.1);
  EXPECT_GT(feature(fe, "d_intensity_mean"), 0.2);  // the sudden change
  const cv::Mat depth(120, 160, CV_16UC1, cv::Scalar(0));
  cv::Mat half = depth.clone();
  half(cv::Rect(0, 0, 80, 120)).setTo(1000);
  EXPECT_NEAR(feature(frameFeatures(rgb, half), "valid_depth_share"), 0.5, 1e-12);
}

TEST(RgbFeatures, HistogramEntropy) {
  EXPECT_DOUBLE_EQ(histogramEntropy(cv::Mat(4, 4, CV_8UC1, cv::Scalar(7))), 0.0);
  cv::Mat two(2, 2, CV_8UC1, cv::Scalar(0));
  two.at<std::uint8_t>(0, 0) = two.at<std::uint8_t>(1, 1) = 255;
  EXPECT_DOUBLE_EQ(histogramEntropy(two), 1.0);
}

TEST(PhotometricStretches, PlansAreSeededAndSpareTheStart) {
  synth::StretchConfig c;
  c.exposure = c.blur = c.low_texture = true;
  c.fraction = 0.5;
  const auto a = synth::planStretches(400, c, 7), b = synth::planStretches(400, c, 7), d = synth::planStretches(400, c, 8);
  EXPECT_EQ(a, b);
  EXPECT_NE(a, d);
  for (int i = 0; i < c.length; ++i) EXPECT_EQ(a[static_cast<std::size_t>(i)], synth::Stretch::None);
  const auto hard = std::count_if(a.begin(), a.end(), [](synth::Stretch s) { return s != synth::Stretch::None; });
  EXPECT_GT(hard, 80);
  EXPECT_LT(hard, 320);
  const auto none = synth::planStretches(100, {}, 1);  // nothing enabled
  EXPECT_EQ(std::count(none.begin(), none.end(), synth::Stretch::None), 100);
}

TEST(RgbWeightModel, ReadsWhatItWritesAndRejectsBadFiles) {
  test::TempDir tmp;
  RgbWeightModel m;
  m.features = rgbFeatureNames();
  const std::size_t n = m.features.size();
  m.mean.assign(n, 0.0);
  m.scale.assign(n, 1.0);
  m.coefficients.assign(n, 0.0);
  m.coefficients[0] = 100.0;  // p rises with the level-0 gradient
  m.intercept = -1.0;
  m.w_max = 0.02;
  json::writeFile(tmp / "m.json", rgbWeightModelToJson(m));
  const RgbWeightModel r = readRgbWeightModel(tmp / "m.json");
  EXPECT_EQ(r.coefficients, m.coefficients);
  EXPECT_DOUBLE_EQ(r.w_max, 0.02);
  LearnedRgbWeight w(r, "m.json");
  const cv::Mat rgb = texture();
  WeightContext ctx;
  ctx.rgb = &rgb;
  const double textured = w.weight(ctx);
  cv::Mat flat = rgb.clone();
  synth::applyStretch(flat, synth::Stretch::LowTexture, 1);
  ctx.rgb = &flat;
  const double plain = w.weight(ctx);
  EXPECT_GT(textured, plain);
  EXPECT_LE(textured, 0.02);
  EXPECT_GE(plain, 0.0);

  auto expectRejected = [&](const std::string& text, const std::string& what) {
    test::writeText(tmp / "bad.json", text);
    try {
      readRgbWeightModel(tmp / "bad.json");
      ADD_FAILURE() << "accepted: " << text;
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find("bad.json"), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find(what), std::string::npos) << e.what();
    }
  };
  expectRejected(R"({"features": ["a"], "mean": [0], "scale": [1], "coefficients": [0], "intercept": 0, "w_max": 0.01})", "features");
  json::Value doc = rgbWeightModelToJson(m);
  doc.set("w_max", -1.0);
  expectRejected(doc.dump(), "w_max");
  doc = rgbWeightModelToJson(m);
  doc.set("scale", json::Array{1.0});
  expectRejected(doc.dump(), "scale");
  expectRejected("{not json", "");
}
