// Highway SIMD projections of surfels (point_projection_kernel.hpp): centres
// for the point index maps (projectPoint) and discs' boxes for the splat
// (projectDisc), a lane's worth of surfels at a time, their arrays gathered.
// The same float operations in the same order as the references (this file
// is compiled without FMA contraction), so the results are theirs.
#undef HWY_TARGET_INCLUDE
#define HWY_TARGET_INCLUDE "map/point_projection_simd.cpp"
#include <hwy/foreach_target.h>  // IWYU pragma: keep
#include <hwy/highway.h>

#include "point_projection_kernel.hpp"

HWY_BEFORE_NAMESPACE();
namespace instamap::map::detail {
namespace HWY_NAMESPACE {
namespace hn = hwy::HWY_NAMESPACE;

/// toCamera (point_projection_kernel.hpp) for a lane's worth of surfels:
/// their xyz triples gathered at element offsets ix (of x) from the position
/// and normal arrays, three-term sums as a + (b + c). (Vectors are passed
/// one by one: sizeless SVE vectors cannot live in arrays or structs.)
/// When the lane group's surfels are consecutive slots (`run` >= 0, the
/// first one's slot; culled candidates come in memory order, so they often
/// are), the triples are loaded contiguously instead: the same values.
template <class D, class VI, class V = hn::Vec<D>>
HWY_INLINE void ToCamera(D d, const PointProjection& c, const float* position, const float* normal, VI ix,
                         std::int64_t run, V& x, V& y, V& z, V& nx, V& ny, V& nz) {
  V px, py, pz, qx, qy, qz;
  if (run >= 0) {
    hn::LoadInterleaved3(d, position + 3 * run, px, py, pz);
    hn::LoadInterleaved3(d, normal + 3 * run, qx, qy, qz);
  } else {
    const VI one = hn::Set(hn::DFromV<VI>(), 1);
    const VI iy = hn::Add(ix, one), iz = hn::Add(iy, one);
    px = hn::GatherIndex(d, position, ix);
    py = hn::GatherIndex(d, position, iy);
    pz = hn::GatherIndex(d, position, iz);
    qx = hn::GatherIndex(d, normal, ix);
    qy = hn::GatherIndex(d, normal, iy);
    qz = hn::GatherIndex(d, normal, iz);
  }
  const float* R = c.R;
  auto row = [&](int r, V a, V b, V e) {
    return hn::Add(hn::Mul(hn::Set(d, R[3 * r]), a),
                   hn::Add(hn::Mul(hn::Set(d, R[3 * r + 1]), b), hn::Mul(hn::Set(d, R[3 * r + 2]), e)));
  };
  x = hn::Add(row(0, px, py, pz), hn::Set(d, c.t[0]));
  y = hn::Add(row(1, px, py, pz), hn::Set(d, c.t[1]));
  z = hn::Add(row(2, px, py, pz), hn::Set(d, c.t[2]));
  nx = row(0, qx, qy, qz);
  ny = row(1, qx, qy, qz);
  nz = row(2, qx, qy, qz);
}

/// The first slot of a lane group's slots `i` when they are consecutive
/// slots, else -1.
template <class VI>
HWY_INLINE std::int64_t SlotRun(VI i) {
  const hn::DFromV<VI> di;
  const auto first = hn::GetLane(i);
  return hn::AllTrue(di, hn::Eq(i, hn::Add(hn::Set(di, first), hn::Iota(di, 0)))) ? static_cast<std::int64_t>(first) : -1;
}

void ProjectPoints(const PointProjection& c, const float* position, const float* normal, const std::uint32_t* index,
                   std::size_t count, std::int32_t* pixel, float* depth) {
  const PointProjection p = c;  // a local: the stores cannot alias it
  const hn::ScalableTag<float> d;
  const hn::RebindToSigned<decltype(d)> di;
  const std::size_t N = hn::Lanes(d);
  const auto fx = hn::Set(d, c.fx), fy = hn::Set(d, c.fy), cx = hn::Set(d, c.cx), cy = hn::Set(d, c.cy);
  const auto near = hn::Set(d, c.near), far = hn::Set(d, c.far), zero = hn::Zero(d), half = hn::Set(d, 0.5f),
             minus_half = hn::Set(d, -0.5f);
  const auto Wf = hn::Set(d, static_cast<float>(c.W)), Hf = hn::Set(d, static_cast<float>(c.H));
  const auto W = hn::Set(di, c.W), none = hn::Set(di, -1), three = hn::Set(di, 3);
  std::size_t k = 0;
  for (; k + N <= count; k += N) {
    // Element offsets of x (indices below INT32_MAX / 3: the caller checks).
    const auto i = hn::BitCast(di, hn::LoadU(hn::RebindToUnsigned<decltype(d)>(), index + k));
    const auto ix = hn::Mul(i, three);
    hn::Vec<decltype(d)> x, y, z, nx, ny, nz;
    ToCamera(d, p, position, normal, ix, SlotRun(i), x, y, z, nx, ny, nz);
    auto ok = hn::And(hn::Ge(z, near), hn::Le(z, far));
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

void ProjectDiscs(const PointProjection& c, float max_r, const float* position, const float* normal, const float* radius,
                  const std::uint32_t* index, std::size_t count, const DiscBoxes& out) {
  const PointProjection p = c;  // a local: the stores cannot alias it
  const hn::ScalableTag<float> d;
  const hn::RebindToSigned<decltype(d)> di;
  const std::size_t N = hn::Lanes(d);
  const auto fx = hn::Set(d, c.fx), fy = hn::Set(d, c.fy), cx = hn::Set(d, c.cx), cy = hn::Set(d, c.cy);
  const auto near = hn::Set(d, c.near), far = hn::Set(d, c.far), zero = hn::Zero(d), rmax = hn::Set(d, max_r);
  const auto Wf = hn::Set(d, static_cast<float>(c.W)), Hf = hn::Set(d, static_cast<float>(c.H)),
             last_u = hn::Set(d, static_cast<float>(c.W) - 1.0f), last_v = hn::Set(d, static_cast<float>(c.H) - 1.0f),
             fminus_one = hn::Set(d, -1.0f);
  const auto three = hn::Set(di, 3), izero = hn::Zero(di), minus_one = hn::Set(di, -1);
  std::size_t k = 0;
  for (; k + N <= count; k += N) {
    const auto i = hn::BitCast(di, hn::LoadU(hn::RebindToUnsigned<decltype(d)>(), index + k));
    // Element offsets of x (indices below INT32_MAX / 3: the caller checks).
    const auto ix = hn::Mul(i, three);
    hn::Vec<decltype(d)> x, y, z, nx, ny, nz;
    const std::int64_t run = SlotRun(i);
    ToCamera(d, p, position, normal, ix, run, x, y, z, nx, ny, nz);
    hn::StoreU(x, d, out.c[0] + k);
    hn::StoreU(y, d, out.c[1] + k);
    hn::StoreU(z, d, out.c[2] + k);
    hn::StoreU(nx, d, out.n[0] + k);
    hn::StoreU(ny, d, out.n[1] + k);
    hn::StoreU(nz, d, out.n[2] + k);
    const auto facing = hn::Add(hn::Mul(nx, x), hn::Add(hn::Mul(ny, y), hn::Mul(nz, z)));
    const auto ok = hn::And(hn::And(hn::Ge(z, near), hn::Le(z, far)), hn::Lt(facing, zero));
    // Refused lanes may divide by zero or below; they are zeroed before the
    // conversions (none overflows) and their boxes set empty.
    const auto r = run >= 0 ? hn::LoadU(d, radius + run) : hn::GatherIndex(d, radius, i);
    const auto u = hn::Add(hn::Div(hn::Mul(fx, x), z), cx), v = hn::Add(hn::Div(hn::Mul(fy, y), z), cy);
    const auto rp = hn::Min(rmax, hn::Div(hn::Mul(r, fx), z));
    const auto u0 = hn::Min(Wf, hn::Max(zero, hn::Ceil(hn::Sub(u, rp))));
    const auto u1 = hn::Max(fminus_one, hn::Min(last_u, hn::Floor(hn::Add(u, rp))));
    const auto v0 = hn::Min(Hf, hn::Max(zero, hn::Ceil(hn::Sub(v, rp))));
    const auto v1 = hn::Max(fminus_one, hn::Min(last_v, hn::Floor(hn::Add(v, rp))));
    const auto oki = hn::RebindMask(di, ok);
    hn::StoreU(hn::IfThenElse(oki, hn::ConvertTo(di, hn::IfThenElseZero(ok, u0)), izero), di, out.u0 + k);
    hn::StoreU(hn::IfThenElse(oki, hn::ConvertTo(di, hn::IfThenElseZero(ok, u1)), minus_one), di, out.u1 + k);
    hn::StoreU(hn::IfThenElse(oki, hn::ConvertTo(di, hn::IfThenElseZero(ok, v0)), izero), di, out.v0 + k);
    hn::StoreU(hn::IfThenElse(oki, hn::ConvertTo(di, hn::IfThenElseZero(ok, v1)), minus_one), di, out.v1 + k);
  }
  for (; k < count; ++k) {
    const std::size_t j = index[k];
    projectDisc(c, max_r, position + 3 * j, normal + 3 * j, radius[j], out, k);
  }
}

}  // namespace HWY_NAMESPACE
}  // namespace instamap::map::detail
HWY_AFTER_NAMESPACE();

#if HWY_ONCE
namespace instamap::map::detail {
HWY_EXPORT(ProjectPoints);
HWY_EXPORT(ProjectDiscs);
void projectPointsSimd(const PointProjection& c, const float* position, const float* normal, const std::uint32_t* index,
                       std::size_t count, std::int32_t* pixel, float* depth) {
  HWY_DYNAMIC_DISPATCH(ProjectPoints)(c, position, normal, index, count, pixel, depth);
}
void projectDiscsSimd(const PointProjection& c, float max_r, const float* position, const float* normal,
                      const float* radius, const std::uint32_t* index, std::size_t count, const DiscBoxes& out) {
  HWY_DYNAMIC_DISPATCH(ProjectDiscs)(c, max_r, position, normal, radius, index, count, out);
}
}  // namespace instamap::map::detail
#endif
