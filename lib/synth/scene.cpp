#include "instamap/synth/scene.hpp"

#include <algorithm>
#include <cmath>

namespace instamap::synth {
namespace {

using Eigen::Vector3d;
using Eigen::Vector3f;

/// Rotation about z by yaw, applied world -> local as R^T.
Vector3d toLocal(const Primitive& p, const Vector3d& v) {
  if (p.yaw == 0.0) return v;
  const double c = std::cos(p.yaw), s = std::sin(p.yaw);
  return {c * v.x() + s * v.y(), -s * v.x() + c * v.y(), v.z()};
}
Vector3d toWorld(const Primitive& p, const Vector3d& v) {
  if (p.yaw == 0.0) return v;
  const double c = std::cos(p.yaw), s = std::sin(p.yaw);
  return {c * v.x() - s * v.y(), s * v.x() + c * v.y(), v.z()};
}

std::uint32_t hashInts(std::int64_t x, std::int64_t y, std::int64_t z, std::uint32_t seed) {
  // Unsigned arithmetic throughout: wrap-around is intended.
  std::uint64_t h = static_cast<std::uint64_t>(x) * 0x9E3779B97F4A7C15ull;
  h ^= static_cast<std::uint64_t>(y) * 0xC2B2AE3D27D4EB4Full + (h << 6) + (h >> 2);
  h ^= static_cast<std::uint64_t>(z) * 0x165667B19E3779F9ull + (h << 6) + (h >> 2);
  h ^= static_cast<std::uint64_t>(seed) * 0x27D4EB2F165667C5ull;
  h ^= h >> 31;
  h *= 0x94D049BB133111EBull;
  h ^= h >> 29;
  return static_cast<std::uint32_t>(h >> 32);
}

float lattice(std::int64_t x, std::int64_t y, std::int64_t z, std::uint32_t seed) {
  return static_cast<float>(hashInts(x, y, z, seed) & 0xFFFFFFu) / 16777215.0f;
}

float smooth(float t) { return t * t * (3.0f - 2.0f * t); }

float valueNoise(const Vector3d& p, std::uint32_t seed) {
  const double fx = std::floor(p.x()), fy = std::floor(p.y()), fz = std::floor(p.z());
  const auto ix = static_cast<std::int64_t>(fx), iy = static_cast<std::int64_t>(fy),
             iz = static_cast<std::int64_t>(fz);
  const float tx = smooth(static_cast<float>(p.x() - fx)), ty = smooth(static_cast<float>(p.y() - fy)),
              tz = smooth(static_cast<float>(p.z() - fz));
  float c[2][2][2];
  for (int a = 0; a < 2; ++a)
    for (int b = 0; b < 2; ++b)
      for (int d = 0; d < 2; ++d) c[a][b][d] = lattice(ix + a, iy + b, iz + d, seed);
  auto lerp = [](float u, float v, float t) { return u + (v - u) * t; };
  const float x00 = lerp(c[0][0][0], c[1][0][0], tx), x10 = lerp(c[0][1][0], c[1][1][0], tx);
  const float x01 = lerp(c[0][0][1], c[1][0][1], tx), x11 = lerp(c[0][1][1], c[1][1][1], tx);
  return lerp(lerp(x00, x10, ty), lerp(x01, x11, ty), tz);
}

Vector3f mix(const Vector3f& a, const Vector3f& b, float t) {
  t = std::clamp(t, 0.0f, 1.0f);
  return a + (b - a) * t;
}

bool solveQuadratic(double a, double b, double c, double& t0, double& t1) {
  const double disc = b * b - 4 * a * c;
  if (disc < 0 || a == 0.0) return false;
  const double s = std::sqrt(disc);
  const double q = b < 0 ? -0.5 * (b - s) : -0.5 * (b + s);
  t0 = q / a;
  t1 = c / q;
  if (t0 > t1) std::swap(t0, t1);
  return true;
}

}  // namespace

float fbm(const Vector3d& p, std::uint32_t seed) {
  float sum = 0.0f, amp = 0.5f, norm = 0.0f;
  Vector3d q = p;
  for (int o = 0; o < 4; ++o) {
    sum += amp * valueNoise(q, seed + static_cast<std::uint32_t>(o) * 101u);
    norm += amp;
    amp *= 0.5f;
    q *= 2.03;
  }
  return sum / norm;
}

bool intersect(const Primitive& prim, const Vector3d& origin, const Vector3d& dir, double t_min, Hit& hit) {
  if (prim.shape != Shape::Room) {
    // Bounding-sphere rejection (dir need not be unit length).
    const Vector3d oc = origin - prim.centre;
    const double a = dir.squaredNorm(), b = oc.dot(dir), c = oc.squaredNorm() - prim.half_extent.squaredNorm();
    if ((c > 0.0 && b > 0.0) || b * b - a * c < 0.0) return false;
  }
  const Vector3d o = toLocal(prim, origin - prim.centre), d = toLocal(prim, dir);
  const Vector3d& h = prim.half_extent;
  Vector3d n_local = Vector3d::Zero();
  double t = 0.0;
  switch (prim.shape) {
    case Shape::Box: {
      double t_near = -1e300, t_far = 1e300;
      int axis_near = -1;
      for (int k = 0; k < 3; ++k) {
        if (std::abs(d[k]) < 1e-15) {
          if (std::abs(o[k]) > h[k]) return false;
          continue;
        }
        double ta = (-h[k] - o[k]) / d[k], tb = (h[k] - o[k]) / d[k];
        if (ta > tb) std::swap(ta, tb);
        if (ta > t_near) {
          t_near = ta;
          axis_near = k;
        }
        t_far = std::min(t_far, tb);
      }
      if (t_near > t_far || t_near <= t_min || axis_near < 0) return false;
      t = t_near;
      n_local[axis_near] = d[axis_near] > 0 ? -1.0 : 1.0;
      break;
    }
    case Shape::Room: {
      // Exit point of the box from inside; the normal faces into the room.
      double t_exit = 1e300;
      int axis = -1;
      for (int k = 0; k < 3; ++k) {
        if (std::abs(d[k]) < 1e-15) continue;
        const double tk = ((d[k] > 0 ? h[k] : -h[k]) - o[k]) / d[k];
        if (tk < t_exit) {
          t_exit = tk;
          axis = k;
        }
      }
      if (axis < 0 || t_exit <= t_min) return false;
      t = t_exit;
      n_local[axis] = d[axis] > 0 ? -1.0 : 1.0;
      break;
    }
    case Shape::Cylinder: {
      const double r = h.x(), hz = h.z();
      double best = 1e300;
      double t0, t1;
      if (solveQuadratic(d.x() * d.x() + d.y() * d.y(), 2 * (o.x() * d.x() + o.y() * d.y()),
                         o.x() * o.x() + o.y() * o.y() - r * r, t0, t1)) {
        for (double tc : {t0, t1}) {
          if (tc > t_min && tc < best && std::abs(o.z() + tc * d.z()) <= hz) {
            best = tc;
            const Vector3d p = o + tc * d;
            n_local = Vector3d(p.x(), p.y(), 0.0).normalized();
            break;
          }
        }
      }
      if (std::abs(d.z()) > 1e-15) {
        for (double zc : {-hz, hz}) {
          const double tc = (zc - o.z()) / d.z();
          const Vector3d p = o + tc * d;
          if (tc > t_min && tc < best && p.x() * p.x() + p.y() * p.y() <= r * r) {
            best = tc;
            n_local = Vector3d(0, 0, zc > 0 ? 1.0 : -1.0);
          }
        }
      }
      if (best >= 1e300) return false;
      t = best;
      break;
    }
    case Shape::Ellipsoid: {
      const Vector3d os = o.cwiseQuotient(h), ds = d.cwiseQuotient(h);
      double t0, t1;
      if (!solveQuadratic(ds.squaredNorm(), 2 * os.dot(ds), os.squaredNorm() - 1.0, t0, t1)) return false;
      t = t0 > t_min ? t0 : t1;
      if (t <= t_min) return false;
      const Vector3d p = o + t * d;
      n_local = p.cwiseQuotient(h.cwiseProduct(h)).normalized();
      break;
    }
  }
  hit.t = t;
  hit.normal = toWorld(prim, n_local);
  if (hit.normal.dot(dir) > 0) hit.normal = -hit.normal;
  return true;
}

Vector3f albedo(const Primitive& prim, const Vector3d& p_world) {
  const Material& m = prim.material;
  const Vector3d p = toLocal(prim, p_world - prim.centre);
  const Vector3d q = p * m.scale;
  switch (m.pattern) {
    case Pattern::Noise:
      return mix(m.colour_a, m.colour_b, 1.6f * (fbm(q, m.seed) - 0.5f) + 0.5f);
    case Pattern::Tiles: {
      const double fx = q.x() - std::floor(q.x()), fy = q.y() - std::floor(q.y());
      const bool grout = fx < 0.04 || fy < 0.04;
      const auto parity = (static_cast<long long>(std::floor(q.x())) + static_cast<long long>(std::floor(q.y()))) & 1;
      const float n = fbm(q * 3.0, m.seed);
      if (grout) return m.colour_b * 0.5f;
      return mix(parity ? m.colour_a : (m.colour_a * 0.8f + m.colour_b * 0.2f), m.colour_b, 0.6f * n);
    }
    case Pattern::Wood: {
      const double ring = q.x() + 3.0 * static_cast<double>(fbm(Vector3d(q.x() * 0.3, q.y() * 4.0, q.z() * 4.0), m.seed));
      const float f = static_cast<float>(0.5 + 0.5 * std::sin(ring * 6.2831853));
      return mix(m.colour_a, m.colour_b, f * f);
    }
    case Pattern::Stripes: {
      const float n = fbm(q * 2.0, m.seed);
      const float f = static_cast<float>(0.5 + 0.5 * std::sin((q.z() + 0.7 * q.x() + 0.4 * static_cast<double>(n)) * 6.2831853));
      return mix(m.colour_a, m.colour_b, f > 0.5f ? 1.0f : 0.2f * n);
    }
    case Pattern::Blotches: {
      const float big = fbm(q * 0.35, m.seed + 7u), fine = fbm(q * 4.0, m.seed + 13u);
      Vector3f base = mix(m.colour_a, m.colour_b, 0.7f * fine);
      if (big > 0.56f) base = mix(base, Vector3f(m.colour_b.z(), m.colour_a.x(), m.colour_b.y()), 0.75f);
      return base;
    }
  }
  return m.colour_a;
}

bool Scene::cast(const Vector3d& origin, const Vector3d& dir, Hit& hit) const {
  bool any = false;
  Hit h;
  for (std::size_t i = 0; i < primitives.size(); ++i) {
    if (intersect(primitives[i], origin, dir, 1e-6, h) && (!any || h.t < hit.t)) {
      hit = h;
      hit.primitive = static_cast<int>(i);
      any = true;
    }
  }
  return any;
}

Vector3f Scene::shade(const Hit& hit, const Vector3d& p) const {
  const Vector3f a = albedo(primitives[static_cast<std::size_t>(hit.primitive)], p);
  const float lambert = static_cast<float>(std::max(0.0, hit.normal.dot(light_dir.normalized())));
  return (a * (ambient + diffuse * lambert)).cwiseMin(1.0f);
}

Vector3d defaultSceneTarget() { return {0.0, 0.0, 0.8}; }

Scene makeDefaultScene() {
  Scene s;
  auto add = [&](Shape shape, Vector3d c, Vector3d h, double yaw, Material m, int inst = 0) {
    Primitive p;
    p.shape = shape;
    p.centre = c;
    p.half_extent = h;
    p.yaw = yaw;
    p.material = m;
    p.instance = inst;
    s.primitives.push_back(p);
  };
  using V = Vector3f;
  // Room 5 x 4 x 2.6 m; walls with large patches and fine texture.
  add(Shape::Room, {0, 0, 1.3}, {2.5, 2.0, 1.3}, 0.0, {V(0.85f, 0.80f, 0.70f), V(0.45f, 0.50f, 0.62f), Pattern::Blotches, 2.5, 11});
  // Floor tiles: a thin box just above z = 0 so floor and walls differ.
  add(Shape::Box, {0, 0, 0.005}, {2.49, 1.99, 0.005}, 0.0, {V(0.70f, 0.62f, 0.52f), V(0.30f, 0.25f, 0.22f), Pattern::Tiles, 2.0, 21});
  // Furniture (background): cabinet, shelf, a picture on the wall, a low sofa block.
  add(Shape::Box, {-2.15, 0.9, 0.55}, {0.32, 0.65, 0.55}, 0.0, {V(0.55f, 0.35f, 0.20f), V(0.25f, 0.15f, 0.08f), Pattern::Wood, 3.0, 31});
  add(Shape::Box, {1.2, 1.8, 0.9}, {0.6, 0.18, 0.9}, 0.0, {V(0.30f, 0.30f, 0.35f), V(0.75f, 0.70f, 0.60f), Pattern::Noise, 6.0, 41});
  add(Shape::Box, {0.0, -1.98, 1.5}, {0.5, 0.015, 0.35}, 0.0, {V(0.90f, 0.60f, 0.20f), V(0.10f, 0.30f, 0.60f), Pattern::Stripes, 5.0, 51});
  add(Shape::Box, {1.9, -1.2, 0.3}, {0.45, 0.7, 0.3}, 0.2, {V(0.25f, 0.45f, 0.30f), V(0.10f, 0.20f, 0.12f), Pattern::Noise, 9.0, 61});
  add(Shape::Box, {-1.6, -1.5, 0.6}, {0.25, 0.25, 0.6}, 0.5, {V(0.7f, 0.7f, 0.72f), V(0.3f, 0.32f, 0.4f), Pattern::Blotches, 5.0, 71});
  // Table: top and legs.
  const Material wood{V(0.65f, 0.45f, 0.28f), V(0.40f, 0.25f, 0.14f), Pattern::Wood, 5.0, 81};
  add(Shape::Box, {0, 0, 0.72}, {0.65, 0.45, 0.02}, 0.0, wood);
  for (double sx : {-0.6, 0.6})
    for (double sy : {-0.4, 0.4}) add(Shape::Box, {sx, sy, 0.35}, {0.025, 0.025, 0.35}, 0.0, wood);
  // Objects on the table top (z = 0.74).
  s.classes = {"background", "box", "cup", "bottle", "ball", "book", "melon"};
  s.instance_class = {0};
  auto object = [&](Shape shape, Vector3d c, Vector3d h, double yaw, Material m, int cls) {
    s.instance_class.push_back(cls);
    add(shape, c, h, yaw, m, s.instanceCount());
  };
  object(Shape::Box, {-0.38, 0.12, 0.74 + 0.13}, {0.09, 0.045, 0.13}, 0.35,
         {V(0.90f, 0.75f, 0.10f), V(0.75f, 0.10f, 0.10f), Pattern::Stripes, 9.0, 101}, 1);
  object(Shape::Cylinder, {0.02, -0.18, 0.74 + 0.055}, {0.045, 0.045, 0.055}, 0.0,
         {V(0.15f, 0.35f, 0.80f), V(0.90f, 0.90f, 0.95f), Pattern::Stripes, 14.0, 111}, 2);
  object(Shape::Cylinder, {0.33, 0.2, 0.74 + 0.13}, {0.038, 0.038, 0.13}, 0.0,
         {V(0.10f, 0.60f, 0.25f), V(0.85f, 0.95f, 0.85f), Pattern::Noise, 12.0, 121}, 3);
  object(Shape::Ellipsoid, {0.3, -0.15, 0.74 + 0.075}, {0.075, 0.075, 0.075}, 0.0,
         {V(0.95f, 0.45f, 0.10f), V(0.30f, 0.10f, 0.05f), Pattern::Stripes, 10.0, 131}, 4);
  object(Shape::Box, {-0.08, 0.24, 0.74 + 0.025}, {0.13, 0.095, 0.025}, -0.25,
         {V(0.60f, 0.10f, 0.45f), V(0.95f, 0.90f, 0.80f), Pattern::Noise, 15.0, 141}, 5);
  object(Shape::Ellipsoid, {-0.35, -0.2, 0.74 + 0.06}, {0.10, 0.08, 0.06}, 0.6,
         {V(0.55f, 0.75f, 0.25f), V(0.20f, 0.35f, 0.10f), Pattern::Noise, 18.0, 151}, 6);
  return s;
}

TriangleMesh meshOf(const Primitive& prim, int segments) {
  TriangleMesh m;
  auto vtx = [&](const Vector3d& local) {
    m.vertices.push_back((toWorld(prim, local) + prim.centre).cast<float>());
    return static_cast<int>(m.vertices.size()) - 1;
  };
  const Vector3d& h = prim.half_extent;
  if (prim.shape == Shape::Box || prim.shape == Shape::Room) {
    for (int i = 0; i < 8; ++i) vtx({(i & 1 ? 1 : -1) * h.x(), (i & 2 ? 1 : -1) * h.y(), (i & 4 ? 1 : -1) * h.z()});
    const int quads[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4}, {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
    for (const auto& q : quads) {
      m.faces.emplace_back(q[0], q[1], q[2]);
      m.faces.emplace_back(q[0], q[2], q[3]);
    }
  } else if (prim.shape == Shape::Cylinder) {
    const int n = std::max(8, segments);
    const int top = vtx({0, 0, h.z()}), bottom = vtx({0, 0, -h.z()});
    for (int i = 0; i < n; ++i) {
      const double a = 2 * M_PI * i / n;
      vtx({h.x() * std::cos(a), h.y() * std::sin(a), h.z()});
      vtx({h.x() * std::cos(a), h.y() * std::sin(a), -h.z()});
    }
    for (int i = 0; i < n; ++i) {
      const int t0 = 2 + 2 * i, b0 = t0 + 1, t1 = 2 + 2 * ((i + 1) % n), b1 = t1 + 1;
      m.faces.emplace_back(t0, b0, b1);
      m.faces.emplace_back(t0, b1, t1);
      m.faces.emplace_back(top, t0, t1);
      m.faces.emplace_back(bottom, b1, b0);
    }
  } else {
    const int n = std::max(8, segments), rings = std::max(4, segments / 2);
    for (int r = 0; r <= rings; ++r) {
      const double phi = M_PI * r / rings;
      for (int i = 0; i < n; ++i) {
        const double a = 2 * M_PI * i / n;
        vtx({h.x() * std::sin(phi) * std::cos(a), h.y() * std::sin(phi) * std::sin(a), h.z() * std::cos(phi)});
      }
    }
    for (int r = 0; r < rings; ++r)
      for (int i = 0; i < n; ++i) {
        const int a = r * n + i, b = r * n + (i + 1) % n, c = a + n, d = b + n;
        m.faces.emplace_back(a, c, d);
        m.faces.emplace_back(a, d, b);
      }
  }
  return m;
}

}  // namespace instamap::synth
