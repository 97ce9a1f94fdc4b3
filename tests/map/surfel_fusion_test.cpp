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

TEST(FusionMaths, ARedundantLayerLiesInsideTheFrontDiscWithAnAgreeingNormal) {
  const Eigen::Vector3f front(0, 0, 1), n(0, 0, -1);
  const float r = 0.004f, cos30 = std::cos(30.0f * 3.14159265f / 180.0f);
  EXPECT_TRUE(redundantLayer(front, n, r, {0.001f, 0.0f, 1.002f}, n, cos30));
  EXPECT_FALSE(redundantLayer(front, n, r, {0.0f, 0.0f, 1.005f}, n, cos30));  // 5 mm behind: outside the disc
  EXPECT_FALSE(redundantLayer(front, n, r, {0.003f, 0.003f, 1.0f}, n, cos30));  // beside it, 4.2 mm away
  const Eigen::Vector3f tilted = Eigen::Vector3f(0.0f, std::sin(0.7f), -std::cos(0.7f));  // 40 degrees
  EXPECT_FALSE(redundantLayer(front, n, r, {0.0f, 0.0f, 1.001f}, tilted, cos30));
  EXPECT_FALSE(redundantLayer(front, n, r, {0.0f, 0.0f, 1.001f}, -n, cos30));  // the back of a thin sheet
}

TEST(FusionMaths, FoldingASurfelWeighsByConfidenceAndKeepsTheLargerRadius) {
  SurfelMap m;
  Surfel a;
  a.position = {0, 0, 1};
  a.normal = {0, 0, -1};
  a.colour = {100, 0, 0};
  a.confidence = 30.0f;
  a.radius = 0.004f;
  a.init_time = 10;
  a.last_update = 50;
  a.observations = 30;
  a.p_object = 0.9f;
  Surfel b = a;
  b.position = {0.002f, 0, 1.002f};
  b.normal = Eigen::Vector3f(0.0f, 0.1f, -1.0f).normalized();
  b.colour = {0, 100, 0};
  b.confidence = 10.0f;
  b.radius = 0.003f;
  b.init_time = 4;
  b.last_update = 40;
  b.observations = 10;
  b.p_object = 0.1f;
  const auto i = static_cast<std::size_t>(m.add(a)), j = static_cast<std::size_t>(m.add(b));
  foldSurfel(m, i, j);
  const Eigen::Vector3f p(0.0005f, 0.0f, 1.0005f);  // 3/4 of a, 1/4 of b
  EXPECT_LT((m.position[i] - p).norm(), 1e-6f);
  EXPECT_NEAR(m.normal[i].norm(), 1.0f, 1e-6f);
  EXPECT_GT(m.normal[i].y(), 0.0f);
  EXPECT_LT(m.normal[i].y(), 0.1f * 0.25f + 1e-3f);
  EXPECT_NEAR(m.colour[i].x(), 75.0f, 1e-4f);
  EXPECT_NEAR(m.colour[i].y(), 25.0f, 1e-4f);
  EXPECT_FLOAT_EQ(m.confidence[i], 40.0f);
  EXPECT_EQ(m.observations[i], 40);
  EXPECT_NEAR(m.p_object[i], 0.7f, 1e-6f);
  EXPECT_EQ(m.init_time[i], 4);
  EXPECT_EQ(m.last_update[i], 50);
  EXPECT_FLOAT_EQ(m.radius[i], 0.004f);  // the larger radius
  EXPECT_FLOAT_EQ(m.confidence[j], 10.0f);  // j is left as it was
  // The larger radius whichever surfel holds it.
  m.radius[j] = 0.006f;
  foldSurfel(m, i, j);
  EXPECT_FLOAT_EQ(m.radius[i], 0.006f);
}

namespace {

/// A stable surfel on the ray of pixel (40, 30) at 1.5 m, and a second one
/// `behind` it along that ray, which the first hides in the point index map.
struct TwoLayers {
  SurfelMap m;
  std::size_t front = 0, back = 0;
  TwoLayers(float behind, float back_confidence, const Eigen::Vector3f& back_normal, int back_instance = 0) {
    const Eigen::Vector3f ray((40.0f - 39.5f) / 60.0f, (30.0f - 29.5f) / 60.0f, 1.0f);
    Surfel s;
    s.position = 1.5f * ray;
    s.normal = {0, 0, -1};
    s.radius = 0.02f;
    s.confidence = 30.0f;
    s.observations = 30;
    front = static_cast<std::size_t>(m.add(s));
    s.position = (1.5f + behind) * ray;
    s.normal = back_normal.normalized();
    s.confidence = back_confidence;
    s.observations = 5;
    s.instance = back_instance;
    back = static_cast<std::size_t>(m.add(s));
  }
  FusionStats fuse(const FusionConfig& c, int hidden_every) {
    SplatRenderer r(RenderConfig{}, kK, 80, 60);
    const auto index = r.renderPoints(m, Pose::Identity(), SurfelFilter::Active, 1, hidden_every);
    SurfelFusion f(c);
    return f.fuse(m, wall(0.0f), index, Pose::Identity(), 1);  // no valid depth: only the layers change
  }
};

}  // namespace

TEST(SurfelFusion, AStableLayerHiddenBehindAStableSurfelIsMergedIntoIt) {
  const Eigen::Vector3f n(0, 0, -1);
  FusionConfig merging;
  merging.merge_layers = true;
  {
    TwoLayers t(0.01f, 15.0f, n);
    const FusionStats s = t.fuse(merging, 1);
    EXPECT_EQ(s.merged_layers, 1u);
    EXPECT_FALSE(t.m.alive[t.back]);
    EXPECT_EQ(t.m.size(), 1u);
    EXPECT_FLOAT_EQ(t.m.confidence[t.front], 45.0f);
    EXPECT_EQ(t.m.observations[t.front], 35);
    EXPECT_GT(t.m.position[t.front].z(), 1.5f);  // a third of the way to the back layer
    std::vector<std::uint32_t> got;
    t.m.collectInBox(t.m.position[t.front], t.m.position[t.front], got);
    EXPECT_NE(std::find(got.begin(), got.end(), static_cast<std::uint32_t>(t.front)), got.end());
  }
  // Kept: without the index map's hidden list, or with merge_layers off (the default).
  EXPECT_FALSE(FusionConfig{}.merge_layers);
  for (const bool on : {false, true}) {
    TwoLayers t(0.01f, 15.0f, n);
    FusionConfig c;
    c.merge_layers = on;
    EXPECT_EQ(t.fuse(c, on ? 0 : 1).merged_layers, 0u);
    EXPECT_EQ(t.m.size(), 2u);
  }
  // Kept: an unstable layer, one outside the front disc, one facing another
  // way, one of another instance.
  struct Case {
    float behind, confidence;
    Eigen::Vector3f normal;
    int instance;
    const char* what;
  };
  for (const Case& k : {Case{0.01f, 5.0f, n, 0, "unstable"}, Case{0.03f, 15.0f, n, 0, "3 cm behind"},
                        Case{0.01f, 15.0f, Eigen::Vector3f(0.0f, 1.0f, -1.0f), 0, "45 degrees"},
                        Case{0.01f, 15.0f, n, 3, "another instance"}}) {
    TwoLayers t(k.behind, k.confidence, k.normal, k.instance);
    EXPECT_EQ(t.fuse(merging, 1).merged_layers, 0u) << k.what;
    EXPECT_EQ(t.m.size(), 2u) << k.what;
  }
}
