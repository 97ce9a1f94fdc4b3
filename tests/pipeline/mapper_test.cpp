#include <gtest/gtest.h>

#include <fstream>
#include <map>

#include <opencv2/imgcodecs.hpp>

#include "instamap/core/error.hpp"
#include "instamap/eval/trajectory_metrics.hpp"
#include "instamap/io/sequence.hpp"
#include "instamap/io/trajectory_io.hpp"
#include "instamap/pipeline/mapper.hpp"
#include "instamap/pipeline/run_report.hpp"
#include "instamap/semantics/instance_export.hpp"
#include "instamap/semantics/segmenter.hpp"
#include "support/test_support.hpp"

using namespace instamap;

TEST(Mapper, TracksASmallSyntheticSequence) {
  test::TempDir tmp;
  test::makeSmallSequence(tmp / "seq", 30, 160, 120);
  const auto seq = io::Sequence::open(tmp / "seq");
  pipeline::MapperConfig cfg;
  pipeline::Mapper mapper(cfg, seq.camera(), 160, 120, std::make_unique<tracking::ConstantRgbWeight>(cfg.pipeline.rgb_weight));
  Trajectory est;
  for (std::size_t i = 0; i < seq.size(); ++i) {
    const auto f = seq.load(i);
    const auto r = mapper.process(f.rgb, f.depth);
    EXPECT_FALSE(r.lost) << "frame " << i << ": " << r.lost_reason;
    est.push_back({f.info.timestamp, r.pose});
  }
  const auto ate = eval::computeAte(io::readTrajectory(tmp / "seq" / "groundtruth.txt"), est);
  EXPECT_LT(ate.rmse, 0.01);
  EXPECT_GT(mapper.map().size(), 5000u);
}

TEST(Mapper, LayingTheMapOutInSpatialOrderKeepsTheAccuracy) {
  test::TempDir tmp;
  test::makeSmallSequence(tmp / "seq", 30, 160, 120);
  const auto seq = io::Sequence::open(tmp / "seq");
  auto run = [&](int interval, bool incremental, int& reorders, bool& compact_after) {
    pipeline::MapperConfig cfg;
    cfg.map.reorder_interval = interval;
    cfg.map.reorder_incremental = incremental;
    pipeline::Mapper mapper(cfg, seq.camera(), 160, 120,
                            std::make_unique<tracking::ConstantRgbWeight>(cfg.pipeline.rgb_weight));
    std::vector<Pose> poses;
    reorders = 0;
    compact_after = true;
    for (std::size_t i = 0; i < seq.size(); ++i) {
      const auto f = seq.load(i);
      const auto r = mapper.process(f.rgb, f.depth);
      poses.push_back(r.pose);
      if (r.map_reordered) {
        ++reorders;
        compact_after = compact_after && mapper.map().slots() == mapper.map().size();
      }
    }
    // The confirmed map: the unstable surfels of the last frames are transient
    // (most expire within map.single_observation_timeout frames).
    std::size_t stable = 0;
    for (std::size_t i = 0; i < mapper.map().slots(); ++i) stable += mapper.map().alive[i] && mapper.map().isStable(i);
    return std::make_pair(poses, stable);
  };
  int reorders = 0;
  bool compact = false;
  const auto [plain, plain_size] = run(0, false, reorders, compact);
  EXPECT_EQ(reorders, 0);
  const auto [ordered, ordered_size] = run(4, false, reorders, compact);
  EXPECT_EQ(reorders, 7);  // frames 4, 8, ..., 28
  EXPECT_TRUE(compact);
  // A quarter of the slots per frame: a pass over the map every 4-5 frames
  // (the map grows while a pass goes on).
  const auto [shares, shares_size] = run(4, true, reorders, compact);
  EXPECT_GE(reorders, 5);
  EXPECT_LE(reorders, 8);
  // The renders break ties between surfels at the same depth by slot, so the
  // poses differ a little (this scene's depth is quantised: ties are common);
  // the accuracy does not.
  ASSERT_EQ(plain.size(), ordered.size());
  ASSERT_EQ(plain.size(), shares.size());
  const auto gt = io::readTrajectory(tmp / "seq" / "groundtruth.txt");
  auto ate = [&](const std::vector<Pose>& poses) {
    Trajectory est;
    for (std::size_t i = 0; i < poses.size(); ++i) est.push_back({gt[i].timestamp, poses[i]});
    return eval::computeAte(gt, est).rmse;
  };
  EXPECT_LT(ate(plain), 0.01);
  EXPECT_NEAR(ate(ordered), ate(plain), 0.0005);
  EXPECT_NEAR(ate(shares), ate(plain), 0.0005);
  EXPECT_NEAR(static_cast<double>(ordered_size), static_cast<double>(plain_size), 0.005 * static_cast<double>(plain_size));
  EXPECT_NEAR(static_cast<double>(shares_size), static_cast<double>(plain_size), 0.005 * static_cast<double>(plain_size));
}

