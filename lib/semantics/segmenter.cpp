#include "instamap/semantics/segmenter.hpp"

#include <iostream>

#include <opencv2/imgcodecs.hpp>

#include "instamap/core/error.hpp"
#include "instamap/util/json.hpp"

namespace fs = std::filesystem;

namespace instamap::semantics {

PredictionsSegmenter::PredictionsSegmenter(fs::path dir, bool strict, std::ostream* warnings)
    : dir_(std::move(dir)), strict_(strict), warnings_(warnings) {}

std::optional<FrameSegmentation> PredictionsSegmenter::segment(const FrameRef& frame) {
  try {
    std::optional<FrameSegmentation> p = io::readPredictions(dir_, frame.stem, frame.size);
    if (p) {
      if (classes_.empty()) classes_ = p->classes;
      if (p->classes != classes_) {
        throw InputError(dir_ / (frame.stem + ".json"), "'classes' differs from the first predictions file's");
      }
    }
    return p;
  } catch (const InputError& e) {
    if (strict_) throw;
    ++skipped_;
    (warnings_ ? *warnings_ : std::cerr) << "instamap: warning: " << e.what() << " (detections of this frame skipped)\n";
    return std::nullopt;
  }
}

std::string PredictionsSegmenter::describe() const {
  return "predictions in " + dir_.string() + (strict_ ? " (strict)" : "");
}

GroundTruthInstances readGroundTruthInstances(const fs::path& file) {
  if (!fs::exists(file)) throw InputError(file, "instance table not found");
  const json::Value doc = json::parseFile(file);
  GroundTruthInstances gt;
  try {
    for (const auto& c : doc.at("classes").asArray()) gt.classes.push_back(c.asString());
    for (const auto& [key, value] : doc.at("instances").asObject()) {
      std::size_t used = 0;
      const int id = std::stoi(key, &used);
      if (used != key.size() || id <= 0 || id > 65535) throw std::runtime_error("instance id '" + key + "' is not in 1..65535");
      int cls = -1;
      for (std::size_t c = 0; c < gt.classes.size(); ++c)
        if (gt.classes[c] == value.asString()) cls = static_cast<int>(c);
      if (cls < 0) throw std::runtime_error("instance " + key + " has unknown class '" + value.asString() + "'");
      if (gt.instance_class.size() <= static_cast<std::size_t>(id)) gt.instance_class.resize(static_cast<std::size_t>(id) + 1, -1);
      gt.instance_class[static_cast<std::size_t>(id)] = cls;
    }
  } catch (const InputError&) {
    throw;
  } catch (const std::exception& e) {
    throw InputError(file, e.what());
  }
  if (gt.classes.size() < 2) throw InputError(file, "'classes' needs background and at least one class");
  return gt;
}

SimulatedSegmenter::SimulatedSegmenter(const fs::path& sequence_dir, const synth::DetectorSimConfig& config,
                                       std::uint64_t seed)
    : labels_dir_(sequence_dir / "labels"), config_(config), seed_(seed) {
  const GroundTruthInstances gt = readGroundTruthInstances(sequence_dir / "instances.json");
  classes_ = gt.classes;
  instance_class_ = gt.instance_class;
  if (!fs::is_directory(labels_dir_)) throw InputError(labels_dir_, "labels folder not found");
}

std::optional<FrameSegmentation> SimulatedSegmenter::segment(const FrameRef& frame) {
  const fs::path file = labels_dir_ / (frame.stem + ".png");
  const cv::Mat labels = cv::imread(file.string(), cv::IMREAD_UNCHANGED);
  if (labels.empty()) throw InputError(file, "missing or unreadable label image");
  if (labels.type() != CV_16UC1) throw InputError(file, "label image must be 16-bit single-channel");
  if (labels.size() != frame.size) throw InputError(file, "label image size differs from the frame's");
  // SplitMix64 of (seed, frame): independent, reproducible draws per frame.
  std::uint64_t z = seed_ + 0x9E3779B97F4A7C15ull * (frame.index + 1);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  FrameSegmentation s = synth::simulateDetections(labels, instance_class_, classes_, config_, z ^ (z >> 31));
  if (s.instances.empty()) return std::nullopt;
  return s;
}

}  // namespace instamap::semantics
