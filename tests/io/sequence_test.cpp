#include <gtest/gtest.h>

#include <fstream>

#include <opencv2/imgcodecs.hpp>

#include "instamap/core/error.hpp"
#include "instamap/io/sequence.hpp"
#include "support/test_support.hpp"

using instamap::InputError;
using namespace instamap::io;
using instamap::test::TempDir;
using instamap::test::writeText;
namespace fs = std::filesystem;

namespace {

/// Expects an InputError whose message names `file_part` and `problem_part`.
template <typename F>
void expectInputError(F&& f, const std::string& file_part, const std::string& problem_part) {
  try {
    f();
    ADD_FAILURE() << "no error raised (expected '" << problem_part << "')";
  } catch (const InputError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find(file_part), std::string::npos) << msg;
    EXPECT_NE(msg.find(problem_part), std::string::npos) << msg;
    EXPECT_EQ(msg.find('\n'), std::string::npos) << "multi-line: " << msg;
  }
}

/// A hand-made 2-frame TUM folder with rgb.txt/depth.txt only.
void makeTinyTum(const fs::path& d) {
  fs::create_directories(d / "rgb");
  fs::create_directories(d / "depth");
  const cv::Mat rgb(16, 16, CV_8UC3, cv::Scalar(10, 20, 30));
  const cv::Mat depth(16, 16, CV_16UC1, cv::Scalar(5000));
  for (const char* s : {"1.000", "1.033"}) cv::imwrite((d / "rgb" / (std::string(s) + ".png")).string(), rgb);
  for (const char* s : {"1.010", "1.045"}) cv::imwrite((d / "depth" / (std::string(s) + ".png")).string(), depth);
  writeText(d / "rgb.txt", "# color\n1.000 rgb/1.000.png\n1.033 rgb/1.033.png\n");
  writeText(d / "depth.txt", "# depth\n1.010 depth/1.010.png\n1.045 depth/1.045.png\n");
  writeText(d / "camera.txt", "10 10 7.5 7.5\n");
}

}  // namespace

TEST(Sequence, OpensSyntheticSequenceAndStreamsAllFrames) {
  TempDir tmp;
  instamap::test::makeSmallSequence(tmp / "seq", 5);
  const auto seq = Sequence::open(tmp / "seq");
  EXPECT_EQ(seq.size(), 5u);
  EXPECT_EQ(seq.listSource(), "associations.txt");
  EXPECT_DOUBLE_EQ(seq.camera().depth_units_per_metre, 5000.0);
  FrameStream stream(seq, 0, seq.size(), 2);
  std::size_t n = 0;
  double last = -1;
  while (auto f = stream.next()) {
    EXPECT_GE(stream.lastWaitMs(), 0.0);
    EXPECT_EQ(f->index, n);
    EXPECT_EQ(f->rgb.type(), CV_8UC3);
    EXPECT_EQ(f->depth.type(), CV_16UC1);
    EXPECT_EQ(f->rgb.cols, 80);
    EXPECT_GT(f->info.timestamp, last);
    last = f->info.timestamp;
    ++n;
  }
  EXPECT_EQ(n, 5u);
}

TEST(Sequence, StreamSubrangeAndEarlyDestruction) {
  TempDir tmp;
  instamap::test::makeSmallSequence(tmp / "seq", 5);
  const auto seq = Sequence::open(tmp / "seq");
  {
    FrameStream s(seq, 3, 10);
    EXPECT_EQ(s.next()->index, 3u);
    EXPECT_EQ(s.next()->index, 4u);
    EXPECT_FALSE(s.next().has_value());
  }
  { FrameStream abandoned(seq, 0, 5, 1); }  // destructor must stop the reader
}

TEST(Sequence, AssociatesRgbAndDepthListsWhenNoAssociationsFile) {
  TempDir tmp;
  makeTinyTum(tmp / "tiny");
  const auto seq = Sequence::open(tmp / "tiny");
  ASSERT_EQ(seq.size(), 2u);
  EXPECT_EQ(seq.listSource(), "rgb.txt+depth.txt");
  EXPECT_EQ(seq.info(1).depth.filename().string(), "1.045.png");
  EXPECT_EQ(seq.info(0).stem, "1.000");
  EXPECT_EQ(seq.load(1).depth.at<std::uint16_t>(0, 0), 5000);
}

