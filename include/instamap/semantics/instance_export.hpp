#pragma once
/// What a semantic run hands over: per-instance summaries (instances.json),
/// per-object surfel clouds, instance colours, and instance masks rendered
/// from the final map (the paper's "2D masks obtained by reprojecting the
/// reconstructed 3D model").
#include <filesystem>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include "instamap/map/splat_renderer.hpp"
#include "instamap/map/surfel_map.hpp"
#include "instamap/semantics/instance_table.hpp"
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

/// One summary per instance of the table that owns at least one surfel and
/// was detected in at least `min_observations` frames.
std::vector<InstanceSummary> summarizeInstances(const map::SurfelMap& map, const InstanceTable& table,
                                                int min_observations = 1);

/// {"classes": [...], "instances": [{"id", "class", "class_probs", "observations", "surfels", "bbox_min", "bbox_max"}]}
json::Value instancesToJson(const std::vector<InstanceSummary>& summaries, const std::vector<std::string>& classes);

/// A distinct, deterministic RGB colour (0..255) per instance id; grey for 0.
Eigen::Vector3f instanceColour(int id);

/// File name of an object's cloud: "<id>_<class>.ply" (class sanitised).
std::string objectFileName(const InstanceSummary& s);

/// Instance ids (CV_16UC1) of the map rendered as discs from a pose; only
/// the ids listed in `keep` (all when empty), others become 0.
cv::Mat renderInstanceMask(const map::SplatRenderer& renderer, const map::SurfelMap& map, const Pose& camera_to_world,
                           int now, const std::vector<int>& keep = {});

}  // namespace instamap::semantics
