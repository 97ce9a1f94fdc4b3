// Highway SIMD rows of the semantic step (semantic_kernel.hpp): the depth-edge
// seeds and the masks' per-pixel maximum, a lane's worth of pixels at a time,
// with the references' float operations in the references' order.
#undef HWY_TARGET_INCLUDE
#define HWY_TARGET_INCLUDE "semantics/semantic_simd.cpp"
#include <hwy/foreach_target.h>  // IWYU pragma: keep
#include <hwy/highway.h>

#include "instamap/core/depth_noise.hpp"
#include "semantic_kernel.hpp"

HWY_BEFORE_NAMESPACE();
namespace instamap::semantics::detail {
namespace HWY_NAMESPACE {
namespace hn = hwy::HWY_NAMESPACE;

int DepthEdgeSeedRow(const float* up, const float* w, const float* down, const float* z, int W, float k,
                     std::uint8_t* seed) {
  const hn::ScalableTag<float> d;
  const hn::Rebind<std::uint8_t, decltype(d)> d8;  // one byte per float lane
  const hn::Rebind<std::int32_t, decltype(d)> di;
  const int N = static_cast<int>(hn::Lanes(d));
  const int span = W - 4;
  const int n = span > 0 ? span - span % N : 0;
  const auto zero = hn::Zero(d), two = hn::Set(d, 2.0f), kv = hn::Set(d, k),
             base = hn::Set(d, static_cast<float>(kAxialSigmaBase)),
             quad = hn::Set(d, static_cast<float>(kAxialSigmaQuadratic)), at = hn::Set(d, 0.4f);
  const auto one_i = hn::Set(di, 1), undecided_i = hn::Set(di, kSeedUndecided), zero_i = hn::Zero(di);
  for (int u = 2; u < 2 + n; u += N) {
    const auto c = hn::LoadU(d, w + u);
    const auto l = hn::LoadU(d, w + u - 1), r = hn::LoadU(d, w + u + 1);
    const auto t = hn::LoadU(d, up + u), b = hn::LoadU(d, down + u);
    const auto measured = hn::Gt(c, zero);
    const auto all = hn::And(hn::And(hn::Gt(l, zero), hn::Gt(r, zero)), hn::And(hn::Gt(t, zero), hn::Gt(b, zero)));
    // limit = k * sigma(z) * w * w, sigma(z) = base + quad * (z - 0.4)^2, as axialDepthSigma<float>.
    const auto dz = hn::Sub(hn::LoadU(d, z + u), at);
    const auto sigma = hn::Add(base, hn::Mul(hn::Mul(quad, dz), dz));
    const auto limit = hn::Mul(hn::Mul(hn::Mul(kv, sigma), c), c);
    const auto c2 = hn::Mul(two, c);
    const auto along = hn::Abs(hn::Add(hn::Sub(l, c2), r));
    const auto across = hn::Abs(hn::Add(hn::Sub(t, c2), b));
    const auto edge = hn::Or(hn::Gt(along, limit), hn::Gt(across, limit));
    auto s = hn::IfThenElseZero(hn::RebindMask(di, hn::And(all, edge)), one_i);
    s = hn::IfThenElse(hn::RebindMask(di, hn::AndNot(all, measured)), undecided_i, s);
    s = hn::IfThenElse(hn::RebindMask(di, measured), s, zero_i);
    hn::StoreU(hn::DemoteTo(d8, s), d8, seed + u);
  }
  return n;
}

void MaskMaxRow(const std::uint8_t* m, int n, int id, int cut, std::uint8_t* best, std::int32_t* instance) {
  const hn::ScalableTag<std::int32_t> di;
  const hn::Rebind<std::uint8_t, decltype(di)> d8;
  const hn::ScalableTag<std::uint8_t> db;
  const int N = static_cast<int>(hn::Lanes(di));
  const int NB = static_cast<int>(hn::Lanes(db));
  int x = 0;
  if (id == 0) {
    for (; x + NB <= n; x += NB) hn::StoreU(hn::Max(hn::LoadU(db, best + x), hn::LoadU(db, m + x)), db, best + x);
  } else {
    const auto cutv = hn::Set(di, cut), idv = hn::Set(di, id);
    for (; x + N <= n; x += N) {
      const auto mv = hn::PromoteTo(di, hn::LoadU(d8, m + x));
      const auto bv = hn::PromoteTo(di, hn::LoadU(d8, best + x));
      const auto wins = hn::And(hn::Gt(mv, cutv), hn::Gt(mv, bv));
      hn::StoreU(hn::IfThenElse(wins, idv, hn::LoadU(di, instance + x)), di, instance + x);
      hn::StoreU(hn::DemoteTo(d8, hn::Max(mv, bv)), d8, best + x);
    }
  }
  maskMaxRow(m + x, n - x, id, cut, best + x, instance + x);  // the row's tail, by the reference
}

}  // namespace HWY_NAMESPACE
}  // namespace instamap::semantics::detail
HWY_AFTER_NAMESPACE();

#if HWY_ONCE
namespace instamap::semantics::detail {
HWY_EXPORT(DepthEdgeSeedRow);
HWY_EXPORT(MaskMaxRow);
int depthEdgeSeedRowSimd(const float* up, const float* w, const float* down, const float* z, int W, float k,
                         std::uint8_t* seed) {
  return HWY_DYNAMIC_DISPATCH(DepthEdgeSeedRow)(up, w, down, z, W, k, seed);
}
void maskMaxRowSimd(const std::uint8_t* m, int n, int id, int cut, std::uint8_t* best, std::int32_t* instance) {
  HWY_DYNAMIC_DISPATCH(MaskMaxRow)(m, n, id, cut, best, instance);
}
}  // namespace instamap::semantics::detail
#endif
