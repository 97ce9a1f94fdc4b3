// The viewer page's parts: base64, the point budget, the surfel PLY reader,
// and the page written from a hand-made run folder (decoded back here).
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <map>
#include <set>

#include "instamap/io/surfel_ply.hpp"
#include "instamap/io/trajectory_io.hpp"
#include "instamap/report/view_page.hpp"
#include "instamap/semantics/instance_export.hpp"
#include "instamap/util/base64.hpp"
#include "instamap/util/json.hpp"
#include "support/test_support.hpp"

namespace instamap {
namespace {

std::string decodeBase64(const std::string& s) {
  auto val = [](char c) -> int {
    if (c >= 'A' && c <= 'Z') return c - 'A';
    if (c >= 'a' && c <= 'z') return c - 'a' + 26;
    if (c >= '0' && c <= '9') return c - '0' + 52;
    return c == '+' ? 62 : c == '/' ? 63 : -1;
  };
  std::string out;
  int bits = 0;
  std::uint32_t acc = 0;  // the bits not yet output (at most 14)
  for (char c : s) {
    const int v = val(c);
    if (v < 0) continue;
    acc = ((acc << 6) | static_cast<std::uint32_t>(v)) & 0xFFFFu;
    bits += 6;
    if (bits >= 8) {
      bits -= 8;
      out.push_back(static_cast<char>((acc >> bits) & 0xFF));
    }
  }
  return out;
}

/// The text between `open` and the next "</script>".
std::string scriptContent(const std::string& page, const std::string& open) {
  const std::size_t a = page.find(open);
  if (a == std::string::npos) return {};
  const std::size_t b = page.find("</script>", a);
  return page.substr(a + open.size(), b - a - open.size());
}

TEST(Base64, Rfc4648TestVectors) {
  EXPECT_EQ(util::base64(""), "");
  EXPECT_EQ(util::base64("f"), "Zg==");
  EXPECT_EQ(util::base64("fo"), "Zm8=");
  EXPECT_EQ(util::base64("foo"), "Zm9v");
  EXPECT_EQ(util::base64("foob"), "Zm9vYg==");
  EXPECT_EQ(util::base64("fooba"), "Zm9vYmE=");
  EXPECT_EQ(util::base64("foobar"), "Zm9vYmFy");
  std::string all;
  for (int i = 0; i < 256; ++i) all.push_back(static_cast<char>(i));
  EXPECT_EQ(decodeBase64(util::base64(all)), all);
}

TEST(SelectPoints, KeepsEverythingThatFitsGroupedByInstance) {
  const std::vector<std::uint32_t> group = {2, 0, 1, 0, 2, 1};
  const auto keep = report::selectPoints(group, 6, 500);
  EXPECT_EQ(keep, (std::vector<std::uint32_t>{1, 3, 2, 5, 0, 4}));
}

TEST(SelectPoints, MeetsTheBudgetAndKeepsSmallInstances) {
  std::vector<std::uint32_t> group(200000, 0);
  for (std::size_t i = 0; i < 300; ++i) group[i * 7] = 1;        // a small instance: kept whole
  for (std::size_t i = 0; i < 20000; ++i) group[100000 + i] = 2;  // a large one: about its share
  const auto keep = report::selectPoints(group, 20000, 500);
  EXPECT_NEAR(static_cast<double>(keep.size()), 20000.0, 600.0);
  std::map<std::uint32_t, std::size_t> per;
  for (std::size_t k = 0; k < keep.size(); ++k) {
    ++per[group[keep[k]]];
    if (k > 0) {
      const bool ordered = group[keep[k - 1]] < group[keep[k]] ||
                           (group[keep[k - 1]] == group[keep[k]] && keep[k - 1] < keep[k]);
      ASSERT_TRUE(ordered) << "at " << k;
    }
  }
  EXPECT_EQ(per[1], 300u);
  EXPECT_NEAR(static_cast<double>(per[2]), 2000.0, 200.0);
  EXPECT_EQ(report::selectPoints(group, 20000, 500), keep);  // deterministic
}

/// A run folder made by hand: four surfels (two on instance 7, one on an
/// instance that is not output, one background), instances.json with a class
/// name that would end a script element, a trajectory and frame times.
void makeRunFolder(const std::filesystem::path& dir) {
  std::filesystem::create_directories(dir);
  map::SurfelMap m;
  const std::pair<Eigen::Vector3f, int> pts[] = {
      {{0.1f, 0.2f, 1.0f}, 7}, {{0.3f, -0.2f, 1.5f}, 7}, {{-0.5f, 0.0f, 2.0f}, 9}, {{0.0f, 0.4f, 3.0f}, 0}};
  for (const auto& [p, inst] : pts) {
    map::Surfel s;
    s.position = p;
    s.colour = {200, 100, 50};
    s.confidence = 12.0f;
    s.radius = 0.01f;
    s.instance = inst;
    s.p_object = inst ? 0.9f : 0.1f;
    m.add(s);
  }
  io::writeSurfelPly(dir / "map.ply", m);
  test::writeText(dir / "instances.json", R"({"classes": ["background", "</script><b>cup"], "instances": [
    {"id": 7, "class": "</script><b>cup", "class_probs": [0.2, 0.8], "observations": 12, "surfels": 2,
     "bbox_min": [0.1, -0.2, 1.0], "bbox_max": [0.3, 0.2, 1.5], "file": "objects/7_cup.ply"}]})");
  test::writeText(dir / "trajectory.txt", "1.0 0 0 0 0 0 0 1\n2.0 0.1 0 0 0 0 0 1\n");
  test::writeText(dir / "frame_times.csv", "frame,total_ms\n0,10.5\n1,11\n");
}

