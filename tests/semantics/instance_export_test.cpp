// The exported views of the instance map (summaries, masks) show the
// confirmed map: stable surfels only, as ElasticFusion saves its model.
#include <gtest/gtest.h>

#include "instamap/map/splat_renderer.hpp"
#include "instamap/map/surfel_map.hpp"
#include "instamap/semantics/instance_export.hpp"
#include "instamap/semantics/instance_table.hpp"

using namespace instamap;

namespace {

/// A square patch of object surfels of `id` facing a camera at the origin
/// (looking +z), centred at x0, at depth z, with the given confidence.
void addPatch(map::SurfelMap& m, int id, float x0, float z, float confidence) {
  for (float y = -0.05f; y <= 0.05f; y += 0.005f)
    for (float x = x0 - 0.05f; x <= x0 + 0.05f; x += 0.005f) {
      map::Surfel s;
      s.position = {x, y, z};
      s.normal = {0, 0, -1};
      s.radius = 0.004f;
      s.confidence = confidence;
      s.instance = id;
      s.p_object = 1.0f;
      m.add(s);
    }
}

}  // namespace

TEST(InstanceExport, SummariesAndMasksShowOnlyStableSurfels) {
  map::SurfelMap m;
  const float stable = static_cast<float>(m.config().stable_confidence);
  addPatch(m, 1, -0.1f, 1.0f, 2.0f * stable);  // confirmed
  addPatch(m, 2, 0.1f, 1.0f, 0.5f * stable);   // seen too few times yet
  semantics::InstanceTable table;
  ASSERT_TRUE(table.setClasses({"background", "thing"}));
  ASSERT_EQ(table.create({0.1, 0.9}, 0), 1);
  ASSERT_EQ(table.create({0.1, 0.9}, 0), 2);

  const auto summaries = semantics::summarizeInstances(m, table);
  ASSERT_EQ(summaries.size(), 1u);
  EXPECT_EQ(summaries[0].id, 1);
  EXPECT_EQ(summaries[0].surfels, 21u * 21u);

  const Intrinsics K{100.0, 100.0, 79.5, 59.5};
  const map::SplatRenderer renderer({}, K, 160, 120);
  const cv::Mat mask = semantics::renderInstanceMask(renderer, m, Pose::Identity(), 0);
  // Patch 1 covers about 10 x 10 pixels left of the centre, patch 2 right of it.
  EXPECT_GT(cv::countNonZero(mask == 1), 80);
  EXPECT_EQ(cv::countNonZero(mask == 2), 0);
  // The same map with the unstable patch confirmed shows both.
  for (std::size_t i = 0; i < m.slots(); ++i) m.confidence[i] = 2.0f * stable;
  const cv::Mat both = semantics::renderInstanceMask(renderer, m, Pose::Identity(), 0);
  EXPECT_GT(cv::countNonZero(both == 2), 80);
  EXPECT_EQ(semantics::summarizeInstances(m, table).size(), 2u);
}
