#pragma once
/// Local and global loop closure (ElasticFusion, Whelan et al. IJRR 2016,
/// Secs. 4-5) on the embedded deformation graph:
/// - local: the inactive part of the map (stable surfels not updated within
///   the active window) is rendered at the tracked pose, and the frame is
///   registered to it with the frame-to-model tracker; a registration that
///   passes the acceptance tests gives constraints that move where the
///   active map puts the frame's points onto where the inactive map says they
///   are, while the inactive surfaces seen are pinned in place;
/// - global: a fern match with a keyframe older than the active window gives
///   an initial pose from the keyframe's features (PnP), the frame is
///   registered to the inactive map from there, and the same constraints follow;
/// - the graph is built from the map's surfels (ordered by the time each was
///   last updated) and optimised; a closure whose constraints stay apart
///   after optimisation is rejected. An accepted one deforms every surfel,
///   the current pose and every frame's pose, merges the active surfels that
///   now coincide with inactive ones into them, and makes the inactive
///   surfaces seen active again, so that the revisited place is fused, not
///   mapped twice.
#include <functional>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "instamap/core/pose.hpp"
#include "instamap/loop/deformation_graph.hpp"
#include "instamap/loop/relocaliser.hpp"
#include "instamap/map/splat_renderer.hpp"
#include "instamap/map/surfel_map.hpp"
#include "instamap/preprocess/frame_preprocessor.hpp"
#include "instamap/tracking/joint_tracker.hpp"