TEST(Sequence, AcceptsDepthFirstAssociations) {
  TempDir tmp;
  makeTinyTum(tmp / "tiny");
  writeText(tmp / "tiny" / "associations.txt", "1.010 depth/1.010.png 1.000 rgb/1.000.png\n");
  const auto seq = Sequence::open(tmp / "tiny");
  ASSERT_EQ(seq.size(), 1u);
  EXPECT_DOUBLE_EQ(seq.info(0).timestamp, 1.0);
  EXPECT_EQ(seq.info(0).rgb.filename().string(), "1.000.png");
  EXPECT_EQ(seq.info(0).depth.filename().string(), "1.010.png");
}

TEST(SequenceErrors, MissingFolderAndLists) {
  TempDir tmp;
  expectInputError([&] { Sequence::open(tmp / "nope"); }, "nope", "sequence folder not found");
  fs::create_directories(tmp / "empty");
  expectInputError([&] { Sequence::open(tmp / "empty"); }, "empty", "rgb.txt");
  writeText(tmp / "norgb" / "rgb.txt", "1.0 rgb/a.png\n");
  expectInputError([&] { Sequence::open(tmp / "norgb"); }, "depth.txt", "file not found");
}

TEST(SequenceErrors, EmptyUnsortedAndNonNumericLists) {
  TempDir tmp;
  makeTinyTum(tmp / "t");
  writeText(tmp / "t" / "rgb.txt", "# nothing\n");
  expectInputError([&] { Sequence::open(tmp / "t"); }, "t", "no frames");
  writeText(tmp / "t" / "rgb.txt", "1.033 rgb/1.033.png\n1.000 rgb/1.000.png\n");
  expectInputError([&] { Sequence::open(tmp / "t"); }, "rgb.txt:2", "not strictly increasing");
  writeText(tmp / "t" / "rgb.txt", "1.000 rgb/1.000.png\nNaN rgb/1.033.png\n");
  expectInputError([&] { Sequence::open(tmp / "t"); }, "rgb.txt:2", "not a finite number");
  writeText(tmp / "t" / "associations.txt", "1.000 rgb/1.000.png oops depth/1.010.png\n");
  expectInputError([&] { Sequence::open(tmp / "t"); }, "associations.txt:1", "not a finite number");
  writeText(tmp / "t" / "associations.txt", "1.000 rgb/1.000.png\n");
  expectInputError([&] { Sequence::open(tmp / "t"); }, "associations.txt:1", "columns");
}

TEST(SequenceErrors, NoAssociationWithinWindow) {
  TempDir tmp;
  makeTinyTum(tmp / "t");
  writeText(tmp / "t" / "depth.txt", "5.0 depth/1.010.png\n");
  expectInputError([&] { Sequence::open(tmp / "t"); }, "rgb.txt", "no rgb frame has a depth frame");
}

TEST(SequenceErrors, MissingCorruptAndMismatchedImages) {
  TempDir tmp;
  makeTinyTum(tmp / "t");
  const fs::path d = tmp / "t";
  {
    const auto seq = Sequence::open(d);
    fs::remove(d / "rgb" / "1.033.png");
    expectInputError([&] { seq.load(1); }, "1.033.png", "image file not found");
    writeText(d / "rgb" / "1.033.png", "this is not a png");
    expectInputError([&] { seq.load(1); }, "1.033.png", "cannot decode image");
  }
  cv::imwrite((d / "rgb" / "1.033.png").string(), cv::Mat(16, 16, CV_8UC3, cv::Scalar(1, 2, 3)));
  cv::imwrite((d / "depth" / "1.045.png").string(), cv::Mat(16, 16, CV_8UC1, cv::Scalar(7)));
  {
    const auto seq = Sequence::open(d);
    expectInputError([&] { seq.load(1); }, "1.045.png", "8-bit");
  }
  cv::imwrite((d / "depth" / "1.045.png").string(), cv::Mat(5, 16, CV_16UC1, cv::Scalar(7)));
  {
    const auto seq = Sequence::open(d);
    expectInputError([&] { seq.load(1); }, "1.045.png", "depth is 16x5 but colour");
  }
  // Whole sequence at a new size: the frames disagree with the first one.
  cv::imwrite((d / "depth" / "1.045.png").string(), cv::Mat(18, 20, CV_16UC1, cv::Scalar(7)));
  cv::imwrite((d / "rgb" / "1.033.png").string(), cv::Mat(18, 20, CV_8UC3, cv::Scalar(1, 2, 3)));
  {
    const auto seq = Sequence::open(d);
    seq.load(0);
    expectInputError([&] { seq.load(1); }, "1.033.png", "but the sequence is 16x16");
  }
}

