#pragma once
/// Smooth hand-held camera paths.
#include "instamap/core/pose.hpp"

namespace instamap::synth {

struct CameraPathConfig {
  Eigen::Vector3d target{0.0, 0.0, 0.8};  ///< point the camera looks at
  double radius = 1.45;          ///< mean horizontal distance to the target (m)
  double height = 1.4;           ///< mean camera height (m)
  double start_angle = -2.4;     ///< azimuth at t = 0 (rad)
  double angular_speed = 0.16;   ///< azimuth rate (rad/s)
  double jitter_position = 0.008;  ///< hand-held shake amplitude (m)
  double jitter_rotation = 0.006;  ///< hand-held shake amplitude (rad)
  /// 0: an open orbit at angular_speed. > 0: a closed loop of this many
  /// seconds: one full turn, every slow change and shake rounded to a whole
  /// number of periods, so that the camera returns exactly to its start pose.
  double loop_period = 0.0;
  /// false: the camera looks at `target` (an orbit round the table). true: it
  /// looks outwards from its circle, `look_distance` beyond it and
  /// `look_drop` below its height: a scan of the room's walls and furniture,
  /// in which what was mapped first leaves the view until the turn comes back
  /// to it (a loop that frame-to-model tracking can drift along).
  bool face_out = false;
  double look_distance = 1.5;  ///< (m), > 0, with face_out
  double look_drop = 0.45;     ///< (m), with face_out
};

/// Camera-to-world pose at time t (seconds), TUM camera axes (x right, y down,
/// z forward). Smooth (C-infinity) in t.
Pose cameraPose(const CameraPathConfig& config, double t);

/// Rotation whose z axis is `forward` and whose x axis is horizontal.
Eigen::Matrix3d lookRotation(const Eigen::Vector3d& forward);

}  // namespace instamap::synth
