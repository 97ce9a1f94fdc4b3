// The viewer page in a real browser: headless Chromium opens pages written by
// `instamap run` and `instamap view` from files, and the test reads its
// console and screenshots. Label "browser" (ctest -LE browser skips them where
// Chromium is absent; the README's test command installs it, so CI runs them).
#include <gtest/gtest.h>

#include <csignal>
#include <fstream>
#include <map>
#include <sstream>
#include <set>
#include <thread>

#include <opencv2/imgcodecs.hpp>
#include <sys/wait.h>
#include <unistd.h>

#include "instamap/semantics/instance_export.hpp"
#include "instamap/util/json.hpp"
#include "support/test_support.hpp"

namespace instamap {
namespace {
namespace fs = std::filesystem;

/// Starts `args` with stdout and stderr into `log`; returns the pid.
pid_t spawn(const std::vector<std::string>& args, const fs::path& log) {
  const pid_t pid = fork();
  if (pid == 0) {
    std::FILE* f = std::fopen(log.c_str(), "w");
    if (f) {
      dup2(fileno(f), 1);
      dup2(fileno(f), 2);
    }
    std::vector<char*> argv;
    for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    execv(argv[0], argv.data());
    _exit(127);
  }
  return pid;
}

int waitExit(pid_t pid) {
  int status = 0;
  waitpid(pid, &status, 0);
  return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
}

int run(const std::vector<std::string>& args, const fs::path& log) { return waitExit(spawn(args, log)); }

int instamap(std::vector<std::string> args, const fs::path& log) {
  args.insert(args.begin(), INSTAMAP_CLI);
  return run(args, log);
}

struct PageView {
  std::vector<std::string> console;  ///< the page's console messages (browser driver notes removed)
  cv::Mat shot;                      ///< BGR screenshot, 1280 x 800
  std::string dom;                   ///< with dump_dom: the document after its scripts ran
};

PageView openPage(const fs::path& work, const fs::path& page, const std::string& hash, bool dump_dom = false) {
  const std::string chromium = INSTAMAP_CHROMIUM;
  if (chromium.empty()) {
    ADD_FAILURE() << "chromium was not found when the tests were configured (install it: scripts/install-deps.sh, "
                     "or skip these tests with ctest -LE browser)";
    return {};
  }
  static int n = 0;
  const fs::path shot = work / ("shot" + std::to_string(++n) + ".png"), log = work / ("chromium" + std::to_string(n) + ".log");
  std::vector<std::string> args = {chromium, "--headless", "--no-sandbox", "--disable-gpu", "--use-gl=swiftshader",
                                   "--enable-unsafe-swiftshader", "--no-first-run", "--window-size=1280,800",
                                   "--virtual-time-budget=15000", "--enable-logging=stderr", "--v=0",
                                   "--user-data-dir=" + (work / "profile").string()};
  args.push_back(dump_dom ? "--dump-dom" : "--screenshot=" + shot.string());
  args.push_back("file://" + fs::absolute(page).string() + hash);
  EXPECT_EQ(run(args, log), 0) << test::readText(log);
  PageView v;
  const std::string out = test::readText(log);
  // Console lines: [...:INFO:CONSOLE:N] "message", source: URL (N)
  std::istringstream lines(out);
  for (std::string line; std::getline(lines, line);) {
    const std::size_t tag = line.find("INFO:CONSOLE");
    if (tag == std::string::npos) continue;
    const std::size_t open = line.find("] \"", tag), close = line.rfind("\", source:");
    if (open == std::string::npos || close == std::string::npos || close < open + 3) continue;
    const std::string message = line.substr(open + 3, close - open - 3);
    if (message.find("GL Driver Message") != std::string::npos) continue;  // swiftshader's performance notes
    v.console.push_back(message);
  }
  if (dump_dom) {
    v.dom = out;
  } else {
    v.shot = cv::imread(shot.string(), cv::IMREAD_COLOR);
    EXPECT_FALSE(v.shot.empty()) << "no screenshot";
  }
  return v;
}

/// The page's console held exactly its ready message; returns it.
std::string readyMessage(const PageView& v) {
  EXPECT_EQ(v.console.size(), 1u) << "console:\n" << [&] {
    std::string s;
    for (const auto& c : v.console) s += c + "\n";
    return s;
  }();
  return v.console.empty() ? "" : v.console.front();
}

/// Pixels per colour in the 3D view (right of the side panel), white excluded.
std::map<std::uint32_t, int> viewColours(const cv::Mat& shot) {
  std::map<std::uint32_t, int> count;
  if (shot.empty()) return count;
  for (int y = 0; y < shot.rows; ++y) {
    for (int x = 345; x < shot.cols - 20; ++x) {  // the panel is 330 px wide; the scroll bar
      const cv::Vec3b c = shot.at<cv::Vec3b>(y, x);
      const std::uint32_t rgb = (std::uint32_t{c[2]} << 16) | (std::uint32_t{c[1]} << 8) | c[0];
      if (rgb != 0xFFFFFF) ++count[rgb];
    }
  }
  return count;
}

class Browser : public ::testing::Test {
protected:
  static void SetUpTestSuite() {
    work_ = new test::TempDir();
    ASSERT_EQ(instamap({"synth", (*work_ / "seq").string(), "--frames", "40", "--width", "320", "--height", "240"},
                       *work_ / "synth.log"), 0);
  }
  static void TearDownTestSuite() {
    delete work_;
    work_ = nullptr;
  }
  static test::TempDir* work_;
};
test::TempDir* Browser::work_ = nullptr;

TEST_F(Browser, InstanceModeShowsEveryOutputInstanceInItsColour) {
  const test::TempDir& w = *work_;
  ASSERT_EQ(instamap({"run", (w / "seq").string(), "--out", (w / "run").string(), "--quiet"}, w / "run.log"), 0)
      << test::readText(w / "run.log");
  const json::Value inst = json::parseFile(w / "run" / "instances.json");
  std::set<std::uint32_t> expected;
  for (const auto& i : inst.arrayAt("instances")) {
    const auto c = semantics::instanceColourRgb8(static_cast<int>(i.numberAt("id")));
    expected.insert((std::uint32_t{c[0]} << 16) | (std::uint32_t{c[1]} << 8) | c[2]);
  }
  ASSERT_GE(expected.size(), 3u);
  // Objects alone (no background, trajectory or frustum): their colours only.
  const PageView v = openPage(w.path(), w / "run" / "report.html", "#mode=instance&bg=0&traj=0&frustum=0&size=3");
  EXPECT_NE(readyMessage(v).find(std::to_string(expected.size()) + " instances, mode instance"), std::string::npos);
  std::set<std::uint32_t> seen;
  for (const auto& [c, n] : viewColours(v.shot))
    if (n >= 10) seen.insert(c);
  EXPECT_EQ(seen, expected);
  // RGB mode: a picture, not a blank canvas.
  const PageView rgb = openPage(w.path(), w / "run" / "report.html", "#mode=rgb");
  readyMessage(rgb);
  const auto colours = viewColours(rgb.shot);
  int covered = 0;
  for (const auto& [c, n] : colours) covered += n;
  EXPECT_GT(covered, 935 * 800 / 20);
  EXPECT_GT(colours.size(), 200u);
  // instamap view writes the same kind of page on request.
  ASSERT_EQ(instamap({"view", (w / "run").string(), "--out", (w / "view.html").string(), "--max-points", "50000"},
                     w / "view.log"), 0) << test::readText(w / "view.log");
  const PageView small = openPage(w.path(), w / "view.html", "#mode=instance&bg=0&traj=0&frustum=0&size=3");
  EXPECT_NE(readyMessage(small).find(" instances"), std::string::npos);
  std::set<std::uint32_t> small_seen;
  for (const auto& [c, n] : viewColours(small.shot))
    if (n >= 10) small_seen.insert(c);
  EXPECT_EQ(small_seen, expected) << "every instance keeps points under a point budget";
}

TEST_F(Browser, ARunWithoutInstancesStillOpens) {
  const test::TempDir& w = *work_;
  // Geometry only, and with detections but no instance output.
  test::writeText(w / "strict.json", R"({"semantics": {"min_observations": 100000}})");
  ASSERT_EQ(instamap({"run", (w / "seq").string(), "--out", (w / "geo").string(), "--quiet", "--detections", "none",
                      "--frames", "15"}, w / "geo.log"), 0) << test::readText(w / "geo.log");
  ASSERT_EQ(instamap({"run", (w / "seq").string(), "--out", (w / "none").string(), "--quiet", "--frames", "15",
                      "--config", (w / "strict.json").string()}, w / "none.log"), 0) << test::readText(w / "none.log");
  for (const char* run_dir : {"geo", "none"}) {
    const PageView v = openPage(w.path(), w / run_dir / "report.html", "#mode=instance");
    EXPECT_NE(readyMessage(v).find(" 0 instances"), std::string::npos) << run_dir;
    const auto colours = viewColours(v.shot);
    int grey = 0, total = 0;
    for (const auto& [c, n] : colours) {
      total += n;
      if (c == 0x808080) grey += n;
    }
    EXPECT_GT(grey, 935 * 800 / 20) << run_dir << ": the map shows as background";
    EXPECT_GT(grey, 0.9 * total) << run_dir;
  }
}

TEST_F(Browser, AnInterruptedRunsPageOpensAndSaysSo) {
  const test::TempDir& w = *work_;
  ASSERT_EQ(instamap({"synth", (w / "long").string(), "--frames", "400", "--width", "160", "--height", "120"},
                     w / "long.log"), 0);
  const pid_t pid = spawn({INSTAMAP_CLI, "run", (w / "long").string(), "--out", (w / "cut").string(), "--quiet",
                           "--threads", "1"}, w / "cut.log");
  for (int i = 0; i < 1200; ++i) {  // until a few frames are done
    std::ifstream t(w / "cut" / "trajectory.txt");
    int lines = 0;
    for (std::string l; std::getline(t, l);) ++lines;
    if (lines > 6) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  kill(pid, SIGINT);
  ASSERT_EQ(waitExit(pid), 130) << test::readText(w / "cut.log");
  const json::Value rep = json::parseFile(w / "cut" / "report.json");
  EXPECT_TRUE(rep.at("interrupted").asBool());
  EXPECT_LT(rep.numberAt("frames_processed"), 400);
  const PageView v = openPage(w.path(), w / "cut" / "report.html", "", true);
  readyMessage(v);
  EXPECT_NE(v.dom.find("interrupted (results so far)"), std::string::npos);
  const PageView shot = openPage(w.path(), w / "cut" / "report.html", "#mode=rgb");
  readyMessage(shot);
  EXPECT_GT(viewColours(shot.shot).size(), 50u);
}

}  // namespace
}  // namespace instamap
