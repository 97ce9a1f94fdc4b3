// Highway SIMD rows of the bilateral depth filter: the same weights and
// inverse-depth average as the reference in frame_preprocessor.cpp, eight or
// sixteen pixels at a time, with Highway's vectorised exp (1 ULP).
#undef HWY_TARGET_INCLUDE
#define HWY_TARGET_INCLUDE "preprocess/bilateral_simd.cpp"
#include <hwy/foreach_target.h>  // IWYU pragma: keep
#include <hwy/highway.h>
#include <hwy/contrib/math/math-inl.h>

#include "bilateral_kernel.hpp"

HWY_BEFORE_NAMESPACE();
namespace instamap::preprocess::detail {
namespace HWY_NAMESPACE {
namespace hn = hwy::HWY_NAMESPACE;

int BilateralRow(const float* depth, const float* inv_depth, int W, int v, int R, const float* spatial, float inv_2sd,
                 float* out) {
  const hn::ScalableTag<float> d;
  const int N = static_cast<int>(hn::Lanes(d));
  const int span = W - 2 * R;
  const int n = span > 0 ? span - span % N : 0;
  const int side = 2 * R + 1;
  const auto zero = hn::Zero(d), one = hn::Set(d, 1.0f), neg_inv_2sd = hn::Set(d, -inv_2sd);
  const std::ptrdiff_t row = static_cast<std::ptrdiff_t>(v) * W;
  for (int u = R; u < R + n; u += N) {
    const auto d0 = hn::LoadU(d, depth + row + u);
    const auto centre = hn::Gt(d0, zero);
    if (hn::AllFalse(d, centre)) {
      hn::StoreU(zero, d, out + u);
      continue;
    }
    const auto inv0 = hn::LoadU(d, inv_depth + row + u);
    const auto scale = hn::Mul(d0, d0);
    auto sum = zero, wsum = zero;
    for (int y = -R; y <= R; ++y) {
      const float* irow = inv_depth + row + static_cast<std::ptrdiff_t>(y) * W + u;
      const float* sw = spatial + (y + R) * side + R;
      for (int x = -R; x <= R; ++x) {
        const auto inv = hn::LoadU(d, irow + x);
        const auto dr = hn::Mul(hn::Sub(inv, inv0), scale);  // ~ d - d0, symmetric in inverse depth
        const auto w = hn::IfThenElseZero(hn::Gt(inv, zero),
                                          hn::Mul(hn::Set(d, sw[x]), hn::Exp(d, hn::Mul(hn::Mul(dr, dr), neg_inv_2sd))));
        sum = hn::MulAdd(w, inv, sum);
        wsum = hn::Add(wsum, w);
      }
    }
    // Inverse-depth average; sum > 0 wherever the centre is valid.
    hn::StoreU(hn::IfThenElseZero(centre, hn::Div(wsum, hn::IfThenElse(centre, sum, one))), d, out + u);
  }
  return n;
}

void InverseDepth(const float* depth, int n, float* inv) {
  const hn::ScalableTag<float> d;
  const int N = static_cast<int>(hn::Lanes(d));
  const auto zero = hn::Zero(d), one = hn::Set(d, 1.0f);
  int i = 0;
  for (; i + N <= n; i += N) {
    const auto z = hn::LoadU(d, depth + i);
    const auto ok = hn::Gt(z, zero);
    hn::StoreU(hn::IfThenElseZero(ok, hn::Div(one, hn::IfThenElse(ok, z, one))), d, inv + i);
  }
  for (; i < n; ++i) inv[i] = depth[i] > 0.0f ? 1.0f / depth[i] : 0.0f;
}

}  // namespace HWY_NAMESPACE
}  // namespace instamap::preprocess::detail
HWY_AFTER_NAMESPACE();

#if HWY_ONCE
namespace instamap::preprocess::detail {
HWY_EXPORT(BilateralRow);
HWY_EXPORT(InverseDepth);
int bilateralRowSimd(const float* depth, const float* inv_depth, int W, int v, int R, const float* spatial, float inv_2sd,
                     float* out) {
  return HWY_DYNAMIC_DISPATCH(BilateralRow)(depth, inv_depth, W, v, R, spatial, inv_2sd, out);
}
void inverseDepthSimd(const float* depth, int n, float* inv) { HWY_DYNAMIC_DISPATCH(InverseDepth)(depth, n, inv); }
}  // namespace instamap::preprocess::detail
#endif
