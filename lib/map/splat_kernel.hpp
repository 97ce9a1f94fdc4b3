#pragma once
/// A disc's pixels in Highway SIMD lanes (splat_simd.cpp); rayDiscDepth
/// (splat_renderer.hpp) is the reference, with the same operations in the
/// same order. Internal to the library.
#include <cstdint>

namespace instamap::map::detail {

/// Lanes a row of ray_x must extend beyond the image (read, never used).
constexpr int kRayPadding = 64;

/// For the pixels of rows [v0, v1] and columns [u0, u1] whose ray (ray_x[x],
/// ray_y[y], 1) meets the disc (centre c, unit normal n facing the camera,
/// radius r, camera frame), zbuffer[y * W + x] keeps the smaller of itself
/// and the key (depth bits << 32 | index), as the scalar splat does.
/// ray_x must hold kRayPadding readable floats after column u1, and zbuffer
/// kRayPadding keys after its last pixel: the lanes read and write back,
/// unchanged, up to 15 keys after u1 (in the next row, or in the padding),
/// so no other thread may write the buffer meanwhile.
void splatDiscSimd(const float* ray_x, const float* ray_y, int W, int u0, int u1, int v0, int v1, const float* c,
                   const float* n, float r, std::uint32_t index, std::uint64_t* zbuffer);

}  // namespace instamap::map::detail
