#pragma once
/// The projections of surfels: their centres for the point index maps
/// (renderPoints, renderPointIndices) and their discs' boxes for the splat
/// (render). Each has a scalar reference (projectPoint, projectDisc) and a
/// Highway SIMD version (point_projection_simd.cpp), the same float
/// operations in the same order, so both give the same results. Internal to
/// the library.
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>

namespace instamap::map::detail {

/// World -> camera rotation (row-major) and translation, pinhole intrinsics,
/// depth range and image size of one projection.
struct PointProjection {
  float R[9];
  float t[3];
  float fx, fy, cx, cy, near, far;
  int W, H;
};

/// A surfel's centre p and normal n (world frame) in the camera frame of c:
/// three-term sums as a + (b + c), the order Eigen's fixed-size products and
/// dot products sum in (the code before these kernels used them).
inline void toCamera(const PointProjection& c, const float* p, const float* n, float pc[3], float nc[3]) {
  const float* R = c.R;
  for (int r = 0; r < 3; ++r) {
    pc[r] = R[3 * r] * p[0] + (R[3 * r + 1] * p[1] + R[3 * r + 2] * p[2]) + c.t[r];
    nc[r] = R[3 * r] * n[0] + (R[3 * r + 1] * n[1] + R[3 * r + 2] * n[2]);
  }
}

/// The rule: a surfel (centre p, normal n, world frame) goes to the pixel its
/// centre projects nearest to, when the centre lies between the near and far
/// planes and the surfel faces the camera. Returns the row-major pixel, or -1
/// when it is not drawn; `z` is the centre's depth.
inline int projectPoint(const PointProjection& c, const float* p, const float* n, float& z) {
  float pc[3], nc[3];
  toCamera(c, p, n, pc, nc);
  const float x = pc[0], y = pc[1], nx = nc[0], ny = nc[1], nz = nc[2];
  z = pc[2];
  // Each test is written to fail on NaN, as the lanes' masks do.
  if (!(z >= c.near && z <= c.far)) return -1;
  if (!(nx * x + (ny * y + nz * z) < 0.0f)) return -1;  // back-facing
  const float xf = c.fx * x / z + c.cx, yf = c.fy * y / z + c.cy;
  if (!(xf >= -0.5f && yf >= -0.5f)) return -1;
  // The nearest pixel: for a >= 0, truncation is the floor, and floor(a) >= W
  // exactly when a >= W, tested before converting (no overflow).
  const float uf = xf + 0.5f, vf = yf + 0.5f;
  if (!(uf < static_cast<float>(c.W) && vf < static_cast<float>(c.H))) return -1;
  return static_cast<int>(vf) * c.W + static_cast<int>(uf);
}

/// projectPoint for surfels index[0..count): pixel[k] and depth[k] for
/// surfel index[k] of the position and normal arrays (xyz per surfel); every
/// index below INT32_MAX / 3 (the gathers' offsets are 32-bit).
/// Dispatched to the best SIMD target; the reference where SIMD is off.
void projectPointsSimd(const PointProjection& c, const float* position, const float* normal, const std::uint32_t* index,
                       std::size_t count, std::int32_t* pixel, float* depth);

/// Splatted discs' places in the image (SplatRenderer::render), one entry per
/// surfel, in arrays: centre and normal in the camera frame, and the
/// inclusive box of pixels the disc may cover (u0 > u1 when not drawn).
struct DiscBoxes {
  float* c[3];
  float* n[3];
  std::int32_t *u0, *u1, *v0, *v1;
};

/// The rule: a surfel (centre p, normal n, radius r, world frame) is drawn
/// when its centre lies between the near and far planes and it faces the
/// camera; its box is the pixels within r f / z (at most max_r) of its
/// projected centre, clipped to the image. Writes entry k of out.
inline void projectDisc(const PointProjection& c, float max_r, const float* p, const float* n, float r,
                        const DiscBoxes& out, std::size_t k) {
  float pc[3], nc[3];
  toCamera(c, p, n, pc, nc);
  const float x = pc[0], y = pc[1], z = pc[2], nx = nc[0], ny = nc[1], nz = nc[2];
  for (int a = 0; a < 3; ++a) {
    out.c[a][k] = pc[a];
    out.n[a][k] = nc[a];
  }
  // Each test is written to fail on NaN, as the lanes' masks do; back-facing
  // discs are refused too (rayDiscDepth would reject every pixel).
  if (!(z >= c.near && z <= c.far && nx * x + (ny * y + nz * z) < 0.0f)) {
    *(out.u0 + k) = *(out.v0 + k) = 0;
    *(out.u1 + k) = *(out.v1 + k) = -1;
    return;
  }
  const float u = c.fx * x / z + c.cx, v = c.fy * y / z + c.cy;
  // A disc of radius r projects inside a circle of about r f / z pixels.
  const float rp = std::min(max_r, r * c.fx / z);
  // Clipped to the image in float (a box off the image stays empty), then
  // converted: integral values well inside the int range.
  const float W = static_cast<float>(c.W), H = static_cast<float>(c.H);
  *(out.u0 + k) = static_cast<std::int32_t>(std::min(W, std::max(0.0f, std::ceil(u - rp))));
  *(out.u1 + k) = static_cast<std::int32_t>(std::max(-1.0f, std::min(W - 1.0f, std::floor(u + rp))));
  *(out.v0 + k) = static_cast<std::int32_t>(std::min(H, std::max(0.0f, std::ceil(v - rp))));
  *(out.v1 + k) = static_cast<std::int32_t>(std::max(-1.0f, std::min(H - 1.0f, std::floor(v + rp))));
}

/// projectDisc for surfels index[0..count): entry k of out for surfel
/// index[k] of the position and normal arrays (xyz per surfel) and the
/// radius array; every index below INT32_MAX / 3 (32-bit gather offsets).
/// Dispatched to the best SIMD target.
void projectDiscsSimd(const PointProjection& c, float max_r, const float* position, const float* normal,
                      const float* radius, const std::uint32_t* index, std::size_t count, const DiscBoxes& out);

}  // namespace instamap::map::detail
