#pragma once
/// The semantic step's dense per-pixel rows in Highway SIMD
/// (semantic_simd.cpp): the depth-edge seeds of recordDepthEdges
/// (mask_depth_gate.cpp) and the masks' per-pixel maximum of pixelSemantics
/// (instance_fusion.cpp). The references there are the scalar loops, with the
/// same float operations in the same order (both files are compiled without
/// FMA contraction), so the results are theirs bit for bit. Internal to the
/// library.
#include <cstdint>

namespace instamap::semantics::detail {

/// Seed value the SIMD row leaves where the reference's general case (a
/// neighbour missing: bridged holes, the image border) must decide.
inline constexpr std::uint8_t kSeedUndecided = 2;

/// Depth-edge seeds of pixels [2, 2 + n) of an inner row (2 <= v < H - 2) of
/// a W-wide image, n the largest multiple of the lane count with 2 + n <= W - 2.
/// `w` is the row's inverse depth (0 = none), `up` and `down` the rows v - 1
/// and v + 1, `z` the row's depth (metres). Where w > 0 and all four
/// neighbours are measured, seed = the second difference of w along the row
/// or the column exceeds k sigma(z) w^2 (0 or 1); where w > 0 and a neighbour
/// is missing, kSeedUndecided; where w is 0, 0. Returns n.
int depthEdgeSeedRowSimd(const float* up, const float* w, const float* down, const float* z, int W, float k,
                         std::uint8_t* seed);

/// One mask's row of pixelSemantics, n pixels: where id != 0 and
/// m > cut and m > best, instance = id; then best = max(best, m). cut is the
/// mask's byte threshold, -1..255 (every byte exceeds -1, none exceeds 255).
void maskMaxRowSimd(const std::uint8_t* m, int n, int id, int cut, std::uint8_t* best, std::int32_t* instance);

/// The scalar reference of maskMaxRowSimd (pixelSemantics without SIMD, and
/// the SIMD row's tail).
inline void maskMaxRow(const std::uint8_t* m, int n, int id, int cut, std::uint8_t* best, std::int32_t* instance) {
  for (int x = 0; x < n; ++x) {
    if (id != 0 && m[x] > cut && m[x] > best[x]) instance[x] = id;
    if (m[x] > best[x]) best[x] = m[x];
  }
}

}  // namespace instamap::semantics::detail
