#pragma once
/// The point index map's projection of surfel centres (renderPoints,
/// renderPointIndices): the scalar reference projectPoint and its Highway SIMD
/// version (point_projection_simd.cpp), the same float operations in the same
/// order, so both give the same pixels and depths. Internal to the library.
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

/// The rule: a surfel (centre p, normal n, world frame) goes to the pixel its
/// centre projects nearest to, when the centre lies between the near and far
/// planes and the surfel faces the camera. Returns the row-major pixel, or -1
/// when it is not drawn; `z` is the centre's depth.
inline int projectPoint(const PointProjection& c, const float* p, const float* n, float& z) {
  // Three-term sums as a + (b + c), the order Eigen's fixed-size products
  // and dot products sum in (the code before this kernel used them).
  const float* R = c.R;
  const float x = R[0] * p[0] + (R[1] * p[1] + R[2] * p[2]) + c.t[0];
  const float y = R[3] * p[0] + (R[4] * p[1] + R[5] * p[2]) + c.t[1];
  z = R[6] * p[0] + (R[7] * p[1] + R[8] * p[2]) + c.t[2];
  // Each test is written to fail on NaN, as the lanes' masks do.
  if (!(z >= c.near && z <= c.far)) return -1;
  const float nx = R[0] * n[0] + (R[1] * n[1] + R[2] * n[2]);
  const float ny = R[3] * n[0] + (R[4] * n[1] + R[5] * n[2]);
  const float nz = R[6] * n[0] + (R[7] * n[1] + R[8] * n[2]);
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

}  // namespace instamap::map::detail
