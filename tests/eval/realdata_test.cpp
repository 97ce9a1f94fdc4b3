// Tests on the real sequences in ../shared/data. They fail loudly when the
// folder is missing; exclude them with `ctest -LE realdata` on a machine
// without it.
#include <gtest/gtest.h>

#include "instamap/eval/trajectory_metrics.hpp"
#include "instamap/io/sequence.hpp"
#include "instamap/io/tum_list.hpp"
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
