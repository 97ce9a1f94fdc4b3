#include "instamap/loop/relocaliser.hpp"

#include <algorithm>
#include <chrono>
#include <exception>

#include <opencv2/calib3d.hpp>
#include <opencv2/features2d.hpp>
#include <opencv2/imgproc.hpp>

#include "short_number.hpp"
#include "../util/median.hpp"

namespace instamap::loop {

using util::median;

void TrackingHistory::add(const tracking::TrackResult& r, std::size_t valid_pixels) {
  rmse_.push_back(r.icp_rmse);
  inliers_.push_back(valid_pixels ? static_cast<double>(r.icp_inliers) / static_cast<double>(valid_pixels) : 0.0);
  rgb_.push_back(r.rgb_rmse);
  behind_.push_back(r.behind_model);
  if (rmse_.size() > static_cast<std::size_t>(frames_)) {
    rmse_.erase(rmse_.begin());
    inliers_.erase(inliers_.begin());
    rgb_.erase(rgb_.begin());
    behind_.erase(behind_.begin());
  }
}

double TrackingHistory::medianRmse() const { return ready() ? median(rmse_) : 0.0; }
double TrackingHistory::medianInlierFraction() const { return ready() ? median(inliers_) : 0.0; }
double TrackingHistory::medianRgbRmse() const { return ready() ? median(rgb_) : 0.0; }
double TrackingHistory::medianBehindModel() const { return ready() ? median(behind_) : 0.0; }

std::string registrationProblem(const tracking::TrackResult& r, std::size_t valid_pixels, const TrackingHistory& recent,
                                const RelocalisationConfig& c, bool relocalising) {
  if (r.lost) return (relocalising ? "tracking from it failed: " : "") + r.reason;
  if (relocalising && !(r.icp_rmse <= c.max_icp_rmse)) return "ICP residual " + detail::shortNumber(r.icp_rmse) + " m above the cap";
  if (!recent.ready()) return "";
  const double fraction = valid_pixels ? static_cast<double>(r.icp_inliers) / static_cast<double>(valid_pixels) : 0.0;
  const bool few = fraction < (relocalising ? c.min_registration_inlier_ratio : c.min_inlier_ratio) * recent.medianInlierFraction();
  const bool far = r.icp_rmse > (relocalising ? c.max_rmse_ratio : c.lost_rmse_ratio) * recent.medianRmse();
  // Live points behind the surfaces the map holds along their rays: the
  // sensor cannot have seen through them, so the pose is off (free_space.hpp).
  // Tracked frames only: a registration renders the whole stable map, whose
  // inactive surfaces hide more than the active ones the recent frames were
  // compared with (5-6 % behind at a right registration after a gap, against
  // 1 % for the tracked frames before it, on the synthetic scene).
  const bool behind = !relocalising &&
                      r.behind_model > std::max(c.min_behind_model, c.max_behind_ratio * recent.medianBehindModel());
  const bool dark = recent.medianRgbRmse() > 0.0 && r.rgb_rmse > c.max_rgb_ratio * recent.medianRgbRmse();
  // A registration must pass the other three; a tracked frame is lost when its
  // geometry disagrees (the residual or the points behind the model) and
  // its pairs or its photometric residual fail too: the light changing
  // raises the photometric residual alone, new surfaces lower the pairs alone.
  if (relocalising ? (few || far || dark) : ((far || behind) && (few || dark))) {
    return "ICP residual " + detail::shortNumber(r.icp_rmse) + " m, pairs " + detail::shortNumber(fraction) + " of the pixels, " +
           detail::shortNumber(r.behind_model) + " of the points behind the model, photometric residual " +
           detail::shortNumber(r.rgb_rmse) + ", against " + detail::shortNumber(recent.medianRmse()) + " m, " +
           detail::shortNumber(recent.medianInlierFraction()) + ", " + detail::shortNumber(recent.medianBehindModel()) + " and " +
           detail::shortNumber(recent.medianRgbRmse()) + " over the last tracked frames";
  }
  return "";
}

Relocaliser::Relocaliser(const RelocalisationConfig& config, const Intrinsics& K)
    : config_(config), K_(K), ferns_(config.ferns) {}

Relocaliser::Features Relocaliser::detect(const cv::Mat& bgr) const {
  cv::Mat grey;
  cv::cvtColor(bgr, grey, cv::COLOR_BGR2GRAY);
  Features f;
  cv::ORB::create(config_.max_features)->detectAndCompute(grey, cv::noArray(), f.keypoints, f.descriptors);
  return f;
}

Keyframe Relocaliser::describe(const cv::Mat& bgr, const cv::Mat& depth, const Pose& pose, int frame) const {
  Keyframe k;
  k.frame = frame;
  k.pose = pose;
  const Features f = detect(bgr);
  std::vector<int> rows;
  for (std::size_t i = 0; i < f.keypoints.size(); ++i) {
    const cv::Point2f& p = f.keypoints[i].pt;
    const int u = static_cast<int>(p.x + 0.5f), v = static_cast<int>(p.y + 0.5f);
    if (u < 0 || v < 0 || u >= depth.cols || v >= depth.rows) continue;
    const float z = depth.at<float>(v, u);
    if (!(z > 0.0f)) continue;
    const double zd = z;
    const Eigen::Vector3d c((static_cast<double>(p.x) - K_.cx) / K_.fx * zd, (static_cast<double>(p.y) - K_.cy) / K_.fy * zd, zd);
    k.points.push_back((pose * c).cast<float>());
    rows.push_back(static_cast<int>(i));
  }
  k.descriptors.create(static_cast<int>(rows.size()), f.descriptors.cols, f.descriptors.type());
  for (std::size_t r = 0; r < rows.size(); ++r) f.descriptors.row(rows[r]).copyTo(k.descriptors.row(static_cast<int>(r)));
  return k;
}

int Relocaliser::offerKeyframe(const FernCode& code, const cv::Mat& bgr, const cv::Mat& depth, const Pose& pose, int frame) {
  if (ferns_.size() > 0) {
    const auto near = ferns_.nearest(code, 1);
    if (!near.empty() && near.front().dissimilarity < config_.new_keyframe_dissimilarity) return -1;
  }
  Keyframe k = describe(bgr, depth, pose, frame);
  k.code = code;
  keyframes_.push_back(std::move(k));
  return ferns_.add(code);
}

void Relocaliser::rememberTrackedFrame(const cv::Mat& bgr, const cv::Mat& depth, const Pose& pose, int frame) {
  bgr.copyTo(last_bgr_);
  depth.copyTo(last_depth_);
  last_pose_ = pose;
  last_frame_ = frame;
  last_.reset();
}

bool Relocaliser::fit(const Features& f, const Keyframe& k, Candidate& c) const {
  if (k.descriptors.rows < config_.min_pnp_inliers || f.descriptors.empty()) return false;
  const cv::BFMatcher matcher(cv::NORM_HAMMING);
  std::vector<std::vector<cv::DMatch>> knn;
  matcher.knnMatch(f.descriptors, k.descriptors, knn, 2);
  std::vector<cv::Point3f> object;
  std::vector<cv::Point2f> image;
  for (const auto& pair : knn) {
    if (pair.size() < 2 || static_cast<double>(pair[0].distance) > config_.match_ratio * static_cast<double>(pair[1].distance)) continue;
    const Eigen::Vector3f& w = k.points[static_cast<std::size_t>(pair[0].trainIdx)];
    object.emplace_back(w.x(), w.y(), w.z());
    image.push_back(f.keypoints[static_cast<std::size_t>(pair[0].queryIdx)].pt);
  }
  if (object.size() < static_cast<std::size_t>(config_.min_pnp_inliers)) return false;
  const cv::Matx33d K(K_.fx, 0, K_.cx, 0, K_.fy, K_.cy, 0, 0, 1);
  cv::Mat rvec, tvec;
  std::vector<int> inliers;
  const bool ok = cv::solvePnPRansac(object, image, K, cv::noArray(), rvec, tvec, false, 300,
                                     static_cast<float>(config_.pnp_reprojection_px), 0.99, inliers, cv::SOLVEPNP_EPNP);
  if (!ok || inliers.size() < static_cast<std::size_t>(config_.min_pnp_inliers)) return false;
  cv::Matx33d R;
  cv::Rodrigues(rvec, R);
  Pose world_to_camera = Pose::Identity();
  for (int a = 0; a < 3; ++a) {
    for (int b = 0; b < 3; ++b) world_to_camera.linear()(a, b) = R(a, b);
    world_to_camera.translation()[a] = tvec.at<double>(a);
  }
  c.pose = world_to_camera.inverse();
  c.pnp_inliers = static_cast<int>(inliers.size());
  return true;
}

std::vector<std::optional<Relocaliser::Candidate>> Relocaliser::fitAll(const Features& f,
                                                                      const std::vector<Reference>& refs) const {
  // Each fit (matching, then PnP RANSAC, ~15 ms on 7-Scenes) is independent
  // of the others and deterministic (OpenCV's RANSAC seeds its own
  // generator), so they run in parallel and their results keep their order.
  std::vector<std::optional<Candidate>> out(refs.size());
  std::vector<std::exception_ptr> failed(refs.size());
  const auto n = static_cast<int>(refs.size());
#pragma omp parallel for schedule(dynamic, 1)
  for (int r = 0; r < n; ++r) {
    const auto R = static_cast<std::size_t>(r);
    try {
      Candidate c = refs[R].seed;
      if (fit(f, *refs[R].keyframe, c)) out[R] = c;
    } catch (...) {
      failed[R] = std::current_exception();
    }
  }
  for (const auto& e : failed)
    if (e) std::rethrow_exception(e);
  return out;
}

std::vector<Relocaliser::Reference> Relocaliser::references(const std::vector<FernDatabase::Match>& near) const {
  std::vector<Reference> refs;
  for (const auto& m : near) {
    Reference r{&keyframes_[static_cast<std::size_t>(m.id)], {}};
    r.seed.keyframe = m.id;
    r.seed.dissimilarity = m.dissimilarity;
    refs.push_back(r);
  }
  return refs;
}

std::vector<Relocaliser::Candidate> Relocaliser::candidates(const FernCode& code, const cv::Mat& bgr, const cv::Mat&) {
  std::vector<Candidate> out;
  const Features f = detect(bgr);
  if (f.keypoints.size() < static_cast<std::size_t>(config_.min_pnp_inliers)) return out;
  std::vector<Reference> refs;
  if (last_frame_ >= 0) {
    // The latest tracked frame first, as the stable sort below keeps it among equals.
    if (!last_) last_ = describe(last_bgr_, last_depth_, last_pose_, last_frame_);
    refs.push_back({&*last_, {}});
  }
  for (const auto& r : references(ferns_.nearest(code, static_cast<std::size_t>(config_.candidates)))) refs.push_back(r);
  for (const auto& c : fitAll(f, refs))
    if (c) out.push_back(*c);
  std::stable_sort(out.begin(), out.end(), [](const Candidate& a, const Candidate& b) { return a.pnp_inliers > b.pnp_inliers; });
  return out;
}

std::optional<Relocaliser::Candidate> Relocaliser::loopCandidate(const FernCode& code, const cv::Mat& bgr,
                                                                 int before_frame, double max_dissimilarity) const {
  std::vector<FernDatabase::Match> near;
  for (const auto& m : ferns_.nearest(code, static_cast<std::size_t>(config_.candidates))) {
    if (m.dissimilarity <= max_dissimilarity && keyframes_[static_cast<std::size_t>(m.id)].frame < before_frame) near.push_back(m);
  }
  if (near.empty()) return std::nullopt;
  const Features f = detect(bgr);
  if (f.keypoints.size() < static_cast<std::size_t>(config_.min_pnp_inliers)) return std::nullopt;
  std::optional<Candidate> best;
  for (const auto& c : fitAll(f, references(near)))
    if (c && (!best || c->pnp_inliers > best->pnp_inliers)) best = c;
  return best;
}

void Relocaliser::moveKeyframes(const std::function<Pose(const Pose&, int)>& moved) {
  for (auto& k : keyframes_) {
    const Pose to = moved(k.pose, k.frame);
    const Eigen::Isometry3f delta = (to * k.pose.inverse()).cast<float>();
    for (auto& p : k.points) p = delta * p;
    k.pose = to;
  }
  if (last_frame_ >= 0) {
    last_pose_ = moved(last_pose_, last_frame_);
    last_.reset();
  }
  queued_.clear();  // initial poses in the map before it moved
}

Relocaliser::Outcome Relocaliser::relocalise(const FernCode& code, const cv::Mat& bgr, const cv::Mat& depth,
                                             const Pose& last_pose, std::size_t valid_pixels, const TrackingHistory& recent,
                                             const std::function<tracking::TrackResult(const Pose&)>& register_from) {
  using Clock = std::chrono::steady_clock;
  const auto since = [](Clock::time_point t) { return std::chrono::duration<double, std::milli>(Clock::now() - t).count(); };
  Outcome out;
  if (queued_.empty()) {
    // A feature search: its initial poses are tried over this and the next
    // lost frames, registrations_per_frame at a time, so that no frame takes
    // the search and several registrations (each a render and a tracking).
    const auto t0 = Clock::now();
    const auto budget = static_cast<std::size_t>(config_.max_registrations);
    const auto distinct = [&](const Pose& p) {
      for (const auto& g : queued_)
        if ((g.pose.translation() - p.translation()).norm() < 0.01 &&
            Eigen::AngleAxisd(g.pose.linear().transpose() * p.linear()).angle() < 0.02)
          return false;
      return true;
    };
    for (const auto& c : candidates(code, bgr, depth))
      if (queued_.size() + 1 < budget && distinct(c.pose)) queued_.push_back(c);
    Candidate last;
    last.pose = last_pose;
    last.keyframe = kLastTrackedPose;
    queued_.push_back(last);
    out.searched = true;
    out.features_ms = since(t0);
  }
  out.problem = "no registration passed";
  for (int g = 0; g < config_.registrations_per_frame && !queued_.empty(); ++g) {
    const Candidate guess = queued_.front();
    queued_.erase(queued_.begin());
    const auto r0 = Clock::now();
    const tracking::TrackResult t = register_from(guess.pose);
    out.registration_ms.push_back(since(r0));
    const std::string problem = registrationProblem(t, valid_pixels, recent, config_, true);
    if (problem.empty()) {
      out.accepted = true;
      out.track = t;
      out.source = guess.keyframe;
      queued_.clear();
      return out;
    }
    if (g == 0) out.problem = problem;
  }
  return out;
}

}  // namespace instamap::loop
