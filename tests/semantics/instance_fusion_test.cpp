#include <gtest/gtest.h>

#include "instamap/semantics/instance_fusion.hpp"

using namespace instamap;
using namespace instamap::semantics;

namespace {

io::PredictedInstance det(cv::Size size, cv::Rect r, std::uint8_t value, std::vector<double> probs) {
  io::PredictedInstance d;
  d.mask = cv::Mat::zeros(size, CV_8UC1);
  d.mask(r).setTo(value);
  d.class_probs = std::move(probs);
  return d;
}

}  // namespace

TEST(PixelSemantics, MaxProbabilityAndMostProbableInstance) {
  const cv::Size size(10, 4);
  cv::Mat a = cv::Mat::zeros(size, CV_8UC1), b = cv::Mat::zeros(size, CV_8UC1);
  a(cv::Rect(0, 0, 6, 4)).setTo(200);
  b(cv::Rect(4, 0, 6, 4)).setTo(230);
  a.at<std::uint8_t>(0, 9) = 100;  // below 0.5: probability only
  const map::PixelSemantics s = pixelSemantics({a, b}, {3, 5}, 0.5, size);
  EXPECT_EQ(s.instance.at<int>(1, 1), 3);
  EXPECT_EQ(s.instance.at<int>(1, 5), 5);  // overlap: the more probable mask
  EXPECT_NEAR(s.p_object.at<float>(1, 5), 230.0f / 255.0f, 1e-6f);
  EXPECT_EQ(s.instance.at<int>(3, 9), 5);
  EXPECT_EQ(s.instance.at<int>(0, 9), 5);
  EXPECT_NEAR(s.p_object.at<float>(2, 2), 200.0f / 255.0f, 1e-6f);
  const map::PixelSemantics none = pixelSemantics({a}, {0}, 0.5, size);  // ignored mask: probability, no id
  EXPECT_EQ(cv::countNonZero(none.instance), 0);
  EXPECT_GT(none.p_object.at<float>(0, 0), 0.7f);
}

TEST(PixelSemantics, ThresholdIsStrict) {
  EXPECT_FALSE(maskByteAbove(127, 0.5));
  EXPECT_TRUE(maskByteAbove(128, 0.5));
  const cv::Size size(2, 1);
  cv::Mat m(size, CV_8UC1);
  m.at<std::uint8_t>(0, 0) = 127;
  m.at<std::uint8_t>(0, 1) = 128;
  const map::PixelSemantics s = pixelSemantics({m}, {4}, 0.5, size);
  EXPECT_EQ(s.instance.at<int>(0, 0), 0);
  EXPECT_EQ(s.instance.at<int>(0, 1), 4);
}

TEST(PixelSemantics, EqualsTheWholeImageDefinitionOnRandomMasks) {
  // Reference: every pixel takes the highest soft value; an id is set where a
  // labelled mask is above the cut and exceeds every earlier mask there.
  const cv::Size size(64, 48);
  cv::RNG rng(7);
  for (int trial = 0; trial < 20; ++trial) {
    std::vector<cv::Mat> masks;
    std::vector<int> ids;
    for (int k = 0; k < 4; ++k) {
      cv::Mat m = cv::Mat::zeros(size, CV_8UC1);
      const int x = rng.uniform(0, 50), y = rng.uniform(0, 36);
      cv::Mat roi = m(cv::Rect(x, y, rng.uniform(1, 64 - x), rng.uniform(1, 48 - y)));
      rng.fill(roi, cv::RNG::UNIFORM, 0, 256);
      if (k == 2 && trial % 3 == 0) m.setTo(0);  // an empty mask
      masks.push_back(m);
      ids.push_back(k == 1 ? 0 : k + 3);
    }
    const map::PixelSemantics s = pixelSemantics(masks, ids, 0.5, size);
    for (int v = 0; v < size.height; ++v)
      for (int u = 0; u < size.width; ++u) {
        int best = 0, id = 0;
        for (std::size_t k = 0; k < masks.size(); ++k) {
          const int p = masks[k].at<std::uint8_t>(v, u);
          if (ids[k] != 0 && p > best && maskByteAbove(static_cast<std::uint8_t>(p), 0.5)) id = ids[k];
          best = std::max(best, p);
        }
        ASSERT_EQ(s.instance.at<std::int32_t>(v, u), id) << trial << " " << u << "," << v;
        ASSERT_FLOAT_EQ(s.p_object.at<float>(v, u), static_cast<float>(best) / 255.0f);
      }
  }
}

