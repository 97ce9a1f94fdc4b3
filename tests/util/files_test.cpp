// util::AtomicFile and the input-file helpers: outputs are complete or
// absent, a failed write names the file, inputs get one-line errors.
#include <csignal>
#include <string>

#include <gtest/gtest.h>
#include <sys/resource.h>

#include "instamap/core/error.hpp"
#include "instamap/util/atomic_file.hpp"
#include "instamap/util/input_file.hpp"
#include "instamap/util/json.hpp"
#include "support/test_support.hpp"

namespace fs = std::filesystem;
using instamap::InputError;
using instamap::test::errorOf;
using instamap::test::readText;
using instamap::test::TempDir;
using instamap::test::writeText;

namespace {

/// Sets RLIMIT_FSIZE (SIGXFSZ ignored, so writes past it fail with EFBIG) for
/// its lifetime: a file-size limit stands in for a full disk.
class FileSizeLimit {
public:
  explicit FileSizeLimit(rlim_t bytes) {
    old_handler_ = std::signal(SIGXFSZ, SIG_IGN);
    getrlimit(RLIMIT_FSIZE, &old_);
    rlimit r = old_;
    r.rlim_cur = bytes;
    setrlimit(RLIMIT_FSIZE, &r);
  }
  ~FileSizeLimit() {
    setrlimit(RLIMIT_FSIZE, &old_);
    std::signal(SIGXFSZ, old_handler_);
  }

private:
  rlimit old_{};
  void (*old_handler_)(int) = nullptr;
};

std::size_t entries(const fs::path& dir) {
  std::size_t n = 0;
  for ([[maybe_unused]] const auto& e : fs::directory_iterator(dir)) ++n;
  return n;
}

}  // namespace

TEST(AtomicFile, CommitWritesEverythingAndLeavesNoTemporary) {
  TempDir tmp;
  const fs::path f = tmp / "out.txt";
  {
    instamap::util::AtomicFile a(f);
    for (int i = 0; i < 100000; ++i) a.stream() << i << '\n';  // crosses the 64 KiB buffer many times
    const std::string big(200000, 'x');                     // one write larger than the buffer
    a.write(big.data(), big.size());
    EXPECT_FALSE(fs::exists(f)) << "the target appears only at commit";
    a.commit();
  }
  const std::string text = readText(f);
  EXPECT_EQ(text.substr(0, 4), "0\n1\n");
  EXPECT_EQ(text.size(), 588890u + 200000u);
  EXPECT_EQ(entries(tmp.path()), 1u);
}

TEST(AtomicFile, AbandonedWriteKeepsThePreviousFileAndRemovesTheTemporary) {
  TempDir tmp;
  const fs::path f = tmp / "report.json";
  writeText(f, "previous");
  {
    instamap::util::AtomicFile a(f);
    a.stream() << "half a result";
  }  // no commit: an exception unwound past it
  EXPECT_EQ(readText(f), "previous");
  EXPECT_EQ(entries(tmp.path()), 1u);
}

TEST(AtomicFile, FullDiskFailsNamingTheFileAndKeepsThePreviousContent) {
  TempDir tmp;
  const fs::path f = tmp / "frame_times.csv";
  writeText(f, "previous");
  std::string msg;
  {
    FileSizeLimit limit(1000);
    msg = errorOf([&] {
      instamap::util::AtomicFile a(f);
      for (int i = 0; i < 10000; ++i) a.stream() << "frame," << i << '\n';
      a.commit();
    });
  }
  EXPECT_NE(msg.find("frame_times.csv: write failed"), std::string::npos) << msg;
  EXPECT_EQ(readText(f), "previous");
  EXPECT_EQ(entries(tmp.path()), 1u) << "the temporary is removed";
  // json::writeFile goes the same way.
  {
    FileSizeLimit limit(0);
    msg = errorOf([&] { instamap::json::writeFile(tmp / "a.json", instamap::json::Value(instamap::json::Array{1, 2})); });
  }
  EXPECT_NE(msg.find("a.json: write failed"), std::string::npos) << msg;
  EXPECT_FALSE(fs::exists(tmp / "a.json"));
}

TEST(AtomicFile, RefusesFoldersAndMissingParents) {
  TempDir tmp;
  EXPECT_NE(errorOf([&] { instamap::util::AtomicFile a(tmp.path()); }).find("is a folder"), std::string::npos);
  EXPECT_NE(errorOf([&] { instamap::util::AtomicFile a(tmp / "no" / "x.txt"); }).find("does not exist"), std::string::npos);
}

TEST(InputFile, NamesTheProblem) {
  TempDir tmp;
  EXPECT_NE(errorOf([&] { instamap::util::readInputFile(tmp / "none.json"); }).find("none.json: file not found"),
            std::string::npos);
  EXPECT_NE(errorOf([&] { instamap::util::readInputFile(tmp.path()); }).find("is a folder, not a file"),
            std::string::npos);
  writeText(tmp / "bom.json", "\xEF\xBB\xBF{\"a\": 1}");
  EXPECT_DOUBLE_EQ(instamap::json::parseFile(tmp / "bom.json").numberAt("a"), 1.0);
}
