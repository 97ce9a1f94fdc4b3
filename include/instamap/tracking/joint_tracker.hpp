#pragma once
/// Frame-to-model tracking: E = E_icp + w_rgb E_rgb minimised by Gauss-Newton
/// on SE(3) over a 3-level pyramid, coarse to fine (seed paper Eq. 1,
/// ElasticFusion Eqs. 2-6).
#include <array>
#include <string>

#include "instamap/core/pose.hpp"
#include "instamap/map/splat_renderer.hpp"
#include "instamap/preprocess/frame_preprocessor.hpp"
#include "instamap/tracking/free_space.hpp"

namespace instamap::tracking {

struct TrackerConfig {
  std::array<int, 3> iterations{10, 5, 4};  ///< per level, finest (0) to coarsest (2)
  double icp_max_distance = 0.1;     ///< metres: pairs farther apart are rejected
  double icp_max_angle_deg = 20.0;   ///< degrees between live and model normals
  double rgb_min_gradient = 0.004;   ///< |grad I| (intensity/pixel) for a pixel to count
  double rgb_depth_gate = 0.05;      ///< metres: model and live depth must agree (occlusion)
  double rgb_huber_k = 1.345;        ///< Huber threshold in units of the RMS residual
  double rgb_initial_sigma = 0.05;   ///< RMS assumed before the first iteration
  double min_inlier_fraction = 0.03; ///< of level-0 pixels, else the frame is lost
  double max_translation = 0.25;     ///< metres per frame, else lost
  double max_rotation_deg = 20.0;    ///< degrees per frame, else lost
  double convergence = 1e-4;         ///< |xi| below which a level stops early (0.1 mm / 0.006 deg)
  /// A level also stops when its update no longer shrinks: |xi| below
  /// stall_below and at least stall_ratio times the level's previous one.
  /// The photometric scale and weights are re-estimated every iteration, so
  /// the finest level's updates level off near 1.2e-4 instead of falling
  /// below `convergence` (0: no such stop), [0, 1]
  double stall_ratio = 0.9;
  double stall_below = 5e-4;          ///< see stall_ratio, [0, 1]
  bool simd = true;                  ///< Gauss-Newton rows in SIMD float lanes summed in double (false: the double reference)
  /// Free-space check of the result (free_space.hpp) at pyramid level 1: a
  /// live point counts as behind the model when farther than this fraction
  /// of the model's depth, [0, 1].
  double behind_margin = 0.05;
};

/// Whether a Gauss-Newton level stops after an update of norm `step` (the
/// level's previous update `last_step`, infinity after its first): below
/// `convergence`, or levelled off (stall_ratio, stall_below).
bool levelStops(double step, double last_step, const TrackerConfig& config);

struct TrackResult {
  Pose pose = Pose::Identity();
  bool lost = false;
  std::string reason;
  int iterations = 0;
  std::size_t icp_inliers = 0, rgb_inliers = 0;
  double icp_rmse = 0.0, rgb_rmse = 0.0;
  /// Share of the live points (pyramid level 1) that lie behind the model
  /// surface along their ray at the resulting pose (countBehindModel), [0, 1].
  double behind_model = 0.0;
  /// The last finest-level Gauss-Newton matrix sum w J^T J (twist order:
  /// translation, rotation): how well the data pin each direction down.
  Eigen::Matrix<double, 6, 6> information = Eigen::Matrix<double, 6, 6>::Zero();
};

class JointTracker {
public:
  explicit JointTracker(const TrackerConfig& config = {}) : config_(config) {}

  /// Aligns `live` to `model` starting from `guess` (camera-to-world).
  /// w_icp = 0 tracks with the photometric term only (ICP pairs are still
  /// counted for the lost-frame test); training of the learned weight uses it.
  TrackResult track(const preprocess::FramePyramid& live, const map::RenderedModel& model, const Pose& guess,
                    double w_rgb, double w_icp = 1.0) const;

  /// One Gauss-Newton system at one level (exposed for tests and benchmarks):
  /// fills A (6x6) and b (6) with sum w J^T J and -sum w J^T r.
  void buildSystem(const preprocess::Level& live, const map::ModelLevel& model, const Pose& model_pose,
                   const Pose& estimate, double w_rgb, double rgb_sigma, Eigen::Matrix<double, 6, 6>& A,
                   Eigen::Matrix<double, 6, 1>& b, std::size_t& icp_n, std::size_t& rgb_n, double& icp_sq,
                   double& rgb_sq, double w_icp = 1.0) const;

  const TrackerConfig& config() const { return config_; }

private:
  TrackerConfig config_;
};

}  // namespace instamap::tracking