TEST(InstanceFusion, CreatesThenJoinsAndAveragesClasses) {
  const cv::Size size(20, 10);
  InstanceTable table;
  InstanceFusion fusion;
  FrameSegmentation seg;
  seg.classes = {"background", "cup", "box"};
  seg.instances = {det(size, cv::Rect(0, 0, 8, 8), 240, {0.0, 1.0, 0.0})};
  // Frame 0: nothing rendered yet, so a new instance.
  InstanceFusionResult r = fusion.apply(seg, cv::Mat::zeros(size, CV_32S), 0, table);
  EXPECT_EQ(r.created, 1);
  EXPECT_EQ(r.instance_of, std::vector<int>{1});
  EXPECT_EQ(r.pixels.instance.at<int>(2, 2), 1);
  // Frame 1: the map shows instance 1 where the new mask falls.
  cv::Mat rendered = cv::Mat::zeros(size, CV_32S);
  rendered(cv::Rect(0, 0, 8, 8)).setTo(1);
  seg.instances = {det(size, cv::Rect(1, 1, 8, 8), 240, {0.0, 0.0, 1.0}),
                   det(size, cv::Rect(12, 0, 6, 6), 240, {0.0, 1.0, 0.0})};
  r = fusion.apply(seg, rendered, 1, table);
  EXPECT_EQ(r.matched, 1);
  EXPECT_EQ(r.created, 1);
  EXPECT_EQ(r.instance_of, (std::vector<int>{1, 2}));
  ASSERT_EQ(table.size(), 2u);
  EXPECT_FLOAT_EQ(table.find(1)->class_probs[1], 0.5f);
  EXPECT_FLOAT_EQ(table.find(1)->class_probs[2], 0.5f);
  EXPECT_EQ(table.find(1)->observations, 2);
}

TEST(InstanceFusion, LowScoresAndOtherClassListsAreRejected) {
  const cv::Size size(10, 10);
  InstanceTable table;
  InstanceFusionConfig cfg;
  cfg.min_score = 0.5;
  InstanceFusion fusion(cfg);
  FrameSegmentation seg;
  seg.classes = {"background", "cup"};
  seg.instances = {det(size, cv::Rect(0, 0, 5, 5), 240, {0.0, 1.0})};
  seg.instances[0].score = 0.3;
  const InstanceFusionResult r = fusion.apply(seg, cv::Mat::zeros(size, CV_32S), 0, table);
  EXPECT_EQ(r.created, 0);
  EXPECT_EQ(table.size(), 0u);
  seg.classes = {"background", "box"};
  EXPECT_THROW(fusion.apply(seg, cv::Mat::zeros(size, CV_32S), 1, table), std::invalid_argument);
}

TEST(LabelIndexMap, LabelsOnlyObjectSurfels) {
  map::SurfelMap m;
  map::Surfel s;
  s.instance = 4;
  s.p_object = 0.8f;
  m.add(s);      // object surfel
  s.p_object = 0.3f;
  m.add(s);      // labelled once, but mostly background
  map::RenderedModel idx;
  idx.index = cv::Mat(1, 3, CV_32S, cv::Scalar(-1));
  idx.index.at<int>(0, 0) = 0;
  idx.index.at<int>(0, 1) = 1;
  const cv::Mat l = labelIndexMap(m, idx);
  EXPECT_EQ(l.at<int>(0, 0), 4);
  EXPECT_EQ(l.at<int>(0, 1), 0);
  EXPECT_EQ(l.at<int>(0, 2), 0);
}
