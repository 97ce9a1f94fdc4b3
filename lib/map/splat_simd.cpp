// Highway SIMD rows of one splatted disc: rayDiscDepth (splat_renderer.hpp)
// for up to 16 pixels of a row at a time, then the depth test of the pixels
// hit, in order. The same float operations in the same order as the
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
  const int N = static_cast<int>(hn::Lanes(d));
  const float np = n[0] * c[0] + n[1] * c[1] + n[2] * c[2];
  if (np >= 0.0f) return;  // back-facing: no pixel
  const auto nx = hn::Set(d, n[0]), nz = hn::Set(d, n[2]), cx = hn::Set(d, c[0]), cy = hn::Set(d, c[1]),
             cz = hn::Set(d, c[2]), npv = hn::Set(d, np), r2 = hn::Set(d, r * r), grazing = hn::Set(d, -1e-4f),
             miss = hn::Set(d, -1.0f), zero = hn::Zero(d);
  HWY_ALIGN float depth[hn::MaxLanes(d)];
  const std::uint64_t low = index;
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
      const auto hit = hn::And(hn::Not(hn::Gt(nd, grazing)), hn::Le(dd, r2));
      const auto z = hn::IfThenElse(hit, t, miss);
      if (hn::AllFalse(d, hn::Gt(z, zero))) continue;
      hn::Store(z, d, depth);
      for (int k = 0; k < w; ++k) {
        if (!(depth[k] > 0.0f)) continue;
        std::uint32_t bits;
        std::memcpy(&bits, &depth[k], sizeof bits);
        const std::uint64_t key = (static_cast<std::uint64_t>(bits) << 32) | low;
        std::uint64_t& slot = zrow[x0 + k];
        if (key < slot) slot = key;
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
