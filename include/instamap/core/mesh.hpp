#pragma once
/// Indexed triangle mesh (ground-truth models, evaluation).
#include <vector>

#include <Eigen/Core>

namespace instamap {

struct TriangleMesh {
  std::vector<Eigen::Vector3f> vertices;
  std::vector<Eigen::Vector3i> faces;
};

}  // namespace instamap
