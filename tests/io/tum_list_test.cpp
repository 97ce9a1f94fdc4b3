#include <gtest/gtest.h>

#include <algorithm>
#include <random>
#include <set>
#include <tuple>

#include "instamap/core/error.hpp"
#include "instamap/io/tum_list.hpp"
#include "support/test_support.hpp"

using instamap::InputError;
using namespace instamap::io;
using instamap::test::TempDir;
using instamap::test::writeText;

TEST(TumList, ReadsEntriesSkippingComments) {
  TempDir tmp;
  writeText(tmp / "rgb.txt", "# color images\n# timestamp filename\n1305031102.175304 rgb/a.png\n"
                             "1305031102.211214\trgb/b.png\r\n\n1305031102.243211,rgb/c.png\n");
  const auto e = readList(tmp / "rgb.txt");
  ASSERT_EQ(e.size(), 3u);
  EXPECT_EQ(e[0].stamp_text, "1305031102.175304");
  EXPECT_DOUBLE_EQ(e[0].timestamp, 1305031102.175304);
  EXPECT_EQ(e[1].fields[0], "rgb/b.png");
  EXPECT_EQ(e[2].fields[0], "rgb/c.png");
  EXPECT_EQ(e[2].line, 6u);
}

TEST(TumList, RejectsNonNumericAndNonFinite) {
  TempDir tmp;
  for (const char* bad : {"abc rgb/a.png\n", "nan rgb/a.png\n", "inf rgb/a.png\n", "1.5x rgb/a.png\n"}) {
    writeText(tmp / "l.txt", std::string("1.0 rgb/0.png\n") + bad);
    try {
      readList(tmp / "l.txt");
      FAIL() << "accepted " << bad;
    } catch (const InputError& err) {
      EXPECT_NE(std::string(err.what()).find("l.txt:2:"), std::string::npos) << err.what();
    }
  }
}

TEST(TumList, RejectsMissingColumnsAndFile) {
  TempDir tmp;
  writeText(tmp / "l.txt", "1.0\n");
  EXPECT_THROW(readList(tmp / "l.txt"), InputError);
  EXPECT_THROW(readList(tmp / "missing.txt"), InputError);
}

TEST(Associate, GreedyBySmallestDifferenceEachUsedOnce) {
  // b=1.015 is closest to a=1.01 (0.005) and also within reach of a=1.0
  // (0.015): greedy gives it to 1.01, so 1.0 takes 0.99 (0.01).
  const std::vector<double> a{1.0, 1.01, 2.0}, b{0.99, 1.015, 2.5};
  const auto m = associate(a, b, 0.02);
  ASSERT_EQ(m.size(), 2u);
  EXPECT_EQ(m[0], std::make_pair(std::size_t{0}, std::size_t{0}));
  EXPECT_EQ(m[1], std::make_pair(std::size_t{1}, std::size_t{1}));
}

TEST(Associate, WindowIsStrictAndOffsetApplies) {
  // Exactly representable differences: 0.5 is not < 0.5, 0.25 is.
  EXPECT_TRUE(associate({0.0}, {0.5}, 0.5).empty());
  EXPECT_EQ(associate({0.0}, {0.25}, 0.5).size(), 1u);
  EXPECT_TRUE(associate({1.0}, {1.5}, 0.02).empty());
  EXPECT_EQ(associate({1.0}, {1.5}, 0.02, -0.5).size(), 1u);
}

TEST(Associate, MatchesBruteForceOnRandomLists) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> jitter(-0.02, 0.02);
  std::vector<double> a, b;
  for (int i = 0; i < 200; ++i) a.push_back(i * 0.033 + jitter(rng));
  for (int i = 0; i < 230; ++i) b.push_back(i * 0.029 + jitter(rng));
  // Brute force exactly as associate.py.
  std::vector<std::tuple<double, double, double, std::size_t, std::size_t>> cand;
  for (std::size_t i = 0; i < a.size(); ++i)
    for (std::size_t j = 0; j < b.size(); ++j)
      if (std::abs(a[i] - b[j]) < 0.02) cand.emplace_back(std::abs(a[i] - b[j]), a[i], b[j], i, j);
  std::sort(cand.begin(), cand.end());
  std::set<std::size_t> ua, ub;
  std::vector<std::pair<std::size_t, std::size_t>> expected;
  for (const auto& [d, ta, tb, i, j] : cand)
    if (!ua.count(i) && !ub.count(j)) {
      ua.insert(i);
      ub.insert(j);
      expected.emplace_back(i, j);
    }
  std::sort(expected.begin(), expected.end());
  EXPECT_EQ(associate(a, b, 0.02), expected);
}
