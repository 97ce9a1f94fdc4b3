#include <gtest/gtest.h>

#include <random>

#include "instamap/core/error.hpp"
#include "instamap/eval/reconstruction_error.hpp"
#include "instamap/synth/scene.hpp"
#include "support/test_support.hpp"

using namespace instamap;
using namespace instamap::eval;

TEST(PointTriangle, AllVoronoiRegions) {
  const Eigen::Vector3f a(0, 0, 0), b(1, 0, 0), c(0, 1, 0);
  EXPECT_NEAR(pointTriangleDistance({0.2f, 0.2f, 0.5f}, a, b, c), 0.5f, 1e-6f);   // face
  EXPECT_NEAR(pointTriangleDistance({-1, -1, 0}, a, b, c), std::sqrt(2.0f), 1e-6f);  // vertex a
  EXPECT_NEAR(pointTriangleDistance({2, 0, 0}, a, b, c), 1.0f, 1e-6f);             // vertex b
  EXPECT_NEAR(pointTriangleDistance({0, 3, 0}, a, b, c), 2.0f, 1e-6f);             // vertex c
  EXPECT_NEAR(pointTriangleDistance({0.5f, -1, 0}, a, b, c), 1.0f, 1e-6f);          // edge ab
  EXPECT_NEAR(pointTriangleDistance({-2, 0.5f, 0}, a, b, c), 2.0f, 1e-6f);          // edge ac
  EXPECT_NEAR(pointTriangleDistance({1, 1, 0}, a, b, c), std::sqrt(0.5f), 1e-6f);   // edge bc
}

TEST(SurfaceDistance, ExactAgainstBruteForceOnASyntheticMesh) {
  synth::Primitive e;
  e.shape = synth::Shape::Ellipsoid;
  e.centre = {0.1, 0.2, 1.0};
  e.half_extent = {0.05, 0.04, 0.06};
  const TriangleMesh mesh = synth::meshOf(e, 12);
  ASSERT_FALSE(mesh.faces.empty());
  const SurfaceDistance d(mesh);
  std::mt19937 rng(1);
  std::uniform_real_distribution<float> u(-0.1f, 0.1f);
  for (int k = 0; k < 200; ++k) {
    const Eigen::Vector3f p = Eigen::Vector3f(0.1f, 0.2f, 1.0f) + Eigen::Vector3f(u(rng), u(rng), u(rng));
    float brute = 1e9f;
    for (const auto& f : mesh.faces)
      brute = std::min(brute, pointTriangleDistance(p, mesh.vertices[static_cast<std::size_t>(f[0])],
                                                     mesh.vertices[static_cast<std::size_t>(f[1])],
                                                     mesh.vertices[static_cast<std::size_t>(f[2])]));
    EXPECT_NEAR(d(p), brute, 1e-7f);
  }
}

TEST(SurfaceDistance, SamplesLieOnTheSurfaceAndPointModelsArePointToPoint) {
  synth::Primitive b;
  b.centre = {0, 0, 1};
  b.half_extent = {0.1, 0.1, 0.1};
  const TriangleMesh mesh = synth::meshOf(b);
  const SurfaceDistance d(mesh);
  const auto samples = sampleSurface(mesh, 0.01f);
  EXPECT_GT(samples.size(), 200u);  // 6 faces of 0.04 m^2 at 1 cm spacing ~ 2400
  for (const auto& p : samples) EXPECT_LT(d(p), 1e-5f);
  TriangleMesh cloud;
  cloud.vertices = {{0, 0, 0}, {1, 0, 0}};
  const SurfaceDistance dc(cloud);
  EXPECT_NEAR(dc({0.2f, 0.1f, 0}), std::sqrt(0.05f), 1e-6f);
}

TEST(ReadModels, AnEmptyModelIsNamed) {
  instamap::test::TempDir tmp;
  instamap::test::writeText(tmp / "7.ply", "ply\nformat ascii 1.0\nelement vertex 0\nproperty float x\nproperty float y\n"
                                           "property float z\nend_header\n");
  try {
    instamap::eval::readModels(tmp.path());
    ADD_FAILURE() << "empty model accepted";
  } catch (const instamap::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("7.ply: model has no vertices"), std::string::npos) << e.what();
  }
}