TEST(Config, JsonRoundTripAndErrors) {
  pipeline::MapperConfig c;
  c.tracker.icp_max_distance = 0.05;
  c.tracker.iterations = {7, 6, 5};
  c.fusion.merge_redundant = false;
  const json::Value j = pipeline::configToJson(c);
  pipeline::MapperConfig d;
  pipeline::applyConfigJson(d, json::parse(j.dump()), "test");
  EXPECT_DOUBLE_EQ(d.tracker.icp_max_distance, 0.05);
  EXPECT_EQ(d.tracker.iterations[0], 7);
  EXPECT_FALSE(d.fusion.merge_redundant);
  EXPECT_THROW(pipeline::applyConfigJson(d, json::parse(R"({"tracker": {"icp_max_distanse": 1}})"), "f.json"), InputError);
  EXPECT_THROW(pipeline::applyConfigJson(d, json::parse(R"({"trackr": {}})"), "f.json"), InputError);
  EXPECT_THROW(pipeline::applyConfigJson(d, json::parse(R"({"map": {"capacity": -1}})"), "f.json"), InputError);
  EXPECT_THROW(pipeline::applyConfigJson(d, json::parse(R"({"fusion": {"free_space_removal": 1}})"), "f.json"), InputError);
  try {
    pipeline::applyConfigJson(d, json::parse(R"({"tracker": {"icp_max_distanse": 1}})"), "f.json");
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("f.json: unknown parameter 'tracker.icp_max_distanse'"), std::string::npos);
  }
  const std::string table = pipeline::describeConfig(c);
  for (const char* key : {"preprocess.max_depth", "map.stable_confidence", "tracker.iterations_level0", "fusion.confidence_sigma",
                          "pipeline.rgb_weight", "render.far"})
    EXPECT_NE(table.find(key), std::string::npos) << key;
}

TEST(Mapper, FusesInstancesWithTheirClasses) {
  test::TempDir tmp;
  test::makeSmallSequence(tmp / "seq", 30, 320, 240);
  const auto seq = io::Sequence::open(tmp / "seq");
  pipeline::MapperConfig cfg;
  pipeline::Mapper mapper(cfg, seq.camera(), 320, 240, std::make_unique<tracking::ConstantRgbWeight>(cfg.pipeline.rgb_weight));
  mapper.enableSemantics();
  semantics::PredictionsSegmenter seg(tmp / "seq" / "predictions", true);
  const auto gt = semantics::readGroundTruthInstances(tmp / "seq" / "instances.json");
  std::map<int, std::map<int, int>> votes;  // map instance -> gt id -> pixels, from the labels
  for (std::size_t i = 0; i < seq.size(); ++i) {
    const auto f = seq.load(i);
    const auto det = seg.segment({i, f.info.stem, f.rgb.size(), &f.rgb});
    const auto r = mapper.process(f.rgb, f.depth, std::nullopt, det ? &*det : nullptr);
    ASSERT_FALSE(r.lost) << "frame " << i;
    EXPECT_EQ(r.semantics.detections, det ? static_cast<int>(det->instances.size()) : 0);
    EXPECT_EQ(r.semantics.matched + r.semantics.created, r.semantics.detections);
  }
  // Reproject the final map at the last pose and compare with the last labels.
  const auto last = seq.load(seq.size() - 1);
  const cv::Mat labels = cv::imread((tmp / "seq" / "labels" / (last.info.stem + ".png")).string(), cv::IMREAD_UNCHANGED);
  const cv::Mat mask = semantics::renderInstanceMask(mapper.renderer(), mapper.map(), mapper.pose(), mapper.frames());
  for (int v = 0; v < mask.rows; ++v)
    for (int u = 0; u < mask.cols; ++u)
      if (mask.at<std::uint16_t>(v, u)) ++votes[mask.at<std::uint16_t>(v, u)][labels.at<std::uint16_t>(v, u)];
  int checked = 0;
  for (const auto& s : semantics::summarizeInstances(mapper.map(), mapper.instances(), 3)) {
    const auto it = votes.find(s.id);
    if (it == votes.end()) continue;
    int best_gt = 0, best_n = 0, total = 0;
    for (const auto& [g, n] : it->second) {
      total += n;
      if (n > best_n) best_n = n, best_gt = g;
    }
    if (total < 50) continue;  // barely in view at the end
    ASSERT_GT(best_gt, 0) << "instance " << s.id << " lies on the background";
    EXPECT_GT(best_n, 0.8 * total) << "instance " << s.id << " straddles objects";
    // Averaging over frames undoes the simulated detector's class confusions.
    EXPECT_EQ(s.class_index, gt.instance_class[static_cast<std::size_t>(best_gt)]) << "instance " << s.id;
    ++checked;
  }
  EXPECT_GE(checked, 3);
  // One class vector per instance, far smaller than one per surfel.
  EXPECT_LT(mapper.instances().classProbabilityBytes() * 100, mapper.map().size() * gt.classes.size() * sizeof(float));
}

