#pragma once
/// Relocalisation (issue 12; ElasticFusion, Whelan et al. 2016, Sec. 5, with
/// Glocker et al.'s ferns): while tracking works, frames whose fern code is
/// dissimilar enough to every stored keyframe become keyframes (pose, code,
/// and ORB features with their world points from the depth image). Once
/// tracking is lost, a frame's nearest keyframes by fern code are matched to
/// it by their features; a PnP RANSAC fit to the matches gives an initial pose
/// that the frame-to-model tracker then refines against the map, and the
/// result counts only when it passes the acceptance test
/// (registrationProblem). The feature step lets the camera be found some
/// distance from where a keyframe was taken, which the tracker alone cannot
/// bridge (its basin is a few centimetres).
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include "instamap/core/camera.hpp"
#include "instamap/core/pose.hpp"
#include "instamap/loop/fern_database.hpp"
#include "instamap/tracking/joint_tracker.hpp"

namespace instamap::loop {

struct RelocalisationConfig {
  bool enabled = true;                      ///< relocalise after tracking is lost (false: keep the old behaviour)
  FernConfig ferns;
  double new_keyframe_dissimilarity = 0.31; ///< a tracked frame becomes a keyframe when its code differs this much from all, [0, 1]
  int candidates = 5;                       ///< nearest keyframes whose features are matched per lost frame, [1, 100]
  int max_registrations = 3;                ///< initial poses one feature search gives (PnP poses, then the last tracked pose), [1, 100]
  int registrations_per_frame = 1;          ///< of them, registrations (render + track) tried per lost frame; the rest on the next lost frames, [1, 100]
  int max_features = 1000;                  ///< ORB features per image, [50, 10000]
  double match_ratio = 0.9;                 ///< Lowe's ratio test of descriptor matches, (0, 1]
  int min_pnp_inliers = 10;                 ///< matches agreeing with a PnP pose for it to be tried, [6, 10000]
  double pnp_reprojection_px = 3.0;         ///< RANSAC inlier threshold (pixels), (0, 100]
  // Acceptance, relative to the recent tracked frames (their medians over
  // `history` frames), so that it holds for any sensor noise and scene: a
  // registration, and every tracked frame, must keep its ICP residual within
  // max_rmse_ratio of theirs and its share of ICP pairs above min_inlier_ratio
  // of theirs. A frame tracked to a wrong pose (after a gap, the camera far
  // from the guess) shows both; a wrong registration that slides along a
  // plane keeps its pairs but not its residual.
  int history = 30;                         ///< tracked frames whose medians are the reference, [3, 10000]
  double max_rmse_ratio = 1.5;              ///< of the reference ICP RMSE (registrations), [1, 100]
  /// A tracked frame is lost when its ICP RMSE exceeds this ratio of the
  /// reference's and its pairs or its photometric residual fail too, [1, 100].
  double lost_rmse_ratio = 1.25;
  double max_rgb_ratio = 1.5;               ///< of the reference photometric RMSE, [1, 100]
  /// The share of live points behind the model surface along their rays
  /// (TrackResult::behind_model) that counts as the geometry disagreeing:
  /// above max_behind_ratio of the reference's and above min_behind_model
  /// (tracked frames only).
  double max_behind_ratio = 4.0;            ///< of the reference share behind the model, [1, 100]
  double min_behind_model = 0.05;           ///< share behind the model always allowed, [0, 1]
  double min_inlier_ratio = 0.75;           ///< of the reference share of ICP pairs, [0, 1]
  /// A registration's share of ICP pairs may be lower (after a gap the view
  /// holds surfaces the map does not have yet), [0, 1].
  double min_registration_inlier_ratio = 0.5;
  double max_icp_rmse = 0.03;               ///< absolute cap of a registration's RMSE (metres), (0, 1]
  /// A frame whose timestamp follows the previous frame's by more than this
  /// many times the usual interval (median of the last `history`) comes after
  /// missing frames: it is relocalised, not tracked from the
  /// constant-velocity guess; 0 = off, [0, 1e6]. Only where frames carry
  /// timestamps (the CLI's sequences; Mapper::process's timestamp).
  double max_time_gap = 10.0;
};

/// The recent tracked frames' ICP statistics: the reference of the acceptance test.
class TrackingHistory {
public:
  explicit TrackingHistory(int frames = 30) : frames_(frames) {}
  void add(const tracking::TrackResult& r, std::size_t valid_pixels);
  /// Median of the recent frames (0 when there are fewer than 3).
  double medianRmse() const;
  double medianInlierFraction() const;
  double medianRgbRmse() const;
  double medianBehindModel() const;
  bool ready() const { return rmse_.size() >= 3; }

private:
  int frames_;
  std::vector<double> rmse_, inliers_, rgb_, behind_;  // oldest first
};

struct Keyframe {
  int frame = 0;
  Pose pose = Pose::Identity();
  FernCode code;
  std::vector<Eigen::Vector3f> points;  ///< world points of the features with depth
  cv::Mat descriptors;                  ///< ORB, one row per point
};

/// Why a registration or a tracked frame is refused ("" = accepted), against
/// the recent frames: a registration needs its ICP residual, its share of ICP
/// pairs over the pixels with depth (`valid_pixels`) and its photometric
/// residual all within their ratios, and its ICP residual under the absolute
/// cap; a tracked frame is lost when its
/// geometry disagrees (ICP residual above lost_rmse_ratio of the recent
/// frames', or too many points behind the model) and its pairs or
/// photometric residual fail too (the light changing raises the photometric
/// residual alone, new surfaces lower the pairs alone). With no history yet
/// only the tracker's own tests and the cap apply.
std::string registrationProblem(const tracking::TrackResult& r, std::size_t valid_pixels, const TrackingHistory& recent,
                                const RelocalisationConfig& c, bool relocalising);

class Relocaliser {
public:
  Relocaliser(const RelocalisationConfig& config, const Intrinsics& K);

