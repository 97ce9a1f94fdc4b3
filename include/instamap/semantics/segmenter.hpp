#pragma once
/// Instance segmentation input: the interface the mapper reads detections
/// through, and its two providers (a predictions folder written by any
/// detector, and the simulated detector of `instamap synth`).
#include <filesystem>
#include <iosfwd>
#include <optional>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "instamap/io/predictions.hpp"
#include "instamap/synth/detector_sim.hpp"

namespace instamap::semantics {

/// One frame's detections: instances with a soft mask (CV_8UC1, value =
/// round(255 p)), a class-probability vector over `classes` and a score,
/// plus the optional photometric weight.
using FrameSegmentation = io::FramePredictions;

/// What a segmenter is given about the frame.
struct FrameRef {
  std::size_t index = 0;
  std::string stem;  ///< rgb file name without extension
  cv::Size size;
  const cv::Mat* rgb = nullptr;  ///< CV_8UC3 BGR (may be unused)
};

class InstanceSegmenter {
public:
  virtual ~InstanceSegmenter() = default;
  /// The frame's detections; nullopt when there are none. Throws InputError
  /// for input it cannot use (strict providers).
  virtual std::optional<FrameSegmentation> segment(const FrameRef& frame) = 0;
  /// Frames whose detections were skipped as invalid (non-strict providers).
  virtual std::size_t skippedFrames() const { return 0; }
  virtual std::string describe() const = 0;
};

/// Reads <dir>/<stem>.json and its masks (docs/formats.md). Invalid
/// predictions throw when strict; otherwise the frame's detections are
/// skipped, counted, and a one-line warning naming the file goes to
/// `warnings` (stderr when null).
class PredictionsSegmenter final : public InstanceSegmenter {
public:
  PredictionsSegmenter(std::filesystem::path dir, bool strict, std::ostream* warnings = nullptr);
  std::optional<FrameSegmentation> segment(const FrameRef& frame) override;
  std::size_t skippedFrames() const override { return skipped_; }
  std::string describe() const override;

private:
  std::filesystem::path dir_;
  bool strict_;
  std::ostream* warnings_;
  std::size_t skipped_ = 0;
  std::vector<std::string> classes_;  // of the first file: later files must agree
};

/// Runs the simulated detector on the sequence's ground-truth labels
/// (<dir>/labels/<stem>.png, classes from <dir>/instances.json), so that any
/// synthetic sequence has detections without a predictions folder.
class SimulatedSegmenter final : public InstanceSegmenter {
public:
  SimulatedSegmenter(const std::filesystem::path& sequence_dir, const synth::DetectorSimConfig& config,
                     std::uint64_t seed);
  std::optional<FrameSegmentation> segment(const FrameRef& frame) override;
  std::string describe() const override { return "simulated detector on " + labels_dir_.string(); }

private:
  std::filesystem::path labels_dir_;
  std::vector<std::string> classes_;
  std::vector<int> instance_class_;
  synth::DetectorSimConfig config_;
  std::uint64_t seed_;
};

/// Ground-truth instance table of a sequence (<dir>/instances.json as written
/// by `instamap synth`): class names and, per instance id, its class index.
struct GroundTruthInstances {
  std::vector<std::string> classes;
  std::vector<int> instance_class;  ///< index = instance id; -1 = unused id
};
GroundTruthInstances readGroundTruthInstances(const std::filesystem::path& file);

}  // namespace instamap::semantics
