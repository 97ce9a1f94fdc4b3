#pragma once
/// TUM trajectory files: `t tx ty tz qx qy qz qw`, camera-to-world.
#include <filesystem>
#include <fstream>
#include <string>

#include "instamap/core/pose.hpp"

namespace instamap::io {

/// Reads a TUM trajectory (e.g. groundtruth.txt). Lines are kept in file order.
/// Throws InputError naming file and line for non-numeric or non-finite values,
/// fewer than 8 columns, or a zero quaternion.
Trajectory readTrajectory(const std::filesystem::path& file);

/// Formats one TUM line; stamp_text (if not empty) is written verbatim.
std::string formatTumLine(double timestamp, const Pose& pose, const std::string& stamp_text = {});

/// Writes poses as they come and flushes each line, so an interrupted run
/// keeps every pose written so far.
class TrajectoryWriter {
public:
  explicit TrajectoryWriter(const std::filesystem::path& file);
  /// Throws InputError for a non-finite pose (nothing is written for it).
  void write(double timestamp, const Pose& pose, const std::string& stamp_text = {});
  /// Closes the file and reports a failed flush or close (throws InputError).
  void close();
  const std::filesystem::path& path() const { return path_; }

private:
  std::filesystem::path path_;
  std::ofstream out_;
};

/// Writes a whole trajectory atomically (complete or absent). `stamp_texts`,
/// when given, holds one verbatim timestamp per pose.
void writeTrajectory(const std::filesystem::path& file, const Trajectory& trajectory,
                     const std::vector<std::string>& stamp_texts = {});

}  // namespace instamap::io
