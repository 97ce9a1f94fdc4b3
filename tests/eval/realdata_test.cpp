// Tests on the real sequences in ../shared/data. They fail loudly when the
// folder is missing; exclude them with `ctest -LE realdata` on a machine
// without it.
#include <gtest/gtest.h>

#include <algorithm>
#include <fstream>
#include <set>

#include "instamap/eval/trajectory_metrics.hpp"
#include "instamap/io/sequence.hpp"
#include "instamap/io/tum_list.hpp"
#include "instamap/io/ycb_video.hpp"
#include "instamap/io/trajectory_io.hpp"
#include "support/test_support.hpp"

using namespace instamap;
namespace fs = std::filesystem;

namespace {

fs::path requireData() {
  const fs::path d = test::dataDir();
  if (d.empty()) {
    ADD_FAILURE() << "real data folder not found (looked at $INSTAMAP_DATA_DIR and " << INSTAMAP_DATA_DIR
                  << "); these tests need ../shared/data";
  }
  return d;
}

}  // namespace

// Reference values from the TUM benchmark's evaluate_ate.py, in ../shared/data/README.md.
TEST(RealData, AteReproducesTumReferenceFr1Xyz) {
  const fs::path d = requireData();
  if (d.empty()) return;
  const fs::path dir = d / "tum_groundtruth_only" / "rgbd_dataset_freiburg1_xyz";
  const auto r = eval::computeAte(io::readTrajectory(dir / "groundtruth.txt"),
                                  io::readTrajectory(dir / "evo_example_rgbdslam_drift_estimate.txt"));
  EXPECT_EQ(r.pairs, 786u);
  EXPECT_NEAR(r.rmse, 0.013473, 1e-6);
  EXPECT_NEAR(r.mean, 0.012029, 1e-6);
  EXPECT_NEAR(r.median, 0.011176, 1e-6);
  EXPECT_NEAR(r.max, 0.034728, 1e-6);
}

TEST(RealData, AteReproducesTumReferenceFr2Desk) {
  const fs::path d = requireData();
  if (d.empty()) return;
  const fs::path dir = d / "tum_groundtruth_only" / "rgbd_dataset_freiburg2_desk";
  const auto r = eval::computeAte(io::readTrajectory(dir / "groundtruth.txt"),
                                  io::readTrajectory(dir / "evo_example_ORB_estimate.txt"));
  EXPECT_EQ(r.pairs, 2223u);
  EXPECT_NEAR(r.rmse, 0.008144, 1e-6);
  EXPECT_NEAR(r.mean, 0.007514, 1e-6);
  EXPECT_NEAR(r.median, 0.007432, 1e-6);
  EXPECT_NEAR(r.max, 0.024329, 1e-6);
}

TEST(RealData, ReadsEverySequenceFolder) {
  const fs::path d = requireData();
  if (d.empty()) return;
  const struct {
    const char* name;
    std::size_t frames;
    double fx, scale;
    int width;
  } cases[] = {{"7scenes_redkitchen_0000-0599", 600, 585.0, 1000.0, 640},
               {"tum_fr1_desk_9", 9, 517.3, 5000.0, 640},
               {"iclnuim_livingroom_5", 5, 525.0, 5000.0, 640}};
  for (const auto& c : cases) {
    SCOPED_TRACE(c.name);
    const auto seq = io::Sequence::open(d / c.name);
    EXPECT_EQ(seq.size(), c.frames);
    EXPECT_DOUBLE_EQ(seq.camera().K.fx, c.fx);
    EXPECT_DOUBLE_EQ(seq.camera().depth_units_per_metre, c.scale);
    const auto f = seq.load(seq.size() - 1);
    EXPECT_EQ(f.rgb.cols, c.width);
    EXPECT_EQ(f.depth.type(), CV_16UC1);
  }
}