namespace instamap::loop {

struct LoopClosureConfig {
  bool enabled = true;                 ///< false: no loop closure (--no-loop-closure)
  int local_interval = 5;              ///< tracked frames between local loop attempts, [1, 100000]
  bool global = true;                  ///< also close global loops through fern matches
  double global_dissimilarity = 0.2;   ///< a keyframe this similar (fern codes) is a global loop candidate, [0, 1]
  int global_interval = 5;             ///< tracked frames between global loop attempts, [1, 100000]
  double min_inactive_coverage = 0.2;  ///< share of the image the inactive map must cover to try a loop, [0, 1]
  /// Metres: a correction that moves the frame's points less (RMS), or less
  /// than the registration's ICP residual, is no loop to close, [0, 1]
  double min_correction = 0.005;
  double max_correction = 0.3;         ///< metres: a local loop moving the camera more is refused, (0, 10]
  double max_correction_deg = 30.0;    ///< degrees, (0, 180]
  double max_rmse_ratio = 2.5;         ///< registration ICP residual against the recent tracked frames' (the old map fits the frame less well than the map it is tracked against), [1, 100]
  double min_overlap_inliers = 0.25;   ///< ICP pairs as a share of the pixels the inactive map covers, [0, 1]
  double occlusion_margin = 0.1;       ///< metres: inactive surfaces this far behind the measured depth are hidden (not rendered for the registration), (0, 10]
  double min_residual_improvement = 0.25;  ///< the registration must lower the ICP RMSE against the inactive map by this share of its value at the tracked pose, [0, 1)
  /// The registration must explain its motion: the drop of the mean squared
  /// ICP residual must reach this share of the mean squared displacement of
  /// the frame's points (1/3 for a motion the surfaces' normals see in full
  /// in every direction, 0 for a slide along a plane), [0, 1]
  double min_explained_motion = 0.1;
  double min_constraint_share = 0.02;  ///< weakest direction's share of the translation information (degenerate geometry), [0, 1]
  int constraint_stride = 16;          ///< pixels between sampled constraints (each way), [1, 640]
  double pin_weight = 1.0;             ///< weight of the pins holding the inactive surfaces, relative to the loop constraints, (0, 1e6]
  double max_mean_error_after = 0.01;  ///< metres: a closure whose constraints stay farther apart on average is rejected, (0, 1]
  double merge_distance = 1.0;         ///< a reactivated surfel absorbs an active one closer than this times its radius, [0, 10]
  double merge_normal_deg = 30.0;      ///< ... whose normal is within this angle, [0, 180]
  /// Spread an accepted registration over the next frames
  /// (LoopCloser::applyPending; Mapper::flush after the last frame): the
  /// graph's optimisation (and its check, which can still refuse the
  /// closure) at the end of the first, the active surfels and every pose at
  /// the end of the second, the inactive surfels (apply_chunk_slots) and the
  /// merging at the end of the third and later ones; so that registration,
  /// optimisation and each part of the deformation fall in different frames.
  /// false: all in the frame of the attempt
  bool defer_apply = true;
  /// With defer_apply: the second pass deforms at most this many map slots
  /// per frame, continuing at the end of the following frames; the merging
  /// comes with its last part (0: the whole second pass in one frame), [0, 1e9]
  int apply_chunk_slots = 1000000;
  /// With defer_apply: Levenberg-Marquardt iterations of the graph's
  /// optimisation per frame (of graph.iterations), continuing at the end of
  /// the following frames (0: the whole optimisation in one frame), [0, 1000]
  int solve_iterations_per_frame = 2;
  DeformationGraphConfig graph;
};

/// One loop-closure attempt, as report.json lists it.
struct LoopAttempt {
  int frame = 0;
  bool global = false;
  int keyframe = -1;          ///< global: the matched keyframe's id
  bool accepted = false;
  std::string reason;         ///< why rejected ("" = accepted)
  double inactive_coverage = 0.0;
  double rmse_before = 0.0, rmse_after = 0.0;  ///< ICP RMSE against the inactive map at the tracked and the registered pose (metres)
  double displacement = 0.0;  ///< RMS displacement of the frame's points by the correction (metres)
  double correction_m = 0.0, correction_deg = 0.0;  ///< registered pose against the tracked one
  int constraints = 0, nodes = 0;
  double error_before = 0.0, error_after = 0.0;     ///< mean constraint distance (metres)
  std::size_t surfels_deformed = 0, surfels_merged = 0, surfels_reactivated = 0;
  double ms = 0.0;             ///< in the attempt's frame: render + track, graph (+ its optimisation and the deformation when not deferred)
  double register_ms = 0.0, solve_ms = 0.0, apply_ms = 0.0;  ///< render + track, graph + optimisation, deformation + merging
  int applied_at = -1;        ///< the frame at whose end the deformation was applied (-1: not accepted, or not yet)
};

/// An accepted closure's deformation, applied (LoopCloser::applyPending).
struct LoopApplied {
  int frame = -1;       ///< the attempt's frame
  int applied_at = -1;  ///< the frame at whose end it was applied (-1: refused by its deferred solve)
  std::size_t surfels_deformed = 0, surfels_merged = 0, surfels_reactivated = 0;
  double ms = 0.0;      ///< the deformation and merging, over all their frames
  /// With defer_apply the graph is solved at the end of the frame after the
  /// attempt: its figures, and why it refused the closure ("" = it did not).
  bool solve_deferred = false;
  std::string rejected;
  double error_before = 0.0, error_after = 0.0, solve_ms = 0.0;
};

/// Why a loop registration is refused ("" = accepted): the tracker's own
/// failure, an ICP residual above max_rmse_ratio of the recent tracked
/// frames', too few ICP pairs for the pixels the inactive map covers, a
/// weakest direction of the translation information below
/// min_constraint_share (e.g. one plane, along which the pose can slide), a
/// correction that moves the points less than min_correction or the
/// residual (already aligned) or the camera more than max_correction (local
/// loops), a residual that does not drop by min_residual_improvement, or a
/// drop that explains too little of the points' motion (a slide).
/// `rmse_before`: the ICP RMSE against the inactive map at the tracked pose;
/// a registration that does not lower it by min_residual_improvement moved
/// the camera without the data asking for it (partial or grazing overlap).
/// `displacement`: the RMS distance the correction moves the frame's points.
std::string loopRegistrationProblem(const tracking::TrackResult& r, std::size_t covered_pixels,
                                    const TrackingHistory& recent, const LoopClosureConfig& c, const Pose& tracked,
                                    double rmse_before, double displacement, bool global);

/// The weakest direction's share of the translation information of a
/// Gauss-Newton system (smallest eigenvalue of its translation block over the
/// block's trace): 1/3 for well-spread normals, 0 for a single plane.
double translationConstraintShare(const Eigen::Matrix<double, 6, 6>& A);

class LoopCloser {
public:
  LoopCloser(const LoopClosureConfig& config, const map::SplatRenderer& renderer);

