#pragma once
/// What a semantic run hands over: per-instance summaries (instances.json),
/// per-object surfel clouds, instance colours, and instance masks rendered
/// from the final map (the paper's "2D masks obtained by reprojecting the
/// reconstructed 3D model").
#include <array>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include "instamap/map/splat_renderer.hpp"
#include "instamap/map/surfel_map.hpp"
#include "instamap/semantics/instance_table.hpp"
#include "instamap/semantics/mask_depth_gate.hpp"
#include "instamap/util/json.hpp"

namespace instamap::semantics {

struct InstanceSummary {
  int id = 0;
  int class_index = 0;
  std::string class_name;
  std::vector<float> class_probs;
  int observations = 0;
  std::size_t surfels = 0;
  Eigen::Vector3f box_min = Eigen::Vector3f::Zero(), box_max = Eigen::Vector3f::Zero();
};

/// One summary per instance of the table that owns at least one stable
/// surfel and was detected in at least `min_observations` frames. Like every
/// exported view of the map (masks, object files, pictures) it counts only
/// the confirmed map: stable surfels, as ElasticFusion saves its model.
/// Unstable surfels (seen too few times yet) are in map.ply only.
std::vector<InstanceSummary> summarizeInstances(const map::SurfelMap& map, const InstanceTable& table,
                                                int min_observations = 1);

/// {"classes": [...], "instances": [{"id", "class", "class_probs", "observations", "surfels", "bbox_min", "bbox_max"}]}
json::Value instancesToJson(const std::vector<InstanceSummary>& summaries, const std::vector<std::string>& classes);

/// A distinct, deterministic RGB colour (0..255) per instance id; grey for 0.
Eigen::Vector3f instanceColour(int id);
/// instanceColour rounded to bytes, as map_instances.ply stores it.
std::array<std::uint8_t, 3> instanceColourRgb8(int id);

/// File name of an object's cloud: "<id>_<class>.ply" (class sanitised).
std::string objectFileName(const InstanceSummary& s);

/// Which instance ids are output: listed ids map to themselves, every other
/// id to 0 (background).
class OutputInstances {
public:
  static OutputInstances all() { return OutputInstances(); }
  explicit OutputInstances(const std::vector<int>& ids);
  int operator()(int id) const {
    if (id <= 0) return 0;
    if (all_) return id;
    return static_cast<std::size_t>(id) < kept_.size() && kept_[static_cast<std::size_t>(id)] ? id : 0;
  }

private:
  OutputInstances() : all_(true) {}
  bool all_ = false;
  std::vector<char> kept_;
};

/// Instance ids (CV_16UC1) of the map's stable surfels rendered as discs
/// from a pose, passed through `output` (ids above 65535 become 0). With the
/// frame's depth edges (and gate.enabled), pixels where the rendered surface
/// is not the one the frame measured take the label of the one it measured
/// (gateMaskByDepth; `relabelled`, when given, is increased by their number).
cv::Mat renderInstanceMask(const map::SplatRenderer& renderer, const map::SurfelMap& map, const Pose& camera_to_world,
                           int now, const OutputInstances& output = OutputInstances::all(),
                           const DepthEdges* edges = nullptr, const MaskDepthGateConfig& gate = {},
                           std::size_t* relabelled = nullptr);

}  // namespace instamap::semantics
