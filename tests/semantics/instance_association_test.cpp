#include <gtest/gtest.h>

#include "instamap/semantics/instance_association.hpp"

using namespace instamap::semantics;

namespace {

cv::Mat rect(cv::Size size, cv::Rect r) {
  cv::Mat m = cv::Mat::zeros(size, CV_8UC1);
  m(r).setTo(255);
  return m;
}

}  // namespace

TEST(InstanceAssociation, OverlapRatioIsRelativeToTheRenderedMask) {
  EXPECT_DOUBLE_EQ(overlapRatio(30, 100), 0.3);
  EXPECT_DOUBLE_EQ(overlapRatio(5, 0), 0.0);
}

TEST(InstanceAssociation, CountsIntersectionsAndRenderedAreas) {
  const cv::Size size(20, 10);
  cv::Mat rendered = cv::Mat::zeros(size, CV_32S);
  rendered(cv::Rect(0, 0, 10, 10)).setTo(3);   // 100 px of instance 3
  rendered(cv::Rect(10, 0, 5, 10)).setTo(8);   // 50 px of instance 8
  const OverlapCounts c = countOverlaps({rect(size, cv::Rect(5, 0, 10, 4))}, rendered);
  EXPECT_EQ(c.rendered.at(3), 100u);
  EXPECT_EQ(c.rendered.at(8), 50u);
  ASSERT_EQ(c.intersection.size(), 1u);
  EXPECT_EQ(c.intersection[0].at(3), 20u);  // columns 5..9, rows 0..3
  EXPECT_EQ(c.intersection[0].at(8), 20u);  // columns 10..14
}

TEST(InstanceAssociation, JoinsTheLargestOverlapAboveTheThreshold) {
  const cv::Size size(20, 10);
  cv::Mat rendered = cv::Mat::zeros(size, CV_32S);
  rendered(cv::Rect(0, 0, 10, 10)).setTo(3);
  rendered(cv::Rect(10, 0, 5, 10)).setTo(8);
  // U(M, 3) = 20/100 = 0.2, U(M, 8) = 20/50 = 0.4: the mask joins 8, the
  // instance whose rendered mask it covers the most of (not the larger one).
  const auto joined = associateMasks(countOverlaps({rect(size, cv::Rect(5, 0, 10, 4))}, rendered), 0.3);
  EXPECT_EQ(joined, std::vector<int>{8});
}

TEST(InstanceAssociation, BelowTheThresholdStartsANewInstance) {
  const cv::Size size(20, 10);
  cv::Mat rendered = cv::Mat::zeros(size, CV_32S);
  rendered(cv::Rect(0, 0, 10, 10)).setTo(3);
  // U = 30/100 = 0.3 exactly: not above 0.3.
  const auto joined = associateMasks(countOverlaps({rect(size, cv::Rect(0, 0, 10, 3))}, rendered), 0.3);
  EXPECT_EQ(joined, std::vector<int>{0});
  const auto joined2 = associateMasks(countOverlaps({rect(size, cv::Rect(0, 0, 10, 4))}, rendered), 0.3);
  EXPECT_EQ(joined2, std::vector<int>{3});
}

TEST(InstanceAssociation, TwoMasksNeverShareAnInstanceTheLargerOverlapWins) {
  const cv::Size size(20, 10);
  cv::Mat rendered = cv::Mat::zeros(size, CV_32S);
  rendered(cv::Rect(0, 0, 10, 10)).setTo(3);
  const std::vector<cv::Mat> masks{rect(size, cv::Rect(0, 0, 10, 4)),   // U = 0.4
                                   rect(size, cv::Rect(0, 4, 10, 6))};  // U = 0.6
  const auto joined = associateMasks(countOverlaps(masks, rendered), 0.3);
  EXPECT_EQ(joined, (std::vector<int>{0, 3}));
}

TEST(InstanceAssociation, EmptyMapMeansEveryMaskIsNew) {
  const cv::Size size(8, 8);
  const auto joined = associateMasks(countOverlaps({rect(size, cv::Rect(0, 0, 4, 4))}, cv::Mat::zeros(size, CV_32S)), 0.3);
  EXPECT_EQ(joined, std::vector<int>{0});
}
