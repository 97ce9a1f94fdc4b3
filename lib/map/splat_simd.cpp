// Highway SIMD rows of one splatted disc: rayDiscDepth (splat_renderer.hpp)
// for up to 16 pixels of a row at a time, then the depth test of the pixels
// hit, in 64-bit lanes. The same float operations in the same order as the
// reference, so the z-buffer gets the same keys.
#undef HWY_TARGET_INCLUDE
#define HWY_TARGET_INCLUDE "map/splat_simd.cpp"
#include <hwy/foreach_target.h>  // IWYU pragma: keep
#include <hwy/highway.h>

#include <cstring>

#include "splat_kernel.hpp"

HWY_BEFORE_NAMESPACE();
namespace instamap::map::detail {
namespace HWY_NAMESPACE {
namespace hn = hwy::HWY_NAMESPACE;

void SplatDisc(const float* ray_x, const float* ray_y, int W, int u0, int u1, int v0, int v1, const float* c,
               const float* n, float r, std::uint32_t index, std::uint64_t* zbuffer) {
  const hn::ScalableTag<float> d;
  const hn::RebindToUnsigned<decltype(d)> du;
  // The depth test in 64-bit lanes (key = depth bits << 32 | index), half as
  // many as the float lanes: the keys are widened from 32-bit halves.
  const hn::ScalableTag<std::uint64_t> d64;
  const hn::Rebind<std::uint32_t, decltype(d64)> d32;
  const int N = static_cast<int>(hn::Lanes(d));
  const int N64 = static_cast<int>(hn::Lanes(d64));
  const float np = n[0] * c[0] + n[1] * c[1] + n[2] * c[2];
  if (np >= 0.0f) return;  // back-facing: no pixel
  const auto nx = hn::Set(d, n[0]), nz = hn::Set(d, n[2]), cx = hn::Set(d, c[0]), cy = hn::Set(d, c[1]),
             cz = hn::Set(d, c[2]), npv = hn::Set(d, np), r2 = hn::Set(d, r * r), grazing = hn::Set(d, -1e-4f),
             zero = hn::Zero(d);
  const auto none = hn::Set(du, ~std::uint32_t{0});
  const auto none64 = hn::Set(d64, 0xFFFFFFFFu), low = hn::Set(d64, index);
  HWY_ALIGN std::uint32_t bits[hn::MaxLanes(d)];
  for (int y = v0; y <= v1; ++y) {
    const float ry = ray_y[y];
    const auto ny_ry = hn::Set(d, n[1] * ry), ryv = hn::Set(d, ry);
    std::uint64_t* zrow = zbuffer + static_cast<std::ptrdiff_t>(y) * W;
    for (int x0 = u0; x0 <= u1; x0 += N) {
      const int w = u1 - x0 + 1 < N ? u1 - x0 + 1 : N;
      const auto rx = hn::LoadU(d, ray_x + x0);  // padded: lanes beyond u1 are read, not used
      const auto nd = hn::Add(hn::Add(hn::Mul(nx, rx), ny_ry), nz);
      const auto t = hn::Div(npv, nd);
      const auto hx = hn::Sub(hn::Mul(t, rx), cx), hy = hn::Sub(hn::Mul(t, ryv), cy), hz = hn::Sub(t, cz);
      const auto dd = hn::Add(hn::Add(hn::Mul(hx, hx), hn::Mul(hy, hy)), hn::Mul(hz, hz));
      const auto hit = hn::And(hn::And(hn::Not(hn::Gt(nd, grazing)), hn::Le(dd, r2)),
                               hn::And(hn::Gt(t, zero), hn::FirstN(d, static_cast<std::size_t>(w))));
      if (hn::AllFalse(d, hit)) continue;
      // A pixel the disc misses gets the key of an empty pixel (all ones),
      // which never wins the minimum.
      hn::Store(hn::IfThenElse(hn::RebindMask(du, hit), hn::BitCast(du, t), none), du, bits);
      for (int k = 0; k < w; k += N64) {
        const auto hi = hn::PromoteTo(d64, hn::Load(d32, bits + k));
        const auto key = hn::Or(hn::ShiftLeft<32>(hi), hn::IfThenElse(hn::Eq(hi, none64), none64, low));
        // The z-buffers are padded (SplatRenderer::zbuffer): a row's last
        // vector may cover pixels after u1, which keep their keys.
        std::uint64_t* slot = zrow + x0 + k;
        hn::StoreU(hn::Min(key, hn::LoadU(d64, slot)), d64, slot);
      }
    }
  }
}

}  // namespace HWY_NAMESPACE
}  // namespace instamap::map::detail
HWY_AFTER_NAMESPACE();

#if HWY_ONCE
namespace instamap::map::detail {
HWY_EXPORT(SplatDisc);
void splatDiscSimd(const float* ray_x, const float* ray_y, int W, int u0, int u1, int v0, int v1, const float* c,
                   const float* n, float r, std::uint32_t index, std::uint64_t* zbuffer) {
  HWY_DYNAMIC_DISPATCH(SplatDisc)(ray_x, ray_y, W, u0, u1, v0, v1, c, n, r, index, zbuffer);
}
}  // namespace instamap::map::detail
#endif
