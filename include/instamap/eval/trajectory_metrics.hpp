#pragma once
/// Trajectory error metrics exactly as the TUM RGB-D benchmark's
/// evaluate_ate.py and evaluate_rpe.py compute them.
#include <optional>
#include <string>
#include <vector>

#include "instamap/core/pose.hpp"

namespace instamap::eval {

/// Horn's closed-form rigid alignment (no scale) of `model` onto `data`
/// (columns are points): returns T minimising sum |T m_i - d_i|^2.
Pose hornAlign(const Eigen::Matrix3Xd& model, const Eigen::Matrix3Xd& data);

struct AteResult {
  std::size_t pairs = 0;
  double rmse = 0.0, mean = 0.0, median = 0.0, max = 0.0, min = 0.0;
  Pose alignment = Pose::Identity();      ///< maps the estimate onto the ground truth
  std::vector<double> gt_stamps, est_stamps;  ///< matched pairs, by ground-truth time
  Eigen::Matrix3Xd gt_xyz, est_xyz_aligned;
  std::vector<double> errors;             ///< per pair, metres
};

struct AteOptions {
  double max_dt = 0.02;  ///< association window (s), strict
  double offset = 0.0;   ///< added to the estimate's timestamps
  double scale = 1.0;    ///< applied to the estimate's positions
};

/// Associates by timestamp, aligns, and returns the translational errors.
/// Duplicate timestamps keep the last entry (as the TUM tool's dict does).
/// Throws std::invalid_argument when fewer than 3 pairs match.
AteResult computeAte(const Trajectory& gt, const Trajectory& est, const AteOptions& options = {});

enum class DeltaUnit { Seconds, Frames };

/// "s" -> Seconds, "frames" or "f" -> Frames, anything else nullopt.
std::optional<DeltaUnit> parseDeltaUnit(const std::string& text);

struct RpeOptions {
  double delta = 1.0;
  DeltaUnit unit = DeltaUnit::Seconds;
  double offset = 0.0;
  double scale = 1.0;
};

struct RpeResult {
  std::size_t pairs = 0;
  double trans_rmse = 0.0, trans_mean = 0.0, trans_median = 0.0, trans_max = 0.0;
  double rot_rmse_deg = 0.0, rot_mean_deg = 0.0, rot_median_deg = 0.0, rot_max_deg = 0.0;
};

/// evaluate_rpe.py with --fixed_delta, using every pair (no random subsampling).
/// Throws std::invalid_argument when fewer than 2 pairs are found.
RpeResult computeRpe(const Trajectory& gt, const Trajectory& est, const RpeOptions& options = {});

/// numpy.median of a copy.
double median(std::vector<double> v);

}  // namespace instamap::eval
