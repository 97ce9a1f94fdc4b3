#include "instamap/tracking/joint_tracker.hpp"

#include <Eigen/Cholesky>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include "instamap/core/se3.hpp"
#include "instamap/tracking/residuals.hpp"
#include "instamap/util/simd.hpp"
#include "../util/row_chunks.hpp"
#include "gauss_newton_kernel.hpp"

namespace instamap::tracking {
namespace detail {
namespace {

/// Adds w J^T J and w J^T r: the same weight w for both (a published
/// implementation weighted JtJ by w^2 but Jtr by w).
inline void accumulate(double* acc, const Jacobian& J, double r, double w) {
  int k = 0;
  for (int i = 0; i < 6; ++i)
    for (int j = i; j < 6; ++j) acc[k++] += w * J[i] * J[j];
  for (int i = 0; i < 6; ++i) acc[21 + i] += w * J[i] * r;
}

/// Bilinear sample of a dense float plane; false when outside.
inline bool bilinear(const float* img, int cols, int rows, double x, double y, double& out) {
  if (x < 0 || y < 0 || x >= cols - 1 || y >= rows - 1) return false;
  const int x0 = static_cast<int>(x), y0 = static_cast<int>(y);
  const double ax = x - x0, ay = y - y0;
  const float* r0 = img + static_cast<std::ptrdiff_t>(y0) * cols;
  const float* r1 = r0 + cols;
  const double a = r0[x0], b = r0[x0 + 1], c = r1[x0], d = r1[x0 + 1];
  out = (1 - ay) * ((1 - ax) * a + ax * b) + ay * ((1 - ax) * c + ax * d);
  return true;
}

inline Eigen::Vector3d load3(const float* p) { return {p[0], p[1], p[2]}; }

}  // namespace

void accumulatePixel(const GaussNewtonInputs& in, int u, int v, double* acc) {
  const std::ptrdiff_t i = static_cast<std::ptrdiff_t>(v) * in.width + u;
  const float* vl = in.live_vertex + 3 * i;
  if (std::isnan(vl[0])) return;
  const Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>> R(in.R), R_cw(in.R_cw);
  const Eigen::Map<const Eigen::Vector3d> t(in.t), t_cw(in.t_cw);
  const Eigen::Vector3d p = R * load3(vl) + t;  // live point, world
  const Eigen::Vector3d pc = R_cw * p + t_cw;    // in the model camera
  if (pc.z() <= 0.0) return;
  const double x = in.fx * pc.x() / pc.z() + in.cx, y = in.fy * pc.y() / pc.z() + in.cy;
  if (x < -0.5 || y < -0.5) return;
  // Nearest pixel; x + 0.5 >= 0 here, so truncation rounds (std::lround is a libm call).
  const int mu = static_cast<int>(x + 0.5), mv = static_cast<int>(y + 0.5);
  const int MW = in.model_width, MH = in.model_height;
  if (mu >= MW || mv >= MH) return;
  const std::ptrdiff_t m = static_cast<std::ptrdiff_t>(mv) * MW + mu;
  // Eq. (2): point-to-plane ICP with projective data association.
  const float* vm = in.model_vertex + 3 * m;
  const float* nl = in.live_normal + 3 * i;
  if (!std::isnan(vm[0]) && !std::isnan(nl[0])) {
    const Eigen::Vector3d vmd = load3(vm), nmd = load3(in.model_normal + 3 * m);
    const Eigen::Vector3d nlw = R * load3(nl);
    if ((p - vmd).squaredNorm() < in.max_d2 && nlw.dot(nmd) > in.min_cos) {
      Jacobian J;
      const double r = icpResidual(p, vmd, nmd, J);
      if (in.w_icp > 0.0) accumulate(acc, J, r, in.w_icp);
      acc[kIcpSq] += r * r;
      acc[kIcpN] += 1;
    }
  }
  // Eq. (4): photometric error against the predicted model intensity.
  if (in.w_rgb <= 0.0) return;
  const float* md = in.model_depth;
  if (md[m] <= 0.0f || std::abs(static_cast<double>(md[m]) - pc.z()) > in.depth_gate) return;
  // The model image must be filled around the sample (no gradient across holes).
  if (mu < 1 || mv < 1 || mu >= MW - 1 || mv >= MH - 1 || md[m - 1] <= 0.0f || md[m + 1] <= 0.0f || md[m - MW] <= 0.0f ||
      md[m + MW] <= 0.0f)
    return;
  double im, gx, gy;
  if (!bilinear(in.model_intensity, MW, MH, x, y, im) || !bilinear(in.model_grad_x, MW, MH, x, y, gx) ||
      !bilinear(in.model_grad_y, MW, MH, x, y, gy))
    return;
  if (gx * gx + gy * gy < in.min_g2) return;
  const double r = im - static_cast<double>(in.live_intensity[i]);
  const Intrinsics K{in.fx, in.fy, in.cx, in.cy};
  const Jacobian J = photometricJacobian(p, R_cw, t_cw, K, gx, gy);
  accumulate(acc, J, r, in.w_rgb * huberWeight(r, in.huber_k));
  acc[kRgbSq] += r * r;
  acc[kRgbN] += 1;
}

}  // namespace detail

namespace {

const float* plane(const cv::Mat& m, int type, const char* what) {
  if (m.type() != type || !m.isContinuous()) throw std::invalid_argument(std::string("JointTracker: ") + what + " is not a dense plane of the expected type");
  return m.ptr<float>();
}

}  // namespace

namespace detail {

GaussNewtonInputs gaussNewtonInputs(const TrackerConfig& config, const preprocess::Level& live,
                                    const map::ModelLevel& model, const Pose& model_pose, const Pose& T, double w_rgb,
                                    double rgb_sigma, double w_icp) {
  GaussNewtonInputs in{};
  in.live_vertex = plane(live.vertex, CV_32FC3, "live vertex map");
  in.live_normal = plane(live.normal, CV_32FC3, "live normal map");
  in.live_intensity = plane(live.intensity, CV_32F, "live intensity");
  in.width = live.vertex.cols;
  in.height = live.vertex.rows;
  in.model_vertex = plane(model.vertex, CV_32FC3, "model vertex map");
  in.model_normal = plane(model.normal, CV_32FC3, "model normal map");
  in.model_depth = plane(model.depth, CV_32F, "model depth");
  const bool use_rgb = w_rgb > 0.0;
  if (use_rgb) {
    in.model_intensity = plane(model.intensity, CV_32F, "model intensity");
    in.model_grad_x = plane(model.grad_x, CV_32F, "model gradient x");
    in.model_grad_y = plane(model.grad_y, CV_32F, "model gradient y");
  }
  in.model_width = model.vertex.cols;
  in.model_height = model.vertex.rows;
  const Eigen::Matrix3d R_cw = model_pose.linear().transpose();
  const Eigen::Vector3d t_cw = -R_cw * model_pose.translation();
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) {
      in.R[3 * r + c] = T.linear()(r, c);
      in.R_cw[3 * r + c] = R_cw(r, c);
    }
    in.t[r] = T.translation()[r];
    in.t_cw[r] = t_cw[r];
  }
  in.fx = live.K.fx;
  in.fy = live.K.fy;
  in.cx = live.K.cx;
  in.cy = live.K.cy;
  in.max_d2 = config.icp_max_distance * config.icp_max_distance;
  in.min_cos = std::cos(config.icp_max_angle_deg * M_PI / 180.0);
  in.min_g2 = config.rgb_min_gradient * config.rgb_min_gradient;
  in.huber_k = config.rgb_huber_k * rgb_sigma;
  in.depth_gate = config.rgb_depth_gate;
  in.w_icp = w_icp;
  in.w_rgb = use_rgb ? w_rgb : 0.0;
  return in;
}

}  // namespace detail

