#include <gtest/gtest.h>

#include <opencv2/imgcodecs.hpp>

#include "instamap/core/error.hpp"
#include "instamap/io/ply.hpp"
#include "instamap/io/predictions.hpp"
#include "instamap/io/sequence.hpp"
#include "instamap/io/trajectory_io.hpp"
#include "instamap/util/json.hpp"
#include "support/test_support.hpp"

using namespace instamap;
namespace fs = std::filesystem;

TEST(SequenceWriter, WritesTheTumLayoutWithGroundTruth) {
  test::TempDir tmp;
  const auto s = test::makeSmallSequence(tmp / "seq", 6, 96, 72);
  EXPECT_EQ(s.frames, 6);
  const auto seq = io::Sequence::open(tmp / "seq");
  ASSERT_EQ(seq.size(), 6u);
  EXPECT_DOUBLE_EQ(seq.camera().K.fx, 525.0 * 96 / 640);
  EXPECT_NEAR(seq.info(1).timestamp - seq.info(0).timestamp, 1.0 / 30, 1e-6);
  const auto gt = io::readTrajectory(tmp / "seq" / "groundtruth.txt");
  ASSERT_EQ(gt.size(), 6u);
  EXPECT_EQ(gt[3].timestamp, seq.info(3).timestamp);
  for (const char* list : {"rgb.txt", "depth.txt"}) EXPECT_TRUE(fs::exists(tmp / "seq" / list));

  const auto table = json::parseFile(tmp / "seq" / "instances.json");
  const auto& classes = table.at("classes").asArray();
  EXPECT_EQ(classes[0].asString(), "background");
  const auto& instances = table.at("instances").asObject();
  EXPECT_EQ(static_cast<int>(instances.size()), s.objects);
  for (const auto& [id, cls] : instances) {
    const auto mesh = io::readMeshPly(tmp / "seq" / "models" / (id + ".ply"));
    EXPECT_GT(mesh.faces.size(), 10u) << id;
    EXPECT_FALSE(cls.asString().empty());
  }
  const auto f = seq.load(2);
  const cv::Mat labels = cv::imread((tmp / "seq" / "labels" / (f.info.stem + ".png")).string(), cv::IMREAD_UNCHANGED);
  ASSERT_EQ(labels.type(), CV_16UC1);
  ASSERT_EQ(labels.size(), f.rgb.size());
  double max_label = 0;
  cv::minMaxLoc(labels, nullptr, &max_label);
  EXPECT_GE(max_label, 1.0);
  EXPECT_LE(max_label, s.objects);
  int frames_with_detections = 0;
  for (std::size_t i = 0; i < seq.size(); ++i) {
    const auto p = io::readPredictions(tmp / "seq" / "predictions", seq.info(i).stem, f.rgb.size());
    if (p && !p->instances.empty()) ++frames_with_detections;
  }
  EXPECT_GT(frames_with_detections, 3);
}

TEST(SequenceWriter, SameSeedSameBytes) {
  test::TempDir tmp;
  test::makeSmallSequence(tmp / "a", 2);
  test::makeSmallSequence(tmp / "b", 2);
  auto cfg = test::smallSynthConfig(2);
  cfg.seed = 2;
  synth::writeSyntheticSequence(tmp / "c", cfg);
  const std::string stem = synth::frameStamp(cfg, 1);
  for (const char* sub : {"depth", "rgb"}) {
    const auto a = test::readText(tmp / "a" / sub / (stem + ".png"));
    EXPECT_EQ(a, test::readText(tmp / "b" / sub / (stem + ".png"))) << sub;
    EXPECT_NE(a, test::readText(tmp / "c" / sub / (stem + ".png"))) << sub;
  }
  EXPECT_EQ(test::readText(tmp / "a" / "predictions" / (stem + ".json")),
            test::readText(tmp / "b" / "predictions" / (stem + ".json")));
}

TEST(SequenceWriter, RejectsBadConfig) {
  test::TempDir tmp;
  EXPECT_THROW(test::makeSmallSequence(tmp / "x", 0), InputError);
  EXPECT_THROW(test::makeSmallSequence(tmp / "y", 2, 8, 8), InputError);
}

TEST(SequenceWriter, UnregisteredColourComesFromTheColourCamerasOwnView) {
  // Colour from a camera 25 mm to the right with 0.9x the focal length: only
  // rgb/ (and the detector, which sees the colour) change; depth, labels/,
  // the poses and camera.txt stay the depth camera's.
  test::TempDir tmp;
  synth::SynthConfig reg = test::smallSynthConfig(2, 96, 72), unreg = reg;
  unreg.colour_baseline = 0.025;
  unreg.colour_focal_scale = 0.9;
  synth::writeSyntheticSequence(tmp / "reg", reg);
  synth::writeSyntheticSequence(tmp / "unreg", unreg);
  const auto a = io::Sequence::open(tmp / "reg"), b = io::Sequence::open(tmp / "unreg");
  EXPECT_EQ(test::readText(tmp / "reg" / "camera.txt"), test::readText(tmp / "unreg" / "camera.txt"));
  EXPECT_EQ(test::readText(tmp / "reg" / "groundtruth.txt"), test::readText(tmp / "unreg" / "groundtruth.txt"));
  for (std::size_t i = 0; i < 2; ++i) {
    const auto fa = a.load(i), fb = b.load(i);
    EXPECT_EQ(cv::norm(fa.depth, fb.depth, cv::NORM_INF), 0.0);
    const cv::Mat la = cv::imread((tmp / "reg" / "labels" / (fa.info.stem + ".png")).string(), cv::IMREAD_UNCHANGED);
    const cv::Mat lb = cv::imread((tmp / "unreg" / "labels" / (fb.info.stem + ".png")).string(), cv::IMREAD_UNCHANGED);
    EXPECT_EQ(cv::norm(la, lb, cv::NORM_INF), 0.0);
    cv::Mat diff;
    cv::absdiff(fa.rgb, fb.rgb, diff);
    EXPECT_GT(cv::countNonZero(diff.reshape(1) > 40), static_cast<int>(fa.rgb.total() / 20)) << i;  // another view
  }
  synth::SynthConfig bad = reg;
  bad.colour_focal_scale = 0.0;
  EXPECT_THROW(synth::writeSyntheticSequence(tmp / "bad", bad), InputError);
}
