#pragma once
/// The mapping pipeline: composes preprocessing, model prediction, tracking
/// and fusion for one frame at a time. It holds state, not algorithms.
#include <memory>
#include <optional>
#include <string>

#include "instamap/core/camera.hpp"
#include "instamap/loop/loop_closure.hpp"
#include "instamap/loop/time_gap.hpp"
#include "instamap/map/splat_renderer.hpp"
#include "instamap/map/surfel_fusion.hpp"
#include "instamap/map/surfel_map.hpp"
#include "instamap/pipeline/config.hpp"
#include "instamap/preprocess/frame_preprocessor.hpp"
#include "instamap/semantics/boundary_refinement.hpp"
#include "instamap/semantics/instance_fusion.hpp"
#include "instamap/semantics/instance_table.hpp"
#include "instamap/tracking/colour_registration.hpp"
#include "instamap/tracking/joint_tracker.hpp"
#include "instamap/tracking/rgb_weight.hpp"

namespace instamap::pipeline {

struct StageTimes {  ///< milliseconds
  double preprocess = 0, predict = 0, track = 0, fuse = 0, semantics = 0, total = 0;
  double loop = 0;  ///< keyframes and relocalisation (part of total)
};

struct SemanticsResult {
  int detections = 0, matched = 0, created = 0, merged = 0;  ///< merged: instances found to be one object
  semantics::RefinementStats refinement;
  semantics::LabelIslandStats islands;  ///< label islands dropped at this frame (every semantics.islands_interval frames)
};

struct FrameResult {
  int index = 0;
  Pose pose = Pose::Identity();
  bool lost = false;
  std::string lost_reason;
  double w_rgb = 0.0;          ///< the weight the frame was tracked with: w_rgb_nominal times the colour check's factor
  double w_rgb_nominal = 0.0;  ///< the weight provider's w_rgb
  /// The colour registration test's score at this frame (colour_registration.hpp), -1 = not tested.
  double colour_registration = -1.0;
  tracking::TrackResult track;
  map::FusionStats fusion;
  StageTimes times;
  bool predicted_from_unstable = false;  ///< stable surfels covered too little of the view
  /// The map was laid out again in spatial order after this frame's fusion
  /// (map.reorder_interval): surfel slot indices changed.
  bool map_reordered = false;
  SemanticsResult semantics;
  int keyframe = -1;        ///< id of the keyframe this frame became, -1 = none
  /// Seconds since the previous frame when its timestamp showed a gap (the
  /// frame was relocalised rather than tracked), 0 = none.
  double time_gap = 0.0;
  /// Tracking resumed at this frame by relocalisation after the frames since
  /// `lost_since` were lost (-1 = not relocalised).
  int relocalised_after = -1;
  /// Where the accepted initial pose came from: a keyframe id, or
  /// loop::Relocaliser::kLastTrackedFrame / kLastTrackedPose.
  int relocalised_keyframe = -1;
  /// A loop-closure attempt at this frame (after fusion), if one was made.
  std::optional<loop::LoopAttempt> loop_closure;
  /// A closure accepted at an earlier frame, whose deformation was completed
  /// at the end of this one (its second pass; loop_closure.defer_apply).
  std::optional<loop::LoopApplied> loop_applied;
};

class Mapper {
public:
  Mapper(const MapperConfig& config, const CameraModel& camera, int width, int height,
         std::unique_ptr<tracking::RgbWeightProvider> rgb_weight);

  /// Tracks and fuses one frame (rgb CV_8UC3, depth CV_16UC1).
  FrameResult process(const cv::Mat& rgb, const cv::Mat& depth, std::optional<double> predicted_weight = std::nullopt);

  /// Semantic mapping: from now on every frame is also fused with instance
  /// semantics; a frame passes its detections (nullptr = none detected, so
  /// its pixels count as background in every surfel's p_o average).
  void enableSemantics() { semantic_ = true; }
  bool semantic() const { return semantic_; }
  /// `timestamp` (seconds, optional): a frame that follows the previous
  /// one by far more than the usual interval (relocalisation.max_time_gap)
  /// is relocalised instead of tracked.
  FrameResult process(const cv::Mat& rgb, const cv::Mat& depth, std::optional<double> predicted_weight,
                      const semantics::FrameSegmentation* detections, std::optional<double> timestamp = std::nullopt);
  const semantics::InstanceTable& instances() const { return instances_; }

