#include <gtest/gtest.h>

#include <limits>

#include "instamap/core/error.hpp"
#include "instamap/io/trajectory_io.hpp"
#include "support/test_support.hpp"

using instamap::InputError;
using instamap::Pose;
using namespace instamap::io;
using instamap::test::TempDir;
using instamap::test::writeText;

TEST(TrajectoryIo, RoundTripIsExact) {
  TempDir tmp;
  instamap::Trajectory t;
  for (int i = 0; i < 5; ++i) {
    Pose p = Pose::Identity();
    p.linear() = Eigen::AngleAxisd(0.1 * i + 0.3, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
    p.translation() = Eigen::Vector3d(0.1 * i, -1.0 / 3.0, 2.0 + i);
    t.push_back({1305031102.175304 + i / 30.0, p});
  }
  writeTrajectory(tmp / "t.txt", t);
  const auto back = readTrajectory(tmp / "t.txt");
  ASSERT_EQ(back.size(), t.size());
  for (std::size_t i = 0; i < t.size(); ++i) {
    EXPECT_EQ(back[i].timestamp, t[i].timestamp);  // shortest round-trip formatting
    EXPECT_TRUE(back[i].pose.isApprox(t[i].pose, 1e-12));
  }
}

TEST(TrajectoryIo, WriterKeepsStampTextAndFlushesEachLine) {
  TempDir tmp;
  TrajectoryWriter w(tmp / "t.txt");
  w.write(1.5, Pose::Identity(), "1305031102.175304");
  // Without closing the writer, the line is already on disk.
  const std::string text = instamap::test::readText(tmp / "t.txt");
  EXPECT_NE(text.find("1305031102.175304 0 0 0 0 0 0 1\n"), std::string::npos) << text;
}

TEST(TrajectoryIo, WriterRefusesNonFinitePose) {
  TempDir tmp;
  TrajectoryWriter w(tmp / "t.txt");
  Pose p = Pose::Identity();
  p.translation().x() = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(w.write(1.0, p), InputError);
}

TEST(TrajectoryIo, ReaderErrorsNameFileAndLine) {
  TempDir tmp;
  for (const char* bad : {"1.0 0 0 0 0 0 0\n", "1.0 0 0 nan 0 0 0 1\n", "1.0 0 0 0 0 0 0 0\n", "x 0 0 0 0 0 0 1\n"}) {
    writeText(tmp / "gt.txt", std::string("# header\n0.5 0 0 0 0 0 0 1\n") + bad);
    try {
      readTrajectory(tmp / "gt.txt");
      FAIL() << "accepted " << bad;
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find("gt.txt:3:"), std::string::npos) << e.what();
    }
  }
}

TEST(TrajectoryIo, QuaternionOrderIsXyzw) {
  TempDir tmp;
  // 90 degrees about z: qz = qw = sqrt(1/2).
  writeText(tmp / "t.txt", "0 1 2 3 0 0 0.7071067811865476 0.7071067811865476\n");
  const auto t = readTrajectory(tmp / "t.txt");
  ASSERT_EQ(t.size(), 1u);
  EXPECT_TRUE((t[0].pose.linear() * Eigen::Vector3d::UnitX()).isApprox(Eigen::Vector3d::UnitY(), 1e-12));
  EXPECT_TRUE(t[0].pose.translation().isApprox(Eigen::Vector3d(1, 2, 3)));
}
