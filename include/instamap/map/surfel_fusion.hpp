#pragma once
/// Fusion of a tracked frame into the surfel map (Keller et al. 2013,
/// ElasticFusion Sec. 3): association through the rendered index map,
/// confidence-weighted averaging, new unstable surfels for unmatched pixels,
/// free-space and redundancy clean-up.
#include <array>
#include <atomic>
#include <cstdint>
#include <memory>
#include <vector>

#include <opencv2/core.hpp>

#include "instamap/core/pose.hpp"
#include "instamap/map/splat_renderer.hpp"
#include "instamap/map/surfel_map.hpp"
#include "instamap/preprocess/frame_preprocessor.hpp"

namespace instamap::map {

struct FusionConfig {
  double confidence_sigma = 0.6;    ///< sigma of alpha = exp(-gamma^2 / (2 sigma^2))
  double depth_window = 0.01;       ///< metres: association window at 1 m ...
  double depth_window_quadratic = 0.02;  ///< ... plus this times z^2
  double normal_angle_deg = 30.0;   ///< association normal window
  double max_radius_growth = 1.5;   ///< skip the geometric update when the new radius is larger than this times the old
  double min_incidence_cos = 0.5;   ///< radius = sqrt(2) z / f / max(cos, this)  (at most 2x at grazing angles)
  double max_radius = 0.05;         ///< metres
  bool free_space_removal = true;   ///< remove unstable surfels the measurement sees through
  bool merge_redundant = true;      ///< merge unstable surfels into a coinciding stable neighbour
  double merge_distance = 0.5;      ///< ... when closer than this times the stable one's radius (neighbours sit ~0.7 apart)
  bool merge_layers = false;        ///< merge a stable surfel hidden behind a stable one into it (redundantLayer): ~30 % fewer surfels, but not the default (accuracy, docs/benchmarks.md) ...
  int layer_check_interval = 4;     ///< ... each surfel checked every this many frames (a share of the slots per frame), [1, 1000]
  bool label_vote = true;           ///< a surfel's instance label changes by majority vote, not to the latest mask's
  bool simd = true;                 ///< association (pass 1's 3x3 windows) in SIMD lanes (false: the scalar reference, associatePixel)
};

/// Per-pixel extra input to fusion from the semantics module (optional).
struct PixelSemantics {
  cv::Mat instance;  ///< CV_32S instance id to give new/updated surfels (0 = none)
  cv::Mat p_object;  ///< CV_32F non-background probability of each pixel
  /// Issue 10: per instance id, whether the frame detected it. When not
  /// empty, a labelled surfel whose instance was not detected at all (a miss)
  /// keeps its p_o: a miss is no evidence about this surfel, unlike being
  /// outside its instance's mask. Empty: the paper's average over all frames.
  std::vector<std::uint8_t> detected;
};

/// Whether a labelled surfel's p_o takes this frame's value (see PixelSemantics::detected).
inline bool updatesObjectProbability(const PixelSemantics& s, std::int32_t instance) {
  if (s.detected.empty() || instance == 0) return true;
  const auto k = static_cast<std::size_t>(instance);
  return k < s.detected.size() && s.detected[k] != 0;
}

struct FusionStats {
  std::size_t updated = 0, added = 0, removed_free_space = 0, merged = 0, removed_stale = 0, dropped_capacity = 0;
  std::size_t merged_layers = 0;  ///< hidden surfels folded into the one in front (pass 5)
};

// ---- per-surfel maths (pure) -------------------------------------------------

/// Measurement confidence alpha = exp(-gamma^2 / (2 sigma^2)), gamma the
/// pixel's distance from the principal point normalised by the largest one.
inline float measurementConfidence(float u, float v, float cx, float cy, float sigma) {
  const float gamma2 = ((u - cx) * (u - cx) + (v - cy) * (v - cy)) / (cx * cx + cy * cy);
  return std::exp(-gamma2 / (2.0f * sigma * sigma));
}

/// Surfel radius from depth, focal length and the cosine between the normal
/// and the viewing ray (clamped below at min_cos), capped at max_radius.
inline float surfelRadius(float z, float f, float cos_incidence, float min_cos, float max_radius) {
  const float r = 1.41421356f * z / f / std::max(std::abs(cos_incidence), min_cos);
  return std::min(r, max_radius);
}

/// Association window (metres) at depth z: window + quadratic z^2, in float
/// (the SIMD association evaluates the same operations in lanes).
inline float depthWindow(float window, float quadratic, float z) { return window + quadratic * z * z; }

/// Whether a surfel hidden behind another at the one pixel both project to
/// is a second layer of the same surface (Keller et al. 2013, removal step:
/// points of similar position and normal are merged): its centre `back`
/// lies inside the front surfel's disc (centre `front`, radius
/// `front_radius`), in 3D, and the normals differ by at most the angle
/// whose cosine is min_cos. Both stable and of one instance, checked by
/// the caller. Such layers are what a surface seen again from other poses
/// leaves behind: fusion updates only the surfel in front, and the ones it
/// hides would otherwise be drawn by every render of that view.
inline bool redundantLayer(const Eigen::Vector3f& front, const Eigen::Vector3f& front_normal, float front_radius,
                           const Eigen::Vector3f& back, const Eigen::Vector3f& back_normal, float min_cos) {
  return front_normal.dot(back_normal) >= min_cos && (back - front).squaredNorm() < front_radius * front_radius;
}

/// Folds surfel j into surfel i, weighted by their confidences: position,
/// normal, colour; confidence and observations (capped) add; the earlier
/// initialisation and the later update are kept, p_o is averaged over both
/// surfels' observations. The radius is the larger one: j's centre lies
/// inside i's disc (redundantLayer), so the two discs' union shrinks by
/// little, and the larger of the two radii keeps the surface without holes
/// where the weighted average would open them (measured in
/// docs/benchmarks.md). j is left as it was (the caller removes it).
void foldSurfel(SurfelMap& m, std::size_t i, std::size_t j);

/// One observation of instance `observed` (non-zero) for a surfel holding
/// `label` with `votes` support (Boyer-Moore majority vote): agreement adds
/// support, disagreement removes it, and the label changes only when its
/// support is gone. A single false detection cannot relabel an established
/// object surfel; a persistent one does.
inline void voteLabel(std::int32_t& label, std::uint8_t& votes, std::int32_t observed) {
  if (label == observed || label == 0 || votes == 0) {
    if (label != observed) votes = 0;
    label = observed;
    if (votes < 255) ++votes;
  } else {
    --votes;
  }
}

/// What pass 1 of fusion reads for its association: the frame's depth and
/// normals and the point index map's planes, all dense and row-major.
struct AssociationPlanes {
  const float* depth = nullptr;         ///< measured depth (metres, 0 = none)
  const float* normal = nullptr;        ///< measured normals, camera frame, 3 floats per pixel (NaN = none)
  const std::int32_t* index = nullptr;  ///< index map: surfel per pixel, -1 = none
  const float* model_depth = nullptr;   ///< its centre's camera-frame depth
  const float* model_confidence = nullptr;
  const float* model_normal = nullptr;  ///< world frame, 3 floats per pixel
  const float* centre = nullptr;        ///< where its centre projects (u, v), 2 floats per pixel
  int width = 0, height = 0;
  float R[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};  ///< camera-to-world rotation, row-major
  float stable_confidence = 0.0f;
  float min_cos_normal = 0.0f;          ///< cos of the normal window
  float window = 0.0f, window_quadratic = 0.0f;  ///< depth window: window + window_quadratic z^2
  bool free_space_removal = true;
};

/// Pass 1 for one pixel: among the index map's surfels in its 3x3 window that
/// agree in depth and normal, the one whose centre projects nearest the pixel
/// (ties: the more confident, then the first in row-major order), and the
/// nearest stable one; plus the unstable surfel at the pixel itself that lies
/// in front of the measurement (free space violated), if any.
struct PixelMatch {
  bool valid = false;  ///< the pixel has a depth and a normal
  std::int32_t best = -1, best_px = -1;                ///< surfel and its index-map pixel
  std::int32_t best_stable = -1, best_stable_px = -1;  ///< the same among stable surfels
  std::int32_t doomed = -1;
  float best_d2 = 1e30f, best_stable_d2 = 1e30f;       ///< squared pixel distances of their centres
};
/// Pass 1's input: the planes of a frame and of its point index map (both at
/// camera-to-world pose T) with fusion's thresholds. Throws
/// std::invalid_argument unless the planes are dense and of one size.
AssociationPlanes associationPlanes(const preprocess::FramePyramid& frame, const RenderedModel& index_map, const Pose& T,
                                    const FusionConfig& config, float stable_confidence);
/// The scalar reference (the SIMD lanes give the same).
PixelMatch associatePixel(const AssociationPlanes& planes, int u, int v);
/// associatePixel for every pixel (row-major), in SIMD lanes where `simd` is
/// set and INSTAMAP_SIMD allows (the image's border by the reference). What
/// fuse() runs row by row; for tests and benchmarks.
std::vector<PixelMatch> associateImage(const AssociationPlanes& planes, bool simd);

/// Confidence-weighted average of one surfel with a measurement (in place).
/// Geometry is updated only when the measurement's radius is not much larger.
void fuseMeasurement(SurfelMap& map, std::size_t i, const Eigen::Vector3f& p, const Eigen::Vector3f& n,
                     const Eigen::Vector3f& colour, float radius, float alpha, int now, float max_radius_growth);

class SurfelFusion {
public:
  explicit SurfelFusion(const FusionConfig& config = {}) : config_(config) {}

