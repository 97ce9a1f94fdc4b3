// Issue 10: each instance's 3D footprint, extent-aware association, merging.
#include <gtest/gtest.h>
#include <omp.h>

#include "instamap/map/surfel_map.hpp"
#include "instamap/semantics/instance_association.hpp"
#include "instamap/semantics/instance_extent.hpp"
#include "instamap/semantics/instance_fusion.hpp"
#include "instamap/semantics/instance_table.hpp"

using namespace instamap;
using namespace instamap::semantics;

namespace {

/// A map with a square patch of object surfels of `id` at depth z, centred
/// on the optical axis, side `half`*2 metres (camera at the origin, looking +z).
void addPatch(map::SurfelMap& m, int id, float x0, float z, float half) {
  for (float y = -half; y <= half; y += 0.005f)
    for (float x = x0 - half; x <= x0 + half; x += 0.005f) {
      map::Surfel s;
      s.position = {x, y, z};
      s.normal = {0, 0, -1};
      s.radius = 0.003f;
      s.confidence = 20.0f;
      s.instance = id;
      s.p_object = 1.0f;
      m.add(s);
    }
}

cv::Mat rect(cv::Size size, cv::Rect r) {
  cv::Mat m = cv::Mat::zeros(size, CV_8UC1);
  m(r).setTo(255);
  return m;
}

const Intrinsics kK{100.0, 100.0, 79.5, 59.5};
const cv::Size kImage(160, 120);

}  // namespace

TEST(InstanceExtent, FootprintIncludesHiddenSurfelsAndKeepsTheirDepthRange) {
  map::SurfelMap m;
  addPatch(m, 1, 0.0f, 1.0f, 0.1f);   // front: 20x20 px around the centre at 1 m
  addPatch(m, 1, 0.0f, 1.15f, 0.1f);  // the object's back face, hidden behind it
  const auto f = InstanceFootprints::project(m, Pose::Identity(), kK, kImage, {8, 0.05});
  const int centre = footprintCell(80, 60, 8, f.grid());
  ASSERT_EQ(f.cell(centre).size(), 1u);
  EXPECT_NEAR(f.cell(centre)[0].z_min, 1.0f, 1e-4);
  EXPECT_NEAR(f.cell(centre)[0].z_max, 1.15f, 1e-4);
  EXPECT_TRUE(f.cell(footprintCell(5, 5, 8, f.grid())).empty());
}

TEST(InstanceExtent, ExplainedCountsOnlyDepthConsistentPixels) {
  map::SurfelMap m;
  addPatch(m, 1, 0.0f, 1.0f, 0.1f);
  const auto f = InstanceFootprints::project(m, Pose::Identity(), kK, kImage, {8, 0.05});
  const cv::Mat mask = rect(kImage, cv::Rect(75, 55, 10, 10));
  cv::Mat depth(kImage, CV_32F, cv::Scalar(1.02f));
  EXPECT_NEAR(f.explained(mask, depth).at(1), 1.0, 1e-9);
  depth.setTo(2.0f);  // an object 1 m behind: the footprint does not explain it
  EXPECT_TRUE(f.explained(mask, depth).empty());
  depth.setTo(0.0f);  // no valid depth: nothing to explain
  EXPECT_TRUE(f.explained(mask, depth).empty());
}

TEST(InstanceExtent, InsideIsTheShareOfTheFootprintTheMaskCovers) {
  map::SurfelMap m;
  addPatch(m, 2, 0.0f, 1.0f, 0.1f);
  const auto f = InstanceFootprints::project(m, Pose::Identity(), kK, kImage, {8, 0.05});
  EXPECT_NEAR(f.inside(rect(kImage, cv::Rect(0, 0, 160, 120))).at(2), 1.0, 1e-9);
  EXPECT_TRUE(f.inside(rect(kImage, cv::Rect(0, 0, 20, 20))).empty());
}

