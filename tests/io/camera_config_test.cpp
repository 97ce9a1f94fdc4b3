#include <gtest/gtest.h>

#include "instamap/core/error.hpp"
#include "instamap/io/camera_config.hpp"
#include "support/test_support.hpp"

using instamap::InputError;
using instamap::Intrinsics;
using namespace instamap::io;
using instamap::test::TempDir;
using instamap::test::writeText;

TEST(CameraConfig, DefaultsWhenNothingIsGiven) {
  TempDir tmp;
  const auto c = resolveCamera(tmp.path());
  EXPECT_DOUBLE_EQ(c.K.fx, 525.0);
  EXPECT_DOUBLE_EQ(c.K.cy, 239.5);
  EXPECT_DOUBLE_EQ(c.depth_units_per_metre, 5000.0);
  EXPECT_NE(c.source.find("default"), std::string::npos);
}

TEST(CameraConfig, FolderNameSelectsTumCamera) {
  TempDir tmp;
  const struct {
    const char* name;
    double fx, cy;
  } cases[] = {{"rgbd_dataset_freiburg1_desk", 517.3, 255.3},
               {"rgbd_dataset_freiburg2_xyz", 520.9, 249.7},
               {"rgbd_dataset_freiburg3_office", 535.4, 247.6}};
  for (const auto& c : cases) {
    std::filesystem::create_directories(tmp / c.name);
    const auto cam = resolveCamera(tmp / c.name);
    EXPECT_DOUBLE_EQ(cam.K.fx, c.fx) << c.name;
    EXPECT_DOUBLE_EQ(cam.K.cy, c.cy) << c.name;
    EXPECT_DOUBLE_EQ(cam.depth_units_per_metre, 5000.0);
  }
}

TEST(CameraConfig, CameraTxtBeatsFolderNameAndFlagsBeatBoth) {
  TempDir tmp;
  const auto dir = tmp / "rgbd_dataset_freiburg1_desk";
  writeText(dir / "camera.txt", "585 585 320 240 1000\n");
  auto cam = resolveCamera(dir);
  EXPECT_DOUBLE_EQ(cam.K.fx, 585.0);
  EXPECT_DOUBLE_EQ(cam.depth_units_per_metre, 1000.0);
  CameraOverrides o;
  o.intrinsics = Intrinsics{500, 501, 300, 200};
  cam = resolveCamera(dir, o);
  EXPECT_DOUBLE_EQ(cam.K.fx, 500.0);
  EXPECT_DOUBLE_EQ(cam.depth_units_per_metre, 1000.0);  // scale still from camera.txt
  o.depth_units_per_metre = 5000.0;
  cam = resolveCamera(dir, o);
  EXPECT_DOUBLE_EQ(cam.depth_units_per_metre, 5000.0);
  EXPECT_NE(cam.source.find("--depth-scale"), std::string::npos);
}

TEST(CameraConfig, FourValueCameraTxtKeepsDefaultScale) {
  TempDir tmp;
  writeText(tmp / "camera.txt", "# fx fy cx cy\n600 600 320 240\n");
  const auto cam = resolveCamera(tmp.path());
  EXPECT_DOUBLE_EQ(cam.K.fx, 600.0);
  EXPECT_DOUBLE_EQ(cam.depth_units_per_metre, 5000.0);
}

TEST(CameraConfig, BadValuesAreErrorsNamingTheSource) {
  TempDir tmp;
  for (const char* bad : {"585 585 320\n", "585 nan 320 240\n", "0 585 320 240\n", "585 585 320 240 -5\n",
                          "585 585 320 240 1000 7\n", "a b c d\n"}) {
    writeText(tmp / "camera.txt", bad);
    try {
      resolveCamera(tmp.path());
      FAIL() << "accepted " << bad;
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find("camera.txt"), std::string::npos) << e.what();
    }
  }
  EXPECT_THROW(parseIntrinsicsFlag("1,2,3"), InputError);
  EXPECT_THROW(parseIntrinsicsFlag("-1,2,3,4"), InputError);
  EXPECT_THROW(parseIntrinsicsFlag("1,2,x,4"), InputError);
  const auto K = parseIntrinsicsFlag("517.3,516.5,318.6,255.3");
  EXPECT_DOUBLE_EQ(K.fy, 516.5);
}

TEST(Intrinsics, ProblemsAndPyramidScaling) {
  const Intrinsics K{525, 525, 319.5, 239.5};
  EXPECT_TRUE(K.problem(640, 480).empty());
  EXPECT_FALSE(K.problem(100, 100).empty());  // principal point outside
  const Intrinsics K1 = K.scaled(1);
  EXPECT_DOUBLE_EQ(K1.fx, 262.5);
  EXPECT_DOUBLE_EQ(K1.cx, 159.5);  // centre of a 320-wide image
  const Eigen::Vector3d p(0.3, -0.2, 2.0);
  const Eigen::Vector2d uv = K.project(p);
  EXPECT_TRUE(K.backproject(uv.x(), uv.y(), 2.0).isApprox(p));
}