  /// Fuses the frame observed at pose T. `index_map` is the point index map
  /// rendered from T (SplatRenderer::renderPoints, SurfelFilter::Active);
  /// rendered with hidden_every = layer_check_interval, its hidden surfels
  /// that are redundant layers are merged into the surfel in front (config
  /// merge_layers).
  FusionStats fuse(SurfelMap& map, const preprocess::FramePyramid& frame, const RenderedModel& index_map,
                   const Pose& T, int now, const PixelSemantics* semantics = nullptr) const;

  const FusionConfig& config() const { return config_; }

private:
  FusionConfig config_;
  // Scratch reused across frames; per-frame work touches only what the
  // frame's pixels touch, never the whole map.
  mutable std::vector<std::int64_t> candidate_;  // per pixel: surfel proposed, -1 none
  mutable std::vector<int> target_px_;           // per pixel: the index-map pixel of the surfel proposed; -2 once its owner moved it out of its cell
  mutable std::vector<std::int64_t> doomed_;     // per pixel: unstable surfel to remove, -1 none
  mutable std::vector<int> merged_;              // per pixel: index-map pixel of a surfel merged into a stable one, -1 none
  mutable std::vector<std::size_t> row_owners_;      // pass 2: owners before each row (prefix sums), H + 1
  mutable std::vector<std::uint64_t> owners_, owners_tmp_;  // pass 2: owners as slot << 32 | pixel, sorted by slot
  mutable std::vector<std::vector<Surfel>> new_surfels_;  // per row: pass 3's new surfels, in pixel order
  mutable std::vector<std::vector<std::uint64_t>> events_;  // per row: pass 4's removals and re-filings, slot << 2 | kind
  mutable std::vector<float> alpha_;                // per pixel: measurementConfidence
  mutable std::vector<std::vector<std::uint64_t>> layers_;  // pass 5: per thread, redundant layers as front << 32 | hidden
  mutable std::vector<std::uint64_t> layer_list_;    // pass 5: all of them, sorted
  mutable std::array<float, 5> alpha_key_{};        // what alpha_ was computed for: width, height, cx, cy, sigma
  // Per index-map pixel: packed (distance, pixel) of the pixel that owns the
  // surfel there (each surfel sits at one pixel of the index map).
  mutable std::unique_ptr<std::atomic<std::uint64_t>[]> owner_;
  mutable std::size_t owner_size_ = 0;
};

}  // namespace instamap::map