bool levelStops(double step, double last_step, const TrackerConfig& config) {
  if (step < config.convergence) return true;
  return config.stall_ratio > 0.0 && step < config.stall_below && step >= config.stall_ratio * last_step;
}

void JointTracker::buildSystem(const preprocess::Level& live, const map::ModelLevel& model, const Pose& model_pose,
                               const Pose& T, double w_rgb, double rgb_sigma, Eigen::Matrix<double, 6, 6>& A,
                               Eigen::Matrix<double, 6, 1>& b, std::size_t& icp_n, std::size_t& rgb_n, double& icp_sq,
                               double& rgb_sq, double w_icp) const {
  using detail::kAcc;
  const detail::GaussNewtonInputs in = detail::gaussNewtonInputs(config_, live, model, model_pose, T, w_rgb, rgb_sigma, w_icp);
  const int W = in.width, H = in.height;
  const bool vectorised = config_.simd && simd::enabled();
  double acc[kAcc] = {0};

#pragma omp parallel for reduction(+ : acc[:kAcc]) schedule(static, util::kRowChunk)
  for (int v = 0; v < H; ++v) {
    const int done = vectorised ? detail::accumulateRowSimd(in, v, acc) : 0;
    for (int u = done; u < W; ++u) detail::accumulatePixel(in, u, v, acc);
  }
  int k = 0;
  for (int i = 0; i < 6; ++i)
    for (int j = i; j < 6; ++j) {
      A(i, j) = acc[k];
      A(j, i) = acc[k];
      ++k;
    }
  for (int i = 0; i < 6; ++i) b[i] = acc[21 + i];
  icp_sq = acc[detail::kIcpSq];
  rgb_sq = acc[detail::kRgbSq];
  icp_n = static_cast<std::size_t>(acc[detail::kIcpN]);
  rgb_n = static_cast<std::size_t>(acc[detail::kRgbN]);
}

