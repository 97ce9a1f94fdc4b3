#include <cstdint>
#include <fstream>
#include <string>

#include <gtest/gtest.h>

#include "instamap/core/error.hpp"
#include "instamap/io/ply.hpp"
#include "instamap/io/surfel_ply.hpp"
#include "support/test_support.hpp"

using instamap::InputError;
using instamap::test::TempDir;

TEST(Ply, MeshRoundTrip) {
  TempDir tmp;
  instamap::TriangleMesh m;
  m.vertices = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0.5f}};
  m.faces = {{0, 1, 2}};
  instamap::io::writeMeshPly(tmp / "m.ply", m);
  const auto back = instamap::io::readMeshPly(tmp / "m.ply");
  ASSERT_EQ(back.vertices.size(), 3u);
  ASSERT_EQ(back.faces.size(), 1u);
  EXPECT_FLOAT_EQ(back.vertices[2].z(), 0.5f);
  EXPECT_EQ(back.faces[0], Eigen::Vector3i(0, 1, 2));
}

TEST(Ply, RejectsBrokenFiles) {
  TempDir tmp;
  instamap::test::writeText(tmp / "a.ply", "not a ply\n");
  EXPECT_THROW(instamap::io::readMeshPly(tmp / "a.ply"), InputError);
  instamap::test::writeText(tmp / "b.ply", "ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\nproperty float y\n"
                                           "property float z\nelement face 1\nproperty list uchar int vertex_indices\n"
                                           "end_header\n0 0 0\n1 1 1\n3 0 1 5\n");
  EXPECT_THROW(instamap::io::readMeshPly(tmp / "b.ply"), InputError);
  EXPECT_THROW(instamap::io::readMeshPly(tmp / "missing.ply"), InputError);
}

TEST(Ply, PointsFromSurfelMapsAndAsciiClouds) {
  TempDir tmp;
  instamap::map::SurfelMap m;
  instamap::map::Surfel s;
  s.position = {0.25f, -1.5f, 2.0f};
  m.add(s);
  s.position = {1, 2, 3};
  m.add(s);
  instamap::io::writeSurfelPly(tmp / "s.ply", m);  // binary, x y z among other properties
  const auto pts = instamap::io::readPlyPoints(tmp / "s.ply");
  ASSERT_EQ(pts.size(), 2u);
  EXPECT_EQ(pts[0], Eigen::Vector3f(0.25f, -1.5f, 2.0f));
  EXPECT_EQ(pts[1], Eigen::Vector3f(1, 2, 3));
  instamap::test::writeText(tmp / "a.ply", "ply\nformat ascii 1.0\nelement vertex 1\nproperty uchar red\nproperty double x\n"
                                           "property double y\nproperty double z\nend_header\n7 0.5 0.25 4\n");
  EXPECT_EQ(instamap::io::readPlyPoints(tmp / "a.ply").at(0), Eigen::Vector3f(0.5f, 0.25f, 4.0f));
  instamap::test::writeText(tmp / "b.ply", "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nend_header\n1\n");
  EXPECT_THROW(instamap::io::readPlyPoints(tmp / "b.ply"), InputError);  // no y z
  instamap::test::writeText(tmp / "c.ply", "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\n");
  EXPECT_THROW(instamap::io::readPlyPoints(tmp / "c.ply"), InputError);  // no end_header
}

namespace {

std::string plyError(const std::filesystem::path& f, bool points) {
  return instamap::test::errorOf([&] {
    if (points) {
      instamap::io::readPlyPoints(f);
    } else {
      instamap::io::readMeshPly(f);
    }
  });
}

}  // namespace

TEST(Ply, ForgedCountsAreRejectedBeforeAnyAllocation) {
  TempDir tmp;
  const auto f = tmp / "forged.ply";
  // Regression (issue 9): 4e9 vertices in a 100-byte file threw std::bad_alloc.
  instamap::test::writeText(f, "ply\nformat binary_little_endian 1.0\nelement vertex 4000000000\nproperty float x\n"
                               "property float y\nproperty float z\nend_header\n0123456789");
  for (bool points : {false, true}) {
    const std::string msg = plyError(f, points);
    EXPECT_NE(msg.find("forged.ply: header declares 4000000000 vertices"), std::string::npos) << msg;
  }
  instamap::test::writeText(f, "ply\nformat ascii 1.0\nelement vertex -5\nproperty float x\nend_header\n");
  EXPECT_NE(plyError(f, true).find("element 'vertex' has no valid count"), std::string::npos);
  instamap::test::writeText(f, "ply\nformat ascii 1.0\nelement edge 2\nend_header\n0 1\n1 2\n");
  EXPECT_NE(plyError(f, true).find("unsupported PLY element 'edge'"), std::string::npos);
}

TEST(Ply, NonFiniteVerticesAreNamedNotCalledTruncated) {
  TempDir tmp;
  const auto f = tmp / "nan.ply";
  instamap::test::writeText(f, "ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\nproperty float y\n"
                               "property float z\nend_header\n0 0 0\n1 nan 1\n");
  for (bool points : {false, true}) EXPECT_NE(plyError(f, points).find("nan.ply: vertex 1 has a non-finite coordinate"), std::string::npos);
  instamap::test::writeText(f, "ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\nproperty float y\n"
                               "property float z\nend_header\n0 0 0\n1 x 1\n");
  EXPECT_NE(plyError(f, true).find("vertex 1 has a value that is not a number"), std::string::npos);
  instamap::test::writeText(f, "ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\nproperty float y\n"
                               "property float z\nend_header\n0 0 0\n1 1\n        \n");
  EXPECT_NE(plyError(f, true).find("truncated vertex data (vertex 1 of 2)"), std::string::npos) << plyError(f, true);
}

TEST(Ply, BinaryMeshesWithOtherIndexTypes) {
  TempDir tmp;
  const auto f = tmp / "b.ply";
  {
    std::ofstream out(f, std::ios::binary);
    out << "ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty double x\nproperty double y\n"
           "property double z\nelement face 1\nproperty list uint8 uint32 vertex_indices\nend_header\n";
    const double v[9] = {0, 0, 0, 1, 0, 0, 0, 1, 2};
    out.write(reinterpret_cast<const char*>(v), sizeof v);
    const unsigned char n = 3;
    const std::uint32_t idx[3] = {2, 1, 0};
    out.write(reinterpret_cast<const char*>(&n), 1);
    out.write(reinterpret_cast<const char*>(idx), sizeof idx);
  }
  const auto m = instamap::io::readMeshPly(f);
  ASSERT_EQ(m.faces.size(), 1u);
  EXPECT_EQ(m.faces[0], Eigen::Vector3i(2, 1, 0));
  EXPECT_FLOAT_EQ(m.vertices[2].z(), 2.0f);
}