  /// Everything the attempts need from the frame just tracked and fused.
  struct FrameInput {
    const preprocess::FramePyramid* frame = nullptr;
    double w_rgb = 0.0;
    int now = 0;
    const TrackingHistory* recent = nullptr;
    const FernCode* code = nullptr;           ///< the frame's fern code (global loops)
    Relocaliser* relocaliser = nullptr;       ///< keyframes and their features (global loops)
  };

  /// Tries a loop at this frame when one is due (and none is pending): a
  /// global one first when a keyframe outside the active window matches,
  /// else a local one. Returns the attempt (none when none was due or the
  /// inactive map is out of view). An accepted closure's deformation is then
  /// pending (defer_apply) or, without deferral, applied at once as
  /// applyPending does.
  std::optional<LoopAttempt> attempt(map::SurfelMap& map, const tracking::JointTracker& tracker,
                                     const tracking::JointTracker& free_tracker, const FrameInput& in, Pose& pose,
                                     std::vector<Pose>& trajectory);
  /// Whether an accepted closure is not yet wholly applied.
  bool pending() const { return pending_.has_value(); }
  /// Applies the pending closure's deformation (none pending: nothing), in
  /// two passes (one per call with defer_apply, else both):
  /// 1. the active surfels whose nodes moved, every pose in `trajectory`
  ///    (index = frame, bound at its frame), `pose` (frame `now`'s), the
  ///    relocaliser's keyframes; returns nothing yet (defer_apply);
  /// 2. the surfels that were inactive at the first pass; then the active
  ///    surfels that coincide with the revisited inactive ones seen from
  ///    `pose` merge into them, and those become active again (updated at
  ///    `now`); returns what the closure did, both passes together.
  std::optional<LoopApplied> applyPending(map::SurfelMap& map, int now, Relocaliser* relocaliser, Pose& pose,
                                          std::vector<Pose>& trajectory);

  const LoopClosureConfig& config() const { return config_; }

private:
  std::optional<LoopAttempt> close(map::SurfelMap& map, const tracking::JointTracker& tracker, const FrameInput& in,
                                   const Pose& guess, bool global, int keyframe, Pose& pose,
                                   std::vector<Pose>& trajectory);
  struct Pending {
    // A constructor of its own: clang cannot default-construct a nested
    // class with member initialisers inside std::optional of the enclosing one.
    Pending(DeformationGraph g, int attempt_frame) : graph(std::move(g)), frame(attempt_frame) {}
    DeformationGraph graph;  // optimised once stage >= 0
    int frame = 0;           // the attempt's
    int stage = 0;           // -1: to optimise, 0: nothing applied yet, 1: the first pass done
    std::vector<DeformationConstraint> constraints;  // stage -1
    int solve_iterations = 0;       // stage -1: optimisation iterations done
    double trust_radius = 0.0;      // ... and where the next part continues
    bool solve_deferred = false;
    double error_before = 0.0, error_after = 0.0, solve_ms = 0.0;
    std::size_t next_slot = 0;  // the second pass: slots below this are done
    std::vector<std::uint8_t> first_pass;  // per slot: deformed (or considered) in the first pass
    int first_pass_time = 0;
    std::size_t deformed = 0;
    double ms = 0.0;
  };
  LoopClosureConfig config_;
  const map::SplatRenderer& renderer_;
  int last_local_ = -1000000, last_global_ = -1000000;
  std::optional<Pending> pending_;
};

}  // namespace instamap::loop
