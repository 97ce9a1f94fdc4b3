#include "instamap/synth/camera_path.hpp"

#include <cmath>

namespace instamap::synth {

Eigen::Matrix3d lookRotation(const Eigen::Vector3d& forward) {
  const Eigen::Vector3d f = forward.normalized();
  const Eigen::Vector3d right = f.cross(Eigen::Vector3d::UnitZ()).normalized();
  const Eigen::Vector3d down = f.cross(right);
  Eigen::Matrix3d R;
  R << right, down, f;  // columns: camera x (right), y (down), z (forward)
  return R;
}

Pose cameraPose(const CameraPathConfig& c, double t) {
  // Smooth orbit with slow radius/height changes plus a few incommensurate
  // sinusoids for hand-held shake (1-3 Hz). A closed loop rounds every
  // frequency to a whole number of turns per period (at least one).
  const double P = c.loop_period;
  auto w = [P](double f) { return P > 0.0 ? 2.0 * M_PI / P * std::max(1.0, std::round(f * P / (2.0 * M_PI))) : f; };
  const double a = c.start_angle + (P > 0.0 ? 2.0 * M_PI / P : c.angular_speed) * t;
  const double r = c.radius + 0.15 * std::sin(w(0.45) * t);
  const double z = c.height + 0.10 * std::sin(w(0.6) * t + 1.0);
  Eigen::Vector3d pos(r * std::cos(a), r * std::sin(a), z);
  const double jp = c.jitter_position, jr = c.jitter_rotation;
  pos += jp * Eigen::Vector3d(std::sin(w(7.1) * t) + 0.5 * std::sin(w(13.3) * t + 0.4),
                              std::sin(w(8.3) * t + 1.1) + 0.5 * std::sin(w(17.9) * t + 2.0),
                              0.7 * std::sin(w(9.7) * t + 2.3));
  const Eigen::Vector3d wobble(0.06 * std::sin(w(0.8) * t), 0.05 * std::sin(w(0.55) * t + 0.7),
                              0.03 * std::sin(w(0.9) * t));
  Eigen::Vector3d target = c.target + wobble;
  if (c.face_out) {
    const Eigen::Vector3d out(std::cos(a), std::sin(a), 0.0);
    target = pos + c.look_distance * out - Eigen::Vector3d(0.0, 0.0, c.look_drop) + wobble;
  }
  Pose T = Pose::Identity();
  const Eigen::Matrix3d shake =
      (Eigen::AngleAxisd(jr * std::sin(w(6.1) * t + 0.3), Eigen::Vector3d::UnitX()) *
       Eigen::AngleAxisd(jr * std::sin(w(7.7) * t + 1.7), Eigen::Vector3d::UnitY()) *
       Eigen::AngleAxisd(jr * 1.5 * std::sin(w(5.3) * t + 0.9), Eigen::Vector3d::UnitZ()))
          .toRotationMatrix();
  T.linear() = lookRotation(target - pos) * shake;
  T.translation() = pos;
  return T;
}

}  // namespace instamap::synth
