#pragma once
/// The bilateral depth filter's inner rows in Highway SIMD (bilateral_simd.cpp);
/// bilateralFilterDepth (frame_preprocessor.cpp) is the reference and does
/// the borders. Internal to the library.

namespace instamap::preprocess::detail {

/// Filters pixels [R, R + n) of row v (R <= v < H - R) of a dense W-wide
/// depth image, n the largest multiple of the lane count with R + n <= W - R,
/// writing out[R .. R + n) and returning n. inv_depth is 1/depth (0 where
/// invalid); spatial the (2R+1)^2 spatial weights, row-major.
int bilateralRowSimd(const float* depth, const float* inv_depth, int W, int v, int R, const float* spatial, float inv_2sd,
                     float* out);

/// inv[i] = depth[i] > 0 ? 1 / depth[i] : 0 for n pixels (SIMD).
void inverseDepthSimd(const float* depth, int n, float* inv);

}  // namespace instamap::preprocess::detail
