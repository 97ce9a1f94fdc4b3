#include "instamap/io/trajectory_io.hpp"

#include <charconv>
#include <cmath>

#include "instamap/core/error.hpp"
#include "instamap/util/atomic_file.hpp"
#include "instamap/io/tum_list.hpp"

namespace instamap::io {
namespace {

constexpr const char* kTrajectoryHeader = "# timestamp tx ty tz qx qy qz qw (camera-to-world)\n";

void appendShortest(std::string& out, double v) {
  char buf[32];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  out.append(buf, r.ptr);
}

}  // namespace

Trajectory readTrajectory(const std::filesystem::path& file) {
  Trajectory traj;
  for (const ListEntry& e : readList(file, 7)) {
    double v[7];
    for (int k = 0; k < 7; ++k) {
      if (!parseFiniteDouble(e.fields[static_cast<std::size_t>(k)], v[k])) {
        throw InputError(file, e.line, "value '" + e.fields[static_cast<std::size_t>(k)] + "' is not a finite number");
      }
    }
    Eigen::Quaterniond q(v[6], v[3], v[4], v[5]);  // file order qx qy qz qw
    if (q.norm() < 1e-9) throw InputError(file, e.line, "quaternion has zero length");
    q.normalize();
    StampedPose sp;
    sp.timestamp = e.timestamp;
    sp.pose = Pose::Identity();
    sp.pose.linear() = q.toRotationMatrix();
    sp.pose.translation() = Eigen::Vector3d(v[0], v[1], v[2]);
    traj.push_back(sp);
  }
  return traj;
}

std::string formatTumLine(double timestamp, const Pose& pose, const std::string& stamp_text) {
  std::string line;
  if (stamp_text.empty()) {
    appendShortest(line, timestamp);
  } else {
    line = stamp_text;
  }
  Eigen::Quaterniond q(pose.linear());
  q.normalize();
  if (q.w() < 0) q.coeffs() = -q.coeffs();  // canonical sign
  const Eigen::Vector3d t = pose.translation();
  for (double v : {t.x(), t.y(), t.z(), q.x(), q.y(), q.z(), q.w()}) {
    line += ' ';
    appendShortest(line, v);
  }
  return line;
}

TrajectoryWriter::TrajectoryWriter(const std::filesystem::path& file) : path_(file), out_(file, std::ios::trunc) {
  if (!out_) throw InputError(file, "cannot open for writing");
  out_ << kTrajectoryHeader;
  out_.flush();
}

void TrajectoryWriter::write(double timestamp, const Pose& pose, const std::string& stamp_text) {
  if (!std::isfinite(timestamp) || !pose.matrix().allFinite()) {
    throw InputError(path_, "refusing to write a non-finite pose at t=" + std::to_string(timestamp));
  }
  out_ << formatTumLine(timestamp, pose, stamp_text) << '\n';
  out_.flush();
  if (!out_) throw InputError(path_, "write failed (disk full?)");
}

void TrajectoryWriter::close() {
  if (!out_.is_open()) return;
  out_.flush();
  const bool ok = static_cast<bool>(out_);
  out_.close();
  if (!ok || !out_) throw InputError(path_, "write failed (disk full?)");
}

void writeTrajectory(const std::filesystem::path& file, const Trajectory& trajectory,
                     const std::vector<std::string>& stamp_texts) {
  if (!stamp_texts.empty() && stamp_texts.size() != trajectory.size()) {
    throw InputError(file, "internal: one timestamp text per pose is needed");
  }
  util::AtomicFile f(file);
  f.stream() << kTrajectoryHeader;
  for (std::size_t i = 0; i < trajectory.size(); ++i) {
    const auto& sp = trajectory[i];
    if (!std::isfinite(sp.timestamp) || !sp.pose.matrix().allFinite()) {
      throw InputError(file, "refusing to write a non-finite pose at t=" + std::to_string(sp.timestamp));
    }
    f.stream() << formatTumLine(sp.timestamp, sp.pose, stamp_texts.empty() ? std::string() : stamp_texts[i]) << '\n';
  }
  f.commit();
}

}  // namespace instamap::io
