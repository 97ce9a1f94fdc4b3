#include "instamap/loop/loop_closure.hpp"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>

#include <Eigen/Eigenvalues>

#include "instamap/core/se3.hpp"
#include "short_number.hpp"

namespace instamap::loop {
namespace {

using Clock = std::chrono::steady_clock;

constexpr double kDeg = M_PI / 180.0;

/// Whether node j was moved by the last optimisation: by more than 0.1 mm
/// (its translation, or its rotation over a 1 m lever). Surfels whose nodes
/// all moved less are left in place, so that a closure touches only the part
/// of the map it changes.
std::vector<std::uint8_t> movedNodes(const DeformationGraph& g) {
  constexpr double kTolerance = 1e-4;
  std::vector<std::uint8_t> moved(g.nodes().size(), 0);
  for (std::size_t j = 0; j < moved.size(); ++j) {
    const auto& n = g.nodes()[j];
    moved[j] = n.t.norm() > kTolerance || (n.R - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff() > kTolerance;
  }
  return moved;
}

/// Merges surfel `drop` into `keep` (confidence-weighted), removes `drop`.
void mergeInto(map::SurfelMap& m, std::size_t keep, std::size_t drop, int now) {
  const float ck = m.confidence[keep], cd = m.confidence[drop], c = ck + cd;
  if (c > 0.0f) {
    m.position[keep] = (ck * m.position[keep] + cd * m.position[drop]) / c;
    const Eigen::Vector3f n = ck * m.normal[keep] + cd * m.normal[drop];
    if (n.norm() > 1e-6f) m.normal[keep] = n.normalized();
    m.colour[keep] = (ck * m.colour[keep] + cd * m.colour[drop]) / c;
  }
  m.confidence[keep] = c;
  m.radius[keep] = std::min(m.radius[keep], m.radius[drop]);
  m.last_update[keep] = now;
  if (m.instance[keep] == 0 && m.instance[drop] != 0) {
    m.instance[keep] = m.instance[drop];
    m.p_object[keep] = m.p_object[drop];
    m.observations[keep] = m.observations[drop];
    m.label_votes[keep] = m.label_votes[drop];
    m.refine_count[keep] = m.refine_count[drop];
    m.refine_frames[keep] = m.refine_frames[drop];
  }
  if (m.leftItsCell(keep)) m.moved(keep);
  m.remove(drop);
}

}  // namespace

double translationConstraintShare(const Eigen::Matrix<double, 6, 6>& A) {
  const Eigen::Matrix3d T = A.topLeftCorner<3, 3>();
  const double trace = T.trace();
  if (!(trace > 0.0)) return 0.0;
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(T, Eigen::EigenvaluesOnly);
  return std::max(0.0, es.eigenvalues()[0]) / trace;
}

std::string loopRegistrationProblem(const tracking::TrackResult& r, std::size_t covered_pixels,
                                    const TrackingHistory& recent, const LoopClosureConfig& c, const Pose& tracked,
                                    double rmse_before, double displacement, bool global) {
  if (r.lost) return "registration failed: " + r.reason;
  if (recent.ready() && r.icp_rmse > c.max_rmse_ratio * recent.medianRmse()) {
    return "ICP residual " + detail::shortNumber(r.icp_rmse) + " m against " + detail::shortNumber(recent.medianRmse()) + " m recently";
  }
  const double share = covered_pixels ? static_cast<double>(r.icp_inliers) / static_cast<double>(covered_pixels) : 0.0;
  if (share < c.min_overlap_inliers) return "ICP pairs cover " + detail::shortNumber(share) + " of the inactive map's pixels";
  const double info = translationConstraintShare(r.information);
  if (info < c.min_constraint_share) return "degenerate geometry (weakest direction " + detail::shortNumber(info) + " of the information)";
  const Pose d = tracked.inverse() * r.pose;
  const double dt = d.translation().norm(), da = rotationAngle(d) / kDeg;
  // What the map feels is how far the frame's points move; it must exceed
  // the fit's own residual to be more than noise.
  if (displacement < std::max(c.min_correction, r.icp_rmse)) return "already aligned";
  if (!global && (dt > c.max_correction || da > c.max_correction_deg)) {
    return "correction " + detail::shortNumber(dt) + " m, " + detail::shortNumber(da) + " deg is too large for a local loop";
  }
  if (!(r.icp_rmse <= (1.0 - c.min_residual_improvement) * rmse_before)) {
    return "the registration lowers the ICP residual only from " + detail::shortNumber(rmse_before) + " to " + detail::shortNumber(r.icp_rmse) + " m";
  }
  const double explained = rmse_before * rmse_before - r.icp_rmse * r.icp_rmse;
  if (!global && explained < c.min_explained_motion * displacement * displacement) {
    return "the residual explains " + detail::shortNumber(explained / std::max(1e-12, displacement * displacement)) +
           " of the motion of the points (" + detail::shortNumber(displacement) + " m): the registration slides";
  }
  return "";
}

LoopCloser::LoopCloser(const LoopClosureConfig& config, const map::SplatRenderer& renderer)
    : config_(config), renderer_(renderer) {}

std::optional<LoopAttempt> LoopCloser::attempt(map::SurfelMap& map, const tracking::JointTracker& tracker,
                                               const tracking::JointTracker& free_tracker, const FrameInput& in,
                                               Pose& pose, std::vector<Pose>& trajectory) {
  if (!config_.enabled || pending_) return std::nullopt;
  const int window = map.config().active_window;
  if (config_.global && in.relocaliser && in.code && in.now - last_global_ >= config_.global_interval) {
    last_global_ = in.now;
    const auto t0 = Clock::now();
    const auto c = in.relocaliser->loopCandidate(*in.code, in.frame->colour, in.now - window, config_.global_dissimilarity);
    if (c) {
      auto a = close(map, free_tracker, in, c->pose, true, c->keyframe, pose, trajectory);
      if (a) {
        a->ms = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();  // with the features' time
        if (a->accepted) last_local_ = in.now;
        return a;
      }
    }
  }
  if (in.now - last_local_ < config_.local_interval) return std::nullopt;
  last_local_ = in.now;
  return close(map, tracker, in, pose, false, -1, pose, trajectory);
}

std::optional<LoopAttempt> LoopCloser::close(map::SurfelMap& map, const tracking::JointTracker& tracker,
                                             const FrameInput& in, const Pose& guess, bool global, int keyframe,
                                             Pose& pose, std::vector<Pose>& trajectory) {
  const auto t0 = Clock::now();
  LoopAttempt a;
  a.frame = in.now;
  a.global = global;
  a.keyframe = keyframe;
  // The inactive surfaces the camera can see: not those hidden behind the measured depth.
  const map::RenderedModel inactive = renderer_.render(map, guess, map::SurfelFilter::StableInactive, in.now, true,
                                                       &in.frame->levels[0].depth, static_cast<float>(config_.occlusion_margin));
  const auto covered = static_cast<std::size_t>(cv::countNonZero(inactive.levels[0].depth));
  a.inactive_coverage = static_cast<double>(covered) / static_cast<double>(inactive.levels[0].depth.total());
  auto done = [&]() -> std::optional<LoopAttempt> {
    a.ms = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
    return a;
  };
  if (a.inactive_coverage < config_.min_inactive_coverage) {
    if (!global) return std::nullopt;  // the usual case: nothing old in view
    a.reason = "the inactive map covers " + detail::shortNumber(a.inactive_coverage) + " of the view";
    return done();
  }
  const tracking::TrackResult t = tracker.track(*in.frame, inactive, guess, in.w_rgb);
  const Pose d = pose.inverse() * t.pose;
  a.correction_m = d.translation().norm();
  a.correction_deg = rotationAngle(d) / kDeg;
  {
    // How well the frame fits the inactive map where tracking put it.
    Eigen::Matrix<double, 6, 6> A;
    Eigen::Matrix<double, 6, 1> b;
    std::size_t icp_n = 0, rgb_n = 0;
    double icp_sq = 0.0, rgb_sq = 0.0;
    tracker.buildSystem(in.frame->levels[0], inactive.levels[0], inactive.pose, pose, 0.0, 1.0, A, b, icp_n, rgb_n,
                        icp_sq, rgb_sq);
    a.rmse_before = icp_n ? std::sqrt(icp_sq / static_cast<double>(icp_n)) : 1e9;
    a.rmse_after = t.icp_rmse;
    // How far the correction moves the frame's points.
    const cv::Mat& live = in.frame->levels[1].vertex;
    double sum = 0.0;
    std::size_t n = 0;
    for (int v = 0; v < live.rows; v += 2) {
      for (int u = 0; u < live.cols; u += 2) {
        const cv::Vec3f& q = live.at<cv::Vec3f>(v, u);
        if (std::isnan(q[0])) continue;
        const Eigen::Vector3d pc(q[0], q[1], q[2]);
        sum += (t.pose * pc - pose * pc).squaredNorm();
        ++n;
      }
    }
    a.displacement = n ? std::sqrt(sum / static_cast<double>(n)) : 0.0;
  }
  a.reason = loopRegistrationProblem(t, covered, *in.recent, config_, pose, a.rmse_before, a.displacement, global);
  a.register_ms = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
  if (!a.reason.empty()) return done();
  const auto t_graph = Clock::now();

  // The graph over the whole map: every n-th live surfel, by last update.
  DeformationGraph graph(config_.graph);
  const std::size_t nodes = graph.nodeCount(map.size());
  {
    std::vector<Eigen::Vector3d> p;
    std::vector<std::int32_t> times;
    const std::size_t stride = std::max<std::size_t>(1, map.size() / std::max<std::size_t>(1, nodes));
    std::size_t seen = 0;
    for (std::size_t i = 0; i < map.slots() && p.size() < nodes; ++i) {
      if (!map.alive[i]) continue;
      if (seen++ % stride == 0) {
        p.push_back(map.position[i].cast<double>());
        times.push_back(map.last_update[i]);
      }
    }
    graph.build(p, times);
  }
  a.nodes = static_cast<int>(graph.nodes().size());
  // Constraints: where the active map puts the frame's points (tracked pose)
  // to where the inactive map says they are (registered pose); the inactive
  // surfaces in view pinned where they are.
  std::vector<DeformationConstraint> cons;
  const cv::Mat& live = in.frame->levels[0].vertex;
  const cv::Mat& old = inactive.levels[0].vertex;
  const int step = config_.constraint_stride;
  for (int v = step / 2; v < live.rows; v += step) {
    for (int u = step / 2; u < live.cols; u += step) {
      const cv::Vec3f& q = live.at<cv::Vec3f>(v, u);
      if (!std::isnan(q[0])) {
        const Eigen::Vector3d pc(q[0], q[1], q[2]);
        DeformationConstraint c;
        c.source = pose * pc;
        c.target = t.pose * pc;
        c.binding = graph.bind(c.source, in.now);
        cons.push_back(c);
      }
      const cv::Vec3f& w = old.at<cv::Vec3f>(v, u);
      const int idx = inactive.index.at<int>(v, u);
      if (!std::isnan(w[0]) && idx >= 0) {
        DeformationConstraint c;
        c.source = Eigen::Vector3d(w[0], w[1], w[2]);
        c.target = c.source;
        c.weight = config_.pin_weight;
        c.binding = graph.bind(c.source, map.last_update[static_cast<std::size_t>(idx)]);
        cons.push_back(c);
      }
    }
  }
  a.constraints = static_cast<int>(cons.size());
  // The registration passed. The graph is optimised and checked by
  // applyPending: at the end of the next frame (defer_apply, the report's
  // entry completed then), or now, followed by the deformation.
  a.accepted = true;
  pending_.emplace(std::move(graph), in.now);
  pending_->stage = -1;
  pending_->constraints = std::move(cons);
  pending_->solve_deferred = config_.defer_apply;
  if (config_.defer_apply) return done();
  const double build_ms = std::chrono::duration<double, std::milli>(Clock::now() - t_graph).count();
  const std::optional<LoopApplied> x = applyPending(map, in.now, in.relocaliser, pose, trajectory);
  a.solve_ms = build_ms + x->solve_ms;
  a.error_before = x->error_before;
  a.error_after = x->error_after;
  if (!x->rejected.empty()) {
    a.accepted = false;
    a.reason = x->rejected;
    return done();
  }
  a.applied_at = x->applied_at;
  a.apply_ms = x->ms;
  a.surfels_deformed = x->surfels_deformed;
  a.surfels_merged = x->surfels_merged;
  a.surfels_reactivated = x->surfels_reactivated;
  return done();
}

std::optional<LoopApplied> LoopCloser::applyPending(map::SurfelMap& map, int now, Relocaliser* relocaliser, Pose& pose,
                                                    std::vector<Pose>& trajectory) {
  if (!pending_) return std::nullopt;
  auto t_apply = Clock::now();
  Pending& P = *pending_;
  if (P.stage == -1) {
    // The deferred optimisation (in parts of solve_iterations_per_frame
    // iterations, one per frame), and the check that can still refuse the closure.
    const int total = P.graph.config().iterations;
    const int part = config_.defer_apply && config_.solve_iterations_per_frame > 0
                         ? std::min(config_.solve_iterations_per_frame, total - P.solve_iterations)
                         : total - P.solve_iterations;
    const DeformationSolve s = P.graph.optimise(P.constraints, part, P.trust_radius);
    if (P.solve_iterations == 0) P.error_before = s.mean_error_before;
    P.solve_iterations += part;
    P.trust_radius = s.trust_region_radius;
    P.error_after = s.mean_error_after;
    P.solve_ms += std::chrono::duration<double, std::milli>(Clock::now() - t_apply).count();
    if (s.solved && !s.converged && P.solve_iterations < total) return std::nullopt;  // the next part next frame
    P.constraints = {};
    std::string problem;
    if (!s.solved) {
      problem = "the deformation graph did not converge";
    } else if (s.mean_error_after > config_.max_mean_error_after) {
      problem = "constraints stay " + detail::shortNumber(s.mean_error_after) + " m apart after optimisation";
    }
    if (!problem.empty()) {
      LoopApplied r;
      r.frame = P.frame;
      r.solve_deferred = P.solve_deferred;
      r.rejected = problem;
      r.error_before = P.error_before;
      r.error_after = P.error_after;
      r.solve_ms = P.solve_ms;
      pending_.reset();
      return r;
    }
    P.stage = 0;
    if (config_.defer_apply) return std::nullopt;  // the deformation from the end of the next frame on
    t_apply = Clock::now();  // the deformation's time, apart from the optimisation's
  }
  const DeformationGraph& graph = P.graph;
  const std::vector<std::uint8_t> moved = movedNodes(graph);
  std::vector<int> moved_before(moved.size() + 1, 0);  // prefix counts: a window without moved nodes is skipped
  for (std::size_t j = 0; j < moved.size(); ++j) moved_before[j + 1] = moved_before[j] + moved[j];
  // Deforms the surfels of slots [from, to) that `which` selects and whose
  // nodes moved; returns how many.
  auto deformWhere = [&](std::size_t from, std::size_t to, auto which) {
    const auto S0 = static_cast<std::int64_t>(from), S = static_cast<std::int64_t>(std::min(to, map.slots()));
    std::vector<std::uint8_t> changed(map.slots(), 0);
    std::size_t deformed = 0;
    if (S <= S0) return deformed;
    const float* xyz = map.position.front().data();
    // Blocks of slots: the surfels a block deforms are picked, bound in
    // batches (DeformationGraph::bindMany: bind()'s nodes, searched in SIMD
    // lanes), then deformed.
    constexpr std::int64_t kBlock = 4096;
    constexpr std::size_t kBatch = 256;
#pragma omp parallel reduction(+ : deformed)
    {
      std::vector<std::uint32_t> pick;
      pick.reserve(static_cast<std::size_t>(kBlock));
      std::array<NodeBinding, kBatch> bound;
#pragma omp for schedule(static)
      for (std::int64_t b0 = S0; b0 < S; b0 += kBlock) {
        pick.clear();
        for (std::int64_t si = b0; si < std::min(S, b0 + kBlock); ++si) {
          const auto i = static_cast<std::size_t>(si);
          if (!map.alive[i] || !which(i)) continue;
          const auto [lo, hi] = graph.window(map.last_update[i]);
          if (moved_before[static_cast<std::size_t>(hi)] == moved_before[static_cast<std::size_t>(lo)]) continue;
          pick.push_back(static_cast<std::uint32_t>(i));
        }
        for (std::size_t q0 = 0; q0 < pick.size(); q0 += kBatch) {
          const std::size_t m = std::min(kBatch, pick.size() - q0);
          graph.bindMany(xyz, map.last_update.data(), map.slots(), pick.data() + q0, m, bound.data());
          for (std::size_t q = 0; q < m; ++q) {
            const std::size_t i = pick[q0 + q];
            const NodeBinding& b = bound[q];
            bool any = false;
            for (int j = 0; j < b.count; ++j) any = any || moved[static_cast<std::size_t>(b.node[static_cast<std::size_t>(j)])];
            if (!any) continue;
            graph.deformSurfel(map.position[i], map.normal[i], b);
            changed[i] = map.leftItsCell(i);
            ++deformed;
          }
        }
      }
    }
    for (auto i = static_cast<std::size_t>(S0); i < static_cast<std::size_t>(S); ++i)
      if (changed[i]) map.moved(i);
    return deformed;
  };
  auto elapsed = [&] { return std::chrono::duration<double, std::milli>(Clock::now() - t_apply).count(); };
  if (P.stage == 0) {
    // First pass: the active surfels (what the next frame is tracked against
    // and fused into), every pose, the keyframes.
    P.first_pass.assign(map.slots(), 0);
    for (std::size_t i = 0; i < map.slots(); ++i) P.first_pass[i] = map.alive[i] && map.isActive(i, now);
    P.deformed += deformWhere(0, map.slots(), [&](std::size_t i) { return P.first_pass[i] != 0; });
    for (std::size_t f = 0; f < trajectory.size(); ++f) {
      trajectory[f] = graph.deformPose(trajectory[f], graph.bind(trajectory[f].translation(), static_cast<std::int32_t>(f)));
    }
    if (relocaliser) {
      relocaliser->moveKeyframes(
          [&](const Pose& T, int frame) { return graph.deformPose(T, graph.bind(T.translation(), frame)); });
    }
    pose = orthonormalized(graph.deformPose(pose, graph.bind(pose.translation(), now)));
    P.first_pass_time = now;
    P.stage = 1;
    P.ms += elapsed();
    if (config_.defer_apply) return std::nullopt;  // the rest at the end of the next frame
  }
  // Second pass: the inactive surfels of the first pass, deferred in parts
  // of apply_chunk_slots slots per frame. Surfels added or updated since
  // were added or updated in the deformed map (their last update is after
  // the first pass's active window began), and are left alone; the parts
  // still to come are inactive, so that tracking and fusion do not use them.
  const int active_since = P.first_pass_time - map.config().active_window;
  const std::size_t first_slots = P.first_pass.size();
  const std::size_t chunk = config_.defer_apply && config_.apply_chunk_slots > 0
                                ? static_cast<std::size_t>(config_.apply_chunk_slots)
                                : first_slots;
  const std::size_t to = std::min(first_slots, P.next_slot + chunk);
  P.deformed += deformWhere(P.next_slot, to, [&](std::size_t i) {
    return !P.first_pass[i] && map.last_update[i] < active_since;
  });
  P.next_slot = to;
  if (P.next_slot < first_slots) {
    P.ms += elapsed();
    return std::nullopt;  // the next part at the end of the next frame
  }
  LoopApplied a;
  a.frame = P.frame;
  a.applied_at = now;
  a.surfels_deformed = P.deformed;
  a.solve_deferred = P.solve_deferred;
  a.error_before = P.error_before;
  a.error_after = P.error_after;
  a.solve_ms = P.solve_ms;

  // The revisited place: active surfels that now coincide with inactive ones
  // merge into them, and the inactive surfaces seen are active again.
  const std::array<cv::Mat, 2> seen =
      renderer_.renderPointIndices(map, pose, map::SurfelFilter::Active, map::SurfelFilter::StableInactive, now);
  const cv::Mat& act = seen[0];
  const cv::Mat& ina = seen[1];
  const float min_cos = static_cast<float>(std::cos(config_.merge_normal_deg * kDeg));
  std::size_t merged = 0, reactivated = 0;
  for (int v = 0; v < ina.rows; ++v) {
    for (int u = 0; u < ina.cols; ++u) {
      const int ii = ina.at<int>(v, u);
      if (ii < 0) continue;
      const auto I = static_cast<std::size_t>(ii);
      const int ia = act.at<int>(v, u);
      if (ia >= 0 && map.alive[static_cast<std::size_t>(ia)]) {
        const auto A = static_cast<std::size_t>(ia);
        const float dist = (map.position[A] - map.position[I]).norm();
        if (dist < static_cast<float>(config_.merge_distance) * map.radius[I] && map.normal[A].dot(map.normal[I]) >= min_cos) {
          mergeInto(map, I, A, now);
          ++merged;
        }
      }
      if (map.last_update[I] != now) {
        map.last_update[I] = now;
        ++reactivated;
      }
    }
  }
  a.ms = P.ms + elapsed();
  a.surfels_merged = merged;
  a.surfels_reactivated = reactivated;
  pending_.reset();
  return a;
}

}  // namespace instamap::loop