TEST(RealData, TumListsAssociateLikeTheOfficialAssociations) {
  // tum_fr1_desk_9 ships the official rgb.txt/depth.txt of the full sequence
  // and the associations made from them; association must agree with them.
  const fs::path d = requireData();
  if (d.empty()) return;
  const fs::path dir = d / "tum_fr1_desk_9";
  const auto rgb = io::readList(dir / "rgb_full_sequence.txt", 1);
  const auto depth = io::readList(dir / "depth_full_sequence.txt", 1);
  const auto official = io::readList(dir / "associations_full_sequence.txt", 3);
  std::vector<double> ta, tb;
  for (const auto& e : rgb) ta.push_back(e.timestamp);
  for (const auto& e : depth) tb.push_back(e.timestamp);
  const auto m = io::associate(ta, tb, 0.02);
  ASSERT_EQ(m.size(), official.size());
  for (std::size_t k = 0; k < m.size(); ++k) {
    EXPECT_EQ(rgb[m[k].first].stamp_text, official[k].stamp_text);
    EXPECT_EQ(depth[m[k].second].stamp_text, official[k].fields[1]);
  }
}

TEST(RealData, GroundTruthOfSequencesReads) {
  const fs::path d = requireData();
  if (d.empty()) return;
  EXPECT_EQ(io::readTrajectory(d / "7scenes_redkitchen_0000-0599" / "groundtruth.txt").size(), 600u);
  EXPECT_EQ(io::readTrajectory(d / "tum_fr1_desk_9" / "groundtruth.txt").size(), 2335u);
}

// YCB-Video: the values the data README states (intrinsics, depth factor), and
// labels that are exactly the frame's cls_indexes, named as in -box.txt.
TEST(RealData, YcbVideoFramesMatchTheirReadme) {
  const fs::path d = requireData();
  if (d.empty()) return;
  const fs::path root = d / "ycbv_2frames";
  const auto seq = io::YcbSequence::open(root / "data");
  ASSERT_EQ(seq.size(), 2u);
  std::vector<std::string> models;
  for (const auto& e : fs::directory_iterator(root / "models")) models.push_back(e.path().filename().string());
  std::sort(models.begin(), models.end());
  ASSERT_EQ(models.size(), 21u);
  for (std::size_t i = 0; i < seq.size(); ++i) {
    const io::YcbFrame f = seq.load(i);
    EXPECT_NEAR(f.meta.K.fx, 1066.778, 1e-3);
    EXPECT_NEAR(f.meta.K.fy, 1067.487, 1e-3);
    EXPECT_NEAR(f.meta.K.cx, 312.987, 1e-3);
    EXPECT_NEAR(f.meta.K.cy, 241.311, 1e-3);
    EXPECT_DOUBLE_EQ(f.meta.factor_depth, 10000.0);
    EXPECT_EQ(f.rgb.size(), cv::Size(640, 480));
    std::set<int> labels;
    for (int v = 0; v < f.labels.rows; ++v)
      for (int u = 0; u < f.labels.cols; ++u)
        if (const int c = f.labels.at<std::uint16_t>(v, u)) labels.insert(c);
    const std::set<int> listed(f.meta.cls_indexes.begin(), f.meta.cls_indexes.end());
    EXPECT_EQ(labels, listed) << f.stem;
    ASSERT_EQ(f.meta.poses.size(), f.meta.cls_indexes.size());
    for (const auto& P : f.meta.poses) {
      const Eigen::Matrix3d R = P.leftCols<3>();
      EXPECT_NEAR((R.transpose() * R - Eigen::Matrix3d::Identity()).norm(), 0.0, 1e-4);
      EXPECT_GT(P(2, 3), 0.2);  // objects in front of the camera
      EXPECT_LT(P(2, 3), 3.0);
    }
    // -box.txt names the same objects: class index k is the k-th model.
    std::ifstream box(root / "data" / (f.stem + "-box.txt"));
    std::set<int> named;
    std::string name;
    double x0, y0, x1, y1;
    while (box >> name >> x0 >> y0 >> x1 >> y1) {
      const auto it = std::find(models.begin(), models.end(), name);
      ASSERT_NE(it, models.end()) << name;
      named.insert(static_cast<int>(it - models.begin()) + 1);
    }
    EXPECT_EQ(named, listed) << f.stem;
    // Depth in metres is plausible for a table-top scene.
    double lo = 1e9, hi = 0;
    for (int v = 0; v < f.depth.rows; ++v)
      for (int u = 0; u < f.depth.cols; ++u)
        if (const int z = f.depth.at<std::uint16_t>(v, u)) {
          lo = std::min(lo, z / f.meta.factor_depth);
          hi = std::max(hi, z / f.meta.factor_depth);
        }
    EXPECT_GT(lo, 0.2);
    EXPECT_LT(hi, 4.0);
  }
}
