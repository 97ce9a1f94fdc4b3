// Highway SIMD projection of surfel centres for the point index map:
// projectPoint (point_projection_kernel.hpp) for a lane's worth of surfels at
// a time, their positions and normals gathered. The same float operations in
// the same order as the reference (this file is compiled without FMA
// contraction), so the pixels and depths are the reference's.
#undef HWY_TARGET_INCLUDE
#define HWY_TARGET_INCLUDE "map/point_projection_simd.cpp"
#include <hwy/foreach_target.h>  // IWYU pragma: keep
#include <hwy/highway.h>

#include "point_projection_kernel.hpp"

HWY_BEFORE_NAMESPACE();
namespace instamap::map::detail {
namespace HWY_NAMESPACE {
namespace hn = hwy::HWY_NAMESPACE;

void ProjectPoints(const PointProjection& c, const float* position, const float* normal, const std::uint32_t* index,
                   std::size_t count, std::int32_t* pixel, float* depth) {
  const hn::ScalableTag<float> d;
  const hn::RebindToSigned<decltype(d)> di;
  const std::size_t N = hn::Lanes(d);
  const auto r0 = hn::Set(d, c.R[0]), r1 = hn::Set(d, c.R[1]), r2 = hn::Set(d, c.R[2]), r3 = hn::Set(d, c.R[3]),
             r4 = hn::Set(d, c.R[4]), r5 = hn::Set(d, c.R[5]), r6 = hn::Set(d, c.R[6]), r7 = hn::Set(d, c.R[7]),
             r8 = hn::Set(d, c.R[8]);
  const auto t0 = hn::Set(d, c.t[0]), t1 = hn::Set(d, c.t[1]), t2 = hn::Set(d, c.t[2]);
  const auto fx = hn::Set(d, c.fx), fy = hn::Set(d, c.fy), cx = hn::Set(d, c.cx), cy = hn::Set(d, c.cy);
  const auto near = hn::Set(d, c.near), far = hn::Set(d, c.far), zero = hn::Zero(d), half = hn::Set(d, 0.5f),
             minus_half = hn::Set(d, -0.5f);
  const auto Wf = hn::Set(d, static_cast<float>(c.W)), Hf = hn::Set(d, static_cast<float>(c.H));
  const auto W = hn::Set(di, c.W), none = hn::Set(di, -1), three = hn::Set(di, 3), one = hn::Set(di, 1),
             two = hn::Set(di, 2);
  std::size_t k = 0;
  for (; k + N <= count; k += N) {
    // Element offsets of x (indices below INT32_MAX / 3: the caller checks).
    const auto ix = hn::Mul(hn::BitCast(di, hn::LoadU(hn::RebindToUnsigned<decltype(d)>(), index + k)), three);
    const auto iy = hn::Add(ix, one), iz = hn::Add(ix, two);
    const auto px = hn::GatherIndex(d, position, ix), py = hn::GatherIndex(d, position, iy),
               pz = hn::GatherIndex(d, position, iz);
    // a + (b + c), as the reference sums.
    const auto x = hn::Add(hn::Add(hn::Mul(r0, px), hn::Add(hn::Mul(r1, py), hn::Mul(r2, pz))), t0);
    const auto y = hn::Add(hn::Add(hn::Mul(r3, px), hn::Add(hn::Mul(r4, py), hn::Mul(r5, pz))), t1);
    const auto z = hn::Add(hn::Add(hn::Mul(r6, px), hn::Add(hn::Mul(r7, py), hn::Mul(r8, pz))), t2);
    auto ok = hn::And(hn::Ge(z, near), hn::Le(z, far));
    const auto nxw = hn::GatherIndex(d, normal, ix), nyw = hn::GatherIndex(d, normal, iy),
               nzw = hn::GatherIndex(d, normal, iz);
    const auto nx = hn::Add(hn::Mul(r0, nxw), hn::Add(hn::Mul(r1, nyw), hn::Mul(r2, nzw)));
    const auto ny = hn::Add(hn::Mul(r3, nxw), hn::Add(hn::Mul(r4, nyw), hn::Mul(r5, nzw)));
    const auto nz = hn::Add(hn::Mul(r6, nxw), hn::Add(hn::Mul(r7, nyw), hn::Mul(r8, nzw)));
    const auto facing = hn::Add(hn::Mul(nx, x), hn::Add(hn::Mul(ny, y), hn::Mul(nz, z)));
    ok = hn::And(ok, hn::Lt(facing, zero));
    // Lanes already refused may divide by zero or below; their results are not used.
    const auto xf = hn::Add(hn::Div(hn::Mul(fx, x), z), cx), yf = hn::Add(hn::Div(hn::Mul(fy, y), z), cy);
    ok = hn::And(ok, hn::And(hn::Ge(xf, minus_half), hn::Ge(yf, minus_half)));
    const auto uf = hn::Add(xf, half), vf = hn::Add(yf, half);
    ok = hn::And(ok, hn::And(hn::Lt(uf, Wf), hn::Lt(vf, Hf)));
    // Refused lanes are zeroed before the conversion, so that none overflows.
    const auto u = hn::ConvertTo(di, hn::IfThenElseZero(ok, uf)), v = hn::ConvertTo(di, hn::IfThenElseZero(ok, vf));
    hn::StoreU(hn::IfThenElse(hn::RebindMask(di, ok), hn::Add(hn::Mul(v, W), u), none), di, pixel + k);
    hn::StoreU(z, d, depth + k);
  }
  for (; k < count; ++k) {
    const std::size_t i = index[k];
    pixel[k] = projectPoint(c, position + 3 * i, normal + 3 * i, depth[k]);
  }
}

}  // namespace HWY_NAMESPACE
}  // namespace instamap::map::detail
HWY_AFTER_NAMESPACE();

#if HWY_ONCE
namespace instamap::map::detail {
HWY_EXPORT(ProjectPoints);
void projectPointsSimd(const PointProjection& c, const float* position, const float* normal, const std::uint32_t* index,
                       std::size_t count, std::int32_t* pixel, float* depth) {
  HWY_DYNAMIC_DISPATCH(ProjectPoints)(c, position, normal, index, count, pixel, depth);
}
}  // namespace instamap::map::detail
#endif
