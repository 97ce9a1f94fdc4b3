#include <gtest/gtest.h>

#include <sstream>

#include "instamap/core/error.hpp"
#include "instamap/semantics/segmenter.hpp"
#include "support/test_support.hpp"

using namespace instamap;
using namespace instamap::semantics;
using instamap::test::TempDir;
using instamap::test::writeText;

namespace {

void writeOne(const TempDir& tmp, const std::string& stem, const std::vector<std::string>& classes) {
  io::FramePredictions fp;
  fp.classes = classes;
  io::PredictedInstance a;
  a.mask = cv::Mat(4, 5, CV_8UC1, cv::Scalar(200));
  a.class_probs.assign(classes.size(), 0.0);
  a.class_probs[1] = 1.0;
  fp.instances.push_back(a);
  io::writePredictions(tmp.path(), stem, fp);
}

}  // namespace

TEST(PredictionsSegmenter, ReadsFramesAndReportsNoneWithoutAFile) {
  TempDir tmp;
  writeOne(tmp, "a", {"background", "cup"});
  PredictionsSegmenter s(tmp.path(), true);
  const auto a = s.segment({0, "a", {5, 4}, nullptr});
  ASSERT_TRUE(a);
  EXPECT_EQ(a->instances.size(), 1u);
  EXPECT_FALSE(s.segment({1, "b", {5, 4}, nullptr}));
}

TEST(PredictionsSegmenter, StrictThrowsLenientSkipsAndCounts) {
  TempDir tmp;
  writeOne(tmp, "a", {"background", "cup"});
  writeText(tmp / "b.json", "{\"classes\": [\"background\", \"cup\"], \"instances\": [");  // broken JSON
  writeOne(tmp, "c", {"background", "box"});                                              // other classes
  PredictionsSegmenter strict(tmp.path(), true);
  ASSERT_TRUE(strict.segment({0, "a", {5, 4}, nullptr}));
  try {
    strict.segment({1, "b", {5, 4}, nullptr});
    ADD_FAILURE() << "broken JSON accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("b.json"), std::string::npos) << e.what();
  }
  EXPECT_THROW(strict.segment({2, "c", {5, 4}, nullptr}), InputError);
  EXPECT_THROW(strict.segment({0, "a", {6, 4}, nullptr}), InputError);  // wrong mask size

  std::ostringstream warn;
  PredictionsSegmenter lenient(tmp.path(), false, &warn);
  EXPECT_TRUE(lenient.segment({0, "a", {5, 4}, nullptr}));
  EXPECT_FALSE(lenient.segment({1, "b", {5, 4}, nullptr}));
  EXPECT_FALSE(lenient.segment({2, "c", {5, 4}, nullptr}));
  EXPECT_EQ(lenient.skippedFrames(), 2u);
  const std::string w = warn.str();
  EXPECT_NE(w.find("b.json"), std::string::npos) << w;
  EXPECT_NE(w.find("c.json"), std::string::npos) << w;
  EXPECT_EQ(std::count(w.begin(), w.end(), '\n'), 2);  // one line each
}

TEST(SimulatedSegmenter, DetectsTheSyntheticObjectsReproducibly) {
  TempDir tmp;
  instamap::test::makeSmallSequence(tmp.path(), 3, 160, 120);
  SimulatedSegmenter a(tmp.path(), synth::DetectorSimConfig{}, 5), b(tmp.path(), synth::DetectorSimConfig{}, 5);
  const auto stem = [&](int i) { return synth::frameStamp(instamap::test::smallSynthConfig(3, 160, 120), i); };
  std::size_t detected = 0;
  for (int i = 0; i < 3; ++i) {
    const auto x = a.segment({static_cast<std::size_t>(i), stem(i), {160, 120}, nullptr});
    const auto y = b.segment({static_cast<std::size_t>(i), stem(i), {160, 120}, nullptr});
    ASSERT_EQ(x.has_value(), y.has_value());
    if (!x) continue;
    detected += x->instances.size();
    ASSERT_EQ(x->instances.size(), y->instances.size());
    for (std::size_t k = 0; k < x->instances.size(); ++k)
      EXPECT_EQ(cv::countNonZero(x->instances[k].mask != y->instances[k].mask), 0);
  }
  EXPECT_GT(detected, 0u);
  EXPECT_THROW(a.segment({0, "no-such-frame", {160, 120}, nullptr}), InputError);
}

TEST(GroundTruthInstances, ReadsTheSynthTableAndRejectsUnknownClasses) {
  TempDir tmp;
  writeText(tmp / "i.json", R"({"classes": ["background", "cup"], "instances": {"2": "cup"}})");
  const GroundTruthInstances gt = readGroundTruthInstances(tmp / "i.json");
  ASSERT_EQ(gt.instance_class.size(), 3u);
  EXPECT_EQ(gt.instance_class[2], 1);
  EXPECT_EQ(gt.instance_class[1], -1);
  writeText(tmp / "j.json", R"({"classes": ["background", "cup"], "instances": {"2": "box"}})");
  EXPECT_THROW(readGroundTruthInstances(tmp / "j.json"), InputError);
}