TEST(InstanceAssociation, ExtentJoinsAFarSideOfTheSameClassOnly) {
  OverlapCounts counts;
  counts.intersection.resize(1);  // nothing rendered of the instance here: U is 0
  ExtentEvidence ev;
  ev.explained = {{{4, 0.8}}};
  ev.same_class = {{{4, true}}};
  EXPECT_EQ(associateMasksWithExtent(counts, ev, 0.3, 0.5), std::vector<int>{4});
  ev.same_class = {{{4, false}}};
  EXPECT_EQ(associateMasksWithExtent(counts, ev, 0.3, 0.5), std::vector<int>{0}) << "another class: a new instance";
  ev.same_class = {{{4, true}}};
  ev.explained = {{{4, 0.4}}};
  EXPECT_EQ(associateMasksWithExtent(counts, ev, 0.3, 0.5), std::vector<int>{0}) << "E below the threshold";
}

TEST(InstanceAssociation, AFragmentDoesNotCaptureTheDetectionOfALargerObject) {
  // Instance 9 is a fragment: its 4 rendered pixels all lie in the mask (U = 1).
  // Instance 2 is the detected object: U = 0.6 but it explains 90 % of the mask.
  OverlapCounts counts;
  counts.rendered = {{9, 4}, {2, 1000}};
  counts.intersection = {{{9, 4}, {2, 600}}};
  ExtentEvidence ev;
  ev.explained = {{{9, 0.02}, {2, 0.9}}};
  ev.same_class = {{{9, false}, {2, true}}};
  EXPECT_EQ(associateMasks(counts, 0.3), std::vector<int>{9}) << "the paper's rule";
  EXPECT_EQ(associateMasksWithExtent(counts, ev, 0.3, 0.5), std::vector<int>{2});
}

TEST(InstanceTable, MergeAveragesByObservations) {
  InstanceTable t;
  t.setClasses({"background", "cup", "book"});
  const int a = t.create({0.0, 1.0, 0.0}, 0);
  t.observe(a, {0.0, 1.0, 0.0}, 1);
  t.observe(a, {0.0, 1.0, 0.0}, 2);  // 3 observations of (0, 1, 0)
  const int b = t.create({0.0, 0.0, 1.0}, 5);  // 1 of (0, 0, 1)
  t.merge(a, b);
  EXPECT_FLOAT_EQ(t.find(a)->class_probs[1], 0.75f);
  EXPECT_FLOAT_EQ(t.find(a)->class_probs[2], 0.25f);
  EXPECT_EQ(t.find(a)->observations, 4);
  EXPECT_EQ(t.find(a)->last_frame, 5);
  EXPECT_EQ(t.find(b)->observations, 0);
  EXPECT_EQ(t.find(b)->merged_into, a);
  EXPECT_THROW(t.merge(a, a), std::invalid_argument);
}

TEST(SurfelMap, RelabelInstanceMovesEverySurfel) {
  map::SurfelMap m;
  addPatch(m, 3, 0.0f, 1.0f, 0.01f);
  addPatch(m, 5, 0.5f, 1.0f, 0.01f);
  const std::size_t n5 = m.relabelInstance(5, 3);
  EXPECT_GT(n5, 0u);
  for (std::size_t i = 0; i < m.slots(); ++i) EXPECT_EQ(m.instance[i], 3);
}

TEST(InstanceFusion, OneDetectionSpanningTwoInstancesOfItsClassMergesThem) {
  map::SurfelMap m;
  addPatch(m, 1, -0.06f, 1.0f, 0.05f);  // two halves of one object, left and right
  addPatch(m, 2, 0.06f, 1.0f, 0.05f);
  InstanceTable table;
  table.setClasses({"background", "cup", "book"});
  table.create({0.1, 0.8, 0.1}, 0);
  table.create({0.1, 0.7, 0.2}, 0);
  const auto f = InstanceFootprints::project(m, Pose::Identity(), kK, kImage, {8, 0.05});
  FrameSegmentation seg;
  seg.classes = table.classes();
  io::PredictedInstance d;
  d.mask = cv::Mat::zeros(kImage, CV_8UC1);
  d.mask(cv::Rect(60, 50, 40, 20)).setTo(230);  // covers both halves
  d.class_probs = {0.1, 0.8, 0.1};
  d.score = 0.9;
  seg.instances.push_back(d);
  cv::Mat rendered = cv::Mat::zeros(kImage, CV_32S);
  rendered(cv::Rect(64, 55, 10, 10)).setTo(1);
  rendered(cv::Rect(86, 55, 10, 10)).setTo(2);
  const cv::Mat depth(kImage, CV_32F, cv::Scalar(1.0f));
  InstanceFusion fusion;
  const auto r = fusion.apply(seg, rendered, 3, table, &f, &depth);
  ASSERT_EQ(r.merges.size(), 1u);
  EXPECT_EQ(r.instance_of[0], r.merges[0].second);
  EXPECT_EQ(table.find(r.merges[0].first)->merged_into, r.merges[0].second);
  // Another class lying inside the mask is not merged.
  InstanceTable t2;
  t2.setClasses(seg.classes);
  t2.create({0.1, 0.8, 0.1}, 0);
  t2.create({0.1, 0.1, 0.8}, 0);  // a book
  EXPECT_TRUE(fusion.apply(seg, rendered, 3, t2, &f, &depth).merges.empty());
}

