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
  // Rows: the first that fit are added, in order; the rest are dropped.
  SurfelMap rows(c);
  EXPECT_EQ(rows.addRows({{at(1, 0, 0)}, {}, {at(2, 0, 0), at(3, 0, 0)}}), 2u);
  EXPECT_EQ(rows.size(), 2u);
  EXPECT_EQ(rows.droppedForCapacity(), 1u);
  EXPECT_FLOAT_EQ(rows.position[1].x(), 2.0f);
}

TEST(SurfelMap, PreallocatedArraysNeverMoveToGrowNorShrinkInAReorder) {
  MapConfig c;
  c.capacity = 5000;
  c.reorder_interval = 0;
  SurfelMap m(c);
  const Eigen::Vector3f* position = m.position.data();
  const float* confidence = m.confidence.data();
  for (int k = 0; k < 3000; ++k) m.add(at(0.01f * static_cast<float>(k % 97), 0.02f * static_cast<float>(k / 97), 1.0f));
  EXPECT_EQ(m.position.data(), position);  // grown in place, not copied
  EXPECT_EQ(m.confidence.data(), confidence);
  for (std::size_t i = 0; i < m.slots(); i += 3) m.remove(i);
  m.reorder();  // the arrays now live in the reorder's scratch storage
  EXPECT_GE(m.position.capacity(), c.capacity);
  EXPECT_GE(m.confidence.capacity(), c.capacity);
  EXPECT_GE(m.observations.capacity(), c.capacity);
  EXPECT_GE(m.alive.capacity(), c.capacity);
  position = m.position.data();
  while (m.size() < c.capacity) m.add(at(0.5f, 0.5f, 1.0f));
  EXPECT_EQ(m.position.data(), position);
  // Without preallocation the arrays grow as needed (and may move).
  c.preallocate = false;
  const SurfelMap small(c);
  EXPECT_LT(small.position.capacity(), c.capacity);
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

/// add() keeps the last cell list and unstable bucket it used, and the batch
/// add fetches slots ahead: both give what one-by-one adds into a fresh
/// lookup give, also after the cached cell and bucket were erased (a cell
/// emptied by removals, a bucket taken by the stale check).
TEST(SurfelMap, BatchAddsTakeTheSlotsAndCellsOfSingleAddsAfterCellsAndBucketsGo) {
  auto cellMembers = [](const SurfelMap& m, float x) {
    std::vector<std::uint32_t> got;
    m.collectInBox({x, 0.0f, 0.0f}, {x, 0.0f, 0.0f}, got);
    std::sort(got.begin(), got.end());
    return got;
  };
  SurfelMap batched, single, rowed;
  // Rows of the batch as fusion hands them over (pass 3, a row of the image each).
  auto rowsOf = [](const std::vector<Surfel>& batch) {
    std::vector<std::vector<Surfel>> rows(3);
    for (std::size_t k = 0; k < batch.size(); ++k) rows[k * 3 / batch.size()].push_back(batch[k]);
    rows.insert(rows.begin() + 1, std::vector<Surfel>{});  // an image row with no new surfel
    return rows;
  };
  std::vector<Surfel> first;
  for (int k = 0; k < 40; ++k) first.push_back(at(0.1f + 0.4f * static_cast<float>(k % 4), 0.1f, 0.1f, 1.0f, 0));
  EXPECT_EQ(batched.add(first), first.size());
  EXPECT_EQ(rowed.addRows(rowsOf(first)), first.size());
  for (const Surfel& s : first) single.add(s);
  for (SurfelMap* m : {&batched, &single, &rowed}) {
    // Empty the last cell (x in [1.2, 1.6)) and let the frame-0 bucket go.
    for (std::size_t i = 3; i < m->slots(); i += 4) m->remove(i);
    EXPECT_EQ(m->removeStaleUnstable(20), 30u);
  }
  // Starting in the emptied cell, into the taken bucket's frame: the cache
  // must not hand out either.
  std::vector<Surfel> second;
  for (int k = 0; k < 30; ++k) second.push_back(at(1.3f - 0.4f * static_cast<float>(k % 4), 0.1f, 0.1f, 1.0f, 0));
  EXPECT_EQ(batched.add(second), second.size());
  // More than the free slots (30): the rest at new slots at the end.
  second.push_back(at(0.2f, 0.2f, 0.1f, 1.0f, 0));
  second.push_back(at(1.25f, 0.2f, 0.1f, 1.0f, 0));
  EXPECT_EQ(batched.add({second.end() - 2, second.end()}), 2u);
  EXPECT_EQ(rowed.addRows(rowsOf(second)), second.size());
  for (const Surfel& s : second) single.add(s);
  ASSERT_EQ(batched.slots(), single.slots());
  ASSERT_EQ(rowed.slots(), single.slots());
  EXPECT_EQ(batched.size(), 32u);
  EXPECT_EQ(batched.alive, single.alive);
  EXPECT_EQ(batched.position, single.position);
  EXPECT_EQ(rowed.alive, single.alive);
  EXPECT_EQ(rowed.position, single.position);
  EXPECT_EQ(rowed.last_update, single.last_update);
  for (const float x : {0.1f, 0.5f, 0.9f, 1.3f}) {
    EXPECT_EQ(cellMembers(batched, x), cellMembers(single, x)) << x;
    EXPECT_EQ(cellMembers(rowed, x), cellMembers(single, x)) << x;
    EXPECT_FALSE(cellMembers(batched, x).empty()) << x;
  }
  // The new surfels are in a bucket of their own: all go at the next check.
  EXPECT_EQ(batched.removeStaleUnstable(20), 32u);
  EXPECT_EQ(batched.size(), 0u);
  EXPECT_EQ(rowed.removeStaleUnstable(20), 32u);
  EXPECT_EQ(rowed.size(), 0u);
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

TEST(SurfelMap, ASurfelObservedOnceGoesAfterTheShorterTimeout) {
  MapConfig c;
  c.single_observation_timeout = 5;
  SurfelMap m(c);  // unstable_timeout 20
  Surfel once = at(0, 0, 0, 1.0f, 0), twice = once;
  once.observations = 1;
  twice.observations = 2;
  const auto a = static_cast<std::size_t>(m.add(once));
  const auto b = static_cast<std::size_t>(m.add(twice));
  EXPECT_EQ(m.removeStaleUnstable(4), 0u);
  EXPECT_EQ(m.removeStaleUnstable(5), 1u);
  EXPECT_FALSE(m.alive[a]);
  EXPECT_TRUE(m.alive[b]);
  // A second observation before the short timeout gives it the long one.
  Surfel later = once;
  later.init_time = later.last_update = 10;
  const auto c2 = static_cast<std::size_t>(m.add(later));
  m.observations[c2] = 2;
  m.last_update[c2] = 12;
  EXPECT_EQ(m.removeStaleUnstable(15), 0u);
  EXPECT_TRUE(m.alive[c2]);
  EXPECT_EQ(m.removeStaleUnstable(20), 1u);  // b: added at 0, seen twice
  EXPECT_EQ(m.removeStaleUnstable(31), 0u);
  EXPECT_EQ(m.removeStaleUnstable(32), 1u);
  EXPECT_FALSE(m.alive[c2]);
  // A timeout above unstable_timeout is unstable_timeout.
  MapConfig big;
  big.single_observation_timeout = 50;
  SurfelMap n(big);
  n.add(once);
  EXPECT_EQ(n.removeStaleUnstable(19), 0u);
  EXPECT_EQ(n.removeStaleUnstable(20), 1u);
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

TEST(SurfelMap, MortonCodeInterleavesTheBitsOfThreeCoordinates) {
  EXPECT_EQ(mortonCode(1, 0, 0), 1u);
  EXPECT_EQ(mortonCode(0, 1, 0), 2u);
  EXPECT_EQ(mortonCode(0, 0, 1), 4u);
  EXPECT_EQ(mortonCode(3, 0, 0), 9u);  // bits 0 and 3
  EXPECT_EQ(mortonCode(0, 5, 0), 0b10000010u);  // bits 1 and 7
  EXPECT_EQ(mortonCode(0x1FFFFF, 0x1FFFFF, 0x1FFFFF), (std::uint64_t{1} << 63) - 1);
  EXPECT_EQ(mortonCode(0x1FFFFF, 0, 0), 0x1249249249249249ull);
  // Larger in one coordinate, the rest equal: a larger code.
  for (std::uint32_t a = 0; a < 64; ++a) {
    EXPECT_LT(mortonCode(a, 7, 9), mortonCode(a + 1, 7, 9));
    EXPECT_LT(mortonCode(3, a, 9), mortonCode(3, a + 1, 9));
    EXPECT_LT(mortonCode(3, 7, a), mortonCode(3, 7, a + 1));
  }
}

namespace {

/// A map of surfels scattered over a few cells, with distinct values in
/// every field, some removed and some moved (so that slots and cells are
/// out of order, as in a map fusion has worked on).
SurfelMap scatteredMap(std::uint32_t seed) {
  SurfelMap m;  // 0.4 m cells
  std::uint32_t state = seed;
  auto rnd = [&]() {
    state = state * 1664525u + 1013904223u;
    return static_cast<float>(state >> 8) / static_cast<float>(1u << 24);
  };
  for (int k = 0; k < 3000; ++k) {
    Surfel s = at(-0.6f + 1.7f * rnd(), -0.5f + 1.3f * rnd(), 0.2f + 1.5f * rnd(), 20.0f * rnd(), k % 13);
    s.normal = Eigen::Vector3f(rnd(), rnd(), 1.0f).normalized();
    s.colour = {255.0f * rnd(), 255.0f * rnd(), 255.0f * rnd()};
    s.radius = 0.001f + 0.01f * rnd();
    s.instance = k % 7;
    s.p_object = rnd();
    s.observations = static_cast<std::uint16_t>(k % 500);
    s.refine_count = static_cast<std::uint8_t>(k % 11);
    s.refine_frames = static_cast<std::uint8_t>(k % 17);
    s.label_votes = static_cast<std::uint8_t>(k % 5);
    m.add(s);
  }
  for (std::size_t i = 0; i < m.slots(); i += 3) m.remove(i);
  for (std::size_t i = 1; i < m.slots(); i += 7) {
    if (!m.alive[i]) continue;
    m.position[i] += Eigen::Vector3f(0.3f, -0.2f, 0.25f);
    m.moved(i);
  }
  for (int k = 0; k < 200; ++k) m.add(at(0.5f * rnd(), 0.5f * rnd(), 1.0f + rnd(), 1.0f, 5));  // into free slots
  return m;
}

void expectSameSurfel(const Surfel& a, const Surfel& b) {
  EXPECT_EQ(a.position, b.position);
  EXPECT_EQ(a.normal, b.normal);
  EXPECT_EQ(a.colour, b.colour);
  EXPECT_EQ(a.confidence, b.confidence);
  EXPECT_EQ(a.radius, b.radius);
  EXPECT_EQ(a.init_time, b.init_time);
  EXPECT_EQ(a.last_update, b.last_update);
  EXPECT_EQ(a.instance, b.instance);
  EXPECT_EQ(a.p_object, b.p_object);
  EXPECT_EQ(a.observations, b.observations);
  EXPECT_EQ(a.refine_count, b.refine_count);
  EXPECT_EQ(a.refine_frames, b.refine_frames);
  EXPECT_EQ(a.label_votes, b.label_votes);
}

std::vector<std::uint32_t> inBox(const SurfelMap& m, const Eigen::Vector3f& lo, const Eigen::Vector3f& hi,
                                 const std::vector<std::int64_t>* new_of_old = nullptr) {
  std::vector<std::uint32_t> got;
  m.collectInBox(lo, hi, got);
  if (new_of_old) {
    for (auto& i : got) i = static_cast<std::uint32_t>((*new_of_old)[i]);
  }
  std::sort(got.begin(), got.end());
  return got;
}

}  // namespace

TEST(SurfelMap, ReorderKeepsEveryLiveSurfelWithItsValuesAndDropsTheDeadSlots) {
  const SurfelMap before = scatteredMap(7);
  SurfelMap m = before;
  ASSERT_GT(before.slots(), before.size());  // there are dead slots
  std::vector<std::int64_t> new_of_old;
  m.reorder(&new_of_old);
  ASSERT_EQ(new_of_old.size(), before.slots());
  EXPECT_EQ(m.size(), before.size());
  EXPECT_EQ(m.slots(), before.size());  // no dead slots left
  std::vector<int> hits(m.slots(), 0);
  for (std::size_t i = 0; i < before.slots(); ++i) {
    if (!before.alive[i]) {
      EXPECT_EQ(new_of_old[i], -1) << "dead slot " << i;
      continue;
    }
    ASSERT_GE(new_of_old[i], 0) << "live slot " << i;
    const auto j = static_cast<std::size_t>(new_of_old[i]);
    ASSERT_LT(j, m.slots());
    ++hits[j];
    EXPECT_TRUE(m.alive[j]);
    expectSameSurfel(m.get(j), before.get(i));
    EXPECT_FALSE(m.leftItsCell(j));
  }
  EXPECT_TRUE(std::all_of(hits.begin(), hits.end(), [](int h) { return h == 1; }));  // one to one
}

TEST(SurfelMap, ReorderLaysTheCellsAndTheirBlocksOutInMortonOrder) {
  SurfelMap m = scatteredMap(11);
  m.reorder();
  const float cs = static_cast<float>(m.config().cell_size);
  auto cellCode = [&](std::size_t i) {
    const Eigen::Vector3i c = cellCoords(cellOf(m.position[i], cs));
    const auto u = [](int v) { return static_cast<std::uint32_t>(v + (1 << 20)); };
    return mortonCode(u(c.x()), u(c.y()), u(c.z()));
  };
  auto blockCode = [&](std::size_t i) {
    const Eigen::Vector3f q = (m.position[i] - cellCoords(cellOf(m.position[i], cs)).cast<float>() * cs) * (8.0f / cs);
    const auto g = [](float v) { return static_cast<std::uint32_t>(std::clamp(v, 0.0f, 7.0f)); };
    return mortonCode(g(q.x()), g(q.y()), g(q.z()));
  };
  std::size_t cell_changes = 0;
  for (std::size_t k = 1; k < m.slots(); ++k) {
    ASSERT_LE(cellCode(k - 1), cellCode(k)) << "slot " << k;
    if (cellCode(k - 1) == cellCode(k)) {
      EXPECT_LE(blockCode(k - 1), blockCode(k)) << "slot " << k;
    } else {
      ++cell_changes;
    }
  }
  EXPECT_EQ(cell_changes + 1, m.cells().size());  // each cell one run of slots
}

TEST(SurfelMap, AfterAReorderTheSpatialIndexAndTheUnstableQueueFollowTheSurfels) {
  const SurfelMap before = scatteredMap(3);
  SurfelMap m = before;
  std::vector<std::int64_t> new_of_old;
  m.reorder(&new_of_old);
  for (const auto& [lo, hi] : std::vector<std::pair<Eigen::Vector3f, Eigen::Vector3f>>{
           {{-1, -1, -1}, {2, 2, 3}}, {{0, 0, 0.5f}, {0.4f, 0.7f, 1.0f}}, {{-0.5f, 0.3f, 1.2f}, {0.1f, 0.9f, 1.9f}}}) {
    EXPECT_EQ(inBox(m, lo, hi), inBox(before, lo, hi, &new_of_old));
  }
  // Removals, moves and additions keep working on the new slots.
  SurfelMap ref = before;
  for (std::size_t i = 0; i < before.slots(); i += 5) {
    if (!before.alive[i]) continue;
    const auto j = static_cast<std::size_t>(new_of_old[i]);
    ref.remove(i);
    m.remove(j);
  }
  for (std::size_t i = 2; i < before.slots(); i += 9) {
    if (!ref.alive[i]) continue;
    const auto j = static_cast<std::size_t>(new_of_old[i]);
    ref.position[i] = m.position[j] = Eigen::Vector3f(1.1f, 0.1f, 0.9f);
    ref.moved(i);
    m.moved(j);
  }
  EXPECT_EQ(inBox(m, {-1, -1, -1}, {2, 2, 3}), inBox(ref, {-1, -1, -1}, {2, 2, 3}, &new_of_old));
  EXPECT_EQ(inBox(m, {1.0f, 0.0f, 0.8f}, {1.2f, 0.2f, 1.0f}), inBox(ref, {1.0f, 0.0f, 0.8f}, {1.2f, 0.2f, 1.0f}, &new_of_old));
  // The same unstable surfels go stale, in both maps.
  std::vector<std::uint8_t> alive_before(m.alive.begin(), m.alive.end());
  const std::size_t removed_ref = ref.removeStaleUnstable(30), removed = m.removeStaleUnstable(30);
  EXPECT_GT(removed, 0u);
  EXPECT_EQ(removed, removed_ref);
  for (std::size_t i = 0; i < ref.slots(); ++i) {
    if (new_of_old[i] < 0 || !alive_before[static_cast<std::size_t>(new_of_old[i])]) continue;
    EXPECT_EQ(m.alive[static_cast<std::size_t>(new_of_old[i])], ref.alive[i]) << "slot " << i;
  }
  const std::size_t slots = m.slots();
  m.reorder();
  EXPECT_EQ(m.slots(), m.size());
  EXPECT_LT(m.slots(), slots);
  const auto compact_slots = static_cast<std::int64_t>(m.slots());
  EXPECT_EQ(m.add(at(0.1f, 0.1f, 1.0f)), compact_slots);  // no free slot: appended
  EXPECT_GT(m.reorderScratchBytes(), 0u);
}

TEST(SurfelMap, ARangeOverTheWholeMapIsLaidOutAsReorderDoesWithTheDeadSlotsAtTheEnd) {
  const SurfelMap before = scatteredMap(5);
  SurfelMap whole = before, ranged = before;
  whole.reorder();
  std::vector<std::int64_t> new_of_old;
  EXPECT_EQ(ranged.reorderRange(0, before.slots(), &new_of_old), before.slots());
  ASSERT_EQ(ranged.slots(), before.slots());  // no slot is dropped
  ASSERT_EQ(ranged.size(), whole.size());
  for (std::size_t k = 0; k < ranged.slots(); ++k) {
    if (k < whole.slots()) {
      ASSERT_TRUE(ranged.alive[k]) << "slot " << k;
      expectSameSurfel(ranged.get(k), whole.get(k));  // the same order as reorder()'s
    } else {
      EXPECT_FALSE(ranged.alive[k]) << "slot " << k;
    }
  }
  for (std::size_t i = 0; i < before.slots(); ++i) {
    if (!before.alive[i]) {
      EXPECT_EQ(new_of_old[i], -1);
    } else {
      expectSameSurfel(ranged.get(static_cast<std::size_t>(new_of_old[i])), before.get(i));
    }
  }
  // The next surfels take the dead slots in order, from the first one on.
  const auto first_dead = static_cast<std::int64_t>(whole.slots());
  EXPECT_EQ(ranged.add(at(0.1f, 0.1f, 1.0f)), first_dead);
  EXPECT_EQ(ranged.add(at(0.1f, 0.1f, 1.0f)), first_dead + 1);
}

TEST(SurfelMap, ARangeIsLaidOutInSpatialOrderAndTheRestOfTheMapStaysAsItWas) {
  const SurfelMap before = scatteredMap(9);
  SurfelMap m = before;
  const std::size_t first = 700, count = 1100, last = first + count;
  ASSERT_LT(last, before.slots());
  std::vector<std::int64_t> new_of_old;
  EXPECT_EQ(m.reorderRange(first, count, &new_of_old), last);
  ASSERT_EQ(m.slots(), before.slots());
  std::size_t live = 0;
  for (std::size_t i = 0; i < before.slots(); ++i) {
    if (i < first || i >= last) {
      EXPECT_EQ(new_of_old[i], before.alive[i] ? static_cast<std::int64_t>(i) : -1) << "slot " << i;
      ASSERT_EQ(m.alive[i], before.alive[i]);
      if (before.alive[i]) expectSameSurfel(m.get(i), before.get(i));
      continue;
    }
    if (!before.alive[i]) {
      EXPECT_EQ(new_of_old[i], -1);
      continue;
    }
    ++live;
    const auto j = static_cast<std::size_t>(new_of_old[i]);
    ASSERT_GE(j, first);
    ASSERT_LT(j, last);
    expectSameSurfel(m.get(j), before.get(i));
    EXPECT_FALSE(m.leftItsCell(j));
  }
  ASSERT_GT(live, 0u);
  ASSERT_LT(live, count);  // the range had dead slots
  // The range's live surfels come first, in the order of cells and blocks.
  const float cs = static_cast<float>(m.config().cell_size);
  auto code = [&](std::size_t i) {
    const Eigen::Vector3i c = cellCoords(cellOf(m.position[i], cs));
    const auto u = [](int v) { return static_cast<std::uint32_t>(v + (1 << 20)); };
    const Eigen::Vector3f q = (m.position[i] - c.cast<float>() * cs) * (8.0f / cs);
    const auto g = [](float v) { return static_cast<std::uint32_t>(std::clamp(v, 0.0f, 7.0f)); };
    return std::make_pair(mortonCode(u(c.x()), u(c.y()), u(c.z())), mortonCode(g(q.x()), g(q.y()), g(q.z())));
  };
  for (std::size_t k = first; k < last; ++k) {
    EXPECT_EQ(m.alive[k] != 0, k < first + live) << "slot " << k;
    if (k > first && k < first + live) {
      EXPECT_LE(code(k - 1), code(k)) << "slot " << k;
    }
  }
  // The spatial index and the unstable queue follow the surfels.
  for (const auto& [lo, hi] : std::vector<std::pair<Eigen::Vector3f, Eigen::Vector3f>>{
           {{-1, -1, -1}, {2, 2, 3}}, {{0, 0, 0.5f}, {0.4f, 0.7f, 1.0f}}, {{-0.5f, 0.3f, 1.2f}, {0.1f, 0.9f, 1.9f}}}) {
    EXPECT_EQ(inBox(m, lo, hi), inBox(before, lo, hi, &new_of_old));
  }
  SurfelMap ref = before;
  const std::size_t removed_ref = ref.removeStaleUnstable(30), removed = m.removeStaleUnstable(30);
  EXPECT_GT(removed, 0u);
  EXPECT_EQ(removed, removed_ref);
  for (std::size_t i = 0; i < ref.slots(); ++i) {
    if (new_of_old[i] >= 0) {
      EXPECT_EQ(m.alive[static_cast<std::size_t>(new_of_old[i])], ref.alive[i]) << "slot " << i;
    }
  }
  // New surfels fill the range's dead slots first, in order.
  SurfelMap fresh = before;
  fresh.reorderRange(first, count);
  for (std::size_t k = first + live; k < first + live + 5; ++k) {
    EXPECT_EQ(fresh.add(at(0.2f, 0.2f, 1.0f)), static_cast<std::int64_t>(k));
  }
  // Ranges in turn over the whole map, then adds, removals and moves, keep it consistent.
  SurfelMap turns = before;
  for (std::size_t at_slot = 0; at_slot < turns.slots();) at_slot = turns.reorderRange(at_slot, 400);
  EXPECT_EQ(turns.size(), before.size());
  EXPECT_EQ(inBox(turns, {-1, -1, -1}, {2, 2, 3}).size(), before.size());
  EXPECT_EQ(turns.reorderRange(turns.slots(), 10), turns.slots());  // past the end: nothing
}
