#pragma once
/// Analytic scenes for synthetic RGB-D sequences: primitives, ray casting and
/// procedural solid textures (view-independent, so colour is consistent
/// across frames as photometric tracking assumes).
#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "instamap/core/mesh.hpp"

namespace instamap::synth {

enum class Shape {
  Box,        ///< half_extent = half sizes
  Cylinder,   ///< upright; half_extent = (radius, radius, half height)
  Ellipsoid,  ///< half_extent = radii
  Room        ///< a box seen from inside (walls, floor, ceiling)
};

enum class Pattern { Noise, Tiles, Wood, Stripes, Blotches };

struct Material {
  Eigen::Vector3f colour_a{0.8f, 0.8f, 0.8f};  ///< linear RGB in [0, 1]
  Eigen::Vector3f colour_b{0.3f, 0.3f, 0.3f};
  Pattern pattern = Pattern::Noise;
  double scale = 4.0;  ///< pattern frequency, 1/m
  std::uint32_t seed = 0;
};

struct Primitive {
  Shape shape = Shape::Box;
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  Eigen::Vector3d half_extent = Eigen::Vector3d::Constant(0.5);
  double yaw = 0.0;  ///< rotation about the world z axis (radians)
  Material material;
  int instance = 0;  ///< ground-truth instance id, 0 = background
};

struct Hit {
  double t = 0.0;  ///< ray parameter (distance for a unit direction)
  Eigen::Vector3d normal = Eigen::Vector3d::Zero();  ///< world, facing the ray
  int primitive = -1;
};

/// Nearest intersection with t > t_min; false when the ray misses.
bool intersect(const Primitive& prim, const Eigen::Vector3d& origin, const Eigen::Vector3d& dir,
               double t_min, Hit& hit);

/// Albedo of the primitive at world point p (solid texture in its own frame).
Eigen::Vector3f albedo(const Primitive& prim, const Eigen::Vector3d& p);

/// Fractal value noise in [0, 1] (4 octaves).
float fbm(const Eigen::Vector3d& p, std::uint32_t seed);

struct Scene {
  std::vector<Primitive> primitives;
  std::vector<std::string> classes;   ///< classes[0] = "background"
  std::vector<int> instance_class;    ///< instance id -> class index (index 0 unused)
  Eigen::Vector3d light_dir{0.3, -0.4, 0.87};  ///< towards the light, world
  float ambient = 0.45f, diffuse = 0.6f;

  int instanceCount() const { return static_cast<int>(instance_class.size()) - 1; }
  /// Nearest hit over all primitives.
  bool cast(const Eigen::Vector3d& origin, const Eigen::Vector3d& dir, Hit& hit) const;
  /// Lambertian shading of the hit (view-independent).
  Eigen::Vector3f shade(const Hit& hit, const Eigen::Vector3d& p) const;
};

/// The built-in furnished room: textured walls, tiled floor, cabinet, shelf,
/// a table and objects of distinct classes on it (boxes, cylinders, ellipsoids).
Scene makeDefaultScene();

/// Centre of the table top, where the camera path looks.
Eigen::Vector3d defaultSceneTarget();

/// The primitive's surface as a triangle mesh in world coordinates.
TriangleMesh meshOf(const Primitive& prim, int segments = 48);

}  // namespace instamap::synth
