#include <gtest/gtest.h>

#include <numeric>

#include <opencv2/imgproc.hpp>

#include "instamap/synth/detector_sim.hpp"

using namespace instamap;
using namespace instamap::synth;

namespace {

const std::vector<std::string> kClasses{"background", "cup", "book", "ball"};
const std::vector<int> kInstanceClass{0, 1, 3};  // instance 1: cup, 2: ball

cv::Mat twoObjects() {
  cv::Mat labels = cv::Mat::zeros(240, 320, CV_16UC1);
  cv::rectangle(labels, cv::Rect(40, 50, 90, 70), cv::Scalar(1), cv::FILLED);
  cv::circle(labels, cv::Point(230, 150), 45, cv::Scalar(2), cv::FILLED);
  return labels;
}

DetectorSimConfig perfectRecall() {
  DetectorSimConfig c;
  c.miss_probability = 0.0;
  c.small_miss_probability = 0.0;
  c.false_positive_rate = 0.0;
  c.confusion_probability = 0.0;
  return c;
}

std::size_t argmax(const std::vector<double>& v) {
  return static_cast<std::size_t>(std::max_element(v.begin(), v.end()) - v.begin());
}

}  // namespace

TEST(DetectorSim, SoftMaskValueIsAMonotoneRamp) {
  EXPECT_FLOAT_EQ(softMaskValue(3.0f, 3.0f, 2.0f, 0.9f), 0.45f);
  EXPECT_LT(softMaskValue(1.0f, 3.0f, 2.0f, 1.0f), 0.5f);
  EXPECT_GT(softMaskValue(10.0f, 3.0f, 2.0f, 1.0f), 0.95f);
  EXPECT_LT(softMaskValue(-5.0f, 3.0f, 2.0f, 1.0f), 0.02f);
}

TEST(DetectorSim, MasksAreUnderConfidentAtTheBoundary) {
  const cv::Mat labels = twoObjects();
  const auto fp = simulateDetections(labels, kInstanceClass, kClasses, perfectRecall(), 5);
  ASSERT_EQ(fp.instances.size(), 2u);
  for (const auto& inst : fp.instances) {
    ASSERT_EQ(inst.mask.size(), labels.size());
    ASSERT_EQ(inst.class_probs.size(), kClasses.size());
    EXPECT_NEAR(std::accumulate(inst.class_probs.begin(), inst.class_probs.end(), 0.0), 1.0, 1e-9);
  }
  // Match by overlap with instance 1 (the rectangle).
  const cv::Mat truth = labels == 1;
  const auto& m = cv::countNonZero((fp.instances[0].mask > 127) & truth) > 0 ? fp.instances[0].mask : fp.instances[1].mask;
  const int true_area = cv::countNonZero(truth);
  const int hard_area = cv::countNonZero(m > 127);
  EXPECT_LT(hard_area, true_area);         // thresholding erodes the object
  EXPECT_GT(hard_area, 0.6 * true_area);   // but keeps most of it
  EXPECT_EQ(cv::countNonZero((m > 127) & ~truth), 0);  // no spill past the boundary at 0.5
  EXPECT_GT(m.at<std::uint8_t>(85, 85), 0.85 * 255);  // confident inside
  EXPECT_EQ(m.at<std::uint8_t>(200, 20), 0);           // nothing far outside
  // A band of pixels inside the object sits just under 0.5.
  cv::Mat eroded;
  cv::erode(truth, eroded, cv::Mat(), cv::Point(-1, -1), 1);
  const cv::Mat ring = truth & ~eroded;
  const cv::Mat under = (m >= 0.3 * 255) & (m < 127) & truth;
  EXPECT_GT(cv::countNonZero(under), 0.3 * cv::countNonZero(ring));
  EXPECT_EQ(argmax(fp.instances[0].class_probs) + argmax(fp.instances[1].class_probs), 1u + 3u);
}

