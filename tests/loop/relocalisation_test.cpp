// Relocalisation (issue 12): fern codes, keyframes, feature-based initial
// poses, the acceptance test, and the mapper resuming after missing frames.
#include <gtest/gtest.h>

#include "instamap/eval/trajectory_metrics.hpp"
#include "instamap/io/sequence.hpp"
#include "instamap/io/trajectory_io.hpp"
#include "instamap/loop/fern_database.hpp"
#include "instamap/loop/relocaliser.hpp"
#include "instamap/loop/time_gap.hpp"
#include "instamap/pipeline/mapper.hpp"
#include "instamap/synth/camera_path.hpp"
#include "instamap/synth/renderer.hpp"
#include "instamap/synth/scene.hpp"
#include "instamap/synth/sequence_writer.hpp"
#include "support/test_support.hpp"

namespace instamap {
namespace {

struct View {
  cv::Mat bgr, depth;  ///< depth CV_32F metres
  Pose pose;
};

View render(double t, int w = 320, int h = 240) {
  static const synth::Scene scene = synth::makeDefaultScene();
  synth::RenderConfig rc;
  rc.width = w;
  rc.height = h;
  rc.K = synth::syntheticIntrinsics(w, h);
  rc.noise = false;
  View v;
  v.pose = synth::cameraPose({}, t);
  const synth::RenderedFrame f = synth::render(scene, v.pose, rc, 1);
  v.bgr = f.rgb;
  v.depth = f.depth_true;
  return v;
}

TEST(Ferns, AFrameMatchesItselfAndNotAFarView) {
  loop::FernDatabase db;
  const View a = render(0.0), near = render(0.1), far = render(12.0);
  const loop::FernCode ca = db.encode(a.bgr, a.depth);
  ASSERT_EQ(ca.size(), 500u);
  for (const auto c : ca) EXPECT_LT(c, 16);
  EXPECT_EQ(loop::FernDatabase::dissimilarity(ca, ca), 0.0);
  const double d_near = loop::FernDatabase::dissimilarity(ca, db.encode(near.bgr, near.depth));
  const double d_far = loop::FernDatabase::dissimilarity(ca, db.encode(far.bgr, far.depth));
  EXPECT_LT(d_near, 0.2);
  EXPECT_GT(d_far, 0.31) << "a view from the other side of the room is a new keyframe";
  EXPECT_LT(d_near, d_far);
  // The database finds the nearest stored code, with its exact distance.
  db.add(db.encode(far.bgr, far.depth));
  db.add(ca);
  db.add(db.encode(render(6.0).bgr, render(6.0).depth));
  const auto m = db.nearest(db.encode(near.bgr, near.depth), 2);
  ASSERT_EQ(m.size(), 2u);
  EXPECT_EQ(m[0].id, 1);
  EXPECT_DOUBLE_EQ(m[0].dissimilarity, d_near);
  EXPECT_LE(m[0].dissimilarity, m[1].dissimilarity);
  // Codes depend only on the seed: another database with the same seed agrees.
  EXPECT_EQ(loop::FernDatabase().encode(a.bgr, a.depth), ca);
  EXPECT_THROW(db.encode(a.bgr, cv::Mat(a.depth.size(), CV_16U)), std::invalid_argument);
}

TEST(Relocaliser, KeyframesAreNewViewsAndFeaturesGiveThePose) {
  const View k0 = render(0.0);
  loop::RelocalisationConfig cfg;
  loop::Relocaliser r(cfg, synth::syntheticIntrinsics(320, 240));
  EXPECT_EQ(r.offerKeyframe(r.encode(k0.bgr, k0.depth), k0.bgr, k0.depth, k0.pose, 0), 0);
  const View same = render(0.05);
  EXPECT_EQ(r.offerKeyframe(r.encode(same.bgr, same.depth), same.bgr, same.depth, same.pose, 1), -1);
  const View other = render(12.0);
  EXPECT_EQ(r.offerKeyframe(r.encode(other.bgr, other.depth), other.bgr, other.depth, other.pose, 2), 1);
  ASSERT_EQ(r.keyframes().size(), 2u);
  EXPECT_GT(r.keyframes()[0].points.size(), 100u);
  // A view 1 s along the path (about 0.25 m and 9 degrees away): the PnP pose
  // from the keyframe's features is within a few centimetres.
  const View lost = render(1.0);
  const auto c = r.candidates(r.encode(lost.bgr, lost.depth), lost.bgr, lost.depth);
  ASSERT_FALSE(c.empty());
  EXPECT_EQ(c.front().keyframe, 0);
  EXPECT_GE(c.front().pnp_inliers, cfg.min_pnp_inliers);
  EXPECT_LT((c.front().pose.translation() - lost.pose.translation()).norm(), 0.03);
  EXPECT_LT(Eigen::AngleAxisd(c.front().pose.linear().transpose() * lost.pose.linear()).angle(), 0.03);
  // The last tracked frame counts as a reference too (keyframe -1).
  const View prev = render(0.8);
  r.rememberTrackedFrame(prev.bgr, prev.depth, prev.pose, 3);
  const auto c2 = r.candidates(r.encode(lost.bgr, lost.depth), lost.bgr, lost.depth);
  ASSERT_FALSE(c2.empty());
  bool from_last = false;
  for (const auto& x : c2) from_last |= x.keyframe == -1;
  EXPECT_TRUE(from_last);
}

TEST(Relocaliser, InitialPosesAreSpreadOverTheLostFrames) {
  // One feature search gives up to max_registrations initial poses; a lost
  // frame registers registrations_per_frame of them and leaves the rest to the
  // next lost frames, which search again only when none are left.
  const View k0 = render(0.0), other = render(12.0), prev = render(0.8), lost = render(1.0);
  auto setUp = [&](int per_frame) {
    loop::RelocalisationConfig cfg;
    cfg.max_registrations = 3;
    cfg.registrations_per_frame = per_frame;
    auto r = std::make_unique<loop::Relocaliser>(cfg, synth::syntheticIntrinsics(320, 240));
    r->offerKeyframe(r->encode(k0.bgr, k0.depth), k0.bgr, k0.depth, k0.pose, 0);
    r->offerKeyframe(r->encode(other.bgr, other.depth), other.bgr, other.depth, other.pose, 2);
    r->rememberTrackedFrame(prev.bgr, prev.depth, prev.pose, 3);
    return r;
  };
  const loop::TrackingHistory recent(30);  // not ready: a registration is judged on its own
  std::vector<Pose> tried;
  bool accept_next = false;
  auto registerFrom = [&](const Pose& guess) {
    tried.push_back(guess);
    tracking::TrackResult t;
    t.pose = guess;
    t.lost = !accept_next;
    t.reason = "test: refused";
    t.icp_rmse = 0.005;
    return t;
  };
  const loop::FernCode code = setUp(1)->encode(lost.bgr, lost.depth);

  // Reference: all initial poses in one frame.
  auto all = setUp(3);
  const auto one = all->relocalise(code, lost.bgr, lost.depth, prev.pose, 1000, recent, registerFrom);
  EXPECT_TRUE(one.searched);
  EXPECT_FALSE(one.accepted);
  // PnP poses (near-duplicates dropped), then the last tracked pose.
  ASSERT_GE(tried.size(), 2u);
  ASSERT_LE(tried.size(), 3u);
  EXPECT_EQ(one.registration_ms.size(), tried.size());
  EXPECT_TRUE(tried.back().isApprox(prev.pose)) << "the last tracked pose comes last";
  const std::vector<Pose> reference = tried;

  // One per frame: the same poses in the same order over as many frames, one search.
  tried.clear();
  auto spread = setUp(1);
  for (std::size_t f = 0; f < reference.size(); ++f) {
    const auto o = spread->relocalise(code, lost.bgr, lost.depth, prev.pose, 1000, recent, registerFrom);
    EXPECT_EQ(o.searched, f == 0) << "frame " << f;
    EXPECT_EQ(o.registration_ms.size(), 1u);
    EXPECT_FALSE(o.accepted);
    EXPECT_EQ(o.problem, "tracking from it failed: test: refused");
  }
  ASSERT_EQ(tried.size(), reference.size());
  for (std::size_t i = 0; i < tried.size(); ++i) EXPECT_TRUE(tried[i].isApprox(reference[i])) << i;
  // None left: the next frame searches again. An accepted registration
  // drops the poses left, so the next loss starts with a search.
  accept_next = true;
  const auto again = spread->relocalise(code, lost.bgr, lost.depth, prev.pose, 1000, recent, registerFrom);
  EXPECT_TRUE(again.searched);
  EXPECT_TRUE(again.accepted);
  EXPECT_TRUE(spread->relocalise(code, lost.bgr, lost.depth, prev.pose, 1000, recent, registerFrom).searched);
}

TEST(Acceptance, ComparesARegistrationWithTheRecentFrames) {
  loop::RelocalisationConfig cfg;
  loop::TrackingHistory recent(cfg.history);
  tracking::TrackResult good;
  good.icp_inliers = 40000;
  good.icp_rmse = 0.004;
  good.rgb_rmse = 0.05;
  EXPECT_EQ(loop::registrationProblem(good, 100000, recent, cfg, false), "");  // no reference yet
  for (int i = 0; i < 10; ++i) recent.add(good, 100000);
  EXPECT_NEAR(recent.medianRmse(), 0.004, 1e-12);
  EXPECT_NEAR(recent.medianInlierFraction(), 0.4, 1e-12);
  tracking::TrackResult wrong = good;  // residual up and pairs down: a wrong pose
  wrong.icp_rmse = 0.0066;
  wrong.icp_inliers = 29000;
  EXPECT_NE(loop::registrationProblem(wrong, 100000, recent, cfg, false), "");
  EXPECT_NE(loop::registrationProblem(wrong, 100000, recent, cfg, true), "");
  tracking::TrackResult sliding = good;  // pairs kept, residual up: refused only as a registration
  sliding.icp_rmse = 0.007;
  sliding.icp_inliers = 48000;
  EXPECT_EQ(loop::registrationProblem(sliding, 100000, recent, cfg, false), "");
  EXPECT_NE(loop::registrationProblem(sliding, 100000, recent, cfg, true), "");
  // The light changing (an exposure stretch): photometric residual up and
  // fewer pairs, the geometry agreeing: a tracked frame, not a registration.
  tracking::TrackResult light = good;
  light.rgb_rmse = 0.36;
  light.icp_inliers = 30000;
  light.icp_rmse = 0.0042;
  EXPECT_EQ(loop::registrationProblem(light, 100000, recent, cfg, false), "");
  EXPECT_NE(loop::registrationProblem(light, 100000, recent, cfg, true), "");
  // The defect of docs/loop.md: after an unannounced gap the tracker settles
  // at a wrong pose whose ICP residual stays near the recent frames' while
  // its pairs fall and its photometric residual rises. Its points lie behind
  // the surfaces the map holds along their rays, which the light changing
  // does not do: it is lost (a registration is refused on its pairs and
  // photometric residual already).
  good.behind_model = 0.006;
  loop::TrackingHistory seen(cfg.history);
  for (int i = 0; i < 10; ++i) seen.add(good, 100000);
  EXPECT_NEAR(seen.medianBehindModel(), 0.006, 1e-12);
  tracking::TrackResult unannounced = good;
  unannounced.icp_rmse = 0.0044;
  unannounced.icp_inliers = 25000;
  unannounced.rgb_rmse = 0.11;
  EXPECT_EQ(loop::registrationProblem(unannounced, 100000, seen, cfg, false), "");  // the geometry alone says nothing
  unannounced.behind_model = 0.13;
  EXPECT_NE(loop::registrationProblem(unannounced, 100000, seen, cfg, false).find("behind the model"), std::string::npos);
  tracking::TrackResult light_behind = light;  // the light changing keeps the points where they were
  light_behind.behind_model = 0.008;
  EXPECT_EQ(loop::registrationProblem(light_behind, 100000, seen, cfg, false), "");
  // Below the floor, or within the ratio of the recent frames', points behind count for nothing.
  unannounced.behind_model = 0.04;  // above 4x the recent 0.006 but under the 0.05 floor
  EXPECT_EQ(loop::registrationProblem(unannounced, 100000, seen, cfg, false), "");
  tracking::TrackResult cluttered = good;  // a scene where 3 % lie behind as a rule
  cluttered.behind_model = 0.03;
  loop::TrackingHistory busy(cfg.history);
  for (int i = 0; i < 10; ++i) busy.add(cluttered, 100000);
  unannounced.behind_model = 0.1;  // 3.3x theirs: within the ratio
  EXPECT_EQ(loop::registrationProblem(unannounced, 100000, busy, cfg, false), "");
  unannounced.behind_model = 0.13;  // 4.3x
  EXPECT_NE(loop::registrationProblem(unannounced, 100000, busy, cfg, false), "");
  tracking::TrackResult lost = good;
  lost.lost = true;
  lost.reason = "too few ICP inliers";
  EXPECT_NE(loop::registrationProblem(lost, 100000, recent, cfg, false).find("too few ICP inliers"), std::string::npos);
}

/// Maps `seq` without the frames [gap_first, gap_first + gap); returns the
/// results of the frames kept and their sequence indices.
std::vector<std::pair<std::size_t, pipeline::FrameResult>> mapWithGap(const io::Sequence& seq, std::size_t gap_first,
                                                                     std::size_t gap, bool relocalise,
                                                                     bool timestamps = true, bool scalar = false,
                                                                     int reorder_interval = -1) {
  pipeline::MapperConfig cfg;
  cfg.relocalisation.enabled = relocalise;
  if (reorder_interval >= 0) cfg.map.reorder_interval = reorder_interval;
  cfg.preprocess.simd = cfg.tracker.simd = !scalar;  // false: the scalar (double) reference kernels
  pipeline::Mapper mapper(cfg, seq.camera(), 320, 240, std::make_unique<tracking::ConstantRgbWeight>(cfg.pipeline.rgb_weight));
  std::vector<std::pair<std::size_t, pipeline::FrameResult>> out;
  for (std::size_t i = 0; i < seq.size(); ++i) {
    if (i >= gap_first && i < gap_first + gap) continue;
    const auto f = seq.load(i);
    out.emplace_back(i, timestamps ? mapper.process(f.rgb, f.depth, std::nullopt, nullptr, f.info.timestamp)
                                   : mapper.process(f.rgb, f.depth));
  }
  return out;
}

/// Tracking resumes within 5 frames of the gap, the frames after it are
/// accurate, and the map keeps its frame.
void expectResumedAccurately(const std::vector<std::pair<std::size_t, pipeline::FrameResult>>& results,
                             const Trajectory& gt, std::size_t first_after) {
  // Tracking resumes within 5 frames of the gap ...
  std::size_t resumed = 0;
  for (const auto& [i, r] : results) {
    if (i >= first_after && !r.lost) {
      resumed = i;
      break;
    }
  }
  ASSERT_GT(resumed, 0u) << "tracking never resumed";
  EXPECT_LT(resumed, first_after + 5);
  // ... and the frames after it are accurate (ATE over them) ...
  Trajectory after;
  for (const auto& [i, r] : results)
    if (i >= resumed && !r.lost) after.push_back({gt[i].timestamp, r.pose});
  const eval::AteResult ate = eval::computeAte(gt, after);
  EXPECT_LT(ate.rmse, 0.01);
  // ... and in the same frame as before the gap (the map is not started anew).
  const Pose world_from_map = gt.front().pose * results.front().second.pose.inverse();
  EXPECT_LT(((world_from_map * results.back().second.pose).translation() - gt[results.back().first].pose.translation()).norm(),
            0.05);
}

TEST(TimeGaps, AFrameFarLaterThanTheUsualIntervalFollowsAGap) {
  loop::TimeGapDetector d(10.0, 30);
  double t = 100.0;
  EXPECT_FALSE(d.observe(t));  // nothing to compare with yet
  for (int i = 0; i < 3; ++i) EXPECT_FALSE(d.observe(t += 1.0 / 30));
  EXPECT_NEAR(d.usualInterval(), 1.0 / 30, 1e-9);
  EXPECT_FALSE(d.observe(t += 3.0 / 30));  // two frames dropped: within the ratio
  const auto gap = d.observe(t += 1.5);     // 45 frames missing
  ASSERT_TRUE(gap);
  EXPECT_NEAR(*gap, 1.5, 1e-9);
  EXPECT_FALSE(d.observe(t += 1.0 / 30));  // the stream goes on at its rate
  EXPECT_FALSE(d.observe(t));              // a repeated stamp says nothing
  EXPECT_FALSE(d.observe(t - 1.0));        // nor one that goes back
  // A lasting change of rate (30 Hz to 2 Hz) is a gap at first, then the usual interval.
  loop::TimeGapDetector slow(10.0, 8);
  t = 0.0;
  for (int i = 0; i < 8; ++i) slow.observe(t += 1.0 / 30);
  int gaps = 0;
  for (int i = 0; i < 20; ++i) gaps += slow.observe(t += 0.5) ? 1 : 0;
  EXPECT_GE(gaps, 1);
  EXPECT_LE(gaps, 5);
  EXPECT_NEAR(slow.usualInterval(), 0.5, 1e-9);
  // Off, or before three intervals: never a gap.
  loop::TimeGapDetector off(0.0, 30);
  for (double s : {0.0, 0.033, 0.066, 0.1, 10.0}) EXPECT_FALSE(off.observe(s));
  loop::TimeGapDetector young(10.0, 30);
  for (double s : {0.0, 0.033, 0.066, 10.0}) EXPECT_FALSE(young.observe(s));
}

/// The small 80-frame sequence the gap tests map, with its ground truth,
/// and the 45 frames from frame 25 on that they leave out.
struct GapScene {
  test::TempDir tmp;
  io::Sequence seq;
  Trajectory gt;
  std::size_t gap_first = 25, gap = 45;
  GapScene()
      : seq((test::makeSmallSequence(tmp / "seq", 80, 320, 240), io::Sequence::open(tmp / "seq"))),
        gt(io::readTrajectory(tmp / "seq" / "groundtruth.txt")) {}
};

/// The 45-frame gap mapped with the frames' timestamps (as `instamap run`
/// does): the first frame after the gap is relocalised, not tracked from the
/// constant-velocity guess.
TEST(Relocalisation, TrackingResumesAfter45MissingFrames) {
  const GapScene scene;
  const auto& [tmp, seq, gt, gap_first, gap] = scene;
  const auto results = mapWithGap(seq, gap_first, gap, true);
  for (const auto& [i, r] : results) {
    if (i == gap_first + gap) {
      EXPECT_NEAR(r.time_gap, seq.info(i).timestamp - seq.info(gap_first - 1).timestamp, 1e-9);
    } else {
      EXPECT_EQ(r.time_gap, 0.0) << "frame " << i;
    }
  }
  expectResumedAccurately(results, gt, gap_first + gap);
}

/// A relocalising frame (a feature search and a registration) does not lay
/// the map out as well: the reorder due then waits for the next frame.
TEST(Relocalisation, TheRelocalisingFrameLeavesTheReorderToTheNextFrame) {
  const GapScene scene;
  const auto& [tmp, seq, gt, gap_first, gap] = scene;
  // The 26th frame mapped (index 25 of the mapper's frames) follows the gap;
  // with an interval of 25 frames a reorder is due there.
  const auto results = mapWithGap(seq, gap_first, gap, true, true, false, 25);
  int reorders = 0;
  bool relocalised = false, tracked_after = false;
  for (const auto& [i, r] : results) {
    reorders += r.map_reordered ? 1 : 0;
    if (i < gap_first + gap || tracked_after) continue;
    if (r.lost || r.relocalised_after >= 0) {
      // Searching and registering (lost), or registered (relocalised): no reorder.
      relocalised = relocalised || r.relocalised_after >= 0;
      EXPECT_FALSE(r.map_reordered) << "frame " << i;
    } else {
      EXPECT_TRUE(relocalised);
      EXPECT_TRUE(r.map_reordered) << "frame " << i;  // the first tracked frame after it
      tracked_after = true;
    }
  }
  EXPECT_TRUE(tracked_after);
  EXPECT_EQ(reorders, 1);
  expectResumedAccurately(results, gt, gap_first + gap);
}

/// The same without timestamps (a library user who passes none): the
/// acceptance test alone must find the frames after the gap lost, on the
/// dispatched kernels and on the scalar reference. Until the free-space check
/// (tracking/free_space.hpp), the sanitizer build with the AVX3 kernels let
/// the first frame after the gap pass as tracked at a wrong pose (docs/loop.md).
TEST(Relocalisation, TrackingResumesAfter45MissingFramesWithoutTimestamps) {
  const GapScene scene;
  const auto& [tmp, seq, gt, gap_first, gap] = scene;
  for (const bool scalar : {false, true}) {
    SCOPED_TRACE(scalar ? "scalar reference kernels" : "dispatched kernels");
    const auto results = mapWithGap(seq, gap_first, gap, true, false, scalar);
    for (const auto& [i, r] : results) EXPECT_EQ(r.time_gap, 0.0) << "frame " << i;
    expectResumedAccurately(results, gt, gap_first + gap);
  }
}

}  // namespace
}  // namespace instamap
