#include "instamap/tracking/joint_tracker.hpp"

#include <Eigen/Cholesky>
#include <cmath>

#include "instamap/core/se3.hpp"
#include "instamap/tracking/residuals.hpp"

namespace instamap::tracking {
namespace {

constexpr int kAcc = 21 + 6 + 4;  // JtJ upper triangle, Jtr, icp_sq, rgb_sq, icp_n, rgb_n

/// Adds w J^T J and w J^T r: the same weight w for both (a published
/// implementation weighted JtJ by w^2 but Jtr by w).
inline void accumulate(double* acc, const Jacobian& J, double r, double w) {
  int k = 0;
  for (int i = 0; i < 6; ++i)
    for (int j = i; j < 6; ++j) acc[k++] += w * J[i] * J[j];
  for (int i = 0; i < 6; ++i) acc[21 + i] += w * J[i] * r;
}

/// Bilinear sample of a CV_32F image; false when outside.
inline bool bilinear(const cv::Mat& img, double x, double y, double& out) {
  if (x < 0 || y < 0 || x >= img.cols - 1 || y >= img.rows - 1) return false;
  const int x0 = static_cast<int>(x), y0 = static_cast<int>(y);
  const double ax = x - x0, ay = y - y0;
  const float* r0 = img.ptr<float>(y0);
  const float* r1 = img.ptr<float>(y0 + 1);
  const double a = r0[x0], b = r0[x0 + 1], c = r1[x0], d = r1[x0 + 1];
  out = (1 - ay) * ((1 - ax) * a + ax * b) + ay * ((1 - ax) * c + ax * d);
  return true;
}

}  // namespace

void JointTracker::buildSystem(const preprocess::Level& live, const map::ModelLevel& model, const Pose& model_pose,
                               const Pose& T, double w_rgb, double rgb_sigma, Eigen::Matrix<double, 6, 6>& A,
                               Eigen::Matrix<double, 6, 1>& b, std::size_t& icp_n, std::size_t& rgb_n, double& icp_sq,
                               double& rgb_sq, double w_icp) const {
  const Eigen::Matrix3d R = T.linear();
  const Eigen::Vector3d t = T.translation();
  const Eigen::Matrix3d R_cw = model_pose.linear().transpose();
  const Eigen::Vector3d t_cw = -R_cw * model_pose.translation();
  const Intrinsics& K = live.K;
  const double max_d2 = config_.icp_max_distance * config_.icp_max_distance;
  const double min_cos = std::cos(config_.icp_max_angle_deg * M_PI / 180.0);
  const double min_g2 = config_.rgb_min_gradient * config_.rgb_min_gradient;
  const double huber_k = config_.rgb_huber_k * rgb_sigma;
  const bool use_rgb = w_rgb > 0.0;
  const int W = live.vertex.cols, H = live.vertex.rows;
  const int MW = model.vertex.cols, MH = model.vertex.rows;
  double acc[kAcc] = {0};

#pragma omp parallel for reduction(+ : acc[:kAcc]) schedule(static)
  for (int v = 0; v < H; ++v) {
    const auto* vrow = live.vertex.ptr<cv::Vec3f>(v);
    const auto* nrow = live.normal.ptr<cv::Vec3f>(v);
    const float* irow = live.intensity.ptr<float>(v);
    for (int u = 0; u < W; ++u) {
      const cv::Vec3f& vl = vrow[u];
      if (std::isnan(vl[0])) continue;
      const Eigen::Vector3d p = R * Eigen::Vector3d(vl[0], vl[1], vl[2]) + t;  // live point, world
      const Eigen::Vector3d pc = R_cw * p + t_cw;                               // in the model camera
      if (pc.z() <= 0.0) continue;
      const double x = K.fx * pc.x() / pc.z() + K.cx, y = K.fy * pc.y() / pc.z() + K.cy;
      if (x < -0.5 || y < -0.5) continue;
      // Nearest pixel; x + 0.5 >= 0 here, so truncation rounds (std::lround is a libm call).
      const int mu = static_cast<int>(x + 0.5), mv = static_cast<int>(y + 0.5);
      if (mu >= MW || mv >= MH) continue;
      // Eq. (2): point-to-plane ICP with projective data association.
      const cv::Vec3f& vm = model.vertex.at<cv::Vec3f>(mv, mu);
      const cv::Vec3f& nl = nrow[u];
      if (!std::isnan(vm[0]) && !std::isnan(nl[0])) {
        const cv::Vec3f& nm = model.normal.at<cv::Vec3f>(mv, mu);
        const Eigen::Vector3d vmd(vm[0], vm[1], vm[2]), nmd(nm[0], nm[1], nm[2]);
        const Eigen::Vector3d nlw = R * Eigen::Vector3d(nl[0], nl[1], nl[2]);
        if ((p - vmd).squaredNorm() < max_d2 && nlw.dot(nmd) > min_cos) {
          Jacobian J;
          const double r = icpResidual(p, vmd, nmd, J);
          if (w_icp > 0.0) accumulate(acc, J, r, w_icp);
          acc[27] += r * r;
          acc[29] += 1;
        }
      }
      // Eq. (4): photometric error against the predicted model intensity.
      if (!use_rgb) continue;
      const double md = model.depth.at<float>(mv, mu);
      if (md <= 0.0 || std::abs(md - pc.z()) > config_.rgb_depth_gate) continue;
      // The model image must be filled around the sample (no gradient across holes).
      if (mu < 1 || mv < 1 || mu >= MW - 1 || mv >= MH - 1 || model.depth.at<float>(mv, mu - 1) <= 0.0f ||
          model.depth.at<float>(mv, mu + 1) <= 0.0f || model.depth.at<float>(mv - 1, mu) <= 0.0f ||
          model.depth.at<float>(mv + 1, mu) <= 0.0f)
        continue;
      double im, gx, gy;
      if (!bilinear(model.intensity, x, y, im) || !bilinear(model.grad_x, x, y, gx) || !bilinear(model.grad_y, x, y, gy))
        continue;
      if (gx * gx + gy * gy < min_g2) continue;
      const double r = im - static_cast<double>(irow[u]);
      const Jacobian J = photometricJacobian(p, R_cw, t_cw, K, gx, gy);
      accumulate(acc, J, r, w_rgb * huberWeight(r, huber_k));
      acc[28] += r * r;
      acc[30] += 1;
    }
  }
  int k = 0;
  for (int i = 0; i < 6; ++i)
    for (int j = i; j < 6; ++j) {
      A(i, j) = acc[k];
      A(j, i) = acc[k];
      ++k;
    }
  for (int i = 0; i < 6; ++i) b[i] = acc[21 + i];
  icp_sq = acc[27];
  rgb_sq = acc[28];
  icp_n = static_cast<std::size_t>(acc[29]);
  rgb_n = static_cast<std::size_t>(acc[30]);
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
    for (int it = 0; it < config_.iterations[L]; ++it) {
      Eigen::Matrix<double, 6, 6> A;
      Eigen::Matrix<double, 6, 1> b;
      buildSystem(live.levels[L], model.levels[L], model.pose, T, w_rgb, sigma, A, b, icp_n, rgb_n, icp_sq, rgb_sq, w_icp);
      ++res.iterations;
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
      if (xi.norm() < config_.convergence) break;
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
  return res;
}

}  // namespace instamap::tracking
