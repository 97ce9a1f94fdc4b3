#pragma once
/// PNG plot of an ATE evaluation: top view of the aligned estimate over the
/// ground truth, and the per-axis error over time.
#include <filesystem>

#include "instamap/eval/trajectory_metrics.hpp"

namespace instamap::eval {

/// Throws InputError when the file cannot be written.
void plotAte(const AteResult& ate, const std::filesystem::path& png, const std::string& title = {});

}  // namespace instamap::eval
