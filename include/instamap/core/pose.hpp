#pragma once
/// Rigid poses and stamped trajectories.
#include <Eigen/Geometry>
#include <vector>

namespace instamap {

/// Camera-to-world rigid transform.
using Pose = Eigen::Isometry3d;

struct StampedPose {
  double timestamp = 0.0;
  Pose pose = Pose::Identity();
};

using Trajectory = std::vector<StampedPose>;

/// True when every coefficient is finite and the rotation block is orthonormal.
bool isValidPose(const Pose& pose, double tolerance = 1e-6);

}  // namespace instamap
