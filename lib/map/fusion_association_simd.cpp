// Highway SIMD rows of fusion's association (pass 1): the same tests and the
// same order of the 3x3 window as associatePixel (surfel_fusion.cpp), eight
// or sixteen pixels at a time. Every load is contiguous: the window's taps
// are the index map's planes shifted by one pixel, so the lanes need no
// gathers, and the per-tap branches of the reference become masks.
#undef HWY_TARGET_INCLUDE
#define HWY_TARGET_INCLUDE "map/fusion_association_simd.cpp"
#include <hwy/foreach_target.h>  // IWYU pragma: keep
#include <hwy/highway.h>

#include "fusion_association_kernel.hpp"

HWY_BEFORE_NAMESPACE();
namespace instamap::map::detail {
namespace HWY_NAMESPACE {
namespace hn = hwy::HWY_NAMESPACE;

int AssociateRow(const AssociationPlanes& p, int v, MatchRow& out) {
  const hn::ScalableTag<float> d;
  const hn::RebindToSigned<decltype(d)> di;
  const int N = static_cast<int>(hn::Lanes(d));
  const int W = p.width;
  const int span = W - 2;
  const int n = span > 0 ? span - span % N : 0;
  const std::ptrdiff_t row = static_cast<std::ptrdiff_t>(v) * W;
  const auto zero = hn::Zero(d), big = hn::Set(d, 1e30f), vf = hn::Set(d, static_cast<float>(v));
  const auto none = hn::Set(di, -1);
  const auto R0 = hn::Set(d, p.R[0]), R1 = hn::Set(d, p.R[1]), R2 = hn::Set(d, p.R[2]), R3 = hn::Set(d, p.R[3]),
             R4 = hn::Set(d, p.R[4]), R5 = hn::Set(d, p.R[5]), R6 = hn::Set(d, p.R[6]), R7 = hn::Set(d, p.R[7]),
             R8 = hn::Set(d, p.R[8]);
  const auto stable_c = hn::Set(d, p.stable_confidence), min_cos = hn::Set(d, p.min_cos_normal),
             w0 = hn::Set(d, p.window), wq = hn::Set(d, p.window_quadratic);
  for (int u0 = 1; u0 < 1 + n; u0 += N) {
    const std::ptrdiff_t at = row + u0;
    const auto z = hn::LoadU(d, p.depth + at);
    hn::Vec<decltype(d)> nx, ny, nz;
    hn::LoadInterleaved3(d, p.normal + 3 * at, nx, ny, nz);
    // The reference skips z <= 0 and a NaN normal (NaN z is processed there too).
    const auto valid = hn::AndNot(hn::Le(z, zero), hn::Eq(nx, nx));
    hn::StoreU(hn::VecFromMask(di, hn::RebindMask(di, valid)), di, out.valid.data() + u0);
    if (hn::AllFalse(d, valid)) continue;
    const auto win = hn::Add(w0, hn::Mul(hn::Mul(wq, z), z));
    const auto neg_win = hn::Neg(win);
    const auto wx = hn::Add(hn::Add(hn::Mul(R0, nx), hn::Mul(R1, ny)), hn::Mul(R2, nz));
    const auto wy = hn::Add(hn::Add(hn::Mul(R3, nx), hn::Mul(R4, ny)), hn::Mul(R5, nz));
    const auto wz = hn::Add(hn::Add(hn::Mul(R6, nx), hn::Mul(R7, ny)), hn::Mul(R8, nz));
    const auto uf = hn::ConvertTo(d, hn::Iota(di, u0));
    auto best = none, best_px = none, stable = none, stable_px = none, doomed = none;
    auto best_d2 = big, best_conf = zero, stable_d2 = big;
    for (int dy = -1; dy <= 1; ++dy) {
      const std::ptrdiff_t trow = row + static_cast<std::ptrdiff_t>(dy) * W;
      for (int dx = -1; dx <= 1; ++dx) {
        const std::ptrdiff_t t = trow + u0 + dx;
        const auto j = hn::LoadU(di, p.index + t);
        const auto has = hn::And(valid, hn::RebindMask(d, hn::Gt(j, none)));
        const auto conf = hn::LoadU(d, p.model_confidence + t);
        const auto is_stable = hn::Gt(conf, stable_c);
        const auto dz = hn::Sub(hn::LoadU(d, p.model_depth + t), z);
        const auto in_front = hn::Lt(dz, neg_win);  // free space violated
        if (dx == 0 && dy == 0 && p.free_space_removal) {
          const auto doom = hn::AndNot(is_stable, hn::And(has, in_front));
          doomed = hn::IfThenElse(hn::RebindMask(di, doom), j, doomed);
        }
        hn::Vec<decltype(d)> mx, my, mz;
        hn::LoadInterleaved3(d, p.model_normal + 3 * t, mx, my, mz);
        const auto dot = hn::Add(hn::Add(hn::Mul(wx, mx), hn::Mul(wy, my)), hn::Mul(wz, mz));
        const auto reject = hn::Or(in_front, hn::Or(hn::Gt(dz, win), hn::Lt(dot, min_cos)));
        const auto ok = hn::AndNot(reject, has);
        hn::Vec<decltype(d)> cu, cv;
        hn::LoadInterleaved2(d, p.centre + 2 * t, cu, cv);
        const auto du = hn::Sub(cu, uf), dv = hn::Sub(cv, vf);
        const auto d2 = hn::Add(hn::Mul(du, du), hn::Mul(dv, dv));
        const auto px = hn::Iota(di, static_cast<std::int32_t>(t));
        const auto better =
            hn::And(ok, hn::Or(hn::Lt(d2, best_d2), hn::And(hn::Eq(d2, best_d2), hn::Gt(conf, best_conf))));
        const auto better_i = hn::RebindMask(di, better);
        best = hn::IfThenElse(better_i, j, best);
        best_px = hn::IfThenElse(better_i, px, best_px);
        best_d2 = hn::IfThenElse(better, d2, best_d2);
        best_conf = hn::IfThenElse(better, conf, best_conf);
        const auto sb = hn::And(hn::And(ok, is_stable), hn::Lt(d2, stable_d2));
        const auto sb_i = hn::RebindMask(di, sb);
        stable = hn::IfThenElse(sb_i, j, stable);
        stable_px = hn::IfThenElse(sb_i, px, stable_px);
        stable_d2 = hn::IfThenElse(sb, d2, stable_d2);
      }
    }
    hn::StoreU(best, di, out.best.data() + u0);
    hn::StoreU(best_px, di, out.best_px.data() + u0);
    hn::StoreU(stable, di, out.best_stable.data() + u0);
    hn::StoreU(stable_px, di, out.best_stable_px.data() + u0);
    hn::StoreU(doomed, di, out.doomed.data() + u0);
    hn::StoreU(best_d2, d, out.best_d2.data() + u0);
    hn::StoreU(stable_d2, d, out.best_stable_d2.data() + u0);
  }
  return n;
}

}  // namespace HWY_NAMESPACE
}  // namespace instamap::map::detail
HWY_AFTER_NAMESPACE();

#if HWY_ONCE
namespace instamap::map::detail {
HWY_EXPORT(AssociateRow);
int associateRowSimd(const AssociationPlanes& planes, int v, MatchRow& out) {
  return HWY_DYNAMIC_DISPATCH(AssociateRow)(planes, v, out);
}
}  // namespace instamap::map::detail
#endif
