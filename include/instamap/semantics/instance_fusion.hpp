#pragma once
/// Instance fusion for one frame: associates the frame's detections with the
/// map's instances (instance_association.hpp), averages their class vectors
/// into the instance table, and turns the masks into per-pixel semantics for
/// surfel fusion (instance id of object pixels, non-background probability).
#include <cmath>
#include <vector>

#include <opencv2/core.hpp>

#include "instamap/map/splat_renderer.hpp"
#include "instamap/map/surfel_fusion.hpp"
#include "instamap/map/surfel_map.hpp"
#include "instamap/semantics/geometric_outline.hpp"
#include "instamap/semantics/instance_extent.hpp"
#include "instamap/semantics/instance_table.hpp"
#include "instamap/semantics/segmenter.hpp"
#include "instamap/semantics/soft_mask.hpp"

namespace instamap::semantics {

struct InstanceFusionConfig {
  double overlap_threshold = 0.3;  ///< U(M, M^) must exceed this to join an instance
  double mask_threshold = 0.5;     ///< soft mask > this is the binary mask M
  double min_score = 0.0;          ///< detections scoring less are ignored
  int min_mask_pixels = 1;         ///< binary masks smaller than this are ignored
  /// Issue 10: association against each instance's 3D footprint
  /// (instance_extent.hpp) besides the rendered mask; false = the paper's rule only.
  bool extent_association = true;
  double extent_threshold = 0.5;   ///< E (share of the mask explained by the footprint) to join without U
  double merge_inside = 0.5;       ///< an instance lying this much inside a mask joined by another of its class merges into it
  /// Issue 10: p_o ignores frames that missed the surfel's instance entirely
  /// (false = the paper's average over every observing frame).
  bool skip_missed_frames = true;
  /// ... once the instance has this many observations: before that (a
  /// possible false positive) misses still count as p = 0, so its surfels fade.
  int skip_missed_after = 3;
  ExtentConfig extent;
  GeometricOutlineConfig outline;  ///< mask outlines moved to depth edges and creases before they label pixels
  /// The masks' per-pixel maximum (pixelSemantics) in SIMD lanes (false: the
  /// scalar reference; the same pixels either way).
  bool simd = true;
};

struct InstanceFusionResult {
  map::PixelSemantics pixels;      ///< for SurfelFusion::fuse and BoundaryRefiner::apply
  std::vector<int> instance_of;    ///< per detection: its instance id, 0 when ignored
  int created = 0, matched = 0;
  std::vector<std::pair<int, int>> merges;  ///< (from, into): instances found to be one object
};

/// The instance-label map that association compares masks with: each pixel of
/// a point index map labelled with its surfel's instance (0 for background).
cv::Mat labelIndexMap(const map::SurfelMap& map, const map::RenderedModel& index_map);

/// Per-pixel semantics from masks and their instance ids (0 = ignored):
/// p_object = max over detections of p (0 outside every mask); instance =
/// id of the most probable mask among those above the threshold. `boxes`,
/// when the caller has them, are the masks' non-zero bounding boxes (else
/// computed here): only they are visited. `simd` false: the scalar
/// reference rows (semantic_kernel.hpp), the same pixels.
map::PixelSemantics pixelSemantics(const std::vector<cv::Mat>& soft_masks, const std::vector<int>& ids,
                                   double mask_threshold, cv::Size size,
                                   const std::vector<cv::Rect>* boxes = nullptr, bool simd = true);

/// PixelSemantics::detected for these per-detection instance ids (0 = none),
/// sized for the table's ids; never empty. Instances with fewer than
/// `established` observations count as detected (their misses are evidence).
std::vector<std::uint8_t> detectedInstances(const std::vector<int>& instance_of, const InstanceTable& table,
                                            int established);

class InstanceFusion {
public:
  explicit InstanceFusion(const InstanceFusionConfig& config = {}) : config_(config) {}

  /// Associates `segmentation` with the instances in `rendered_instances`
  /// (labelIndexMap of the map before this frame's fusion, at the tracked
  /// pose) and updates `table`. Throws std::invalid_argument when the class
  /// list differs from the table's.
  InstanceFusionResult apply(const FrameSegmentation& segmentation, const cv::Mat& rendered_instances, int frame,
                             InstanceTable& table) const;
  /// The same with each instance's 3D footprint and the frame's measured
  /// depth (CV_32F metres), used when config().extent_association is set:
  /// far sides join their object, and instances that one detection spans
  /// and whose classes agree are reported in `merges` (the table is merged
  /// here; the caller relabels the map's surfels).
  InstanceFusionResult apply(const FrameSegmentation& segmentation, const cv::Mat& rendered_instances, int frame,
                             InstanceTable& table, const InstanceFootprints* footprints, const cv::Mat* depth,
                             const cv::Mat* normal = nullptr, const cv::Mat* vertex = nullptr) const;

  const InstanceFusionConfig& config() const { return config_; }

private:
  InstanceFusionConfig config_;
};

}  // namespace instamap::semantics
