#pragma once
/// The viewer page: one self-contained HTML file (three.js r111 from Debian's
/// libjs-three inlined, the map's points base64-encoded inside it) that shows
/// a run folder's map in 3D (colour by RGB, instance, class, p_o, confidence,
/// stable/unstable), its trajectories and last camera frustum, the instance
/// list, the run's headline figures, a top-view trajectory plot, the
/// per-frame time plot and the rendered views (map_rgb.png,
/// map_instances.png). `instamap view` writes it on request and `instamap run`
/// writes it as report.html. It needs no network access to open.
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "instamap/core/camera.hpp"
#include "instamap/util/json.hpp"

namespace instamap::report {

struct ViewPageConfig {
  /// Point budget: larger maps are subsampled to about this many points (each
  /// instance keeps at least min(its surfels, min_points_per_instance)). >= 1.
  std::size_t max_points = 2000000;
  std::size_t min_points_per_instance = 500;
  std::string title;  ///< "" = the run folder's name
  /// Refuse a folder whose output marker says the run is still running (a
  /// killed run). instamap run itself writes report.html before it marks the
  /// folder complete, so it turns this off.
  bool require_finished = true;
};

struct ViewPageSummary {
  std::size_t points_in_map = 0, points_shown = 0, instances = 0;
  std::size_t bytes = 0;  ///< size of the page
};

/// Which points a page keeps for a budget: the indices of the kept points,
/// grouped by `group` (0 = background first, then 1, 2, ...), in index order
/// within a group. Every point is kept when they fit the budget; otherwise
/// each group keeps a deterministic pseudo-random subset of about its share
/// of the budget, and at least min(its size, min_per_group).
std::vector<std::uint32_t> selectPoints(const std::vector<std::uint32_t>& group, std::size_t budget,
                                        std::size_t min_per_group);

/// Reads the run folder `run_dir` (map.ply, and when present report.json,
/// instances.json, trajectory.txt, trajectory_final.txt, frame_times.csv,
/// map_rgb.png, map_instances.png) and writes the page to `out` atomically.
/// Throws InputError naming the file that is missing or malformed, or `out`
/// when it exists and is not a page instamap wrote (it is never overwritten
/// then), or the folder when it holds a run that did not finish.
ViewPageSummary writeViewPage(const std::filesystem::path& run_dir, const std::filesystem::path& out,
                              const ViewPageConfig& config = {});

/// A camera as report.json's "camera" and the page store it:
/// {"fx", "fy", "cx", "cy", "width", "height"}.
json::Value cameraJson(const Intrinsics& K, int width, int height);

/// True when `file` starts like a page written by writeViewPage.
bool isViewPage(const std::filesystem::path& file);

}  // namespace instamap::report
