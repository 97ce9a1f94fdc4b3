#pragma once
/// The result files of a mapping run, written the same way by `instamap run`
/// and by the Python API's Mapper.save (docs/formats.md, "Written by `instamap run --out DIR`"):
/// map.ply, frame_times.csv and report.json, and with semantics
/// instances.json, objects/<id>_<class>.ply, map_instances.ply and
/// masks/<stem>.png (instance ids reprojected from the final map); pictures of
/// the map from an overview pose (map_rgb.png, with semantics map_instances.png)
/// and report.html (the viewer page of the folder, report/view_page).
#include <filesystem>
#include <string>
#include <vector>

#include "instamap/core/pose.hpp"
#include "instamap/pipeline/mapper.hpp"
#include "instamap/pipeline/run_report.hpp"

namespace instamap::pipeline {

/// One processed frame as the outputs name it.
struct RunFrame {
  std::string stem;        ///< masks/<stem>.png
  double timestamp = 0.0;  ///< trajectory time
  std::string stamp_text;  ///< timestamp as the sequence wrote it ("" = formatted from timestamp)
  Pose pose = Pose::Identity();
};

struct RunOutputOptions {
  bool semantic = false;  ///< write the instance outputs
  bool masks = true;      ///< with semantic: masks/<stem>.png per frame
  std::size_t skipped_detection_frames = 0;
  bool interrupted = false;
  std::string sequence;   ///< report.json "sequence" ("" = not written)
  /// The sequence's ground truth, when it has one: report.json gets "ate" (of
  /// trajectory.txt, as `instamap eval ate` computes it).
  const Trajectory* ground_truth = nullptr;
  /// Point budget of report.html (the viewer page); 0 = no report.html.
  std::size_t report_max_points = 1000000;
};

struct RunOutputSummary {
  std::size_t surfels_written = 0;
  std::size_t objects = 0;  ///< instances written (with semantic)
};

/// Writes every result but trajectory.txt into `dir` (an io::OutputFolder),
/// report.json after the others (its presence means they are complete), then
/// report.html, which is made from them. Throws
/// InputError naming the file that could not be written.
RunOutputSummary writeRunOutputs(const std::filesystem::path& dir, const Mapper& mapper, const RunReport& report,
                                 const std::vector<RunFrame>& frames, const RunOutputOptions& options);

}  // namespace instamap::pipeline