TEST(Mapper, SemanticFramesWithoutDetectionsCountAsBackground) {
  test::TempDir tmp;
  test::makeSmallSequence(tmp / "seq", 3, 160, 120);
  const auto seq = io::Sequence::open(tmp / "seq");
  pipeline::MapperConfig cfg;
  pipeline::Mapper mapper(cfg, seq.camera(), 160, 120, std::make_unique<tracking::ConstantRgbWeight>(0.0));
  mapper.enableSemantics();
  for (std::size_t i = 0; i < seq.size(); ++i) {
    const auto f = seq.load(i);
    mapper.process(f.rgb, f.depth, std::nullopt, nullptr);
  }
  const auto& m = mapper.map();
  std::size_t labelled = 0;
  for (std::size_t i = 0; i < m.slots(); ++i) labelled += m.alive[i] && (m.instance[i] != 0 || m.p_object[i] != 0.0f);
  EXPECT_EQ(labelled, 0u);
  EXPECT_EQ(mapper.instances().size(), 0u);
}

TEST(Config, EveryParameterIsCheckedAgainstItsRange) {
  auto message = [](const std::string& doc) {
    pipeline::MapperConfig d;
    try {
      pipeline::applyConfigJson(d, json::parse(doc), "bad.json");
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_EQ(message(R"({"map": {"cell_size": 0}})"), "bad.json: map.cell_size is 0; it must be in [0.01, 10]");
  EXPECT_EQ(message(R"({"map": {"cell_size": -1}})"), "bad.json: map.cell_size is -1; it must be in [0.01, 10]");
  EXPECT_EQ(message(R"({"map": {"cell_size": 1e-9}})"), "bad.json: map.cell_size is 1e-09; it must be in [0.01, 10]");
  EXPECT_EQ(message(R"({"tracker": {"iterations_level1": -1}})"),
            "bad.json: tracker.iterations_level1 is -1; it must be in [0, 100]");
  EXPECT_EQ(message(R"({"map": {"capacity": 0}})"), "bad.json: map.capacity is 0; it must be in [1, 1e+09]");
  EXPECT_EQ(message(R"({"preprocess": {"min_depth": 3, "max_depth": 3}})"),
            "bad.json: preprocess.min_depth must be less than preprocess.max_depth");
  EXPECT_EQ(message(R"({"render": {"near": 5}})"), "bad.json: render.near must be less than render.far");
  EXPECT_EQ(message(R"({"tracker": {"iterations_level0": 0, "iterations_level1": 0, "iterations_level2": 0}})"),
            "bad.json: tracker.iterations_level0..2 are all 0: no level would be tracked");
  EXPECT_EQ(message(R"({"tracker": {"max_rotation_deg": 0}})"),
            "bad.json: tracker.max_rotation_deg is 0; it must be in (0, 180]");
  EXPECT_EQ(message(R"({"semantics": {"mask_threshold": 1}})"),
            "bad.json: semantics.mask_threshold is 1; it must be in [0, 1)");
  EXPECT_EQ(message(R"({"semantics": {"refine_window": 255}})"),
            "bad.json: semantics.refine_window is 255; it must be in [1, 254]");
  EXPECT_EQ(message(R"({"map": {"active_window": 1e12}})"), "bad.json: map.active_window must be an integer");
  EXPECT_EQ(message(R"({"map": {"cell_size": 0.5}})"), "") << "valid values pass";
  // The defaults are valid, and the table shows every range.
  EXPECT_NO_THROW(pipeline::validateConfig(pipeline::MapperConfig{}));
  const std::string table = pipeline::describeConfig(pipeline::MapperConfig{});
  EXPECT_NE(table.find("[0.01, 10]"), std::string::npos);
  EXPECT_NE(table.find("true|false"), std::string::npos);
}

TEST(Config, TheMapperRefusesAnInvalidConfigAndTinyImages) {
  pipeline::MapperConfig c;
  c.map.cell_size = 0.0;
  auto make = [](const pipeline::MapperConfig& cfg, int w, int h) {
    pipeline::Mapper m(cfg, CameraModel{}, w, h, std::make_unique<tracking::ConstantRgbWeight>(0.01));
  };
  EXPECT_THROW(make(c, 64, 48), InputError);
  EXPECT_THROW(make(pipeline::MapperConfig{}, 3, 3), InputError);
  EXPECT_NO_THROW(make(pipeline::MapperConfig{}, 16, 16));
}

TEST(Mapper, FlushDropsLabelIslandsBeforeTheOutputsAreRead) {
  test::TempDir tmp;
  test::makeSmallSequence(tmp / "seq", 12, 160, 120);
  const auto seq = io::Sequence::open(tmp / "seq");
  pipeline::MapperConfig cfg;
  pipeline::Mapper mapper(cfg, seq.camera(), 160, 120, std::make_unique<tracking::ConstantRgbWeight>(0.0));
  mapper.enableSemantics();
  semantics::PredictionsSegmenter seg(tmp / "seq" / "predictions", true);
  for (std::size_t i = 0; i < seq.size(); ++i) {
    const auto f = seq.load(i);
    const auto det = seg.segment({i, f.info.stem, f.rgb.size(), &f.rgb});
    mapper.process(f.rgb, f.depth, std::nullopt, det ? &*det : nullptr);
  }
  // The largest instance, and a stray confirmed surfel with its label 1 m away.
  std::map<int, int> count;
  for (std::size_t i = 0; i < mapper.map().slots(); ++i)
    if (mapper.map().alive[i] && mapper.map().isStable(i) && mapper.map().objectInstance(i) != 0)
      ++count[mapper.map().objectInstance(i)];
  ASSERT_FALSE(count.empty());
  const auto largest = std::max_element(count.begin(), count.end(), [](auto& a, auto& b) { return a.second < b.second; });
  ASSERT_GT(largest->second, 100);
  map::Surfel stray;
  stray.position = mapper.pose().translation().cast<float>() + Eigen::Vector3f(1.0f, 1.0f, 1.0f);
  stray.radius = 0.005f;
  stray.confidence = 2.0f * mapper.map().stableConfidence();
  stray.instance = largest->first;
  stray.p_object = 0.9f;
  const auto s = static_cast<std::size_t>(mapper.map().add(stray));
  const std::size_t before = mapper.islandLabelsCleared();
  mapper.flush();
  EXPECT_EQ(mapper.map().objectInstance(s), 0);
  EXPECT_GE(mapper.islandLabelsCleared(), before + 1);
  std::size_t kept = 0;
  for (std::size_t i = 0; i < mapper.map().slots(); ++i)
    kept += mapper.map().alive[i] && mapper.map().isStable(i) && mapper.map().objectInstance(i) == largest->first;
  EXPECT_GT(kept, static_cast<std::size_t>(largest->second) * 9 / 10);  // the object itself keeps its labels
}

TEST(RunReport, ALoopClosureRefusedByItsDeferredOptimisationIsReportedAsRefused) {
  // Two accepted registrations: the first is completed by its deformation,
  // the second refused by the optimisation a frame later.
  pipeline::Mapper mapper(pipeline::MapperConfig{}, CameraModel{}, 64, 48,
                          std::make_unique<tracking::ConstantRgbWeight>(0.01));
  pipeline::RunReport report;
  for (const int frame : {10, 20}) {
    pipeline::FrameResult r;
    r.index = frame;
    loop::LoopAttempt a;
    a.frame = frame;
    a.accepted = true;
    a.constraints = 100;
    a.nodes = 20;
    r.loop_closure = a;
    report.add(r);
  }
  loop::LoopApplied done;
  done.frame = 10;
  done.applied_at = 13;
  done.solve_deferred = true;
  done.error_before = 0.03;
  done.error_after = 4e-6;
  done.solve_ms = 50.0;
  done.surfels_deformed = 1234;
  report.addLoopApplied(done);
  loop::LoopApplied refused;
  refused.frame = 20;
  refused.solve_deferred = true;
  refused.rejected = "constraints stay 0.02 m apart after optimisation";
  refused.error_before = 0.04;
  refused.error_after = 0.02;
  refused.solve_ms = 60.0;
  report.addLoopApplied(refused);
  const json::Value j = report.toJson(mapper, false);
  const json::Value& lc = j.at("loop_closure");
  EXPECT_EQ(lc.numberAt("attempts"), 2.0);
  EXPECT_EQ(lc.numberAt("accepted"), 1.0);
  const json::Array& list = lc.arrayAt("list");
  ASSERT_EQ(list.size(), 2u);
  EXPECT_TRUE(list[0].at("accepted").asBool());
  EXPECT_EQ(list[0].numberAt("applied_at_frame"), 13.0);
  EXPECT_EQ(list[0].numberAt("error_after_m"), 4e-6);
  EXPECT_EQ(list[0].numberAt("solve_ms"), 50.0);
  EXPECT_EQ(list[0].numberAt("surfels_deformed"), 1234.0);
  EXPECT_FALSE(list[1].at("accepted").asBool());
  EXPECT_EQ(list[1].stringAt("reason"), refused.rejected);
  EXPECT_EQ(list[1].numberAt("error_before_m"), 0.04);
  EXPECT_EQ(list[1].numberAt("error_after_m"), 0.02);
  EXPECT_EQ(list[1].find("applied_at_frame"), nullptr);
}

TEST(RunReport, TheInputWaitIsAColumnOfFrameTimesAndAStageOfTheReport) {
  pipeline::Mapper mapper(pipeline::MapperConfig{}, CameraModel{}, 64, 48,
                          std::make_unique<tracking::ConstantRgbWeight>(0.01));
  pipeline::RunReport report;
  const double waits[] = {1.5, 4.0, 2.5};
  for (int i = 0; i < 3; ++i) {
    pipeline::FrameResult r;
    r.index = i;
    report.add(r, waits[i]);
  }
  const json::Value j = report.toJson(mapper, false);
  EXPECT_EQ(j.at("time_per_frame_ms").at("input_wait").numberAt("median"), 2.5);
  test::TempDir tmp;
  report.writeFrameTimes(tmp / "frame_times.csv");
  std::ifstream in(tmp / "frame_times.csv");
  std::string header, line;
  std::getline(in, header);
  EXPECT_EQ(header.substr(header.rfind(',') + 1), "input_wait_ms");
  std::vector<std::string> last;
  while (std::getline(in, line)) last.push_back(line.substr(line.rfind(',') + 1));
  EXPECT_EQ(last, (std::vector<std::string>{"1.5", "4", "2.5"}));
}

TEST(Mapper, TheColourCheckTurnsTheWeightDownForUnregisteredColourOnly) {
  // The same scene and path twice: colour registered to depth, and colour from
  // a camera 25 mm aside with 0.9x the focal length (as a raw Kinect v1's).
  for (const bool registered : {true, false}) {
    test::TempDir tmp;
    synth::SynthConfig sc = test::smallSynthConfig(12, 320, 240);
    if (!registered) {
      sc.colour_baseline = 0.025;
      sc.colour_focal_scale = 0.9;
    }
    synth::writeSyntheticSequence(tmp / "seq", sc);
    const auto seq = io::Sequence::open(tmp / "seq");
    pipeline::MapperConfig cfg;
    cfg.pipeline.colour_check.interval = 3;
    pipeline::Mapper mapper(cfg, seq.camera(), 320, 240, std::make_unique<tracking::ConstantRgbWeight>(0.01));
    std::vector<double> weights;
    for (std::size_t i = 0; i < seq.size(); ++i) {
      const auto f = seq.load(i);
      const auto r = mapper.process(f.rgb, f.depth);
      ASSERT_FALSE(r.lost) << i;
      EXPECT_EQ(r.w_rgb_nominal, 0.01);
      EXPECT_EQ(r.colour_registration >= 0.0, i % 3 == 0) << i;  // tested every third frame
      weights.push_back(r.w_rgb);
    }
    EXPECT_EQ(mapper.colourCheck().tests(), 4u);
    EXPECT_EQ(weights[5], 0.01);  // full weight until min_tests (3) tests
    if (registered) {
      EXPECT_GT(mapper.colourCheck().median(), 0.9);
      EXPECT_EQ(weights.back(), 0.01);
    } else {
      EXPECT_LT(mapper.colourCheck().median(), 0.7);
      EXPECT_EQ(weights[6], 0.0);  // from the third test on
      EXPECT_EQ(weights.back(), 0.0);
    }
  }
}
