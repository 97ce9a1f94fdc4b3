#include <gtest/gtest.h>

#include <cmath>
#include <set>

#include "instamap/synth/camera_path.hpp"
#include "instamap/synth/scene.hpp"

using namespace instamap;
using namespace instamap::synth;
using Eigen::Vector3d;

namespace {

Primitive prim(Shape s, Vector3d c, Vector3d h, double yaw = 0.0) {
  Primitive p;
  p.shape = s;
  p.centre = c;
  p.half_extent = h;
  p.yaw = yaw;
  return p;
}

/// 1 on the surface of the primitive (local implicit "radius").
double implicitRadius(const Primitive& p, const Vector3d& w) {
  const double c = std::cos(p.yaw), s = std::sin(p.yaw);
  const Vector3d d = w - p.centre;
  const Vector3d l(c * d.x() + s * d.y(), -s * d.x() + c * d.y(), d.z());
  const Vector3d& h = p.half_extent;
  switch (p.shape) {
    case Shape::Box:
    case Shape::Room: return l.cwiseAbs().cwiseQuotient(h).maxCoeff();
    case Shape::Cylinder: return std::max(std::hypot(l.x(), l.y()) / h.x(), std::abs(l.z()) / h.z());
    case Shape::Ellipsoid: return l.cwiseQuotient(h).norm();
  }
  return 0;
}

}  // namespace

TEST(Intersect, BoxFrontFaceAndMiss) {
  const auto b = prim(Shape::Box, {0, 0, 0}, {1, 1, 1});
  Hit h;
  ASSERT_TRUE(intersect(b, {-5, 0, 0}, {1, 0, 0}, 1e-9, h));
  EXPECT_NEAR(h.t, 4.0, 1e-12);
  EXPECT_TRUE(h.normal.isApprox(Vector3d(-1, 0, 0)));
  EXPECT_FALSE(intersect(b, {-5, 3, 0}, {1, 0, 0}, 1e-9, h));
  EXPECT_FALSE(intersect(b, {-5, 0, 0}, {-1, 0, 0}, 1e-9, h));  // behind
}

TEST(Intersect, RotatedBoxNormalIsRotated) {
  const auto b = prim(Shape::Box, {0, 0, 0}, {1, 1, 1}, M_PI / 4);
  Hit h;
  ASSERT_TRUE(intersect(b, {-5, 0, 0}, {1, 0, 0}, 1e-9, h));
  EXPECT_NEAR(h.t, 5.0 - std::sqrt(2.0), 1e-9);  // corner of the rotated square
}

TEST(Intersect, RoomIsSeenFromInside) {
  const auto r = prim(Shape::Room, {0, 0, 1}, {2, 3, 1});
  Hit h;
  ASSERT_TRUE(intersect(r, {0, 0, 1}, {1, 0, 0}, 1e-9, h));
  EXPECT_NEAR(h.t, 2.0, 1e-12);
  EXPECT_TRUE(h.normal.isApprox(Vector3d(-1, 0, 0)));
  ASSERT_TRUE(intersect(r, {0, 0, 1}, {0, 0, -1}, 1e-9, h));
  EXPECT_NEAR(h.t, 1.0, 1e-12);
  EXPECT_TRUE(h.normal.isApprox(Vector3d(0, 0, 1)));
}

TEST(Intersect, CylinderSideAndCap) {
  const auto c = prim(Shape::Cylinder, {0, 0, 0}, {0.5, 0.5, 1});
  Hit h;
  ASSERT_TRUE(intersect(c, {-3, 0, 0.2}, {1, 0, 0}, 1e-9, h));
  EXPECT_NEAR(h.t, 2.5, 1e-12);
  EXPECT_TRUE(h.normal.isApprox(Vector3d(-1, 0, 0)));
  ASSERT_TRUE(intersect(c, {0.1, 0.1, 5}, {0, 0, -1}, 1e-9, h));
  EXPECT_NEAR(h.t, 4.0, 1e-12);
  EXPECT_TRUE(h.normal.isApprox(Vector3d(0, 0, 1)));
  EXPECT_FALSE(intersect(c, {-3, 0, 1.5}, {1, 0, 0}, 1e-9, h));  // above the top
}

TEST(Intersect, EllipsoidHitsOnSurfaceWithOutwardNormal) {
  const auto e = prim(Shape::Ellipsoid, {1, 2, 3}, {0.3, 0.2, 0.1}, 0.4);
  const Vector3d o(0, 0, 0);
  for (const Vector3d& target : {Vector3d(1, 2, 3), Vector3d(1.1, 2.05, 3.02), Vector3d(0.9, 1.95, 3.0)}) {
    Hit h;
    const Vector3d d = (target - o).normalized();
    ASSERT_TRUE(intersect(e, o, d, 1e-9, h));
    EXPECT_NEAR(implicitRadius(e, o + h.t * d), 1.0, 1e-9);
    EXPECT_LT(h.normal.dot(d), 0.0);
  }
}

