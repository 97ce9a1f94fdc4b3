#include "instamap/tracking/motion_model.hpp"

#include <Eigen/Cholesky>

namespace instamap::tracking {

Pose dampedMotion(const Pose& previous, const Pose& next, const Matrix6d& information, double eps) {
  const Pose plain = orthonormalized(previous.inverse() * next);
  if (!(eps > 0.0)) return plain;
  const Matrix6d& A = information;
  Matrix6d L = Matrix6d::Zero();
  L.diagonal().head<3>().setConstant(eps * A.topLeftCorner<3, 3>().trace() / 3.0);
  L.diagonal().tail<3>().setConstant(eps * A.bottomRightCorner<3, 3>().trace() / 3.0);
  if (!(L.diagonal().minCoeff() > 0.0)) return plain;  // no information: nothing to be relative to
  const Eigen::LDLT<Matrix6d> ldlt(A + L);
  if (ldlt.info() != Eigen::Success) return plain;
  const Vector6d xi = logSE3(orthonormalized(next * previous.inverse()));
  const Vector6d damped = ldlt.solve(A * xi);
  if (!damped.allFinite()) return plain;
  return orthonormalized(next.inverse() * expSE3(damped) * next);
}

}  // namespace instamap::tracking
