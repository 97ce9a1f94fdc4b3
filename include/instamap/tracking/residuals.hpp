#pragma once
/// Per-correspondence residuals and Jacobians of the joint tracker, as small
/// pure functions. The pose increment xi = (rho, phi) acts on the left:
/// T <- exp(xi) T, so a world point p moves by rho + phi x p.
#include <Eigen/Core>

#include "instamap/core/camera.hpp"

namespace instamap::tracking {

using Jacobian = Eigen::Matrix<double, 1, 6>;

/// Point-to-plane ICP (ElasticFusion Eq. 2): r = n_m . (p - v_m), with p the
/// live point in world coordinates and (v_m, n_m) the model point and normal.
/// dr/dxi = [n_m^T, (p x n_m)^T].
inline double icpResidual(const Eigen::Vector3d& p, const Eigen::Vector3d& v_m, const Eigen::Vector3d& n_m, Jacobian& J) {
  J.head<3>() = n_m.transpose();
  J.tail<3>() = p.cross(n_m).transpose();
  return n_m.dot(p - v_m);
}

/// Photometric term (ElasticFusion Eq. 4): the live pixel's world point p is
/// projected into the model prediction (rendered at R_cw, t_cw) where the
/// model intensity has gradient g = (gx, gy). For r = I_model(pi(p_c)) - I_live,
/// dr/dxi = g . dpi/dp_c . R_cw . [I, -[p]x].
inline Jacobian photometricJacobian(const Eigen::Vector3d& p, const Eigen::Matrix3d& R_cw, const Eigen::Vector3d& t_cw,
                                    const Intrinsics& K, double gx, double gy) {
  const Eigen::Vector3d pc = R_cw * p + t_cw;
  const double iz = 1.0 / pc.z();
  // g . dpi/dp_c
  const Eigen::RowVector3d gp(gx * K.fx * iz, gy * K.fy * iz, -(gx * K.fx * pc.x() + gy * K.fy * pc.y()) * iz * iz);
  const Eigen::RowVector3d a = gp * R_cw;  // d r / d p (world)
  Jacobian J;
  J.head<3>() = a;
  J.tail<3>() = p.cross(a.transpose()).transpose();  // a . (phi x p) = phi . (p x a)
  return J;
}

/// Huber weight for a residual r with scale k (Jacobians and residuals are
/// both multiplied by sqrt(w) in the normal equations: JtJ and Jtr get w once).
inline double huberWeight(double r, double k) {
  const double a = std::abs(r);
  return a <= k ? 1.0 : k / a;
}

}  // namespace instamap::tracking