TEST(ViewPage, CarriesTheMapInstancesAndFiguresInOneFile) {
  test::TempDir tmp;
  makeRunFolder(tmp / "run");
  const auto s = report::writeViewPage(tmp / "run", tmp / "page.html");
  EXPECT_EQ(s.points_in_map, 4u);
  EXPECT_EQ(s.points_shown, 4u);
  EXPECT_EQ(s.instances, 1u);
  const std::string page = test::readText(tmp / "page.html");
  EXPECT_TRUE(report::isViewPage(tmp / "page.html"));
  // Self-contained: three.js is inlined, nothing is fetched.
  EXPECT_NE(page.find("REVISION=\"111\""), std::string::npos);
  EXPECT_NE(page.find("OrbitControls"), std::string::npos);
  EXPECT_EQ(page.find("src=\"http"), std::string::npos);
  EXPECT_EQ(page.find("<link"), std::string::npos);
  // A class name cannot end the data's script element.
  EXPECT_EQ(page.find("</script><b>"), std::string::npos);
  const json::Value meta = json::parse(scriptContent(page, "<script type=\"application/json\" id=\"instamap-meta\">"));
  EXPECT_EQ(meta.at("instances").asArray().size(), 1u);
  const auto& inst = meta.at("instances").asArray()[0];
  EXPECT_EQ(inst.stringAt("class"), "</script><b>cup");
  EXPECT_EQ(inst.numberAt("class_index"), 1);
  EXPECT_DOUBLE_EQ(inst.numberAt("top_prob"), 0.8);
  const auto c = semantics::instanceColourRgb8(7);
  EXPECT_EQ(inst.numbersAt("colour"), (std::vector<double>{double(c[0]), double(c[1]), double(c[2])}));
  EXPECT_EQ(meta.at("trajectories").asArray().size(), 1u);
  EXPECT_EQ(meta.at("frame_times").numbersAt("total_ms"), (std::vector<double>{10.5, 11}));
  EXPECT_EQ(meta.at("points").numberAt("background"), 2);  // the background surfel and the one not output

  // The binary block decodes to the map: positions within the quantisation step.
  const std::size_t n = 4;
  const std::string bin = decodeBase64(scriptContent(page, "<script type=\"application/octet-stream\" id=\"instamap-points\">"));
  ASSERT_GE(bin.size(), 18 * n);
  const auto lo = meta.at("points").numbersAt("box_min"), hi = meta.at("points").numbersAt("box_max");
  const io::SurfelCloud cloud = io::readSurfelPly(tmp / "run" / "map.ply");
  std::multiset<std::uint32_t> groups;
  for (std::size_t j = 0; j < n; ++j) {
    std::uint32_t g = 0;
    std::memcpy(&g, bin.data() + 4 * n + 4 * j, 4);
    groups.insert(g);
    std::uint16_t q[3];
    std::memcpy(q, bin.data() + 8 * n + 6 * j, 6);
    Eigen::Vector3f p;
    for (int k = 0; k < 3; ++k) p[k] = static_cast<float>(lo[k] + (hi[k] - lo[k]) * q[k] / 65535.0);
    float best = 1e9f;
    for (const auto& x : cloud.position) best = std::min(best, (x - p).norm());
    EXPECT_LT(best, 1e-4f) << "point " << j;
    EXPECT_EQ(static_cast<unsigned char>(bin[14 * n + 3 * j]), 200);
    float conf = 0;
    std::memcpy(&conf, bin.data() + 4 * j, 4);
    EXPECT_EQ(conf, 12.0f);
  }
  EXPECT_EQ(groups, (std::multiset<std::uint32_t>{0, 0, 1, 1}));
}

