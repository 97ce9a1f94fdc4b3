#pragma once
/// Every parameter of every module in one place: MapperConfig, with a field
/// registry so that --config files, --print-config and the documentation
/// come from one list of names, defaults and help strings.
#include <string>

#include "instamap/loop/loop_closure.hpp"
#include "instamap/loop/relocaliser.hpp"
#include "instamap/map/splat_renderer.hpp"
#include "instamap/map/surfel_fusion.hpp"
#include "instamap/map/surfel_map.hpp"
#include "instamap/preprocess/frame_preprocessor.hpp"
#include "instamap/semantics/boundary_refinement.hpp"
#include "instamap/semantics/instance_fusion.hpp"
#include "instamap/semantics/label_islands.hpp"
#include "instamap/semantics/mask_depth_gate.hpp"
#include "instamap/tracking/colour_registration.hpp"
#include "instamap/tracking/joint_tracker.hpp"
#include "instamap/util/json.hpp"

namespace instamap::pipeline {

struct PipelineConfig {
  double rgb_weight = 0.01;          ///< constant w_rgb (chosen by measurement, docs/benchmarks.md)
  double min_stable_coverage = 0.3;  ///< below this share of rendered pixels, predict from all active surfels
  bool constant_velocity = true;     ///< initial guess from the last inter-frame motion
  /// The last motion is extrapolated only along the directions its frame's
  /// data pinned down (tracking/motion_model.hpp): it is shrunk by
  /// (A + L)^-1 A, A the tracker's information, L this share of A's mean
  /// translation and rotation information on the diagonal; a direction ten
  /// times weaker than its block's mean keeps half its motion (0 = the plain
  /// constant velocity), [0, 1e6]. Chosen on the room scans, checked on the
  /// other sequences (docs/benchmarks.md).
  double motion_prior = 0.1;
  /// w_rgb is scaled down when the colour is found not registered to the
  /// depth (tracking/colour_registration.hpp).
  tracking::ColourRegistrationConfig colour_check;
};

struct SemanticsConfig {
  semantics::InstanceFusionConfig association;
  semantics::RefinementConfig refinement;
  semantics::LabelIslandConfig islands;
  /// Exported masks checked against each frame's depth.
  semantics::MaskDepthGateConfig mask_gate;
  int min_observations = 3;  ///< instances detected in fewer frames are not output (false positives)
};

struct MapperConfig {
  preprocess::PreprocessConfig preprocess;
  map::MapConfig map;
  map::RenderConfig render;
  tracking::TrackerConfig tracker;
  map::FusionConfig fusion;
  PipelineConfig pipeline;
  SemanticsConfig semantics;
  loop::RelocalisationConfig relocalisation;
  loop::LoopClosureConfig loop_closure;
};

/// All values as JSON: {"section": {"field": value, ...}, ...}.
json::Value configToJson(const MapperConfig& config);
/// Applies a (partial) JSON document; unknown sections or fields and values
/// of the wrong type are errors naming `source` and the key.
void applyConfigJson(MapperConfig& config, const json::Value& doc, const std::string& source);
/// Checks every parameter against its valid range (shown by describeConfig)
/// and the relations between them (min_depth < max_depth, near < far, ...);
/// throws InputError "<source>: <section.field> is <v>; it must be in [lo, hi]".
void validateConfig(const MapperConfig& config, const std::string& source = "configuration");
/// Reads and validates a config file (throws InputError).
void loadConfigFile(MapperConfig& config, const std::filesystem::path& file);
/// A table: section.field, default, valid range, help (for --describe-config and docs).
std::string describeConfig(const MapperConfig& config);

}  // namespace instamap::pipeline
