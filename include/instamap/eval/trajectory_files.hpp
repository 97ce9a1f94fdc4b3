#pragma once
/// ATE and RPE of two TUM trajectory files, as `instamap eval ate|rpe GT EST`
/// and instamap.eval.ate|rpe compute them: both files must hold poses, and a
/// failed association is an InputError naming the estimate and the ground truth.
#include <filesystem>

#include "instamap/eval/trajectory_metrics.hpp"

namespace instamap::eval {

/// Reads a TUM trajectory; InputError "<file>: trajectory has no poses" when empty.
Trajectory readNonEmptyTrajectory(const std::filesystem::path& file);

AteResult ateOfTrajectories(const Trajectory& gt, const Trajectory& est, const AteOptions& options,
                            const std::string& gt_name, const std::string& est_name);
RpeResult rpeOfTrajectories(const Trajectory& gt, const Trajectory& est, const RpeOptions& options,
                            const std::string& gt_name, const std::string& est_name);

}  // namespace instamap::eval
