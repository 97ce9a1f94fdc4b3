#pragma once
/// DeformationGraph::bind() for many points at once: for each point, the
/// `keep` nodes nearest in space among its window of nodes nearest in time,
/// ascending (ties in the order the window lists them), and the weights of
/// the nearest `k` of them.
/// The scalar reference is bind() itself; the Highway version
/// (node_binding_simd.cpp) makes the same float operations in the same order
/// (squared distances as (dx dx + dy dy) + dz dz, no FMA contraction) and the
/// same sorted insertion, so both choose the same nodes. Internal to the
/// library.
#include <cstddef>
#include <cstdint>

namespace instamap::loop::detail {

/// What the search reads of a graph.
struct NodeWindows {
  const float* gx = nullptr;  ///< node positions, ordered by time
  const float* gy = nullptr;
  const float* gz = nullptr;
  const std::int32_t* first = nullptr;  ///< per time stamp from first_time: the window's first node
  std::int32_t first_time = 0;
  std::int32_t stamps = 0;  ///< entries of `first` (time stamps outside clamp to the ends)
  int width = 0;            ///< nodes per window (all windows have this many)
  int keep = 0;             ///< nearest nodes kept per point, [1, 9], <= width
  int k = 0;                ///< of which weighted (bind()'s k), [1, keep]
};

/// For points index[0..count): positions xyz[3 i .. 3 i + 2], time stamps
/// time[i]. Writes, per point q, its `keep` nearest nodes' indices to
/// node[q keep + s] (s = 0 nearest) and the weights of the first min(k, keep)
/// to weight[q keep + s]. A point with a non-finite position gets node -1 in
/// some entries (the caller binds it with the scalar code). Processes whole
/// lane groups only; returns how many points it did (the first ones), the
/// rest are the caller's.
std::size_t nearestNodesSimd(const NodeWindows& w, const float* xyz, const std::int32_t* time,
                             const std::uint32_t* index, std::size_t count, float* weight, std::int32_t* node);

}  // namespace instamap::loop::detail
