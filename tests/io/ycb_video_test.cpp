#include <cstdint>
#include <string>

#include <gtest/gtest.h>

#include <opencv2/imgcodecs.hpp>

#include "instamap/core/error.hpp"
#include "instamap/io/ycb_video.hpp"
#include "support/test_support.hpp"

using namespace instamap;

TEST(YcbVideo, BadInputNamesTheFile) {
  test::TempDir tmp;
  EXPECT_THROW(io::YcbSequence::open(tmp / "missing"), InputError);
  EXPECT_THROW(io::YcbSequence::open(tmp.path()), InputError);  // no frames
  cv::imwrite((tmp / "000001-color.png").string(), cv::Mat(4, 6, CV_8UC3, cv::Scalar(1, 2, 3)));
  cv::imwrite((tmp / "000001-depth.png").string(), cv::Mat(4, 6, CV_16UC1, cv::Scalar(5000)));
  cv::imwrite((tmp / "000001-label.png").string(), cv::Mat(4, 6, CV_8UC1, cv::Scalar(0)));
  test::writeText(tmp / "000001-meta.mat", "MATLAB 5.0 MAT-file, but truncated");
  const auto seq = io::YcbSequence::open(tmp.path());
  ASSERT_EQ(seq.size(), 1u);
  try {
    seq.load(0);
    ADD_FAILURE() << "corrupt meta.mat accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("000001-meta.mat"), std::string::npos) << e.what();
  }
  std::filesystem::remove(tmp / "000001-meta.mat");
  EXPECT_THROW(io::readYcbMeta(tmp / "000001-meta.mat"), InputError);
  cv::imwrite((tmp / "000001-depth.png").string(), cv::Mat(4, 6, CV_8UC1, cv::Scalar(50)));
  try {
    seq.load(0);
    ADD_FAILURE() << "8-bit depth accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("000001-depth.png"), std::string::npos) << e.what();
  }
}

// Regression from fuzz_ycb_meta: a 591-byte meta.mat whose variable declares
// huge dimensions made matio allocate 3.8 GB. The sizes are now checked first.
TEST(YcbVideo, ForgedVariableSizesAreRejectedBeforeMatioAllocates) {
  test::TempDir tmp;
  std::string mat(116, ' ');
  mat.replace(0, 10, "MATLAB 5.0");
  mat += std::string(8, '\0');                    // subsystem data offset
  mat += std::string("\x00\x01IM", 4);            // version, endian indicator
  auto u32 = [&](std::uint32_t v) { mat.append(reinterpret_cast<const char*>(&v), 4); };
  u32(14);  // miMATRIX
  u32(48);  // bytes that follow
  u32(6), u32(8), u32(6), u32(0);                  // array flags: double
  u32(5), u32(8), u32(100000), u32(100000);        // dimensions 100000 x 100000
  u32(1), u32(1), u32('K'), u32(0);                // name "K", padded
  mat += std::string(8, '\0');
  test::writeText(tmp / "meta.mat", mat);
  try {
    io::readYcbMeta(tmp / "meta.mat");
    ADD_FAILURE() << "forged dimensions accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("meta.mat: MATLAB variable is too large"), std::string::npos) << e.what();
  }
  // Regression from the 30-minute run of fuzz_ycb_meta: sane dimensions but a
  // name sub-element declaring 4 GB, which matio allocated.
  mat.resize(128);
  u32(14);
  u32(136);
  u32(6), u32(8), u32(6), u32(0);   // array flags: double
  u32(5), u32(8), u32(3), u32(3);   // dimensions 3 x 3
  u32(1), u32(0xFFFFFFF0u);         // name: miINT8, 4 GB
  mat += std::string(96, '\0');
  test::writeText(tmp / "meta.mat", mat);
  try {
    io::readYcbMeta(tmp / "meta.mat");
    ADD_FAILURE() << "forged name size accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("meta.mat: MATLAB variable has a malformed name"), std::string::npos) << e.what();
  }
  // Regression from the second 30-minute run: a sparse-class variable (class 5)
  // whose further declared sizes matio allocated (3.3 GB).
  mat.resize(128);
  u32(14);
  u32(72);
  u32(6), u32(8), u32(5), u32(0);   // array flags: sparse
  u32(5), u32(8), u32(3), u32(3);   // dimensions 3 x 3
  u32(1), u32(1), u32('K'), u32(0); // name "K"
  mat += std::string(40, '\0');
  test::writeText(tmp / "meta.mat", mat);
  try {
    io::readYcbMeta(tmp / "meta.mat");
    ADD_FAILURE() << "sparse variable accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("meta.mat: MATLAB variable is not a numeric array"), std::string::npos)
        << e.what();
  }
  test::writeText(tmp / "meta.mat", "0000: 4d41 5444 hex dump, not a MAT file");
  EXPECT_THROW(io::readYcbMeta(tmp / "meta.mat"), InputError);
}
