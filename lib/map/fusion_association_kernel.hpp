#pragma once
/// Pass 1 of fusion (the association) in Highway SIMD lanes
/// (fusion_association_simd.cpp); associatePixel (surfel_fusion.cpp) is the
/// reference and does the image's border. Internal to the library.
#include <cstdint>
#include <vector>

#include "instamap/map/surfel_fusion.hpp"

namespace instamap::map::detail {

/// One image row of PixelMatch, as arrays (what the lanes store).
struct MatchRow {
  std::vector<std::int32_t> valid, best, best_px, best_stable, best_stable_px, doomed;
  std::vector<float> best_d2, best_stable_d2;
  void resize(int width) {
    const auto w = static_cast<std::size_t>(width);
    for (auto* a : {&valid, &best, &best_px, &best_stable, &best_stable_px, &doomed}) a->resize(w);
    best_d2.resize(w);
    best_stable_d2.resize(w);
  }
  void set(int u, const PixelMatch& m) {
    const auto i = static_cast<std::size_t>(u);
    valid[i] = m.valid ? -1 : 0;
    best[i] = m.best;
    best_px[i] = m.best_px;
    best_stable[i] = m.best_stable;
    best_stable_px[i] = m.best_stable_px;
    doomed[i] = m.doomed;
    best_d2[i] = m.best_d2;
    best_stable_d2[i] = m.best_stable_d2;
  }
  PixelMatch at(int u) const {
    const auto i = static_cast<std::size_t>(u);
    PixelMatch m;
    m.valid = valid[i] != 0;
    if (!m.valid) return m;  // the lanes skip the rest for chunks without a valid pixel
    m.best = best[i];
    m.best_px = best_px[i];
    m.best_stable = best_stable[i];
    m.best_stable_px = best_stable_px[i];
    m.doomed = doomed[i];
    m.best_d2 = best_d2[i];
    m.best_stable_d2 = best_stable_d2[i];
    return m;
  }
};

/// associatePixel for pixels [1, 1 + n) of row v (1 <= v < height - 1), n
/// the largest multiple of the lane count with 1 + n <= width - 1, written
/// to out[1 .. 1 + n); returns n.
int associateRowSimd(const AssociationPlanes& planes, int v, MatchRow& out);

}  // namespace instamap::map::detail