TEST(ViewPage, NeverOverwritesAFileItDidNotWrite) {
  test::TempDir tmp;
  makeRunFolder(tmp / "run");
  test::writeText(tmp / "notes.html", "my notes");
  EXPECT_NE(test::errorOf([&] { report::writeViewPage(tmp / "run", tmp / "notes.html"); }).find("not a page instamap wrote"),
            std::string::npos);
  EXPECT_EQ(test::readText(tmp / "notes.html"), "my notes");
  EXPECT_NE(test::errorOf([&] { report::writeViewPage(tmp / "run", tmp / "run" / "map.ply"); }).find("refusing to overwrite"),
            std::string::npos);
  report::writeViewPage(tmp / "run", tmp / "page.html");
  EXPECT_EQ(test::errorOf([&] { report::writeViewPage(tmp / "run", tmp / "page.html"); }), "");  // its own page
}

TEST(ViewPage, NamesTheFileThatIsMissingOrBroken) {
  test::TempDir tmp;
  EXPECT_NE(test::errorOf([&] { report::writeViewPage(tmp / "nothere", tmp / "p.html"); }).find("run folder not found"),
            std::string::npos);
  makeRunFolder(tmp / "run");
  test::writeText(tmp / "run" / "frame_times.csv", "frame,total_ms\n0,ten\n");
  EXPECT_NE(test::errorOf([&] { report::writeViewPage(tmp / "run", tmp / "p.html"); }).find("frame_times.csv: line 2"),
            std::string::npos);
  test::writeText(tmp / "run" / "frame_times.csv", "frame,total_ms\n0,1\n");
  test::writeText(tmp / "run" / "instances.json", R"({"instances": [{"id": 1}]})");
  EXPECT_NE(test::errorOf([&] { report::writeViewPage(tmp / "run", tmp / "p.html"); }).find("instances.json"),
            std::string::npos);
  std::filesystem::remove(tmp / "run" / "instances.json");
  std::filesystem::remove(tmp / "run" / "map.ply");
  EXPECT_NE(test::errorOf([&] { report::writeViewPage(tmp / "run", tmp / "p.html"); }).find("map.ply"), std::string::npos);
  EXPECT_FALSE(std::filesystem::exists(tmp / "p.html"));
}

TEST(ViewPage, RefusesARunThatDidNotFinish) {
  test::TempDir tmp;
  makeRunFolder(tmp / "run");
  test::writeText(tmp / "run" / ".instamap.json", R"({"instamap": "run", "state": "running", "files": [], "folders": [], "trees": []})");
  const std::string e = test::errorOf([&] { report::writeViewPage(tmp / "run", tmp / "p.html"); });
  EXPECT_NE(e.find("did not finish"), std::string::npos) << e;
}

TEST(SurfelPly, ReadsBackWhatItWrote) {
  test::TempDir tmp;
  makeRunFolder(tmp / "run");
  const io::SurfelCloud c = io::readSurfelPly(tmp / "run" / "map.ply");
  ASSERT_EQ(c.size(), 4u);
  EXPECT_EQ(c.instance, (std::vector<std::int32_t>{7, 7, 9, 0}));
  EXPECT_FLOAT_EQ(c.position[1].y(), -0.2f);
  EXPECT_EQ(c.colour[2], (std::array<std::uint8_t, 3>{200, 100, 50}));
  EXPECT_FLOAT_EQ(c.p_o[0], 0.9f);
  EXPECT_FLOAT_EQ(c.confidence[3], 12.0f);
  test::writeText(tmp / "bad.ply", "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\n"
                                   "property float z\nproperty int instance\nend_header\n0 0 0 -3\n");
  EXPECT_NE(test::errorOf([&] { io::readSurfelPly(tmp / "bad.ply"); }).find("not a non-negative integer"), std::string::npos);
}

}  // namespace
}  // namespace instamap
