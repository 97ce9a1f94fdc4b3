#include <gtest/gtest.h>

#include <algorithm>

#include "instamap/map/surfel_map.hpp"

using namespace instamap::map;

namespace {
Surfel at(float x, float y, float z, float conf = 1.0f, int t = 0) {
  Surfel s;
  s.position = {x, y, z};
  s.confidence = conf;
  s.radius = 0.01f;
  s.init_time = s.last_update = t;
  return s;
}
}  // namespace

TEST(SurfelMap, AddRemoveReusesSlots) {
  SurfelMap m;
  const auto a = m.add(at(0, 0, 1)), b = m.add(at(1, 0, 1));
  EXPECT_EQ(m.size(), 2u);
  m.remove(static_cast<std::size_t>(a));
  EXPECT_EQ(m.size(), 1u);
  const auto c = m.add(at(2, 0, 1));
  EXPECT_EQ(c, a);  // the free slot is reused
  EXPECT_EQ(m.slots(), 2u);
  EXPECT_FLOAT_EQ(m.get(static_cast<std::size_t>(c)).position.x(), 2.0f);
  EXPECT_TRUE(m.alive[static_cast<std::size_t>(b)]);
}

TEST(SurfelMap, CapacityIsReportedNotACrash) {
  MapConfig c;
  c.capacity = 2;
  SurfelMap m(c);
  EXPECT_GE(m.add(at(0, 0, 0)), 0);
  EXPECT_GE(m.add(at(0, 0, 0)), 0);
  EXPECT_EQ(m.add(at(0, 0, 0)), -1);
  EXPECT_EQ(m.droppedForCapacity(), 1u);
}

TEST(SurfelMap, SpatialIndexFollowsMovesAndRemovals) {
  SurfelMap m;  // 0.4 m cells
  const auto a = static_cast<std::size_t>(m.add(at(0.1f, 0.1f, 0.1f)));
  const auto b = static_cast<std::size_t>(m.add(at(5.0f, 5.0f, 5.0f)));
  std::vector<std::uint32_t> got;
  m.collectInBox({-1, -1, -1}, {1, 1, 1}, got);
  EXPECT_EQ(got, std::vector<std::uint32_t>{static_cast<std::uint32_t>(a)});
  m.position[b] = {0.5f, 0.5f, 0.5f};
  m.moved(b);
  got.clear();
  m.collectInBox({-1, -1, -1}, {1, 1, 1}, got);
  std::sort(got.begin(), got.end());
  EXPECT_EQ(got.size(), 2u);
  m.remove(a);
  got.clear();
  m.collectInBox({-1, -1, -1}, {1, 1, 1}, got);
  EXPECT_EQ(got, std::vector<std::uint32_t>{static_cast<std::uint32_t>(b)});
  EXPECT_EQ(cellCoords(cellKey({-3, 7, -1000})), Eigen::Vector3i(-3, 7, -1000));
}