  const map::SurfelMap& map() const { return map_; }
  map::SurfelMap& map() { return map_; }
  const map::SplatRenderer& renderer() const { return renderer_; }
  const MapperConfig& config() const { return config_; }
  const tracking::RgbWeightProvider& rgbWeight() const { return *rgb_weight_; }
  const tracking::ColourRegistration& colourCheck() const { return colour_check_; }
  int frames() const { return frame_; }
  const Pose& pose() const { return pose_; }
  /// Every processed frame's pose after all loop-closure deformations so far
  /// (index = frame; lost frames keep the pose they were held at).
  const std::vector<Pose>& finalTrajectory() const { return trajectory_; }
  /// Completes a loop closure still pending: one accepted at one of the last
  /// two frames processed, whose deformation would otherwise be finished at
  /// the end of the next frames (loop_closure.defer_apply). Call it after the last frame,
  /// before reading the final map or trajectory; processing may go on
  /// afterwards. Returns what was applied, if anything.
  /// With semantics it also drops the labels of the map's label islands
  /// (semantics.islands), so that the outputs read a map just cleaned; once
  /// per map state: again only after more frames or an applied closure.
  std::optional<loop::LoopApplied> flush();
  /// Surfel labels dropped as label islands so far (semantics.islands).
  std::size_t islandLabelsCleared() const { return island_labels_cleared_; }
  const loop::Relocaliser& relocaliser() const { return relocaliser_; }
  /// Whether frames keep their depth edges for the exported masks (on by
  /// default with semantics.mask_depth_gate; off when no masks will be
  /// written, e.g. `instamap run --no-masks`, to save their memory).
  void keepDepthEdges(bool keep) { keep_depth_edges_ = keep; }
  /// With semantics: frame `i`'s measured depth near its depth edges, for the
  /// exported masks (semantics.mask_depth_gate); nullptr when not recorded.
  const semantics::DepthEdges* depthEdges(std::size_t i) const {
    return i < depth_edges_.size() && depth_edges_[i].width > 0 ? &depth_edges_[i] : nullptr;
  }
  /// Memory held by those records.
  std::size_t depthEdgeBytes() const {
    std::size_t n = 0;
    for (const auto& e : depth_edges_) n += e.bytes();
    return n;
  }
  /// The exported masks' depth gate (semantics.mask_depth_gate and its keys).
  semantics::MaskDepthGateConfig maskGate() const { return config_.semantics.mask_gate; }
  /// True while tracking is lost and relocalisation has not yet succeeded.
  bool relocalising() const { return lost_since_ >= 0; }

private:
  MapperConfig config_;
  preprocess::FramePreprocessor preprocessor_;
  map::SurfelMap map_;
  map::SplatRenderer renderer_;
  tracking::JointTracker tracker_;
  tracking::ColourRegistration colour_check_;  // scales w_rgb down when colour is not registered to depth
  map::SurfelFusion fusion_;
  std::unique_ptr<tracking::RgbWeightProvider> rgb_weight_;
  double depth_units_per_metre_;
  semantics::InstanceFusion instance_fusion_;
  semantics::BoundaryRefiner refiner_;
  loop::Relocaliser relocaliser_;
  loop::TrackingHistory history_;
  loop::LoopCloser loop_closer_;
  std::vector<Pose> trajectory_;  // per frame, deformed with the map
  int reordered_at_ = 0;  // frame of the last SurfelMap::reorder()
  std::size_t reorder_cursor_ = 0;  // first slot of the next SurfelMap::reorderRange()
  tracking::JointTracker reloc_tracker_;  // the tracker without its per-frame jump limits (the camera may be far from a guess)  // the recent tracked frames' ICP statistics
  int lost_since_ = -1;  // first lost frame while relocalising, -1 = tracking
  loop::TimeGapDetector time_gaps_;
  semantics::InstanceTable instances_;
  semantics::SurfaceImage surface_;  // the surface mask outlines follow (reused between frames)
  std::vector<semantics::DepthEdges> depth_edges_;  // per frame, for the exported masks (empty record: none)
  bool semantic_ = false;
  bool keep_depth_edges_ = true;
  int frame_ = 0;
  std::size_t island_labels_cleared_ = 0;
  int islands_clean_at_ = -1;  // frames_ when the last label-island pass ran (-1: none yet)
  Pose pose_ = Pose::Identity();
  Pose motion_ = Pose::Identity();  // last inter-frame motion (camera frame)
};

}  // namespace instamap::pipeline