TrackResult JointTracker::track(const preprocess::FramePyramid& live, const map::RenderedModel& model,
                                const Pose& guess, double w_rgb, double w_icp) const {
  TrackResult res;
  Pose T = guess;
  double sigma = config_.rgb_initial_sigma;
  std::size_t icp_n = 0, rgb_n = 0;
  double icp_sq = 0, rgb_sq = 0;
  for (int l = preprocess::kLevels - 1; l >= 0; --l) {
    const auto L = static_cast<std::size_t>(l);
    double last_step = std::numeric_limits<double>::infinity();
    for (int it = 0; it < config_.iterations[L]; ++it) {
      Eigen::Matrix<double, 6, 6> A;
      Eigen::Matrix<double, 6, 1> b;
      buildSystem(live.levels[L], model.levels[L], model.pose, T, w_rgb, sigma, A, b, icp_n, rgb_n, icp_sq, rgb_sq, w_icp);
      ++res.iterations;
      if (l == 0) res.information = A;
      if ((w_icp > 0.0 ? icp_n : 0) + rgb_n < 12) break;  // nothing to align at this level
      // Robust scale from the RMS of this iteration's residuals (not from their count).
      if (rgb_n > 0) sigma = std::max(1e-3, std::sqrt(rgb_sq / static_cast<double>(rgb_n)));
      const Eigen::LDLT<Eigen::Matrix<double, 6, 6>> ldlt(A);
      if (ldlt.info() != Eigen::Success || !ldlt.isPositive() || ldlt.vectorD().minCoeff() <= 1e-12 * A.trace()) {
        res.lost = true;
        res.reason = "degenerate system";
        res.pose = guess;
        return res;
      }
      const Vector6d xi = ldlt.solve(-b);
      if (!xi.allFinite()) {
        res.lost = true;
        res.reason = "non-finite update";
        res.pose = guess;
        return res;
      }
      T = orthonormalized(expSE3(xi) * T);  // Eq. (6): left update
      const double step = xi.norm();
      if (levelStops(step, last_step, config_)) break;
      last_step = step;
    }
  }
  res.icp_inliers = icp_n;
  res.rgb_inliers = rgb_n;
  res.icp_rmse = icp_n ? std::sqrt(icp_sq / static_cast<double>(icp_n)) : 0.0;
  res.rgb_rmse = rgb_n ? std::sqrt(rgb_sq / static_cast<double>(rgb_n)) : 0.0;
  const double pixels = static_cast<double>(live.levels[0].vertex.total());
  const Pose step = model.pose.inverse() * T;
  if (static_cast<double>(icp_n) < config_.min_inlier_fraction * pixels) {
    res.lost = true;
    res.reason = "too few ICP inliers (" + std::to_string(icp_n) + ")";
  } else if (step.translation().norm() > config_.max_translation ||
             rotationAngle(step) > config_.max_rotation_deg * M_PI / 180.0) {
    res.lost = true;
    res.reason = "implausible jump";
  }
  res.pose = res.lost ? guess : T;
  if (!res.lost) {
    constexpr std::size_t kLevel = 1;
    res.behind_model = countBehindModel(live.levels[kLevel], model.levels[kLevel], model.pose, T,
                                        static_cast<float>(config_.behind_margin))
                           .fraction();
  }
  return res;
}

}  // namespace instamap::tracking
