#include <gtest/gtest.h>

#include <opencv2/imgcodecs.hpp>

#include "instamap/core/error.hpp"
#include "instamap/io/predictions.hpp"
#include "support/test_support.hpp"

using instamap::InputError;
using namespace instamap::io;
using instamap::test::TempDir;
using instamap::test::writeText;

namespace {

FramePredictions sample() {
  FramePredictions fp;
  fp.classes = {"background", "cup", "book"};
  fp.weight = 0.8;
  PredictedInstance a;
  a.mask = cv::Mat(4, 5, CV_8UC1, cv::Scalar(0));
  a.mask.at<std::uint8_t>(1, 2) = 200;
  a.class_probs = {0.1, 0.7, 0.2};
  a.score = 0.9;
  fp.instances.push_back(a);
  return fp;
}

void expectRejected(const TempDir& tmp, const std::string& json, const std::string& what) {
  writeText(tmp / "f.json", json);
  try {
    readPredictions(tmp.path(), "f", {5, 4});
    ADD_FAILURE() << "accepted: " << json;
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find(what), std::string::npos) << e.what();
  }
}

}  // namespace

TEST(Predictions, RoundTrip) {
  TempDir tmp;
  writePredictions(tmp.path(), "f", sample());
  const auto fp = readPredictions(tmp.path(), "f", {5, 4});
  ASSERT_TRUE(fp.has_value());
  EXPECT_EQ(fp->classes.size(), 3u);
  ASSERT_TRUE(fp->weight.has_value());
  EXPECT_DOUBLE_EQ(*fp->weight, 0.8);
  ASSERT_EQ(fp->instances.size(), 1u);
  EXPECT_EQ(fp->instances[0].mask_file, "f_0.png");
  EXPECT_EQ(fp->instances[0].mask.at<std::uint8_t>(1, 2), 200);
  EXPECT_DOUBLE_EQ(fp->instances[0].class_probs[1], 0.7);
}

TEST(Predictions, MissingJsonMeansNoDetections) {
  TempDir tmp;
  EXPECT_FALSE(readPredictions(tmp.path(), "none", {5, 4}).has_value());
}

TEST(Predictions, BadFilesAreReportedWithTheFileName) {
  TempDir tmp;
  writePredictions(tmp.path(), "f", sample());  // provides f_0.png (5x4)
  cv::imwrite((tmp / "big.png").string(), cv::Mat(9, 9, CV_8UC1, cv::Scalar(0)));
  expectRejected(tmp, "{\"classes\": [\"background\", \"cup\"", "f.json");
  expectRejected(tmp, R"({"classes": ["background","cup","book"], "instances": [{"mask": "f_0.png", "class_probs": [0.5, 0.5]}]})",
                 "class_probs has 2 entries");
  expectRejected(tmp, R"({"classes": ["background","cup","book"], "instances": [{"mask": "f_0.png", "class_probs": [0.5, 0.4, 0.3]}]})",
                 "sum to");
  expectRejected(tmp, R"({"classes": ["background","cup","book"], "instances": [{"mask": "gone.png", "class_probs": [0.2, 0.4, 0.4]}]})",
                 "gone.png");
  expectRejected(tmp, R"({"classes": ["background","cup","book"], "instances": [{"mask": "big.png", "class_probs": [0.2, 0.4, 0.4]}]})",
                 "mask is 9x9 but the frame is 5x4");
  expectRejected(tmp, R"({"classes": ["background","cup","book"], "instances": [{"class_probs": [0.2, 0.4, 0.4]}]})",
                 "missing key 'mask'");
  // Type errors and duplicate keys name the key (issue 9).
  expectRejected(tmp, R"({"classes": ["background","cup","book"], "instances": [{"mask": "f_0.png", "class_probs": [0.2, 0.4, 0.4], "score": "high"}]})",
                 "instances[0]: 'score' must be a number");
  expectRejected(tmp, R"({"classes": ["background","cup","book"], "instances": [{"mask": "f_0.png", "class_probs": [0.2, "x", 0.4]}]})",
                 "instances[0]: 'class_probs' must hold only numbers");
  expectRejected(tmp, R"({"classes": ["background", 3], "instances": []})", "'classes' must hold only strings");
  expectRejected(tmp, R"({"classes": ["background","cup"], "instances": [], "classes": ["x"]})", "duplicate key 'classes'");
  expectRejected(tmp, R"({"classes": ["background","cup"], "instances": [], "weight": -1})",
                 "'weight' must be a non-negative number");
  expectRejected(tmp, R"({"classes": ["background","cup"], "instances": [{"mask": "../f_0.png", "class_probs": [0.5, 0.5]}]})",
                 "'mask' must name a file inside the predictions folder");
}
