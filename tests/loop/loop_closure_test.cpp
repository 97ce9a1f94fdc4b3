// Loop closure (issue 12): the acceptance test of a loop registration, and
// the information share that finds degenerate geometry.
#include <gtest/gtest.h>

#include "instamap/core/se3.hpp"
#include "instamap/loop/loop_closure.hpp"
#include "instamap/map/surfel_fusion.hpp"
#include "instamap/synth/camera_path.hpp"
#include "instamap/synth/renderer.hpp"
#include "instamap/synth/scene.hpp"
#include "instamap/synth/sequence_writer.hpp"

namespace instamap::loop {
namespace {

/// sum J^T J of point-to-plane rows [n, p x n] for the given points and normals.
Eigen::Matrix<double, 6, 6> information(const std::vector<Eigen::Vector3d>& p, const std::vector<Eigen::Vector3d>& n) {
  Eigen::Matrix<double, 6, 6> A = Eigen::Matrix<double, 6, 6>::Zero();
  for (std::size_t i = 0; i < p.size(); ++i) {
    Eigen::Matrix<double, 6, 1> J;
    J << n[i], p[i].cross(n[i]);
    A += J * J.transpose();
  }
  return A;
}

/// Points on one plane (z = 1), or on three faces of a box.
Eigen::Matrix<double, 6, 6> scene(bool box) {
  std::vector<Eigen::Vector3d> p, n;
  for (int i = 0; i < 20; ++i) {
    for (int j = 0; j < 20; ++j) {
      const double a = -0.5 + i / 19.0, b = -0.5 + j / 19.0;
      p.emplace_back(a, b, 1.0);
      n.emplace_back(0, 0, -1);
      if (box) {
        p.emplace_back(-0.5, a, 1.0 + 0.5 * (b + 0.5));
        n.emplace_back(1, 0, 0);
        p.emplace_back(a, -0.5, 1.0 + 0.5 * (b + 0.5));
        n.emplace_back(0, 1, 0);
      }
    }
  }
  return information(p, n);
}

TEST(LoopClosure, InformationShareFindsASinglePlane) {
  EXPECT_LT(translationConstraintShare(scene(false)), 1e-9);
  EXPECT_NEAR(translationConstraintShare(scene(true)), 1.0 / 3.0, 1e-6);
  EXPECT_EQ(translationConstraintShare(Eigen::Matrix<double, 6, 6>::Zero()), 0.0);
}

struct Case {
  tracking::TrackResult r;
  TrackingHistory recent{30};
  LoopClosureConfig c;
  Pose tracked = Pose::Identity();
  std::size_t covered = 10000;
  double rmse_before = 0.02;
  double displacement = 0.03;
  Case() {
    tracking::TrackResult h;
    h.icp_rmse = 0.005;
    h.icp_inliers = 50000;
    for (int i = 0; i < 10; ++i) recent.add(h, 100000);
    r.icp_rmse = 0.006;
    r.icp_inliers = 8000;
    r.information = scene(true);
    r.pose = Pose::Identity();
    r.pose.translation() = Eigen::Vector3d(0.03, 0.0, 0.0);
  }
  std::string problem(bool global = false) const {
    return loopRegistrationProblem(r, covered, recent, c, tracked, rmse_before, displacement, global);
  }
};

TEST(LoopClosure, AGoodRegistrationIsAccepted) { EXPECT_EQ(Case().problem(), ""); }

TEST(LoopClosure, WrongRegistrationsAreRejected) {
  {
    Case k;
    k.r.lost = true;
    k.r.reason = "too few ICP inliers";
    EXPECT_NE(k.problem().find("registration failed"), std::string::npos);
  }
  {
    Case k;  // far worse fit than the recent frames
    k.r.icp_rmse = 0.015;
    k.rmse_before = 0.05;
    EXPECT_NE(k.problem().find("ICP residual"), std::string::npos) << k.problem();
  }
  {
    Case k;  // pairs on a fraction of what the inactive map covers
    k.r.icp_inliers = 2000;
    EXPECT_NE(k.problem().find("ICP pairs"), std::string::npos) << k.problem();
  }
  {
    Case k;  // a single plane: the registration can slide along it
    k.r.information = scene(false);
    EXPECT_NE(k.problem().find("degenerate"), std::string::npos) << k.problem();
  }
  {
    Case k;  // moved 3 cm but fits no better than where tracking put it
    k.rmse_before = 0.0065;
    EXPECT_NE(k.problem().find("lowers the ICP residual only"), std::string::npos) << k.problem();
  }
  {
    Case k;  // a 5 cm shift of the points that lowers the residual only from 8 to 6 mm: a slide
    k.rmse_before = 0.008;
    k.displacement = 0.05;
    EXPECT_NE(k.problem().find("slides"), std::string::npos) << k.problem();
  }
  {
    Case k;  // a jump no local loop makes
    k.displacement = 0.5;
    k.r.pose.translation() = Eigen::Vector3d(0.5, 0.0, 0.0);
    EXPECT_NE(k.problem().find("too large"), std::string::npos) << k.problem();
    EXPECT_EQ(k.problem(true), "");  // a global loop may
  }
  {
    Case k;  // the points move less than the fit's residual: nothing to correct
    k.displacement = 0.004;
    EXPECT_EQ(k.problem(), "already aligned");
    k.displacement = 0.0055;
    k.r.icp_rmse = 0.006;
    EXPECT_EQ(k.problem(), "already aligned");
  }
}

/// A revisited place: the map holds the surfaces seen from `truth` twice,
/// once as mapped long ago (inactive, frame 0) and once as the drifted
/// tracker mapped them again (active, frame `now`, moved by `drift`). The
/// live frame is seen from `truth`; tracking put it at drift * truth.
struct Revisit {
  static constexpr int W = 320, H = 240, now = 300;
  Intrinsics K = synth::syntheticIntrinsics(W, H);
  map::SurfelMap m;
  preprocess::FramePyramid live;
  Pose truth = synth::cameraPose({}, 3.0), drift = Pose::Identity();
  std::size_t per_copy = 0;
  explicit Revisit(bool drifted = true) {
    if (drifted) {
      drift.linear() = Eigen::AngleAxisd(0.6 * M_PI / 180.0, Eigen::Vector3d::UnitZ()).toRotationMatrix();
      drift.translation() = Eigen::Vector3d(0.03, -0.015, 0.01);
    }
    static const synth::Scene scene = synth::makeDefaultScene();
    synth::RenderConfig rc;
    rc.width = W;
    rc.height = H;
    rc.K = K;
    rc.noise = false;
    const synth::RenderedFrame f = synth::render(scene, truth, rc, 1);
    const preprocess::FramePreprocessor pre({}, K, rc.depth_units_per_metre);
    live = pre.process(f.rgb, f.depth);
    const auto& L = live.levels[0];
    for (int copy = 0; copy < 2; ++copy) {
      const Pose to_world = copy == 0 ? truth : drift * truth;
      for (int v = 0; v < H; ++v) {
        for (int u = 0; u < W; ++u) {
          const cv::Vec3f q = L.vertex.at<cv::Vec3f>(v, u), n = L.normal.at<cv::Vec3f>(v, u);
          if (std::isnan(q[0]) || std::isnan(n[0])) continue;
          map::Surfel s;
          s.position = (to_world * Eigen::Vector3d(q[0], q[1], q[2])).cast<float>();
          s.normal = (to_world.linear() * Eigen::Vector3d(n[0], n[1], n[2])).cast<float>();
          s.radius = map::surfelRadius(q[2], static_cast<float>(K.fx), std::abs(n[2]), 0.5f, 0.05f);
          const cv::Vec3b c = f.rgb.at<cv::Vec3b>(v, u);
          s.colour = Eigen::Vector3f(c[2], c[1], c[0]);
          s.confidence = 20.0f;
          s.init_time = s.last_update = copy == 0 ? 0 : now;
          m.add(s);
        }
      }
      if (copy == 0) per_copy = m.size();
    }
  }
};

/// Recent tracked frames with a 3 mm ICP residual and half of the pixels paired.
TrackingHistory typicalHistory() {
  TrackingHistory recent(30);
  tracking::TrackResult typical;
  typical.icp_rmse = 0.003;
  typical.icp_inliers = 30000;
  for (int i = 0; i < 10; ++i) recent.add(typical, 60000);
  return recent;
}

/// A loop attempt at the revisited place: the renderer, tracker, recent
/// history and frame input, the camera at the drifted pose.
struct RevisitAttempt {
  Revisit r;
  const map::SplatRenderer renderer{{}, r.K, Revisit::W, Revisit::H};
  const tracking::JointTracker tracker;
  const TrackingHistory recent = typicalHistory();
  LoopCloser::FrameInput in;
  Pose pose = r.drift * r.truth;
  RevisitAttempt() {
    in.frame = &r.live;
    in.now = Revisit::now;
    in.recent = &recent;
  }
  RevisitAttempt(const RevisitAttempt&) = delete;
  RevisitAttempt& operator=(const RevisitAttempt&) = delete;
  /// A node per 500 surfels: this small map (one view, twice) then gets about
  /// 150 nodes, so that the 16 nearest in time to a surfel are of its own copy.
  static LoopClosureConfig config() {
    LoopClosureConfig c;
    c.graph.surfels_per_node = 500;
    return c;
  }
};

/// Calls applyPending (at most 10 times) until the pending closure reports
/// its outcome; `between` runs after each call that returned nothing.
/// `calls` receives how many calls it took.
template <class Between>
std::optional<LoopApplied> applyUntilReported(LoopCloser& closer, map::SurfelMap& m, Pose& pose,
                                              std::vector<Pose>& trajectory, int& calls, Between between) {
  std::optional<LoopApplied> x;
  calls = 0;
  while (!x && calls < 10) {
    x = closer.applyPending(m, Revisit::now, nullptr, pose, trajectory);
    ++calls;
    if (!x) between();
  }
  return x;
}

TEST(LoopClosure, ALocalLoopMovesTheDriftedSurfacesOntoTheOldOnesAndMergesThem) {
  // Deferred (the deformation at the end of the next frame, here at the
  // same pose), deferred with the second pass in three parts, at once, and
  // deferred with the optimisation one iteration per frame: the same outcome.
  std::vector<Eigen::Vector3f> deferred_positions;
  for (const int variant : {0, 1, 2, 3}) {
    const bool defer = variant != 2, parts = variant == 1, split = variant == 3;
    SCOPED_TRACE(variant == 0   ? "deferred"
                 : variant == 1 ? "deferred, second pass in parts"
                 : variant == 2 ? "at once"
                                : "deferred, optimisation in parts");
    RevisitAttempt t;
    Revisit& r = t.r;
    const tracking::JointTracker& tracker = t.tracker;
    LoopCloser::FrameInput& in = t.in;
    Pose& pose = t.pose;
    LoopClosureConfig config = RevisitAttempt::config();
    config.defer_apply = defer;
    if (parts) config.apply_chunk_slots = static_cast<int>(r.m.slots() / 3 + 1);
    config.solve_iterations_per_frame = split ? 1 : 0;
    LoopCloser closer(config, t.renderer);
    // Poses of frame 0 (bound to the old surfaces) and of the last frame (bound to the drifted ones).
    std::vector<Pose> trajectory(Revisit::now, r.truth);
    trajectory.back() = r.drift * r.truth;
    const std::size_t before = r.m.size();
    const auto a = closer.attempt(r.m, tracker, tracker, in, pose, trajectory);
    ASSERT_TRUE(a.has_value());
    ASSERT_TRUE(a->accepted) << a->reason << " (constraint error " << a->error_before << " -> " << a->error_after << " m, "
                             << a->constraints << " constraints, " << a->nodes << " nodes)";
    EXPECT_GT(a->correction_m, 0.02);
    std::size_t merged = a->surfels_merged;
    double error_after = a->error_after;
    if (defer) {
      // Nothing moved yet; no new attempt while one is pending.
      EXPECT_TRUE(closer.pending());
      EXPECT_EQ(a->applied_at, -1);
      EXPECT_EQ(r.m.size(), before);
      EXPECT_EQ(pose.matrix(), (r.drift * r.truth).matrix());
      EXPECT_FALSE(closer.attempt(r.m, tracker, tracker, in, pose, trajectory).has_value());
      // The optimisation, at the end of the next frame (split: of the next
      // frames, until it has run its iterations or converged): nothing
      // moves. Then the first pass: the active (drifted) copy and the poses
      // move, the inactive copy waits for the second, and nothing merges yet.
      const std::vector<Eigen::Vector3f> positions_before = r.m.position;
      int solve_calls = 0;
      for (;;) {
        EXPECT_FALSE(closer.applyPending(r.m, Revisit::now, nullptr, pose, trajectory).has_value());
        EXPECT_TRUE(closer.pending());
        if (r.m.position != positions_before) break;  // the first pass
        EXPECT_EQ(pose.matrix(), (r.drift * r.truth).matrix());
        ++solve_calls;
        ASSERT_LT(solve_calls, 10);
      }
      if (split) {
        EXPECT_GE(solve_calls, 2);
        EXPECT_LE(solve_calls, config.graph.iterations);
      } else {
        EXPECT_EQ(solve_calls, 1);
      }
      EXPECT_EQ(r.m.size(), before);
      EXPECT_LT((pose.translation() - r.truth.translation()).norm(), 0.003);
      double drifted_moved = 0.0;
      for (std::size_t i = r.per_copy; i < r.m.slots(); ++i) drifted_moved += (r.m.position[i] - positions_before[i]).norm();
      EXPECT_GT(drifted_moved / static_cast<double>(r.m.slots() - r.per_copy), 0.01);
      for (std::size_t i = 0; i < r.per_copy; ++i) ASSERT_EQ(r.m.position[i], positions_before[i]) << i;  // inactive: not yet
      int calls = 0;
      const std::optional<LoopApplied> x = applyUntilReported(closer, r.m, pose, trajectory, calls, [&] {
        EXPECT_EQ(r.m.size(), before);  // nothing merges before the last part
      });
      ASSERT_TRUE(x.has_value());
      EXPECT_EQ(calls, parts ? 3 : 1);
      EXPECT_TRUE(x->solve_deferred);
      EXPECT_TRUE(x->rejected.empty());
      EXPECT_GT(x->error_before, 0.01);
      error_after = x->error_after;
      EXPECT_EQ(x->frame, Revisit::now);
      EXPECT_GT(x->surfels_deformed, r.per_copy / 4);
      merged = x->surfels_merged;
    } else {
      EXPECT_EQ(a->applied_at, Revisit::now);
    }
    EXPECT_LT(error_after, 0.002);  // the constraints are met
    EXPECT_FALSE(closer.pending());
    EXPECT_FALSE(closer.applyPending(r.m, Revisit::now, nullptr, pose, trajectory).has_value());
    // The camera is back where it is.
    EXPECT_LT((pose.translation() - r.truth.translation()).norm(), 0.003);
    EXPECT_LT(rotationAngle(pose.inverse() * r.truth), 0.1 * M_PI / 180.0);
    // The drifted copy merged into the old one.
    EXPECT_GT(merged, r.per_copy / 4);
    EXPECT_EQ(r.m.size(), before - merged);
    // Old surfaces stay where they were; the poses follow their surfaces.
    EXPECT_LT((trajectory.front().translation() - r.truth.translation()).norm(), 0.002);
    EXPECT_LT((trajectory.back().translation() - r.truth.translation()).norm(), 0.005);
    // The revisited place is active again.
    std::size_t active_old = 0;
    for (std::size_t i = 0; i < r.per_copy; ++i) active_old += r.m.alive[i] && r.m.isActive(i, Revisit::now);
    EXPECT_GT(active_old, r.per_copy / 4);
    // The second pass in parts gives the map of the one-part pass, bit for bit.
    if (variant == 0) deferred_positions = r.m.position;
    if (variant == 1) {
      EXPECT_EQ(r.m.position, deferred_positions);
    }
  }
}

TEST(LoopClosure, TheDeferredOptimisationCanStillRefuseAClosure) {
  // The registration passes; the graph cannot meet its constraints within
  // the (here impossible) bound, so the closure is refused at the end of the
  // frame where the optimisation ends (the next one, or with the default
  // solve_iterations_per_frame a later one) and nothing moves.
  RevisitAttempt t;
  Revisit& r = t.r;
  Pose& pose = t.pose;
  LoopClosureConfig config = RevisitAttempt::config();
  config.max_mean_error_after = 1e-12;
  LoopCloser closer(config, t.renderer);
  std::vector<Pose> trajectory(Revisit::now, r.truth);
  const auto a = closer.attempt(r.m, t.tracker, t.tracker, t.in, pose, trajectory);
  ASSERT_TRUE(a.has_value());
  ASSERT_TRUE(a->accepted) << a->reason;  // the registration passed
  const std::vector<Eigen::Vector3f> positions = r.m.position;
  int calls = 0;
  const std::optional<LoopApplied> x =
      applyUntilReported(closer, r.m, pose, trajectory, calls, [&] { EXPECT_EQ(r.m.position, positions); });
  ASSERT_TRUE(x.has_value());
  EXPECT_LE(calls, (config.graph.iterations + config.solve_iterations_per_frame - 1) / config.solve_iterations_per_frame);
  EXPECT_TRUE(x->solve_deferred);
  EXPECT_NE(x->rejected.find("apart after optimisation"), std::string::npos) << x->rejected;
  EXPECT_EQ(x->applied_at, -1);
  EXPECT_GT(x->error_before, 0.01);
  EXPECT_FALSE(closer.pending());
  EXPECT_EQ(r.m.position, positions);
  EXPECT_EQ(pose.matrix(), (r.drift * r.truth).matrix());
}

TEST(LoopClosure, NoLoopWhenTheOldSurfacesAgreeWithTheTrackedPose) {
  Revisit same(false);  // both copies at the truth: nothing to correct
  const map::SplatRenderer renderer({}, same.K, Revisit::W, Revisit::H);
  const tracking::JointTracker tracker;
  LoopCloser closer({}, renderer);
  const TrackingHistory recent = typicalHistory();
  LoopCloser::FrameInput in;
  in.frame = &same.live;
  in.now = Revisit::now;
  in.recent = &recent;
  Pose pose = same.truth;  // tracked where it is: the old map agrees
  std::vector<Pose> trajectory(3, same.truth);
  const std::size_t before = same.m.size();
  const auto a = closer.attempt(same.m, tracker, tracker, in, pose, trajectory);
  ASSERT_TRUE(a.has_value());
  EXPECT_FALSE(a->accepted);
  EXPECT_EQ(same.m.size(), before);
  EXPECT_EQ(pose.matrix(), same.truth.matrix());
}

TEST(LoopClosure, OccluderHidesSurfacesBehindTheMeasuredDepth) {
  Revisit r;
  const map::SplatRenderer renderer({}, r.K, Revisit::W, Revisit::H);
  const map::RenderedModel all = renderer.render(r.m, r.truth, map::SurfelFilter::StableInactive, Revisit::now, false);
  // A wall 0.5 m in front of the camera hides everything behind it.
  const cv::Mat wall(Revisit::H, Revisit::W, CV_32F, cv::Scalar(0.5f));
  const map::RenderedModel hidden =
      renderer.render(r.m, r.truth, map::SurfelFilter::StableInactive, Revisit::now, false, &wall, 0.1f);
  EXPECT_GT(cv::countNonZero(all.levels[0].depth), Revisit::W * Revisit::H / 4);
  EXPECT_EQ(cv::countNonZero(hidden.levels[0].depth), 0);
  // The frame's own depth hides nothing of the surfaces it sees.
  const map::RenderedModel seen = renderer.render(r.m, r.truth, map::SurfelFilter::StableInactive, Revisit::now, false,
                                                  &r.live.levels[0].depth, 0.1f);
  EXPECT_GT(cv::countNonZero(seen.levels[0].depth), cv::countNonZero(all.levels[0].depth) * 95 / 100);
}

}  // namespace
}  // namespace instamap::loop
