#pragma once
/// Object reconstruction error (Hoang et al., reconstruction table): each
/// reconstructed object is brought into the ground-truth frame with the ATE
/// alignment of the run's trajectory, refined by ICP against its
/// ground-truth model, and scored by the mean distance from its points to the
/// model surface (exact point-to-triangle for meshes, point-to-point for
/// point-cloud models).
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "instamap/core/mesh.hpp"
#include "instamap/core/pose.hpp"

namespace instamap::eval {

/// Distance from p to the closest point of triangle (a, b, c) (Ericson,
/// Real-Time Collision Detection, 5.1.5).
float pointTriangleDistance(const Eigen::Vector3f& p, const Eigen::Vector3f& a, const Eigen::Vector3f& b,
                            const Eigen::Vector3f& c);

/// A ground-truth model: a mesh (faces non-empty) or a point cloud.
struct GroundTruthModel {
  std::string name;
  TriangleMesh mesh;
};

/// Nearest-surface distance queries against one model (kd-tree over triangle
/// centroids, exact over every triangle that can be closest).
class SurfaceDistance {
public:
  explicit SurfaceDistance(const TriangleMesh& model);
  ~SurfaceDistance();
  SurfaceDistance(const SurfaceDistance&) = delete;
  SurfaceDistance& operator=(const SurfaceDistance&) = delete;
  float operator()(const Eigen::Vector3f& p) const;

private:
  struct Index;
  std::unique_ptr<Index> index_;
};

/// Deterministic area-uniform samples of a mesh's surface (about one per
/// spacing^2), or the points themselves for a point-cloud model.
std::vector<Eigen::Vector3f> sampleSurface(const TriangleMesh& model, float spacing);

struct ReconOptions {
  bool icp = true;                   ///< refine each object's alignment with ICP (PCL)
  double icp_max_distance = 0.02;    ///< metres: correspondences farther apart are ignored
  int icp_iterations = 50;
  double max_model_distance = 0.05;  ///< metres: an object whose median distance to every model exceeds this is unmatched
};

struct ObjectError {
  int id = 0;
  std::string class_name, model;
  std::size_t points = 0;
  double mean_before_icp_mm = 0.0, mean_mm = 0.0;
};

struct ReconResult {
  std::vector<ObjectError> objects;
  std::vector<int> unmatched;  ///< instance ids with no model near them (median distance)
  double mean_mm = 0.0;        ///< mean over matched objects
};

/// Models in a folder: <name>.ply meshes, or <name>/points.xyz clouds.
/// Throws InputError naming the folder or file.
std::vector<GroundTruthModel> readModels(const std::filesystem::path& dir);

/// Scores the objects of a run (RUN_DIR/instances.json, objects/*.ply,
/// trajectory.txt) against the models, in the ground-truth frame.
ReconResult evaluateReconstruction(const std::filesystem::path& run_dir, const std::filesystem::path& models_dir,
                                   const std::filesystem::path& gt_trajectory, const ReconOptions& options = {});

/// Throws InputError naming the run when no object matched a model (a
/// result with nothing scored is a failed evaluation, not a zero error).
void requireMatchedObject(const ReconResult& r, const std::filesystem::path& run_dir,
                          const std::filesystem::path& models_dir);

}  // namespace instamap::eval