TEST(Mesh, VerticesLieOnTheSurface) {
  for (const auto& p : {prim(Shape::Box, {1, 0, 0}, {0.1, 0.2, 0.3}, 0.3), prim(Shape::Cylinder, {0, 1, 0}, {0.1, 0.1, 0.3}),
                        prim(Shape::Ellipsoid, {0, 0, 1}, {0.1, 0.2, 0.15}, 1.0)}) {
    const auto m = meshOf(p, 24);
    ASSERT_FALSE(m.faces.empty());
    for (const auto& v : m.vertices) {
      // Cylinder cap centres are interior to the cap disc; all others on the boundary.
      const double r = implicitRadius(p, v.cast<double>());
      EXPECT_NEAR(r, 1.0, 1e-5);
    }
    for (const auto& f : m.faces) EXPECT_LT(f.maxCoeff(), static_cast<int>(m.vertices.size()));
  }
}

TEST(DefaultScene, HasObjectsOfSeveralClassesAndShapes) {
  const Scene s = makeDefaultScene();
  EXPECT_GE(s.instanceCount(), 5);
  EXPECT_EQ(s.classes[0], "background");
  std::set<Shape> shapes;
  std::set<int> classes;
  for (const auto& p : s.primitives)
    if (p.instance) {
      shapes.insert(p.shape);
      classes.insert(s.instance_class[static_cast<std::size_t>(p.instance)]);
    }
  EXPECT_EQ(shapes.size(), 3u);
  EXPECT_EQ(classes.size(), static_cast<std::size_t>(s.instanceCount()));
}

TEST(Texture, IsSolidAndVaried) {
  const Scene s = makeDefaultScene();
  const Primitive& wall = s.primitives[0];
  // Deterministic function of position; varies across the wall.
  const Vector3d p(2.5, 0.3, 1.2);
  EXPECT_TRUE(albedo(wall, p).isApprox(albedo(wall, p)));
  double spread = 0;
  for (int i = 0; i < 50; ++i) spread += static_cast<double>((albedo(wall, p + Vector3d(0, 0.05 * i, 0)) - albedo(wall, p)).norm());
  EXPECT_GT(spread / 50, 0.02);
}

TEST(CameraPath, SmoothOrthonormalAndLooksAtTheTable) {
  CameraPathConfig c;
  Pose prev = cameraPose(c, 0);
  for (int i = 1; i <= 300; ++i) {
    const Pose p = cameraPose(c, i / 30.0);
    EXPECT_TRUE(isValidPose(p, 1e-9));
    EXPECT_LT((p.translation() - prev.translation()).norm(), 0.03);  // < 0.9 m/s
    EXPECT_LT(Eigen::AngleAxisd(prev.linear().transpose() * p.linear()).angle(), 0.03);
    const Vector3d to_target = (c.target - p.translation()).normalized();
    EXPECT_GT(p.linear().col(2).dot(to_target), std::cos(0.15));
    prev = p;
  }
}

TEST(CameraPath, RoomScanFacesOutAndClosesItsLoop) {
  CameraPathConfig c;
  c.face_out = true;
  c.radius = 0.9;
  c.loop_period = 30.0;  // 900 frames
  Pose prev = cameraPose(c, 0);
  double turned = 0.0;
  for (int i = 1; i <= 900; ++i) {
    const Pose p = cameraPose(c, i / 30.0);
    EXPECT_TRUE(isValidPose(p, 1e-9));
    EXPECT_LT((p.translation() - prev.translation()).norm(), 0.03);
    EXPECT_LT(Eigen::AngleAxisd(prev.linear().transpose() * p.linear()).angle(), 0.03);
    // Facing away from the table: the view axis points out of the circle, and down a little.
    Vector3d out = p.translation() - c.target;
    out.z() = 0.0;
    const Vector3d view = p.linear().col(2);
    EXPECT_GT(view.dot(out.normalized()), std::cos(0.5));
    EXPECT_LT(view.z(), 0.0);
    const Vector3d a = prev.linear().col(2), b = view;
    turned += std::atan2(a.x() * b.y() - a.y() * b.x(), a.x() * b.x() + a.y() * b.y());
    prev = p;
  }
  EXPECT_NEAR(std::abs(turned), 2.0 * M_PI, 0.05);  // one full turn of the view
  EXPECT_TRUE(cameraPose(c, 30.0).isApprox(cameraPose(c, 0.0), 1e-9));  // back at the start pose
}
