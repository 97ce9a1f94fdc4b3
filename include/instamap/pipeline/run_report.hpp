#pragma once
/// Collects per-frame results of a run: report.json and frame_times.csv
/// (shared by `instamap run` and the Python API, so both write the same).
#include <filesystem>
#include <string>
#include <vector>

#include "instamap/pipeline/mapper.hpp"
#include "instamap/util/json.hpp"

namespace instamap::pipeline {

class RunReport {
public:
  /// One processed frame. `input_wait_ms`: how long the caller waited for
  /// the frame's images before processing it (the run command's reader;
  /// 0 where frames are handed in, as in the Python API).
  void add(const FrameResult& r, double input_wait_ms = 0.0);
  /// A loop closure's deformation, applied after its attempt was added
  /// (FrameResult::loop_applied, Mapper::flush): completes that attempt.
  void addLoopApplied(const loop::LoopApplied& x);
  /// Time spent reading or computing the frame's detections (ms).
  void addDetectionInput(double ms) { detection_input_ms_.push_back(ms); }
  /// The semantic part of report.json: instances, detections, refinement,
  /// semantics time and the memory of class probabilities.
  json::Value semanticsJson(const Mapper& mapper, std::size_t skipped_frames) const;
  /// Median and 95th percentile of a stage (ms) over frames [first, last).
  static json::Value stats(std::vector<double> v);
  json::Value toJson(const Mapper& mapper, bool interrupted) const;
  std::size_t frames() const { return times_.size(); }
  std::size_t lost() const { return lost_.size(); }
  double medianTrackFuseMs() const;
  double totalSeconds() const;
  /// One line per frame: index and stage times in ms.
  void writeFrameTimes(const std::filesystem::path& csv) const;

private:
  std::vector<StageTimes> times_;
  std::vector<double> input_wait_ms_;
  std::vector<double> w_rgb_;
  std::vector<double> w_rgb_nominal_, colour_registration_;  // the provider's weight; the registration score (-1: none)
  std::vector<std::pair<int, std::string>> lost_;
  struct Relocalisation {
    int lost_from = 0, resumed_at = 0, keyframe = -1;
  };
  std::vector<Relocalisation> relocalisations_;
  std::vector<std::pair<int, double>> time_gaps_;  // frame, seconds since the previous frame
  std::vector<loop::LoopAttempt> loop_attempts_;
  std::size_t fallback_predictions_ = 0;
  std::size_t map_reorders_ = 0;
  std::vector<double> detection_input_ms_;
  std::size_t detections_ = 0, matched_ = 0, created_ = 0, refined_ = 0, refine_resets_ = 0, merged_ = 0;
};

/// Peak resident set size of this process in bytes.
long peakRssBytes();

}  // namespace instamap::pipeline
