#include <gtest/gtest.h>

#include <algorithm>

#include "instamap/map/surfel_fusion.hpp"

using namespace instamap;
using namespace instamap::map;

namespace {

const Intrinsics kK{60, 60, 39.5, 29.5};

/// A fronto-parallel wall at depth z (80x60), with colour.
preprocess::FramePyramid wall(float z) {
  preprocess::FramePreprocessor pre(preprocess::PreprocessConfig{}, kK, 5000.0);
  const cv::Mat depth(60, 80, CV_16UC1, cv::Scalar(static_cast<double>(z) * 5000.0));
  const cv::Mat rgb(60, 80, CV_8UC3, cv::Scalar(30, 60, 90));
  return pre.process(rgb, depth);
}

FusionStats fuseOnce(SurfelFusion& f, SurfelMap& m, const preprocess::FramePyramid& frame, int now) {
  SplatRenderer r(RenderConfig{}, kK, 80, 60);
  const auto index = r.renderPoints(m, Pose::Identity(), SurfelFilter::Active, now);
  return f.fuse(m, frame, index, Pose::Identity(), now);
}

}  // namespace

TEST(FusionMaths, ConfidenceAndRadius) {
  EXPECT_FLOAT_EQ(measurementConfidence(39.5f, 29.5f, 39.5f, 29.5f, 0.6f), 1.0f);
  EXPECT_NEAR(measurementConfidence(0.0f, 0.0f, 39.5f, 29.5f, 0.6f), std::exp(-1.0f / 0.72f), 1e-6f);
  EXPECT_NEAR(surfelRadius(2.0f, 500.0f, 1.0f, 0.5f, 0.05f), 1.41421356f * 2.0f / 500.0f, 1e-7f);
  EXPECT_NEAR(surfelRadius(2.0f, 500.0f, 0.1f, 0.5f, 0.05f), 2 * 1.41421356f * 2.0f / 500.0f, 1e-7f);  // clamped at 2x
  EXPECT_FLOAT_EQ(surfelRadius(100.0f, 10.0f, 1.0f, 0.5f, 0.05f), 0.05f);
}

TEST(FusionMaths, ConfidenceWeightedAverage) {
  SurfelMap m;
  Surfel s;
  s.position = {0, 0, 1};
  s.normal = {0, 0, -1};
  s.colour = {100, 100, 100};
  s.confidence = 3.0f;
  s.radius = 0.01f;
  const auto i = static_cast<std::size_t>(m.add(s));
  fuseMeasurement(m, i, {0, 0, 1.04f}, {0, 0, -1}, {200, 100, 0}, 0.012f, 1.0f, 7, 1.5f);
  EXPECT_NEAR(m.position[i].z(), 1.01f, 1e-6f);
  EXPECT_NEAR(m.colour[i].x(), 125.0f, 1e-4f);
  EXPECT_NEAR(m.radius[i], 0.0105f, 1e-6f);
  EXPECT_FLOAT_EQ(m.confidence[i], 4.0f);
  EXPECT_EQ(m.last_update[i], 7);
  // A much larger footprint updates colour and confidence only.
  fuseMeasurement(m, i, {0, 0, 2.0f}, {0, 0, -1}, {125, 100, 25}, 0.05f, 1.0f, 8, 1.5f);
  EXPECT_NEAR(m.position[i].z(), 1.01f, 1e-6f);
  EXPECT_FLOAT_EQ(m.confidence[i], 5.0f);
}

TEST(SurfelFusion, RepeatedViewsUpdateInsteadOfAdding) {
  SurfelFusion f;
  SurfelMap m;
  const auto frame = wall(1.5f);
  const FusionStats first = fuseOnce(f, m, frame, 0);
  EXPECT_GT(first.added, 3000u);
  EXPECT_EQ(first.updated, 0u);
  const FusionStats second = fuseOnce(f, m, frame, 1);
  EXPECT_EQ(second.added, 0u);
  EXPECT_EQ(second.updated, first.added);
  EXPECT_EQ(m.size(), first.added);
  for (std::size_t i = 0; i < m.slots(); ++i) EXPECT_EQ(m.last_update[i], 1);
  // Confidence grows by alpha each time: after 12 views it is 12 alpha(pixel),
  // and only surfels whose 12 alpha exceeds c_stable = 10 are stable.
  for (int t = 2; t < 12; ++t) fuseOnce(f, m, frame, t);
  std::size_t stable = 0;
  for (std::size_t i = 0; i < m.slots(); ++i) {
    const Eigen::Vector2d uv = kK.project(m.position[i].cast<double>());
    const float alpha = measurementConfidence(static_cast<float>(std::lround(uv.x())), static_cast<float>(std::lround(uv.y())),
                                              39.5f, 29.5f, 0.6f);
    EXPECT_NEAR(m.confidence[i], 12.0f * alpha, 1e-3f);
    EXPECT_EQ(m.isStable(i), 12.0f * alpha > 10.0f);
    stable += m.isStable(i);
  }
  EXPECT_GT(stable, first.added / 10);
}

