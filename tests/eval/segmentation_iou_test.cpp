#include <gtest/gtest.h>

#include <opencv2/imgcodecs.hpp>

#include "instamap/core/error.hpp"
#include "instamap/eval/segmentation_iou.hpp"
#include "instamap/io/sequence.hpp"
#include "support/test_support.hpp"

using namespace instamap;
using namespace instamap::eval;

TEST(Hungarian, FindsTheMaximumWeightAssignmentNotTheGreedyOne) {
  Eigen::MatrixXd w(2, 2);
  w << 10, 9,
       8, 1;  // greedy (10 first) gives 11; the optimum is 9 + 8 = 17
  EXPECT_EQ(hungarianMaximize(w), (std::vector<int>{1, 0}));
}

TEST(Hungarian, RectangularAndZeroWeightsStayUnassigned) {
  Eigen::MatrixXd w(3, 2);
  w << 0, 0,
       5, 0,
       0, 7;
  EXPECT_EQ(hungarianMaximize(w), (std::vector<int>{-1, 0, 1}));
  Eigen::MatrixXd v(1, 3);
  v << 1, 4, 2;
  EXPECT_EQ(hungarianMaximize(v), std::vector<int>{1});
  EXPECT_TRUE(hungarianMaximize(Eigen::MatrixXd(0, 3)).empty());
}

TEST(Hungarian, AgreesWithBruteForceOnRandomMatrices) {
  std::srand(3);
  for (int trial = 0; trial < 50; ++trial) {
    Eigen::MatrixXd w = (Eigen::MatrixXd::Random(4, 4).array() + 1.0).matrix();
    std::vector<int> perm{0, 1, 2, 3};
    double best = -1;
    do {
      double s = 0;
      for (int r = 0; r < 4; ++r) s += w(r, perm[static_cast<std::size_t>(r)]);
      best = std::max(best, s);
    } while (std::next_permutation(perm.begin(), perm.end()));
    const auto a = hungarianMaximize(w);
    double got = 0;
    for (int r = 0; r < 4; ++r) got += w(r, a[static_cast<std::size_t>(r)]);
    EXPECT_NEAR(got, best, 1e-9);
  }
}

TEST(SegmentationIou, JointCountsAndIou) {
  cv::Mat a = cv::Mat::zeros(2, 4, CV_16UC1), b = cv::Mat::zeros(2, 4, CV_16UC1);
  a(cv::Rect(0, 0, 2, 2)).setTo(1);
  b(cv::Rect(1, 0, 2, 2)).setTo(5);
  const auto c = jointLabelCounts(a, b);
  EXPECT_EQ(c.at({1, 5}), 2u);
  EXPECT_EQ(c.at({1, 0}), 2u);
  EXPECT_EQ(c.at({0, 5}), 2u);
  EXPECT_EQ(c.at({0, 0}), 2u);
  EXPECT_DOUBLE_EQ(iouFromCounts(2, 4, 4), 2.0 / 6.0);
  EXPECT_DOUBLE_EQ(iouFromCounts(0, 0, 0), 0.0);
}

namespace {

void writeLabels(const std::filesystem::path& file, const cv::Mat& m) { ASSERT_TRUE(cv::imwrite(file.string(), m)); }

}  // namespace

TEST(SegmentationIou, EvaluatesMapMasksAndPredictionsOnAHandMadeSequence) {
  test::TempDir tmp;
  test::makeSmallSequence(tmp / "seq", 2, 80, 60);
  const auto seq = io::Sequence::open(tmp / "seq");
  std::filesystem::remove_all(tmp / "seq" / "predictions");
  std::filesystem::create_directories(tmp / "seq" / "predictions");
  std::filesystem::create_directories(tmp / "run" / "masks");
  test::writeText(tmp / "seq" / "instances.json", R"({"classes": ["background", "cup", "box"], "instances": {"1": "cup", "2": "box"}})");
  // Ground truth: object 1 = 20x20 square, object 2 = 10x10 square.
  cv::Mat gt = cv::Mat::zeros(60, 80, CV_16UC1);
  gt(cv::Rect(0, 0, 20, 20)).setTo(1);
  gt(cv::Rect(40, 40, 10, 10)).setTo(2);
  // Map: instance 9 covers object 1 exactly, instance 4 half of object 2.
  cv::Mat map = cv::Mat::zeros(60, 80, CV_16UC1);
  map(cv::Rect(0, 0, 20, 20)).setTo(9);
  map(cv::Rect(40, 40, 5, 10)).setTo(4);
  for (std::size_t i = 0; i < 2; ++i) {
    writeLabels(tmp / "seq" / "labels" / (seq.info(i).stem + ".png"), gt);
    writeLabels(tmp / "run" / "masks" / (seq.info(i).stem + ".png"), map);
  }
  // Predictions: frame 0 detects object 1 with a 20x10 half mask; frame 1 none.
  io::FramePredictions fp;
  fp.classes = {"background", "cup", "box"};
  io::PredictedInstance d;
  d.mask = cv::Mat::zeros(60, 80, CV_8UC1);
  d.mask(cv::Rect(0, 0, 20, 10)).setTo(230);
  d.class_probs = {0.0, 1.0, 0.0};
  fp.instances.push_back(d);
  io::writePredictions(tmp / "seq" / "predictions", seq.info(0).stem, fp);

  const IouResult r = evaluateIou(tmp / "seq", tmp / "run");
  EXPECT_EQ(r.frames, 2u);
  EXPECT_EQ(r.pairs, 4u);
  ASSERT_EQ(r.objects.size(), 2u);
  EXPECT_EQ(r.objects[0].map_id, 9);
  EXPECT_EQ(r.objects[1].map_id, 4);
  EXPECT_DOUBLE_EQ(r.objects[0].map, 1.0);
  EXPECT_DOUBLE_EQ(r.objects[1].map, 0.5);
  EXPECT_DOUBLE_EQ(r.objects[0].single_frame, 0.25);  // 0.5 in frame 0, missed in frame 1
  EXPECT_DOUBLE_EQ(r.objects[1].single_frame, 0.0);
  EXPECT_DOUBLE_EQ(r.map, 0.75);
  EXPECT_DOUBLE_EQ(r.single_frame, 0.125);
  EXPECT_EQ(r.objects[0].gt_class, "cup");

  // A label missing from the table is an error naming the file.
  test::writeText(tmp / "seq" / "instances.json", R"({"classes": ["background", "cup"], "instances": {"1": "cup"}})");
  try {
    evaluateIou(tmp / "seq", tmp / "run");
    ADD_FAILURE() << "unknown label accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("labels"), std::string::npos) << e.what();
  }
  EXPECT_THROW(evaluateIou(tmp / "seq", tmp / "nothing"), InputError);
}
