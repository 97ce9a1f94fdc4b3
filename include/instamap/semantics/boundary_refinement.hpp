#pragma once
/// Boundary refinement (Hoang et al., Sec. "Fusion and Segmentation
/// Improvement"): Mask R-CNN under-segments object boundaries, so surfels
/// there end with a non-background probability just under 0.5. Such a
/// surfel s (lo < p_o < hi) carries a confidence theta(s), 0 when first seen;
/// each frame theta += 1 only if (i) its pixel's non-background probability
/// exceeds `pixel_threshold` and (ii) an object pixel lies in its
/// neighbourhood; after `window` frames, theta >= sigma assigns s to the
/// closest instance, otherwise theta resets to 0.
///
/// The paper states "theta exceeds sigma" with n = sigma = 10, which a
/// counter of at most n could never do; instamap reads it as "reaches".
#include <cstdint>
#include <vector>

#include <opencv2/core.hpp>

#include "instamap/map/splat_renderer.hpp"
#include "instamap/map/surfel_fusion.hpp"
#include "instamap/map/surfel_map.hpp"

namespace instamap::semantics {

struct RefinementConfig {
  bool enabled = true;            ///< --no-refine turns it off (ablation)
  double p_low = 0.4;             ///< surfels with p_low < p_o < p_high are boundary candidates
  double p_high = 0.5;
  double pixel_threshold = 0.4;   ///< (i): the surfel's pixel must exceed this non-background probability
  int neighbourhood_px = 1;       ///< (ii): object pixel within this Chebyshev radius (1 = 8-neighbourhood)
  int window = 10;                ///< n: frames per decision
  int sigma = 10;                 ///< sigma_object: theta needed to assign
  int assign_radius_px = 6;       ///< search radius for the closest instance at assignment
};

/// One surfel's refinement state.
struct RefineState {
  int theta = 0;   ///< frames of the window that met (i) and (ii)
  int frames = 0;  ///< frames of the window so far
};

enum class RefineOutcome { None, Assign, Reset };

/// Whether a surfel with this p_o is a boundary candidate (compared in the
/// probabilities' own float precision, so p_o = 0.4f is not above 0.4).
inline bool isBoundaryCandidate(float p_o, const RefinementConfig& c) {
  return p_o > static_cast<float>(c.p_low) && p_o < static_cast<float>(c.p_high);
}

/// One frame's step for a candidate surfel: updates `s` and says whether the
/// window ended in an assignment or a reset (then s is zeroed).
RefineOutcome refineStep(RefineState& s, float pixel_p_object, bool object_pixel_nearby, const RefinementConfig& c);

struct RefinementStats {
  std::size_t candidates = 0, assigned = 0, reset = 0;
};

class BoundaryRefiner {
public:
  explicit BoundaryRefiner(const RefinementConfig& config = {}) : config_(config) {}

  /// Steps every candidate surfel seen in `index_map` (a point index map of
  /// this frame, SplatRenderer::renderPoints), reading its pixel in the
  /// frame's semantics (p_object, instance of object pixels). Assigned surfels
  /// take the instance of the closest object pixel of the frame, else of the
  /// closest map object surfel in the index map.
  RefinementStats apply(map::SurfelMap& map, const map::RenderedModel& index_map,
                        const map::PixelSemantics& semantics) const;

  const RefinementConfig& config() const { return config_; }

private:
  RefinementConfig config_;
  mutable std::vector<std::vector<int>> assign_;  // scratch: per row, the columns whose window ended in an assignment
};

}  // namespace instamap::semantics