TEST(SequenceErrors, ImagesTooSmallForThePyramid) {
  TempDir tmp;
  const fs::path d = tmp / "t";
  makeTinyTum(d);
  cv::imwrite((d / "rgb" / "1.000.png").string(), cv::Mat(3, 3, CV_8UC3, cv::Scalar(1, 2, 3)));
  cv::imwrite((d / "depth" / "1.010.png").string(), cv::Mat(3, 3, CV_16UC1, cv::Scalar(7)));
  const auto seq = Sequence::open(d);
  expectInputError([&] { seq.load(0); }, "1.000.png", "image is 3x3; instamap needs 16 to 8192 pixels per side");
}

TEST(Sequence, BomAndFileNamesWithSpaces) {
  TempDir tmp;
  const fs::path d = tmp / "t";
  makeTinyTum(d);
  fs::rename(d / "rgb" / "1.000.png", d / "rgb" / "first frame.png");
  fs::rename(d / "depth" / "1.010.png", d / "depth" / "first depth.png");
  writeText(d / "rgb.txt", "\xEF\xBB\xBF" "# color\n1.000 rgb/first frame.png\n1.033 rgb/1.033.png\n");
  writeText(d / "depth.txt", "\xEF\xBB\xBF" "1.010 depth/first depth.png\n1.045 depth/1.045.png\n");
  {
    const auto seq = Sequence::open(d);
    ASSERT_EQ(seq.size(), 2u);
    EXPECT_EQ(seq.info(0).rgb.filename(), "first frame.png");
    EXPECT_EQ(seq.load(0).rgb.cols, 16);
  }
  writeText(d / "associations.txt", "\xEF\xBB\xBF" "1.000 rgb/first frame.png 1.010 depth/first depth.png\n"
                                    "1.033 rgb/1.033.png 1.045 depth/1.045.png\n");
  {
    const auto seq = Sequence::open(d);
    ASSERT_EQ(seq.size(), 2u);
    EXPECT_EQ(seq.info(0).depth.filename(), "first depth.png");
    EXPECT_EQ(seq.load(0).depth.cols, 16);
  }
  // Two numeric columns between file names with spaces: ambiguous, said so.
  writeText(d / "associations.txt", "1.000 rgb/a 2 b.png 1.010 depth/x.png\n");
  expectInputError([&] { Sequence::open(d); }, "associations.txt:1", "ambiguous");
}

TEST(SequenceErrors, StreamRethrowsLoadErrors) {
  TempDir tmp;
  makeTinyTum(tmp / "t");
  fs::remove(tmp / "t" / "depth" / "1.045.png");
  const auto seq = Sequence::open(tmp / "t");
  FrameStream s(seq, 0, 2);
  EXPECT_TRUE(s.next().has_value());
  expectInputError([&] { s.next(); }, "1.045.png", "not found");
}

TEST(SequenceErrors, IntrinsicsUnfitForImage) {
  TempDir tmp;
  makeTinyTum(tmp / "t");
  writeText(tmp / "t" / "camera.txt", "10 10 300 200\n");  // principal point outside 16x16
  const auto seq = Sequence::open(tmp / "t");
  expectInputError([&] { seq.load(0); }, "1.000.png", "bad intrinsics");
}
