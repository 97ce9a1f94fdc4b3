#include "instamap/semantics/label_islands.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <unordered_map>

namespace instamap::semantics {
namespace {

std::uint32_t findRoot(std::vector<std::uint32_t>& parent, std::uint32_t a) {
  while (parent[a] != a) {
    parent[a] = parent[parent[a]];  // path halving
    a = parent[a];
  }
  return a;
}

}  // namespace

std::vector<std::int32_t> labelPieces(const map::SurfelMap& map, float link_factor, std::size_t& pieces) {
  std::vector<std::int32_t> piece(map.slots(), -1);
  pieces = 0;
  // The considered surfels in slot order, gathered by the threads in blocks.
  std::vector<std::uint32_t> slot;
  {
    const auto slots = static_cast<long>(map.slots());
    const long block = 1L << 16;
    const long blocks = (slots + block - 1) / block;
    std::vector<std::vector<std::uint32_t>> found(static_cast<std::size_t>(blocks));
#pragma omp parallel for schedule(dynamic, 1)
    for (long k = 0; k < blocks; ++k) {
      auto& f = found[static_cast<std::size_t>(k)];
      for (long i = k * block; i < std::min(slots, (k + 1) * block); ++i) {
        const auto u = static_cast<std::size_t>(i);
        if (map.alive[u] && map.isStable(u) && map.objectInstance(u) != 0) f.push_back(static_cast<std::uint32_t>(u));
      }
    }
    for (const auto& f : found) slot.insert(slot.end(), f.begin(), f.end());
  }
  if (slot.empty()) return piece;
  const std::size_t n = slot.size();
  std::vector<float> radii(n);
  for (std::size_t k = 0; k < n; ++k) radii[k] = map.radius[slot[k]];
  // Grid cells of twice the reach of a surfel of the 99th-percentile radius
  // (see the pair loop below).
  const std::size_t k99 = n * 99 / 100;
  std::nth_element(radii.begin(), radii.begin() + static_cast<std::ptrdiff_t>(k99), radii.end());
  const float small = radii[k99];
  const float cell = std::max(2.0f * link_factor * small, 1e-4f);
  // The nodes by instance, then in cell order (x, then y, then z: a cell's
  // z-neighbours are adjacent), each node's values copied next to each other.
  // Surfels of different instances never link, so each instance's range is
  // linked on its own, the instances in parallel.
  struct Node {
    Eigen::Vector3f p;
    float r;
    std::int32_t instance;
  };
  std::vector<std::pair<std::int32_t, map::CellKey>> key(n);
  for (std::size_t k = 0; k < n; ++k) {
    key[k] = {map.objectInstance(slot[k]),
              map::cellKey((map.position[slot[k]] / cell).array().floor().cast<int>().matrix())};
  }
  std::vector<std::uint32_t> order(n);
  std::iota(order.begin(), order.end(), 0u);
  std::sort(order.begin(), order.end(), [&](std::uint32_t a, std::uint32_t b) { return key[a] < key[b]; });
  std::vector<Node> node(n);
  std::vector<map::CellKey> sorted_key(n);
  std::vector<std::uint32_t> sorted_slot(n);
  std::vector<std::uint32_t> range_start;  // first node of each instance, then n
  for (std::size_t k = 0; k < n; ++k) {
    const std::uint32_t i = slot[order[k]];
    node[k] = {map.position[i], map.radius[i], key[order[k]].first};
    sorted_key[k] = key[order[k]].second;
    sorted_slot[k] = i;
    if (k == 0 || node[k].instance != node[k - 1].instance) range_start.push_back(static_cast<std::uint32_t>(k));
  }
  range_start.push_back(static_cast<std::uint32_t>(n));
  std::vector<std::uint32_t> parent(n);
  std::iota(parent.begin(), parent.end(), 0u);
  const auto link = [&](std::uint32_t a, std::uint32_t b) {
    if (!discsTouch(node[a].p, node[a].r, node[b].p, node[b].r, link_factor)) return;
    const std::uint32_t ra = findRoot(parent, a), rb = findRoot(parent, b);
    if (ra != rb) parent[std::max(ra, rb)] = std::min(ra, rb);
  };
  const auto ranges = static_cast<long>(range_start.size() - 1);
#pragma omp parallel for schedule(dynamic, 1)
  for (long g = 0; g < ranges; ++g) {
    const std::uint32_t begin = range_start[static_cast<std::size_t>(g)], end = range_start[static_cast<std::size_t>(g) + 1];
    const auto keys_begin = sorted_key.begin() + begin, keys_end = sorted_key.begin() + end;
    // [first, last) of the instance's nodes in cells (x, y, z0..z1): adjacent in key order.
    const auto column = [&](const Eigen::Vector3i& c, int z0, int z1) {
      const auto first = std::lower_bound(keys_begin, keys_end, map::cellKey({c.x(), c.y(), z0}));
      const auto last = std::upper_bound(first, keys_end, map::cellKey({c.x(), c.y(), z1}));
      return std::make_pair(static_cast<std::uint32_t>(first - sorted_key.begin()),
                            static_cast<std::uint32_t>(last - sorted_key.begin()));
    };
    // Two surfels no larger than the 99th percentile touch only within one
    // cell of each other: each such pair is tested once, from the one first in
    // key order, over the columns from its own onwards (half the neighbourhood).
    // A larger surfel tests every partner smaller than it (or as large and
    // earlier) within its own reach.
    std::vector<std::pair<std::uint32_t, std::uint32_t>> runs;
    for (std::uint32_t b = begin; b < end;) {
      std::uint32_t e = b;
      while (e < end && sorted_key[e] == sorted_key[b]) ++e;
      const Eigen::Vector3i c = map::cellCoords(sorted_key[b]);
      runs.clear();
      runs.push_back(column(c, c.z() - 1, c.z() + 1));  // own column: partners after the node
      for (const auto& [dx, dy] : {std::pair{0, 1}, {1, -1}, {1, 0}, {1, 1}})
        runs.push_back(column(c + Eigen::Vector3i(dx, dy, 0), c.z() - 1, c.z() + 1));
      for (std::uint32_t a = b; a < e; ++a) {
        if (node[a].r > small) {
          const int reach = static_cast<int>(std::ceil(2.0f * link_factor * node[a].r / cell));
          for (int dx = -reach; dx <= reach; ++dx)
            for (int dy = -reach; dy <= reach; ++dy) {
              const auto [f, l] = column(c + Eigen::Vector3i(dx, dy, 0), c.z() - reach, c.z() + reach);
              for (std::uint32_t o = f; o < l; ++o)
                if (node[o].r < node[a].r || (node[o].r == node[a].r && o < a)) link(a, o);
            }
          continue;
        }
        for (std::size_t k = 0; k < runs.size(); ++k) {
          const auto [f, l] = runs[k];
          for (std::uint32_t o = k == 0 ? std::max(f, a + 1) : f; o < l; ++o)
            if (node[o].r <= small) link(a, o);
        }
      }
      b = e;
    }
  }
  std::vector<std::int32_t> id(n, -1);
  for (std::uint32_t a = 0; a < n; ++a) {
    const std::uint32_t r = findRoot(parent, a);
    if (id[r] < 0) id[r] = static_cast<std::int32_t>(pieces++);
    piece[sorted_slot[a]] = id[r];
  }
  return piece;
}

LabelIslandStats clearLabelIslands(map::SurfelMap& map, const LabelIslandConfig& config) {
  LabelIslandStats stats;
  if (!config.enabled) return stats;
  std::size_t pieces = 0;
  const std::vector<std::int32_t> piece = labelPieces(map, static_cast<float>(config.link_factor), pieces);
  stats.pieces = pieces;
  std::vector<std::size_t> size(pieces, 0);
  std::vector<std::int32_t> instance_of(pieces, 0);
  for (std::size_t i = 0; i < piece.size(); ++i) {
    if (piece[i] < 0) continue;
    ++stats.surfels;
    ++size[static_cast<std::size_t>(piece[i])];
    instance_of[static_cast<std::size_t>(piece[i])] = map.instance[i];
  }
  std::unordered_map<std::int32_t, std::size_t> largest;
  for (std::size_t p = 0; p < pieces; ++p) {
    std::size_t& l = largest[instance_of[p]];
    l = std::max(l, size[p]);
  }
  std::vector<std::uint8_t> island(pieces, 0);
  for (std::size_t p = 0; p < pieces; ++p) {
    if (isIsland(size[p], largest[instance_of[p]], config.min_fraction)) {
      island[p] = 1;
      ++stats.islands;
    }
  }
  for (std::size_t i = 0; i < piece.size(); ++i) {
    if (piece[i] < 0 || !island[static_cast<std::size_t>(piece[i])]) continue;
    map.instance[i] = 0;
    map.label_votes[i] = 0;
    map.refine_count[i] = 0;
    map.refine_frames[i] = 0;
    ++stats.cleared;
  }
  return stats;
}

}  // namespace instamap::semantics
