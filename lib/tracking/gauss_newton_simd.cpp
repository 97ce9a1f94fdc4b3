// Highway SIMD rows of the joint tracker's Gauss-Newton system: the same
// terms as detail::accumulatePixel (joint_tracker.cpp), in float lanes,
// summed per row in float and added to the system in double. Compiled once
// per Highway target; HWY_DYNAMIC_DISPATCH picks the best at run time.
#undef HWY_TARGET_INCLUDE
#define HWY_TARGET_INCLUDE "tracking/gauss_newton_simd.cpp"
#include <hwy/foreach_target.h>  // IWYU pragma: keep
#include <hwy/highway.h>

#include "gauss_newton_kernel.hpp"

HWY_BEFORE_NAMESPACE();
namespace instamap::tracking::detail {
namespace HWY_NAMESPACE {
namespace hn = hwy::HWY_NAMESPACE;

int RowSystem(const GaussNewtonInputs& in, int v, double* acc) {
  const hn::ScalableTag<float> d;
  const hn::RebindToSigned<decltype(d)> di;
  using V = hn::Vec<decltype(d)>;
  const int N = static_cast<int>(hn::Lanes(d));
  const int W = in.width, n = W - W % N;
  if (n == 0) return 0;
  const int MW = in.model_width, MH = in.model_height;
  auto S = [&](double x) { return hn::Set(d, static_cast<float>(x)); };
  const V r00 = S(in.R[0]), r01 = S(in.R[1]), r02 = S(in.R[2]), r10 = S(in.R[3]), r11 = S(in.R[4]), r12 = S(in.R[5]),
          r20 = S(in.R[6]), r21 = S(in.R[7]), r22 = S(in.R[8]);
  const V t0 = S(in.t[0]), t1 = S(in.t[1]), t2 = S(in.t[2]);
  const V c00 = S(in.R_cw[0]), c01 = S(in.R_cw[1]), c02 = S(in.R_cw[2]), c10 = S(in.R_cw[3]), c11 = S(in.R_cw[4]),
          c12 = S(in.R_cw[5]), c20 = S(in.R_cw[6]), c21 = S(in.R_cw[7]), c22 = S(in.R_cw[8]);
  const V s0 = S(in.t_cw[0]), s1 = S(in.t_cw[1]), s2 = S(in.t_cw[2]);
  const V fx = S(in.fx), fy = S(in.fy), cx = S(in.cx), cy = S(in.cy);
  const V zero = hn::Zero(d), one = hn::Set(d, 1.0f), half = hn::Set(d, 0.5f), minus_half = hn::Set(d, -0.5f);
  const V max_d2 = S(in.max_d2), min_cos = S(in.min_cos), min_g2 = S(in.min_g2), huber_k = S(in.huber_k);
  const V gate = S(in.depth_gate), w_icp = S(in.w_icp), w_rgb = S(in.w_rgb);
  const V mw_lim = hn::Set(d, static_cast<float>(MW) - 0.5f), mh_lim = hn::Set(d, static_cast<float>(MH) - 0.5f);
  const V bil_x = hn::Set(d, static_cast<float>(MW - 1)), bil_y = hn::Set(d, static_cast<float>(MH - 1));
  const auto MWi = hn::Set(di, MW), three = hn::Set(di, 3), onei = hn::Set(di, 1);
  const auto zeroi = hn::Zero(di), mu_end = hn::Set(di, MW - 1), mv_end = hn::Set(di, MH - 1);
  const bool use_icp = in.w_icp > 0.0, use_rgb = in.w_rgb > 0.0;
  const auto iota = hn::Iota(di, 0);
  const int model_pixels = MW * MH;
  // Consecutive live pixels mostly land on consecutive model pixels (the
  // camera moves little between frames). When the lanes `used` index a run
  // base, base + 1, ... with room for the taps either side (`margin` pixels
  // before, `margin` + N after), contiguous loads replace the gathers: the
  // used lanes get the same values, the others are masked out as before.
  // Returns the run's base, or -1 when the lanes do not form one.
  auto runBase = [&](hn::Mask<decltype(d)> used, decltype(hn::Set(di, 0)) idx, int margin) {
    if (in.gather_only) return -1;
    const intptr_t first = hn::FindFirstTrue(d, used);
    if (first < 0) return -1;
    const int base = hn::ExtractLane(idx, static_cast<std::size_t>(first)) - static_cast<int>(first);
    if (base - margin < 0 || base + N + margin > model_pixels) return -1;
    const auto on_run = hn::Eq(idx, hn::Add(hn::Set(di, base), iota));
    return hn::AllTrue(di, hn::Or(hn::Not(hn::RebindMask(di, used)), on_run)) ? base : -1;
  };

  V a[kAcc];
  for (V& x : a) x = zero;
  // w J^T J (upper triangle) and w J^T r; J and r are zero on masked lanes.
  auto add = [&](const V (&J)[6], V r, V w) {
    int k = 0;
    for (int i = 0; i < 6; ++i) {
      const V wJ = hn::Mul(w, J[i]);
      for (int j = i; j < 6; ++j) a[k] = hn::MulAdd(wJ, J[j], a[k]), ++k;
      a[21 + i] = hn::MulAdd(wJ, r, a[21 + i]);
    }
  };
  // J = [g, p x g] for a world-frame gradient g (Eqs. 2 and 4 share this
  // form: g is the model normal for ICP, dr/dp for the photometric term),
  // zero on masked lanes.
  auto pointJacobian = [&](hn::Mask<decltype(d)> ok, V px, V py, V pz, V gx, V gy, V gz, V (&J)[6]) {
    J[0] = hn::IfThenElseZero(ok, gx);
    J[1] = hn::IfThenElseZero(ok, gy);
    J[2] = hn::IfThenElseZero(ok, gz);
    J[3] = hn::IfThenElseZero(ok, hn::Sub(hn::Mul(py, gz), hn::Mul(pz, gy)));
    J[4] = hn::IfThenElseZero(ok, hn::Sub(hn::Mul(pz, gx), hn::Mul(px, gz)));
    J[5] = hn::IfThenElseZero(ok, hn::Sub(hn::Mul(px, gy), hn::Mul(py, gx)));
  };
  auto bilinear = [&](const float* img, decltype(hn::Set(di, 0)) i00, int run, V ax, V ay) {
    V p00, p01, p10, p11;
    if (run >= 0) {
      p00 = hn::LoadU(d, img + run);
      p01 = hn::LoadU(d, img + run + 1);
      p10 = hn::LoadU(d, img + run + MW);
      p11 = hn::LoadU(d, img + run + MW + 1);
    } else {
      p00 = hn::GatherIndex(d, img, i00);
      p01 = hn::GatherIndex(d, img, hn::Add(i00, onei));
      p10 = hn::GatherIndex(d, img, hn::Add(i00, MWi));
      p11 = hn::GatherIndex(d, img, hn::Add(hn::Add(i00, MWi), onei));
    }
    const V top = hn::MulAdd(ax, hn::Sub(p01, p00), p00), bottom = hn::MulAdd(ax, hn::Sub(p11, p10), p10);
    return hn::MulAdd(ay, hn::Sub(bottom, top), top);
  };

  const std::ptrdiff_t row = static_cast<std::ptrdiff_t>(v) * W;
  for (int u = 0; u < n; u += N) {
    V vx, vy, vz;
    hn::LoadInterleaved3(d, in.live_vertex + 3 * (row + u), vx, vy, vz);
    auto valid = hn::Not(hn::IsNaN(vx));
    if (hn::AllFalse(d, valid)) continue;
    // Live point in the world and in the model camera.
    const V px = hn::MulAdd(r00, vx, hn::MulAdd(r01, vy, hn::MulAdd(r02, vz, t0)));
    const V py = hn::MulAdd(r10, vx, hn::MulAdd(r11, vy, hn::MulAdd(r12, vz, t1)));
    const V pz = hn::MulAdd(r20, vx, hn::MulAdd(r21, vy, hn::MulAdd(r22, vz, t2)));
    const V qx = hn::MulAdd(c00, px, hn::MulAdd(c01, py, hn::MulAdd(c02, pz, s0)));
    const V qy = hn::MulAdd(c10, px, hn::MulAdd(c11, py, hn::MulAdd(c12, pz, s1)));
    const V qz = hn::MulAdd(c20, px, hn::MulAdd(c21, py, hn::MulAdd(c22, pz, s2)));
    valid = hn::And(valid, hn::Gt(qz, zero));
    const V iz = hn::Div(one, hn::IfThenElse(valid, qz, one));
    const V x = hn::MulAdd(hn::Mul(fx, qx), iz, cx), y = hn::MulAdd(hn::Mul(fy, qy), iz, cy);
    // Nearest model pixel (the reference's x >= -0.5 and round(x) < MW).
    valid = hn::And(valid, hn::And(hn::Ge(x, minus_half), hn::Ge(y, minus_half)));
    valid = hn::And(valid, hn::And(hn::Lt(x, mw_lim), hn::Lt(y, mh_lim)));
    if (hn::AllFalse(d, valid)) continue;
    const auto vi = hn::RebindMask(di, valid);
    const auto mu = hn::IfThenElseZero(vi, hn::ConvertTo(di, hn::IfThenElseZero(valid, hn::Add(x, half))));
    const auto mv = hn::IfThenElseZero(vi, hn::ConvertTo(di, hn::IfThenElseZero(valid, hn::Add(y, half))));
    const auto m = hn::Add(hn::Mul(mv, MWi), mu);
    // The model pixels' run, with room for the depth taps a row up and down.
    const int m_run = runBase(valid, m, MW + 1);

    // Eq. (2): point-to-plane ICP with projective data association.
    {
      V vmx, vmy, vmz, nmx, nmy, nmz;
      if (m_run >= 0) {
        hn::LoadInterleaved3(d, in.model_vertex + 3 * static_cast<std::ptrdiff_t>(m_run), vmx, vmy, vmz);
        hn::LoadInterleaved3(d, in.model_normal + 3 * static_cast<std::ptrdiff_t>(m_run), nmx, nmy, nmz);
      } else {
        const auto m3 = hn::Mul(m, three);
        vmx = hn::GatherIndex(d, in.model_vertex, m3);
        vmy = hn::GatherIndex(d, in.model_vertex, hn::Add(m3, onei));
        vmz = hn::GatherIndex(d, in.model_vertex, hn::Add(m3, hn::Set(di, 2)));
        nmx = hn::GatherIndex(d, in.model_normal, m3);
        nmy = hn::GatherIndex(d, in.model_normal, hn::Add(m3, onei));
        nmz = hn::GatherIndex(d, in.model_normal, hn::Add(m3, hn::Set(di, 2)));
      }
      V nx, ny, nz;
      hn::LoadInterleaved3(d, in.live_normal + 3 * (row + u), nx, ny, nz);
      auto ok = hn::And(valid, hn::And(hn::Not(hn::IsNaN(vmx)), hn::Not(hn::IsNaN(nx))));
      const V dx = hn::Sub(px, vmx), dy = hn::Sub(py, vmy), dz = hn::Sub(pz, vmz);
      const V d2 = hn::MulAdd(dx, dx, hn::MulAdd(dy, dy, hn::Mul(dz, dz)));
      const V nwx = hn::MulAdd(r00, nx, hn::MulAdd(r01, ny, hn::Mul(r02, nz)));
      const V nwy = hn::MulAdd(r10, nx, hn::MulAdd(r11, ny, hn::Mul(r12, nz)));
      const V nwz = hn::MulAdd(r20, nx, hn::MulAdd(r21, ny, hn::Mul(r22, nz)));
      const V cosang = hn::MulAdd(nwx, nmx, hn::MulAdd(nwy, nmy, hn::Mul(nwz, nmz)));
      ok = hn::And(ok, hn::And(hn::Lt(d2, max_d2), hn::Gt(cosang, min_cos)));
      if (!hn::AllFalse(d, ok)) {
        const V r = hn::IfThenElseZero(ok, hn::MulAdd(nmx, dx, hn::MulAdd(nmy, dy, hn::Mul(nmz, dz))));
        if (use_icp) {
          V J[6];
          pointJacobian(ok, px, py, pz, nmx, nmy, nmz, J);
          add(J, r, w_icp);
        }
        a[kIcpSq] = hn::MulAdd(r, r, a[kIcpSq]);
        a[kIcpN] = hn::Add(a[kIcpN], hn::IfThenElseZero(ok, one));
      }
    }

    // Eq. (4): photometric error against the predicted model intensity.
    if (!use_rgb) continue;
    const V md = m_run >= 0 ? hn::LoadU(d, in.model_depth + m_run) : hn::GatherIndex(d, in.model_depth, m);
    auto ok = hn::And(valid, hn::And(hn::Gt(md, zero), hn::Le(hn::Abs(hn::Sub(md, qz)), gate)));
    // The model image must be filled around the sample (no gradient across holes).
    ok = hn::And(ok, hn::RebindMask(d, hn::And(hn::And(hn::Gt(mu, zeroi), hn::Gt(mv, zeroi)),
                                              hn::And(hn::Lt(mu, mu_end), hn::Lt(mv, mv_end)))));
    if (hn::AllFalse(d, ok)) continue;
    {
      V dl, dr, du, dd;
      if (m_run >= 0) {
        const float* md0 = in.model_depth + m_run;
        dl = hn::LoadU(d, md0 - 1);
        dr = hn::LoadU(d, md0 + 1);
        du = hn::LoadU(d, md0 - MW);
        dd = hn::LoadU(d, md0 + MW);
      } else {
        // Neighbour indices only on lanes inside the border (others read pixel 0).
        const auto inside = hn::RebindMask(di, ok);
        const auto left = hn::IfThenElseZero(inside, hn::Sub(m, onei)), right = hn::IfThenElseZero(inside, hn::Add(m, onei));
        const auto up = hn::IfThenElseZero(inside, hn::Sub(m, MWi)), down = hn::IfThenElseZero(inside, hn::Add(m, MWi));
        dl = hn::GatherIndex(d, in.model_depth, left);
        dr = hn::GatherIndex(d, in.model_depth, right);
        du = hn::GatherIndex(d, in.model_depth, up);
        dd = hn::GatherIndex(d, in.model_depth, down);
      }
      ok = hn::And(ok, hn::And(hn::And(hn::Gt(dl, zero), hn::Gt(dr, zero)), hn::And(hn::Gt(du, zero), hn::Gt(dd, zero))));
    }
    // Bilinear samples need x in [0, MW - 1) and y in [0, MH - 1).
    ok = hn::And(ok, hn::And(hn::And(hn::Ge(x, zero), hn::Ge(y, zero)), hn::And(hn::Lt(x, bil_x), hn::Lt(y, bil_y))));
    if (hn::AllFalse(d, ok)) continue;
    const auto oki = hn::RebindMask(di, ok);
    const V xs = hn::IfThenElseZero(ok, x), ys = hn::IfThenElseZero(ok, y);
    const auto x0 = hn::ConvertTo(di, xs), y0 = hn::ConvertTo(di, ys);
    const V ax = hn::Sub(xs, hn::ConvertTo(d, x0)), ay = hn::Sub(ys, hn::ConvertTo(d, y0));
    const auto i00 = hn::IfThenElseZero(oki, hn::Add(hn::Mul(y0, MWi), x0));
    // The bilinear taps' run: room for the pixel right and the row down.
    const int i_run = runBase(ok, i00, MW + 1);
    const V im = bilinear(in.model_intensity, i00, i_run, ax, ay);
    const V gx = bilinear(in.model_grad_x, i00, i_run, ax, ay);
    const V gy = bilinear(in.model_grad_y, i00, i_run, ax, ay);
    ok = hn::And(ok, hn::Ge(hn::MulAdd(gx, gx, hn::Mul(gy, gy)), min_g2));
    if (hn::AllFalse(d, ok)) continue;
    const V il = hn::LoadU(d, in.live_intensity + row + u);
    const V r = hn::IfThenElseZero(ok, hn::Sub(im, il));
    // g . dpi/dp_c, then through R_cw to the world (photometricJacobian).
    const V gpx = hn::Mul(hn::Mul(gx, fx), iz), gpy = hn::Mul(hn::Mul(gy, fy), iz);
    const V gpz = hn::Neg(hn::Mul(hn::MulAdd(hn::Mul(gx, fx), qx, hn::Mul(hn::Mul(gy, fy), qy)), hn::Mul(iz, iz)));
    const V ax_ = hn::MulAdd(gpx, c00, hn::MulAdd(gpy, c10, hn::Mul(gpz, c20)));
    const V ay_ = hn::MulAdd(gpx, c01, hn::MulAdd(gpy, c11, hn::Mul(gpz, c21)));
    const V az_ = hn::MulAdd(gpx, c02, hn::MulAdd(gpy, c12, hn::Mul(gpz, c22)));
    V J[6];
    pointJacobian(ok, px, py, pz, ax_, ay_, az_, J);
    // Huber: 1 inside k, k / |r| outside.
    const V ar = hn::Abs(r);
    const V huber = hn::IfThenElse(hn::Le(ar, huber_k), one, hn::Div(huber_k, hn::Max(ar, huber_k)));
    add(J, r, hn::Mul(w_rgb, huber));
    a[kRgbSq] = hn::MulAdd(r, r, a[kRgbSq]);
    a[kRgbN] = hn::Add(a[kRgbN], hn::IfThenElseZero(ok, one));
  }
  HWY_ALIGN float lanes[hn::MaxLanes(d)];
  for (int k = 0; k < kAcc; ++k) {
    hn::Store(a[k], d, lanes);
    double s = 0.0;
    for (int l = 0; l < N; ++l) s += static_cast<double>(lanes[l]);
    acc[k] += s;
  }
  return n;
}

}  // namespace HWY_NAMESPACE
}  // namespace instamap::tracking::detail
HWY_AFTER_NAMESPACE();

#if HWY_ONCE
namespace instamap::tracking::detail {
HWY_EXPORT(RowSystem);
int accumulateRowSimd(const GaussNewtonInputs& in, int v, double* acc) { return HWY_DYNAMIC_DISPATCH(RowSystem)(in, v, acc); }
}  // namespace instamap::tracking::detail
#endif