TEST(SurfelFusion, EachSurfelIsUpdatedOnceByThePixelNearestItsCentre) {
  SurfelFusion f;
  const auto frame = wall(1.5f);
  SurfelMap empty;
  const std::size_t valid = fuseOnce(f, empty, frame, 0).added;  // one new surfel per valid pixel
  // One surfel on the wall, its centre on the ray of pixel (40, 30).
  SurfelMap m;
  Surfel s;
  s.position = {(40.0f - 39.5f) / 60.0f * 1.5f, (30.0f - 29.5f) / 60.0f * 1.5f, 1.5f};
  s.normal = {0, 0, -1};
  s.radius = 0.02f;
  s.confidence = 1.0f;
  const auto i = static_cast<std::size_t>(m.add(s));
  const FusionStats st = fuseOnce(f, m, frame, 1);
  // All nine pixels of its window propose it; the centre pixel owns it and
  // the other eight are covered by it: neither update nor new surfels.
  EXPECT_EQ(st.updated, 1u);
  EXPECT_EQ(st.added, valid - 9);
  EXPECT_NEAR(m.confidence[i], 1.0f + measurementConfidence(40.0f, 30.0f, 39.5f, 29.5f, 0.6f), 1e-5f);
  EXPECT_EQ(m.last_update[i], 1);
}

TEST(SurfelFusion, SurfelsThatAnUpdateMovesIntoAnotherCellAreFiledThere) {
  SurfelFusion f;
  MapConfig c;
  c.cell_size = 0.02;  // cells [0.98, 1.00) and [1.00, 1.02) in depth
  SurfelMap m(c);
  fuseOnce(f, m, wall(0.99f), 0);
  const std::size_t added = m.size();
  // The wall seen 2.5 cm further (inside the depth window): each update
  // moves its surfel to about 1.0025 m, into the next cell.
  const FusionStats s = fuseOnce(f, m, wall(1.015f), 1);
  EXPECT_EQ(s.updated, added);
  std::size_t moved = 0;
  std::vector<std::uint32_t> got;
  for (std::size_t i = 0; i < m.slots(); ++i) {
    if (!m.alive[i]) continue;
    moved += m.position[i].z() >= 1.0f;
    got.clear();
    m.collectInBox(m.position[i], m.position[i], got);
    EXPECT_NE(std::find(got.begin(), got.end(), static_cast<std::uint32_t>(i)), got.end()) << "surfel " << i;
  }
  EXPECT_EQ(moved, added);
}

TEST(SurfelFusion, FreeSpaceViolationsAreRemoved) {
  SurfelFusion f;
  SurfelMap m;
  fuseOnce(f, m, wall(1.0f), 0);  // unstable surfels at 1 m
  const std::size_t before = m.size();
  // The sensor now sees a wall at 2 m through them.
  const FusionStats s = fuseOnce(f, m, wall(2.0f), 1);
  EXPECT_GT(s.removed_free_space, before / 2);
  EXPECT_GT(s.added, before / 2);
}

TEST(SurfelFusion, UnobservedUnstableSurfelsExpire) {
  // Seen once: gone single_observation_timeout (5) frames later; seen twice:
  // unstable_timeout (20) frames after the last observation.
  const auto empty = wall(0.0f);  // no valid depth
  for (const int seen : {1, 2}) {
    SurfelFusion f;
    SurfelMap m;
    for (int t = 0; t < seen; ++t) fuseOnce(f, m, wall(1.0f), t);
    const std::size_t n = m.size();
    ASSERT_GT(n, 0u);
    const int gone_at = seen == 1 ? 5 : (seen - 1) + 20;
    std::size_t removed = 0;
    for (int t = seen; t <= gone_at; ++t) {
      const FusionStats s = fuseOnce(f, m, empty, t);
      removed += s.removed_stale;
      if (t < gone_at) {
        EXPECT_EQ(m.size(), n) << "seen " << seen << ", frame " << t;
      }
    }
    EXPECT_EQ(m.size(), 0u) << "seen " << seen;
    EXPECT_EQ(removed, n);
  }
}

TEST(SurfelFusion, SemanticsSetInstanceAndAverageObjectProbability) {
  SurfelFusion f;
  SurfelMap m;
  const auto frame = wall(1.5f);
  SplatRenderer r(RenderConfig{}, kK, 80, 60);
  PixelSemantics sem;
  sem.instance = cv::Mat(60, 80, CV_32S, cv::Scalar(2));
  sem.p_object = cv::Mat(60, 80, CV_32F, cv::Scalar(0.8));
  f.fuse(m, frame, r.renderPoints(m, Pose::Identity(), SurfelFilter::Active, 0), Pose::Identity(), 0, &sem);
  sem.p_object.setTo(0.4);
  sem.instance.setTo(0);
  f.fuse(m, frame, r.renderPoints(m, Pose::Identity(), SurfelFilter::Active, 1), Pose::Identity(), 1, &sem);
  const std::size_t i = 0;
  EXPECT_EQ(m.instance[i], 2);  // kept: a pixel without instance does not erase it
  EXPECT_NEAR(m.p_object[i], 0.6f, 1e-6f);
  EXPECT_EQ(m.observations[i], 2);
}

TEST(FusionMaths, InstanceLabelsChangeByMajorityVote) {
  std::int32_t label = 0;
  std::uint8_t votes = 0;
  voteLabel(label, votes, 4);
  voteLabel(label, votes, 4);
  voteLabel(label, votes, 4);
  EXPECT_EQ(label, 4);
  EXPECT_EQ(votes, 3);
  voteLabel(label, votes, 9);  // one stray detection does not relabel
  EXPECT_EQ(label, 4);
  EXPECT_EQ(votes, 2);
  voteLabel(label, votes, 9);
  voteLabel(label, votes, 9);  // support gone: the persistent label takes over
  EXPECT_EQ(label, 4);
  EXPECT_EQ(votes, 0);
  voteLabel(label, votes, 9);
  EXPECT_EQ(label, 9);
  EXPECT_EQ(votes, 1);
}