/// The cells inside planes, marked a bit per slot: exactly the surfels of the
/// cells whose bounding sphere is not outside a plane, and the same set when
/// the buckets are shared out in parts (as the renderer's threads do).
TEST(SurfelMap, MarksTheSurfelsOfTheCellsInsideThePlanes) {
  SurfelMap m;  // 0.4 m cells
  std::vector<float> xs;
  for (int i = 0; i < 300; ++i) {
    const float x = -6.0f + 0.04f * static_cast<float>(i);
    xs.push_back(x);
    m.add(at(x, 0.1f * static_cast<float>(i % 7), 0.2f));
  }
  // The half-space x >= 0.5 and the slab x <= 3.
  const std::vector<Eigen::Vector4f> planes{{1, 0, 0, -0.5f}, {-1, 0, 0, 3.0f}};
  const std::size_t words = (m.slots() + 63) / 64;
  std::vector<std::uint64_t> all(words, 0);
  m.markInPlanes(planes, all.data(), 0, m.cellBuckets());
  const float cs = static_cast<float>(m.config().cell_size), half_diagonal = 0.8660254f * cs;
  std::size_t marked = 0;
  for (std::size_t i = 0; i < m.slots(); ++i) {
    const Eigen::Vector3f centre = (cellCoords(cellOf(m.position[i], cs)).cast<float>().array() + 0.5f).matrix() * cs;
    const bool inside = centre.x() - 0.5f >= -half_diagonal && 3.0f - centre.x() >= -half_diagonal;
    const bool bit = (all[i >> 6] >> (i & 63)) & 1u;
    EXPECT_EQ(bit, inside) << "surfel at x = " << xs[i];
    marked += bit ? 1 : 0;
  }
  EXPECT_GT(marked, 50u);
  EXPECT_LT(marked, 150u);
  // Three parts of the buckets mark the same surfels, each once.
  std::vector<std::uint64_t> parts(words, 0);
  const std::size_t B = m.cellBuckets();
  std::size_t in_parts = 0;
  for (std::size_t p = 0; p < 3; ++p) {
    std::vector<std::uint64_t> part(words, 0);
    m.markInPlanes(planes, part.data(), B * p / 3, B * (p + 1) / 3);
    for (std::size_t w = 0; w < words; ++w) {
      EXPECT_EQ(parts[w] & part[w], 0u) << "a surfel marked by two parts";
      parts[w] |= part[w];
      in_parts += static_cast<std::size_t>(__builtin_popcountll(part[w]));
    }
  }
  EXPECT_EQ(parts, all);
  EXPECT_EQ(in_parts, marked);
}

TEST(SurfelMap, StaleUnstableSurfelsGoAfterTheTimeout) {
  SurfelMap m;  // timeout 20, stable above 10
  const auto u = static_cast<std::size_t>(m.add(at(0, 0, 0, 1.0f, 0)));
  const auto s = static_cast<std::size_t>(m.add(at(0, 0, 0, 11.0f, 0)));
  const auto refreshed = static_cast<std::size_t>(m.add(at(0, 0, 0, 1.0f, 0)));
  m.last_update[refreshed] = 15;
  EXPECT_EQ(m.removeStaleUnstable(19), 0u);
  EXPECT_EQ(m.removeStaleUnstable(20), 1u);
  EXPECT_FALSE(m.alive[u]);
  EXPECT_TRUE(m.alive[s]);  // stable surfels stay
  EXPECT_TRUE(m.alive[refreshed]);
  EXPECT_EQ(m.removeStaleUnstable(34), 0u);
  EXPECT_EQ(m.removeStaleUnstable(35), 1u);
  EXPECT_FALSE(m.alive[refreshed]);
}

TEST(SurfelMap, ObjectSurfelsAreAlwaysActive) {
  SurfelMap m;  // active window 200
  const auto bg = static_cast<std::size_t>(m.add(at(0, 0, 0, 20.0f, 0)));
  const auto obj = static_cast<std::size_t>(m.add(at(0, 0, 0, 20.0f, 0)));
  m.instance[obj] = 3;
  m.p_object[obj] = 0.7f;  // an object surfel: labelled, and p_o reaches 0.5
  EXPECT_TRUE(m.isActive(bg, 200));
  EXPECT_FALSE(m.isActive(bg, 201));
  EXPECT_TRUE(m.isActive(obj, 100000));
  EXPECT_TRUE(m.isStable(bg));
  m.p_object[obj] = 0.3f;  // labelled once but mostly background: an ordinary surfel
  EXPECT_EQ(m.objectInstance(obj), 0);
  EXPECT_FALSE(m.isActive(obj, 100000));
  m.refine_frames[obj] = kRefinedSurfel;  // boundary refinement assigned it
  EXPECT_EQ(m.objectInstance(obj), 3);
  EXPECT_TRUE(m.isActive(obj, 100000));
}