TEST(ObjectProbability, AMissIsNoEvidenceButOutsideTheMaskIs) {
  map::PixelSemantics s;
  EXPECT_TRUE(map::updatesObjectProbability(s, 3)) << "no detection list: the paper's average";
  InstanceTable t;
  t.setClasses({"background", "cup"});
  for (int k = 0; k < 4; ++k) t.create({0.2, 0.8}, 0);
  for (int id : {1, 3, 4}) t.observe(id, {0.2, 0.8}, 1);  // instances 1, 3, 4 established (2 observations)
  s.detected = detectedInstances({0, 3}, t, 2);  // instance 3 detected this frame, 1 and 4 missed
  EXPECT_TRUE(map::updatesObjectProbability(s, 3)) << "detected: outside its mask pulls p_o down";
  EXPECT_FALSE(map::updatesObjectProbability(s, 1)) << "missed entirely: p_o kept";
  EXPECT_FALSE(map::updatesObjectProbability(s, 4));
  EXPECT_TRUE(map::updatesObjectProbability(s, 2)) << "not established (1 observation): its misses still count";
  EXPECT_FALSE(map::updatesObjectProbability(s, 9)) << "created after the list was made: not detected";
  EXPECT_TRUE(map::updatesObjectProbability(s, 0)) << "background surfels always average";
  s.detected = detectedInstances({}, t, 2);  // a frame without detections
  EXPECT_FALSE(map::updatesObjectProbability(s, 1));
}

TEST(InstanceExtent, FootprintIsTheSameForAnyThreadCount) {
  map::SurfelMap m;
  addPatch(m, 1, 0.0f, 1.0f, 0.1f);
  addPatch(m, 2, 0.05f, 1.2f, 0.1f);  // overlaps the first in the image, behind it
  addPatch(m, 3, -0.1f, 0.8f, 0.05f);
  const int threads = omp_get_max_threads();
  omp_set_num_threads(1);
  const auto one = InstanceFootprints::project(m, Pose::Identity(), kK, kImage, {8, 0.05});
  omp_set_num_threads(2);
  const auto two = InstanceFootprints::project(m, Pose::Identity(), kK, kImage, {8, 0.05});
  omp_set_num_threads(threads);
  std::size_t entries = 0;
  for (int k = 0; k < one.grid().area(); ++k) {
    ASSERT_EQ(one.cell(k).size(), two.cell(k).size()) << k;
    for (std::size_t e = 0; e < one.cell(k).size(); ++e) {
      EXPECT_EQ(one.cell(k)[e].id, two.cell(k)[e].id);
      EXPECT_EQ(one.cell(k)[e].z_min, two.cell(k)[e].z_min);
      EXPECT_EQ(one.cell(k)[e].z_max, two.cell(k)[e].z_max);
      if (e > 0) {
        EXPECT_LT(one.cell(k)[e - 1].id, one.cell(k)[e].id);  // sorted by id
      }
    }
    entries += one.cell(k).size();
  }
  EXPECT_GT(entries, 20u);
  const cv::Mat mask = rect(kImage, {60, 40, 40, 40});
  EXPECT_EQ(one.inside(mask), two.inside(mask));
}
