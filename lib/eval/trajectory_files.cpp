#include "instamap/eval/trajectory_files.hpp"

#include <stdexcept>

#include "instamap/core/error.hpp"
#include "instamap/io/trajectory_io.hpp"

namespace instamap::eval {

Trajectory readNonEmptyTrajectory(const std::filesystem::path& file) {
  Trajectory t = io::readTrajectory(file);
  if (t.empty()) throw InputError(file, "trajectory has no poses");
  return t;
}

AteResult ateOfTrajectories(const Trajectory& gt, const Trajectory& est, const AteOptions& options,
                            const std::string& gt_name, const std::string& est_name) {
  try {
    return computeAte(gt, est, options);
  } catch (const std::invalid_argument& ex) {
    throw InputError(est_name + ": " + ex.what() + " (ground truth " + gt_name + ")");
  }
}

RpeResult rpeOfTrajectories(const Trajectory& gt, const Trajectory& est, const RpeOptions& options,
                            const std::string& gt_name, const std::string& est_name) {
  try {
    return computeRpe(gt, est, options);
  } catch (const std::invalid_argument& ex) {
    throw InputError(est_name + ": " + ex.what() + " (ground truth " + gt_name + ")");
  }
}

}  // namespace instamap::eval
