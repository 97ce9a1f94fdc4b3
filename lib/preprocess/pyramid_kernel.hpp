#pragma once
/// The pyramid's vertex and normal maps in Highway SIMD (pyramid_simd.cpp);
/// vertexMap and normalAt (frame_preprocessor.hpp) are the references, with
/// the same float operations in the same order. Internal to the library.

namespace instamap::preprocess::detail {

/// Vertices of pixels [0, n) of row v of a W-wide depth row, n the largest
/// multiple of the lane count <= W: out (xyz per pixel) gets
/// ((u - cx) z / fx, (v - cy) z / fy, z) where z > 0, else NaN. Returns n.
int vertexRowSimd(const float* depth, int W, int v, float fx, float fy, float cx, float cy, float* out);

/// Normals of pixels [1, 1 + n) of a row of a W-wide vertex map (xyz per
/// pixel; `up`, `row` and `down` the rows v - 1, v, v + 1), n the largest
/// multiple of the lane count with 1 + n <= W - 1, as normalAt computes them;
/// writes out (xyz per pixel) there and returns n.
int normalRowSimd(const float* up, const float* row, const float* down, int W, float* out);

}  // namespace instamap::preprocess::detail
