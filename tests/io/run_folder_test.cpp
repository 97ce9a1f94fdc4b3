// io::OutputFolder: the output-folder policy that keeps users' data safe.
#include <functional>

#include <gtest/gtest.h>

#include "instamap/core/error.hpp"
#include "instamap/io/run_folder.hpp"
#include "support/test_support.hpp"

namespace fs = std::filesystem;
using instamap::InputError;
using instamap::io::OutputFolder;
using instamap::test::readText;
using instamap::test::TempDir;
using instamap::test::writeText;

using instamap::test::errorOf;

TEST(OutputFolder, CreatesNewAndUsesEmptyFolders) {
  TempDir tmp;
  OutputFolder a = OutputFolder::prepare(tmp / "new" / "deeper", instamap::io::runLayout(), {}, false);
  EXPECT_TRUE(fs::is_directory(tmp / "new" / "deeper"));
  EXPECT_EQ(instamap::io::outputState(a.dir(), "run"), "running");
  a.finish();
  EXPECT_EQ(instamap::io::outputState(a.dir(), "run"), "complete");
  fs::create_directories(tmp / "empty");
  OutputFolder b = OutputFolder::prepare(tmp / "empty", instamap::io::runLayout(), {}, false);
  b.finish(true);
  EXPECT_EQ(instamap::io::outputState(b.dir(), "run"), "interrupted");
  EXPECT_EQ(instamap::io::outputState(tmp / "new", "run"), "") << "no marker: no instamap output";
}

TEST(OutputFolder, RefusesForeignNonEmptyFoldersAndFiles) {
  TempDir tmp;
  writeText(tmp / "data" / "notes.txt", "mine");
  const std::string msg = errorOf([&] { OutputFolder::prepare(tmp / "data", instamap::io::runLayout(), {}, true); });
  EXPECT_NE(msg.find("is not empty and holds no instamap run output"), std::string::npos) << msg;
  EXPECT_EQ(readText(tmp / "data" / "notes.txt"), "mine");
  EXPECT_FALSE(fs::exists(tmp / "data" / instamap::io::kOutputMarker));
  writeText(tmp / "file", "x");
  EXPECT_NE(errorOf([&] { OutputFolder::prepare(tmp / "file", instamap::io::runLayout(), {}, true); })
                .find("exists and is not a folder"),
            std::string::npos);
  // Another kind's output is never replaced by this kind.
  OutputFolder::prepare(tmp / "seq", instamap::io::sequenceLayout(), {}, false).finish();
  writeText(tmp / "seq" / "rgb.txt", "x");
  EXPECT_NE(errorOf([&] { OutputFolder::prepare(tmp / "seq", instamap::io::runLayout(), {}, true); })
                .find("holds an instamap 'sequence' output"),
            std::string::npos);
}

TEST(OutputFolder, NeverTheInputNorInsideItNorAroundIt) {
  TempDir tmp;
  writeText(tmp / "seq" / "rgb.txt", "x");
  const auto layout = instamap::io::runLayout();
  const std::vector<fs::path> inputs = {tmp / "seq"};
  EXPECT_NE(errorOf([&] { OutputFolder::prepare(tmp / "seq", layout, inputs, true); }).find("is the input"),
            std::string::npos);
  EXPECT_NE(errorOf([&] { OutputFolder::prepare(tmp / "seq/./", layout, inputs, true); }).find("is the input"),
            std::string::npos);
  EXPECT_NE(errorOf([&] { OutputFolder::prepare(tmp / "seq" / "out", layout, inputs, true); }).find("lies inside"),
            std::string::npos);
  EXPECT_NE(errorOf([&] { OutputFolder::prepare(tmp.path(), layout, inputs, true); }).find("contains the input"),
            std::string::npos);
  EXPECT_NE(errorOf([&] { OutputFolder::prepare(tmp / "x" / ".." / "seq", layout, inputs, true); }).find("is the input"),
            std::string::npos);
  fs::create_symlink(tmp / "seq", tmp / "link");
  EXPECT_NE(errorOf([&] { OutputFolder::prepare(tmp / "link", layout, inputs, true); }).find("is the input"),
            std::string::npos);
  EXPECT_FALSE(fs::exists(tmp / "seq" / "out"));
  // Output files likewise.
  EXPECT_NE(errorOf([&] { instamap::io::checkOutputFile(tmp / "seq" / "rgb.txt", {tmp / "seq" / "rgb.txt"}); })
                .find("is an input"),
            std::string::npos);
  EXPECT_NE(errorOf([&] { instamap::io::checkOutputFile(tmp / "seq" / "m.json", inputs); }).find("lies inside"),
            std::string::npos);
  EXPECT_NO_THROW(instamap::io::checkOutputFile(tmp / "seq.json", inputs)) << "a name sharing a prefix is not inside";
}

TEST(OutputFolder, ReplacingRemovesExactlyTheEarlierOutputsFiles) {
  TempDir tmp;
  const fs::path d = tmp / "run";
  OutputFolder::prepare(d, instamap::io::runLayout(), {}, false).finish();
  for (const char* f : {"trajectory.txt", "map.ply", "report.json", "instances.json", "masks/1.png", "masks/2.png",
                        "objects/1_cup.ply", ".map.ply.tmp-1-0"})
    writeText(d / f, "old");
  writeText(d / "masks" / "readme.txt", "user's");
  writeText(d / "my_notes.txt", "user's");
  const std::string msg = errorOf([&] { OutputFolder::prepare(d, instamap::io::runLayout(), {}, false); });
  EXPECT_NE(msg.find("holds an earlier instamap run output; pass --overwrite"), std::string::npos) << msg;
  EXPECT_TRUE(fs::exists(d / "masks" / "1.png")) << "refused: nothing removed";
  OutputFolder::prepare(d, instamap::io::runLayout(), {}, true);
  for (const char* f : {"trajectory.txt", "map.ply", "report.json", "instances.json", "masks/1.png", "masks/2.png",
                        "objects", ".map.ply.tmp-1-0"})
    EXPECT_FALSE(fs::exists(d / f)) << f;
  EXPECT_EQ(readText(d / "masks" / "readme.txt"), "user's");
  EXPECT_EQ(readText(d / "my_notes.txt"), "user's");
  EXPECT_EQ(instamap::io::outputState(d, "run"), "running");
}

TEST(OutputFolder, AForgedMarkerCannotRemoveAnythingOutsideTheFolder) {
  TempDir tmp;
  writeText(tmp / "precious.txt", "keep");
  writeText(tmp / "run" / instamap::io::kOutputMarker,
            R"({"instamap": "run", "state": "complete", "files": ["../precious.txt"], "folders": [], "trees": []})");
  const std::string msg = errorOf([&] { OutputFolder::prepare(tmp / "run", instamap::io::runLayout(), {}, true); });
  EXPECT_NE(msg.find("is not a plain file name"), std::string::npos) << msg;
  EXPECT_EQ(readText(tmp / "precious.txt"), "keep");
}
