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
