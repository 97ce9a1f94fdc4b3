#include <cstdint>
#include <string>
#include <vector>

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

namespace {

/// A MAT v5 file: the 128-byte header, then one miMATRIX element of
/// `element_bytes` whose first words are `words` (flags, dimensions, name...).
std::string matFile(std::uint32_t element_bytes, const std::vector<std::uint32_t>& words, std::size_t padding) {
  std::string mat(116, ' ');
  mat.replace(0, 10, "MATLAB 5.0");
  mat += std::string(8, '\0');                  // subsystem data offset
  mat += std::string("\x00\x01IM", 4);          // version, endian indicator
  auto u32 = [&](std::uint32_t v) { mat.append(reinterpret_cast<const char*>(&v), 4); };
  u32(14);  // miMATRIX
  u32(element_bytes);
  for (std::uint32_t w : words) u32(w);
  return mat + std::string(padding, '\0');
}

/// `mat` with the header's version word set to the bytes `lo`, `hi`.
std::string withVersion(std::string mat, unsigned char lo, unsigned char hi) {
  mat[124] = static_cast<char>(lo);
  mat[125] = static_cast<char>(hi);
  return mat;
}

}  // namespace

// Regressions from fuzz_ycb_meta: files of a few hundred bytes that made matio
// allocate gigabytes. The declared sizes are now checked before matio reads.
TEST(YcbVideo, ForgedVariableSizesAreRejectedBeforeMatioAllocates) {
  test::TempDir tmp;
  const auto f = tmp / "meta.mat";
  struct Case {
    std::string file, message;
  };
  const Case cases[] = {
      // 10-second run: dimensions 100000 x 100000 in a 48-byte variable (3.8 GB).
      {matFile(48, {6, 8, 6, 0, 5, 8, 100000, 100000, 1, 1, 'K', 0}, 8), "MATLAB variable is too large"},
      // First 30-minute run: sane dimensions, a name declaring 4 GB.
      {matFile(136, {6, 8, 6, 0, 5, 8, 3, 3, 1, 0xFFFFFFF0u}, 96), "MATLAB variable has a malformed name"},
      // Second 30-minute run: a sparse-class variable (3.3 GB from its further sizes).
      {matFile(72, {6, 8, 5, 0, 5, 8, 3, 3, 1, 1, 'K', 0}, 40), "MATLAB variable is not a numeric array"},
      // CI fuzz step, 2026-12-15: a 35-byte variable ending before its name tag; matio
      // read the tag from the next bytes anyway (a name of 4 GB).
      {matFile(35, {6, 8, 6, 0, 5, 8, 3, 8, 1, 0xF6FFFFFFu}, 24), "MATLAB variable header is truncated"},
      {"0000: 4d41 5444 hex dump, not a MAT file", "not a little-endian MATLAB v5 file"},
      // CI fuzz step, 2026-12-21: version word 0x0108. matio read the file as
      // MATLAB v4 and allocated the name length that header declared (745 MB).
      {withVersion(matFile(48, {6, 8, 6, 0, 5, 8, 3, 3, 1, 1, 'K', 0}, 8), 0x08, 0x01), "not a MATLAB v5 file"},
      // Version 0x0200: matio hands the file to HDF5 (MATLAB v7.3).
      {withVersion(matFile(48, {6, 8, 6, 0, 5, 8, 3, 3, 1, 1, 'K', 0}, 8), 0x00, 0x02), "MATLAB v7.3 (HDF5) files are not supported"},
  };
  for (const Case& c : cases) {
    test::writeText(f, c.file);
    const std::string msg = test::errorOf([&] { io::readYcbMeta(f); });
    EXPECT_NE(msg.find("meta.mat: " + c.message), std::string::npos) << msg;
  }
}
