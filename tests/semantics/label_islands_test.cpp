// Label islands: an instance's small connected pieces (stray surfels a
// bleeding mask labelled) lose their labels; its surface keeps them.
#include <gtest/gtest.h>

#include <set>

#include "instamap/map/surfel_map.hpp"
#include "instamap/semantics/label_islands.hpp"

using namespace instamap;

namespace {

constexpr float kStable = 20.0f;  // above the default stable confidence (10)

/// A grid of nx x ny surfels of `id` in the plane z = 1 from (x0, y0), `step`
/// apart, radius r, p_o = p; returns the first slot.
std::size_t addGrid(map::SurfelMap& m, int id, float x0, float y0, int nx, int ny, float step, float r,
                    float p = 0.9f, float confidence = kStable) {
  const std::size_t first = m.slots();
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i) {
      map::Surfel s;
      s.position = {x0 + static_cast<float>(i) * step, y0 + static_cast<float>(j) * step, 1.0f};
      s.normal = {0, 0, -1};
      s.radius = r;
      s.confidence = confidence;
      s.instance = id;
      s.p_object = p;
      m.add(s);
    }
  return first;
}

}  // namespace

TEST(LabelIslands, DiscsTouchWithinTheSumOfTheirRadii) {
  const Eigen::Vector3f a(0, 0, 1);
  EXPECT_TRUE(semantics::discsTouch(a, 0.01f, {0.019f, 0, 1}, 0.01f, 1.0f));
  EXPECT_FALSE(semantics::discsTouch(a, 0.01f, {0.021f, 0, 1}, 0.01f, 1.0f));
  EXPECT_TRUE(semantics::discsTouch(a, 0.01f, {0.03f, 0, 1}, 0.01f, 2.0f));  // a wider link
  EXPECT_TRUE(semantics::discsTouch(a, 0.03f, {0.035f, 0, 1}, 0.01f, 1.0f));  // unequal radii
}

TEST(LabelIslands, IslandIsSmallAgainstTheLargestPiece) {
  EXPECT_TRUE(semantics::isIsland(1, 100, 0.02));
  EXPECT_FALSE(semantics::isIsland(2, 100, 0.02));
  EXPECT_FALSE(semantics::isIsland(100, 100, 0.02));  // the largest piece never is
  EXPECT_FALSE(semantics::isIsland(5, 100, 0.0));     // 0 keeps every piece
}

TEST(LabelIslands, PiecesAreConnectedSurfelsOfOneInstance) {
  map::SurfelMap m;
  addGrid(m, 1, 0.0f, 0.0f, 10, 10, 0.005f, 0.004f);            // instance 1: one piece
  const std::size_t far = addGrid(m, 1, 0.2f, 0.0f, 2, 1, 0.005f, 0.004f);  // apart from it
  addGrid(m, 2, 0.05f, 0.0f, 10, 10, 0.005f, 0.004f);           // instance 2, touching instance 1
  const std::size_t unstable = addGrid(m, 1, 0.3f, 0.0f, 3, 3, 0.005f, 0.004f, 0.9f, 1.0f);
  const std::size_t background = addGrid(m, 1, 0.4f, 0.0f, 3, 3, 0.005f, 0.004f, 0.2f);  // p_o below 0.5
  std::size_t pieces = 0;
  const auto piece = semantics::labelPieces(m, 1.0f, pieces);
  EXPECT_EQ(pieces, 3u);
  std::set<int> ids1(piece.begin(), piece.begin() + 100), ids2(piece.begin() + 102, piece.begin() + 202);
  EXPECT_EQ(ids1.size(), 1u);
  EXPECT_EQ(ids2.size(), 1u);
  EXPECT_NE(*ids1.begin(), *ids2.begin());  // touching, but another instance
  EXPECT_EQ(piece[far], piece[far + 1]);
  EXPECT_NE(piece[far], *ids1.begin());
  EXPECT_EQ(piece[unstable], -1);    // not confirmed: not considered
  EXPECT_EQ(piece[background], -1);  // not an object surfel
}

TEST(LabelIslands, ALargeSurfelLinksToSmallNeighbours) {
  // One large disc among small ones: the pair is found from the large side,
  // whose reach spans several grid cells of the small radius.
  map::SurfelMap m;
  addGrid(m, 1, 0.0f, 0.0f, 20, 20, 0.002f, 0.0015f);
  map::Surfel big;
  big.position = {0.038f + 0.035f, 0.0f, 1.0f};  // 35 mm from the grid's edge: within 40 + 1.5 mm
  big.normal = {0, 0, -1};
  big.radius = 0.04f;
  big.confidence = kStable;
  big.instance = 1;
  big.p_object = 0.9f;
  const auto b = static_cast<std::size_t>(m.add(big));
  std::size_t pieces = 0;
  const auto piece = semantics::labelPieces(m, 1.0f, pieces);
  EXPECT_EQ(pieces, 1u);
  EXPECT_EQ(piece[b], piece[0]);
}

TEST(LabelIslands, SmallPiecesLoseTheirLabelsTheSurfaceKeepsThem) {
  map::SurfelMap m;
  addGrid(m, 1, 0.0f, 0.0f, 30, 30, 0.005f, 0.004f);                         // 900: the object
  const std::size_t half = addGrid(m, 1, 0.3f, 0.0f, 15, 15, 0.005f, 0.004f);  // 225: a second large piece
  const std::size_t speck = addGrid(m, 1, 0.0f, 0.3f, 2, 2, 0.005f, 0.004f);   // 4 < 2 % of 900: an island
  const std::size_t other = addGrid(m, 2, 0.0f, 0.6f, 2, 2, 0.005f, 0.004f);   // 4: all of instance 2
  m.refine_frames[speck] = map::kRefinedSurfel;
  const auto stats = semantics::clearLabelIslands(m, {});
  EXPECT_EQ(stats.surfels, 900u + 225u + 4u + 4u);
  EXPECT_EQ(stats.pieces, 4u);
  EXPECT_EQ(stats.islands, 1u);
  EXPECT_EQ(stats.cleared, 4u);
  for (std::size_t i = speck; i < speck + 4; ++i) {
    EXPECT_EQ(m.instance[i], 0);
    EXPECT_EQ(m.objectInstance(i), 0);
    EXPECT_EQ(m.label_votes[i], 0);
    EXPECT_EQ(m.refine_frames[i], 0);
  }
  EXPECT_EQ(m.objectInstance(0), 1);
  EXPECT_EQ(m.objectInstance(half), 1);
  EXPECT_EQ(m.objectInstance(other), 2);  // small, but its instance's largest piece
  // Off: nothing changes.
  addGrid(m, 1, 0.0f, 0.9f, 1, 1, 0.005f, 0.004f);
  semantics::LabelIslandConfig off;
  off.enabled = false;
  EXPECT_EQ(semantics::clearLabelIslands(m, off).cleared, 0u);
  EXPECT_EQ(m.objectInstance(m.slots() - 1), 1);
}