TEST(DetectorSim, ConfusionMissAndFalsePositives) {
  const cv::Mat labels = twoObjects();
  DetectorSimConfig c = perfectRecall();
  c.confusion_probability = 1.0;
  auto fp = simulateDetections(labels, kInstanceClass, kClasses, c, 1);
  ASSERT_EQ(fp.instances.size(), 2u);
  for (const auto& inst : fp.instances) {
    const std::size_t top = argmax(inst.class_probs);
    EXPECT_NE(top, 0u);  // a confusion is another object class
    // neither true class of the object its mask covers
    const int id = cv::countNonZero((inst.mask > 127) & (labels == 1)) > 0 ? 1 : 2;
    EXPECT_NE(static_cast<int>(top), kInstanceClass[static_cast<std::size_t>(id)]);
  }
  c = perfectRecall();
  c.miss_probability = 1.0;
  c.small_miss_probability = 1.0;
  EXPECT_TRUE(simulateDetections(labels, kInstanceClass, kClasses, c, 1).instances.empty());
  c = perfectRecall();
  c.false_positive_rate = 3.0;
  int extra = 0;
  for (std::uint64_t s = 0; s < 20; ++s)
    extra += static_cast<int>(simulateDetections(labels, kInstanceClass, kClasses, c, s).instances.size()) - 2;
  EXPECT_NEAR(extra / 20.0, 3.0, 1.2);
}

TEST(DetectorSim, DeterministicAndSkipsTinyObjects) {
  cv::Mat labels = twoObjects();
  labels.at<std::uint16_t>(5, 5) = 1;  // joins instance 1, negligible
  cv::rectangle(labels, cv::Rect(300, 0, 3, 3), cv::Scalar(2), cv::FILLED);
  const auto a = simulateDetections(labels, kInstanceClass, kClasses, DetectorSimConfig{}, 9);
  const auto b = simulateDetections(labels, kInstanceClass, kClasses, DetectorSimConfig{}, 9);
  ASSERT_EQ(a.instances.size(), b.instances.size());
  for (std::size_t k = 0; k < a.instances.size(); ++k) {
    EXPECT_EQ(cv::norm(a.instances[k].mask, b.instances[k].mask, cv::NORM_INF), 0.0);
    EXPECT_EQ(a.instances[k].class_probs, b.instances[k].class_probs);
  }
  cv::Mat tiny = cv::Mat::zeros(240, 320, CV_16UC1);
  cv::rectangle(tiny, cv::Rect(10, 10, 5, 5), cv::Scalar(1), cv::FILLED);
  EXPECT_TRUE(simulateDetections(tiny, kInstanceClass, kClasses, perfectRecall(), 1).instances.empty());
}

// Issue 10: the symmetric error models of the benchmark.
TEST(DetectorSim, ErrorModelsUnderBleedAndCoarse) {
  cv::Mat labels = cv::Mat::zeros(120, 160, CV_16UC1);
  cv::circle(labels, {80, 60}, 30, cv::Scalar(1), cv::FILLED);
  const std::vector<int> cls = {0, 1};
  const std::vector<std::string> names = {"background", "ball"};
  auto binaryArea = [&](const std::string& model) {
    auto c = instamap::synth::detectorModel(model);
    c.miss_probability = 0.0;
    c.false_positive_rate = 0.0;
    const auto fp = instamap::synth::simulateDetections(labels, cls, names, c, 7);
    EXPECT_EQ(fp.instances.size(), 1u);
    return fp.instances.empty() ? 0 : cv::countNonZero(fp.instances[0].mask > 127);
  };
  const int truth = cv::countNonZero(labels);
  EXPECT_LT(binaryArea("under"), truth) << "under-segments";
  EXPECT_GT(binaryArea("bleed"), truth) << "bleeds outwards";
  const int coarse = binaryArea("coarse");
  EXPECT_GT(coarse, truth * 8 / 10);
  EXPECT_LT(coarse, truth * 12 / 10);
  EXPECT_THROW(instamap::synth::detectorModel("perfect"), std::invalid_argument);
}
