// Highway SIMD search of the nodes that bind points (node_binding_kernel.hpp):
// a lane's worth of points at a time, each lane walking its own window of
// nodes (gathered) and keeping its nearest in a sorted insertion made of
// compares and selects. The same float operations in the same order as
// DeformationGraph::bind() (this file is compiled without FMA contraction),
// so the nodes and their order are bind()'s.
#undef HWY_TARGET_INCLUDE
#define HWY_TARGET_INCLUDE "loop/node_binding_simd.cpp"
#include <hwy/foreach_target.h>  // IWYU pragma: keep
#include <hwy/highway.h>

#include <algorithm>
#include <limits>

#include "node_binding_kernel.hpp"

HWY_BEFORE_NAMESPACE();
namespace instamap::loop::detail {
namespace HWY_NAMESPACE {
namespace hn = hwy::HWY_NAMESPACE;

/// One lane group of points: index[0..N) (N = Lanes(d)); their bindings to
/// weight/node in the layout of nearestNodesSimd.
template <int K, class D>
HWY_INLINE void NearestGroup(D d, const NodeWindows& w, const float* xyz, const std::int32_t* time,
                             const std::uint32_t* index, float* weight_out, std::int32_t* node_out) {
  const hn::RebindToSigned<D> di;
  const hn::RebindToUnsigned<D> du;
  constexpr std::size_t M = hn::MaxLanes(d);
  const std::size_t N = hn::Lanes(d);
  const auto idx = hn::BitCast(di, hn::LoadU(du, index));
  const auto ix = hn::Mul(idx, hn::Set(di, 3));  // element offsets (indices below INT32_MAX / 3: the caller checks)
  const auto one = hn::Set(di, 1);
  const auto px = hn::GatherIndex(d, xyz, ix), py = hn::GatherIndex(d, xyz, hn::Add(ix, one)),
             pz = hn::GatherIndex(d, xyz, hn::Add(hn::Add(ix, one), one));
  // The window: time clamped to the stamps the table covers, then looked up.
  const auto t = hn::Min(hn::Max(hn::GatherIndex(di, time, idx), hn::Set(di, w.first_time)),
                         hn::Set(di, w.first_time + (w.stamps - 1)));
  const auto lo = hn::GatherIndex(di, w.first, hn::Sub(t, hn::Set(di, w.first_time)));
  // The sorted list per lane, nearest first (vectors cannot live in arrays
  // on sizeless targets: the list lives in memory, K vectors of each).
  HWY_ALIGN float bd[K * M];
  HWY_ALIGN std::int32_t bj[K * M];
  const auto inf = hn::Set(d, std::numeric_limits<float>::infinity());
  const auto none = hn::Set(di, -1);
  for (int s = 0; s < K; ++s) {
    hn::Store(inf, d, bd + s * N);
    hn::Store(none, di, bj + s * N);
  }
  // Points of one lane group often share their window (surfels stored near
  // each other were often seen at the same time): then each node is
  // broadcast to the lanes instead of gathered.
  const std::int32_t lo0 = hn::GetLane(lo);
  const bool shared = hn::AllTrue(di, hn::Eq(lo, hn::Set(di, lo0)));
  for (int c = 0; c < w.width; ++c) {
    const auto j = hn::Add(lo, hn::Set(di, c));
    hn::Vec<D> dx, dy, dz;
    if (shared) {
      const auto jc = static_cast<std::size_t>(lo0 + c);
      dx = hn::Sub(hn::Set(d, w.gx[jc]), px);
      dy = hn::Sub(hn::Set(d, w.gy[jc]), py);
      dz = hn::Sub(hn::Set(d, w.gz[jc]), pz);
    } else {
      dx = hn::Sub(hn::GatherIndex(d, w.gx, j), px);
      dy = hn::Sub(hn::GatherIndex(d, w.gy, j), py);
      dz = hn::Sub(hn::GatherIndex(d, w.gz, j), pz);
    }
    const auto dd = hn::Add(hn::Add(hn::Mul(dx, dx), hn::Mul(dy, dy)), hn::Mul(dz, dz));
    // Entry s becomes entry s - 1 when the new distance goes before that
    // one (strictly nearer: a tie goes after), the new distance when it goes
    // between the two, else stays (bind()'s insertion, ties included).
    auto prev_d = inf;
    auto prev_j = none;
    auto prev_m = hn::FirstN(d, 0);
    for (int s = 0; s < K; ++s) {
      const auto cur_d = hn::Load(d, bd + s * N);
      const auto cur_j = hn::Load(di, bj + s * N);
      const auto m = hn::Lt(dd, cur_d);
      hn::Store(hn::IfThenElse(prev_m, prev_d, hn::IfThenElse(m, dd, cur_d)), d, bd + s * N);
      hn::Store(hn::IfThenElse(hn::RebindMask(di, prev_m), prev_j, hn::IfThenElse(hn::RebindMask(di, m), j, cur_j)), di,
                bj + s * N);
      prev_d = cur_d;
      prev_j = cur_j;
      prev_m = m;
    }
  }
  // The weights (bind()'s bindingOf, lane-wise): (1 - d / d_max)^2 over the
  // `used` nearest, d_max the next one's distance (or 1.5 the farthest's),
  // normalised; all equally far: equal weights.
  const int used = std::min(w.k, K);
  HWY_ALIGN float wt[K * M];
  const auto one_f = hn::Set(d, 1.0f);
  const auto d_max = K > w.k ? hn::Sqrt(hn::Load(d, bd + static_cast<std::size_t>(w.k) * N))
                             : hn::Add(hn::Mul(hn::Sqrt(hn::Load(d, bd + static_cast<std::size_t>(used - 1) * N)),
                                               hn::Set(d, 1.5f)),
                                       hn::Set(d, 1e-9f));
  const auto zero = hn::Zero(d);
  const auto inv_d_max = hn::IfThenElseZero(hn::Gt(d_max, zero), hn::Div(one_f, d_max));
  auto sum = zero;
  for (int s = 0; s < used; ++s) {
    const auto x = hn::Sub(one_f, hn::Mul(hn::Sqrt(hn::Load(d, bd + static_cast<std::size_t>(s) * N)), inv_d_max));
    const auto ws = hn::Mul(x, x);
    hn::Store(ws, d, wt + static_cast<std::size_t>(s) * N);
    sum = hn::Add(sum, ws);
  }
  const auto equal = hn::Not(hn::Gt(sum, hn::Set(d, 1e-12f)));
  const auto inv_sum = hn::IfThenZeroElse(equal, hn::Div(one_f, sum));
  const auto equal_w = hn::Set(d, 1.0f / static_cast<float>(used));
  for (int s = 0; s < used; ++s) {
    float* ws = wt + static_cast<std::size_t>(s) * N;
    hn::Store(hn::IfThenElse(equal, equal_w, hn::Mul(hn::Load(d, ws), inv_sum)), d, ws);
  }
  for (std::size_t l = 0; l < N; ++l) {
    for (int s = 0; s < used; ++s) {
      weight_out[l * K + static_cast<std::size_t>(s)] = wt[static_cast<std::size_t>(s) * N + l];
    }
    for (int s = 0; s < K; ++s) node_out[l * K + static_cast<std::size_t>(s)] = bj[static_cast<std::size_t>(s) * N + l];
  }
}

template <int K>
std::size_t NearestAll(const NodeWindows& w, const float* xyz, const std::int32_t* time, const std::uint32_t* index,
                       std::size_t count, float* weight, std::int32_t* node) {
  const hn::ScalableTag<float> d;
  const std::size_t N = hn::Lanes(d);
  std::size_t k = 0;
  for (; k + N <= count; k += N) NearestGroup<K>(d, w, xyz, time, index + k, weight + k * K, node + k * K);
  return k;
}

std::size_t NearestNodes(const NodeWindows& w, const float* xyz, const std::int32_t* time, const std::uint32_t* index,
                         std::size_t count, float* weight, std::int32_t* node) {
  switch (w.keep) {
    case 1: return NearestAll<1>(w, xyz, time, index, count, weight, node);
    case 2: return NearestAll<2>(w, xyz, time, index, count, weight, node);
    case 3: return NearestAll<3>(w, xyz, time, index, count, weight, node);
    case 4: return NearestAll<4>(w, xyz, time, index, count, weight, node);
    case 5: return NearestAll<5>(w, xyz, time, index, count, weight, node);
    case 6: return NearestAll<6>(w, xyz, time, index, count, weight, node);
    case 7: return NearestAll<7>(w, xyz, time, index, count, weight, node);
    case 8: return NearestAll<8>(w, xyz, time, index, count, weight, node);
    case 9: return NearestAll<9>(w, xyz, time, index, count, weight, node);
    default: return 0;
  }
}

}  // namespace HWY_NAMESPACE
}  // namespace instamap::loop::detail
HWY_AFTER_NAMESPACE();

#if HWY_ONCE
namespace instamap::loop::detail {
HWY_EXPORT(NearestNodes);
std::size_t nearestNodesSimd(const NodeWindows& w, const float* xyz, const std::int32_t* time,
                             const std::uint32_t* index, std::size_t count, float* weight, std::int32_t* node) {
  return HWY_DYNAMIC_DISPATCH(NearestNodes)(w, xyz, time, index, count, weight, node);
}
}  // namespace instamap::loop::detail
#endif