  /// The frame's fern code (bgr CV_8UC3, depth CV_32F metres, 0 = invalid).
  FernCode encode(const cv::Mat& bgr, const cv::Mat& depth) const { return ferns_.encode(bgr, depth); }

  /// Stores the frame as a keyframe when its code is dissimilar enough to
  /// every stored one (or it is the first); returns its id, else -1.
  int offerKeyframe(const FernCode& code, const cv::Mat& bgr, const cv::Mat& depth, const Pose& camera_to_world, int frame);

  static constexpr int kLastTrackedFrame = -1;  ///< the pose from the last tracked frame's features
  static constexpr int kLastTrackedPose = -2;   ///< the last tracked pose itself (no features)
  struct Candidate {
    Pose pose = Pose::Identity();  ///< camera-to-world initial guess
    int keyframe = kLastTrackedFrame;  ///< keyframe id whose features gave the pose, or one of the two below
    int pnp_inliers = 0;
    double dissimilarity = 1.0;
  };
  /// Keeps the latest tracked frame (a copy of its images): after a short
  /// gap it is the view nearest to the lost camera, nearer than any keyframe.
  void rememberTrackedFrame(const cv::Mat& bgr, const cv::Mat& depth, const Pose& camera_to_world, int frame);

  /// Initial poses for a lost frame from the features of the latest tracked
  /// frame (keyframe -1) and of its nearest keyframes, most PnP inliers
  /// first; none when no features fit.
  std::vector<Candidate> candidates(const FernCode& code, const cv::Mat& bgr, const cv::Mat& depth);

  struct Outcome {
    bool accepted = false;
    tracking::TrackResult track;       ///< the accepted registration (empty when none)
    int source = kLastTrackedPose;     ///< where its initial pose came from (Candidate::keyframe)
    std::string problem;               ///< why the first registration tried was refused
    bool searched = false;             ///< this frame ran a feature search (no initial poses were left)
    double features_ms = 0.0;          ///< its time: ORB features, matching and PnP (ms)
    std::vector<double> registration_ms;  ///< each registration tried in this frame, in order (ms)
  };
  /// One relocalisation attempt for a lost frame. When no initial poses are
  /// left from an earlier lost frame, a feature search gives at most
  /// max_registrations of them (the PnP poses with the most inliers,
  /// near-duplicates skipped, then `last_pose`). Of these, the next
  /// registrations_per_frame are registered by `register_from`, which renders
  /// the map there and tracks; the rest wait for the next lost frames. The
  /// first registration that passes registrationProblem against `recent` is
  /// accepted, and the poses left are dropped.
  Outcome relocalise(const FernCode& code, const cv::Mat& bgr, const cv::Mat& depth, const Pose& last_pose,
                     std::size_t valid_pixels, const TrackingHistory& recent,
                     const std::function<tracking::TrackResult(const Pose&)>& register_from);

  /// Global loop closure: the best initial pose from the features of the
  /// keyframes nearest by fern code that were taken before `before_frame` and
  /// are within `max_dissimilarity`; none when no such keyframe's features fit.
  std::optional<Candidate> loopCandidate(const FernCode& code, const cv::Mat& bgr, int before_frame,
                                         double max_dissimilarity) const;

  /// After the map was deformed: each keyframe (and the latest tracked frame)
  /// takes the pose `moved` gives it, its feature points moving rigidly with it.
  void moveKeyframes(const std::function<Pose(const Pose& camera_to_world, int frame)>& moved);

  const std::vector<Keyframe>& keyframes() const { return keyframes_; }
  const RelocalisationConfig& config() const { return config_; }

private:
  struct Features {
    std::vector<cv::KeyPoint> keypoints;
    cv::Mat descriptors;
  };
  Features detect(const cv::Mat& bgr) const;
  /// Keyframe fields (pose, frame, features with world points) of a view.
  Keyframe describe(const cv::Mat& bgr, const cv::Mat& depth, const Pose& camera_to_world, int frame) const;
  /// A PnP pose of the query features from a keyframe's, if enough agree.
  bool fit(const Features& query, const Keyframe& k, Candidate& out) const;
  /// A view to fit a lost frame's features to, and the candidate it gives
  /// (its id and dissimilarity) before the fit fills in the pose.
  struct Reference {
    const Keyframe* keyframe;
    Candidate seed;
  };
  /// The keyframes of fern matches as references.
  std::vector<Reference> references(const std::vector<FernDatabase::Match>& near) const;
  /// fit() against each reference, in parallel, the results in their order.
  std::vector<std::optional<Candidate>> fitAll(const Features& query, const std::vector<Reference>& refs) const;
  RelocalisationConfig config_;
  Intrinsics K_;
  FernDatabase ferns_;
  std::vector<Keyframe> keyframes_;
  cv::Mat last_bgr_, last_depth_;
  Pose last_pose_ = Pose::Identity();
  int last_frame_ = -1;
  std::optional<Keyframe> last_;  // the latest tracked frame described, once needed
  std::vector<Candidate> queued_;  // initial poses of the last feature search not tried yet
};

}  // namespace instamap::loop
