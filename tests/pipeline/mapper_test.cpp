#include <gtest/gtest.h>

#include "instamap/core/error.hpp"
#include "instamap/eval/trajectory_metrics.hpp"
#include "instamap/io/sequence.hpp"
#include "instamap/io/trajectory_io.hpp"
#include "instamap/pipeline/mapper.hpp"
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
