// Highway SIMD rows of the pyramid's vertex and normal maps: vertexMap and
// normalAt (frame_preprocessor.cpp) for a lane's worth of pixels at a time,
// the xyz triples loaded and stored interleaved. The same float operations in
// the same order as the references (this file and the references' are
// compiled without FMA contraction), so the maps are the references' bit for
// bit, NaNs included.
#undef HWY_TARGET_INCLUDE
#define HWY_TARGET_INCLUDE "preprocess/pyramid_simd.cpp"
#include <hwy/foreach_target.h>  // IWYU pragma: keep
#include <hwy/highway.h>

#include <limits>

#include "pyramid_kernel.hpp"

HWY_BEFORE_NAMESPACE();
namespace instamap::preprocess::detail {
namespace HWY_NAMESPACE {
namespace hn = hwy::HWY_NAMESPACE;

int VertexRow(const float* depth, int W, int v, float fx, float fy, float cx, float cy, float* out) {
  const hn::ScalableTag<float> d;
  const int N = static_cast<int>(hn::Lanes(d));
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const auto vfx = hn::Set(d, fx), vfy = hn::Set(d, fy), vcx = hn::Set(d, cx), zero = hn::Zero(d),
             nanv = hn::Set(d, nan), step = hn::Set(d, static_cast<float>(N));
  const auto ry = hn::Set(d, static_cast<float>(v) - cy);
  auto u = hn::Iota(d, 0.0f);
  int x = 0;
  for (; x + N <= W; x += N, u = hn::Add(u, step)) {
    const auto z = hn::LoadU(d, depth + x);
    const auto ok = hn::Gt(z, zero);
    const auto px = hn::Div(hn::Mul(hn::Sub(u, vcx), z), vfx);
    const auto py = hn::Div(hn::Mul(ry, z), vfy);
    hn::StoreInterleaved3(hn::IfThenElse(ok, px, nanv), hn::IfThenElse(ok, py, nanv), hn::IfThenElse(ok, z, nanv), d,
                          out + 3 * x);
  }
  return x;
}

int NormalRow(const float* up, const float* row, const float* down, int W, float* out) {
  const hn::ScalableTag<float> d;
  const int N = static_cast<int>(hn::Lanes(d));
  const int span = W - 2;
  const int n = span > 0 ? span - span % N : 0;
  const auto zero = hn::Zero(d), one = hn::Set(d, 1.0f), nanv = hn::Set(d, std::numeric_limits<float>::quiet_NaN());
  for (int u = 1; u < 1 + n; u += N) {
    decltype(hn::Zero(d)) lx, ly, lz, rx, ry, rz, tx, ty, tz, bx, by, bz, px, py, pz;
    hn::LoadInterleaved3(d, row + 3 * (u - 1), lx, ly, lz);
    hn::LoadInterleaved3(d, row + 3 * (u + 1), rx, ry, rz);
    hn::LoadInterleaved3(d, up + 3 * u, tx, ty, tz);
    hn::LoadInterleaved3(d, down + 3 * u, bx, by, bz);
    hn::LoadInterleaved3(d, row + 3 * u, px, py, pz);
    // All four neighbours valid (NaN x marks an invalid vertex).
    auto ok = hn::And(hn::And(hn::Not(hn::IsNaN(lx)), hn::Not(hn::IsNaN(rx))),
                      hn::And(hn::Not(hn::IsNaN(tx)), hn::Not(hn::IsNaN(bx))));
    const auto ax = hn::Sub(rx, lx), ay = hn::Sub(ry, ly), az = hn::Sub(rz, lz);
    const auto cx = hn::Sub(bx, tx), cy = hn::Sub(by, ty), cz = hn::Sub(bz, tz);
    const auto nx = hn::Sub(hn::Mul(ay, cz), hn::Mul(az, cy));
    const auto ny = hn::Sub(hn::Mul(az, cx), hn::Mul(ax, cz));
    const auto nz = hn::Sub(hn::Mul(ax, cy), hn::Mul(ay, cx));
    const auto len = hn::Sqrt(hn::Add(hn::Add(hn::Mul(nx, nx), hn::Mul(ny, ny)), hn::Mul(nz, nz)));
    ok = hn::And(ok, hn::Gt(len, zero));  // NaN lengths fail too
    const auto inv = hn::Div(one, hn::IfThenElse(ok, len, one));
    auto ox = hn::Mul(nx, inv), oy = hn::Mul(ny, inv), oz = hn::Mul(nz, inv);
    // Face the camera.
    const auto flip = hn::Gt(hn::Add(hn::Add(hn::Mul(ox, px), hn::Mul(oy, py)), hn::Mul(oz, pz)), zero);
    ox = hn::IfThenElse(flip, hn::Neg(ox), ox);
    oy = hn::IfThenElse(flip, hn::Neg(oy), oy);
    oz = hn::IfThenElse(flip, hn::Neg(oz), oz);
    hn::StoreInterleaved3(hn::IfThenElse(ok, ox, nanv), hn::IfThenElse(ok, oy, nanv), hn::IfThenElse(ok, oz, nanv), d,
                          out + 3 * u);
  }
  return n;
}

}  // namespace HWY_NAMESPACE
}  // namespace instamap::preprocess::detail
HWY_AFTER_NAMESPACE();

#if HWY_ONCE
namespace instamap::preprocess::detail {
HWY_EXPORT(VertexRow);
HWY_EXPORT(NormalRow);
int vertexRowSimd(const float* depth, int W, int v, float fx, float fy, float cx, float cy, float* out) {
  return HWY_DYNAMIC_DISPATCH(VertexRow)(depth, W, v, fx, fy, cx, cy, out);
}
int normalRowSimd(const float* up, const float* row, const float* down, int W, float* out) {
  return HWY_DYNAMIC_DISPATCH(NormalRow)(up, row, down, W, out);
}
}  // namespace instamap::preprocess::detail
#endif
