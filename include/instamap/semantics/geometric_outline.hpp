#pragma once
/// A detection's outline moved to the geometry (issue 10). Detectors miss an
/// object's rim (under-segmentation) or spill over it (bleeding, blobby
/// Mask R-CNN outlines); the depth image has what the mask lacks: an object
/// on a table is bounded by depth discontinuities (its silhouette) and
/// concave creases (where it stands on the support). As in MaskFusion, the
/// mask is cut there, and as in the seed paper's boundary refinement, the
/// object side of that boundary is pulled in:
///
///   - the core (the binary mask eroded by `core_erosion_px`) is grown
///     outwards (each step away from the core, so that one gap in the
///     boundary lets the outline through only there, not all round) over
///     4-neighbours that lie on one continuous surface (sameSurface): no
///     depth jump between the two (neither off the other's tangent plane,
///     and the step not steeper along the line of sight than a surface seen
///     at `edge_incidence_deg`), and no crease between the new point and
///     the one `crease_reach_px` pixels behind it (a smoothed crease turns
///     a little at each pixel);
///     convex edges pass inside the mask (a box's edges), and beyond it
///     with `convex_passes` (the default: a box's or a book's side face
///     that the mask missed is reached over its edge);
///   - growth may leave the mask by at most `grow_px` pixels (0: it only
///     cuts), so a missed rim is reached up to the object's true boundary;
///   - mask pixels it does not reach are cut (p = 0) unless they have no
///     valid geometry (no evidence either way), and reached pixels get at
///     least the core's mean probability.
#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>
#include <vector>

#include <opencv2/core.hpp>

#include "instamap/core/pose.hpp"
#include "instamap/map/splat_renderer.hpp"
#include "instamap/map/surfel_map.hpp"
#include "instamap/semantics/soft_mask.hpp"

namespace instamap::semantics {

struct GeometricOutlineConfig {
  bool enabled = true;           ///< off: masks are used as detected
  int grow_px = 6;               ///< how far beyond the mask the outline may reach (0 = only cut)
  double depth_step = 0.01;      ///< metres off the tangent plane between neighbours at 1 m, times z^2 beyond
  double crease_deg = 35.0;      ///< a larger normal change across a step is a crease
  /// A step running along the line of sight more steeply than a surface seen
  /// at this incidence (plus the depth_step noise window) is a depth edge,
  /// whatever the normals say: they are estimated across the edge there.
  double edge_incidence_deg = 80.0;
  bool convex_passes = true;     ///< convex creases pass beyond the mask too (inside it they always do)
  /// A step's new normal is compared with the one this many pixels behind
  /// (a smoothed crease turns over several pixels, a little at each).
  int crease_reach_px = 3;
  int core_erosion_px = 3;       ///< the seed: the mask eroded by this much (the mask itself if that is empty)
};

/// The largest step off a tangent plane that still counts as one surface:
/// `depth_step` metres at 1 m, growing with z^2 beyond (depth noise).
inline float depthWindow(float depth_step, float z) { return depth_step * std::max(1.0f, z * z); }

/// Whether the step between two neighbouring points runs along the line of
/// sight more than `tan_incidence` times its extent across it, plus `window`
/// (noise): steeper than any surface seen at that incidence, so a jump to
/// what lies behind a silhouette. It needs no normals; estimated from
/// neighbours, they are mixed across such an edge, and the two points on
/// either side of it can both have one nearly parallel to the jump.
inline bool steepStep(const cv::Vec3f& x1, const cv::Vec3f& x2, float tan_incidence, float window) {
  const cv::Vec3f d = x2 - x1;
  const cv::Vec3f sight = x1 + x2;
  const float s2 = sight.dot(sight);
  if (!(s2 > 0.0f)) return false;
  const float along = std::abs(d.dot(sight)) / std::sqrt(s2);
  const float across = std::sqrt(std::max(0.0f, d.dot(d) - along * along));
  return along > tan_incidence * across + window;
}

/// Whether two valid neighbouring points are on one side of a depth edge:
/// neither lies further than the window off the other's tangent plane. That
/// is small along any surface, even one seen at a grazing angle, and large
/// into what lies behind a silhouette for the point that faces the camera.
/// With `tan_incidence` finite, the step must also not be steep (steepStep).
inline bool depthContinuous(const cv::Vec3f& x1, const cv::Vec3f& n1, const cv::Vec3f& x2, const cv::Vec3f& n2,
                            float depth_step, float tan_incidence = std::numeric_limits<float>::infinity()) {
  const cv::Vec3f d = x2 - x1;
  const float off = std::max(std::abs(d.dot(n1)), std::abs(d.dot(n2)));
  const float window = depthWindow(depth_step, 0.5f * (x1[2] + x2[2]));
  if (!(off < window)) return false;
  return !(tan_incidence < std::numeric_limits<float>::infinity() && steepStep(x1, x2, tan_incidence, window));
}

/// Whether the surface bends by more than `cos_crease` between two valid
/// points. A convex bend (normals diverging along x1 -> x2, as over a box's
/// edge) passes when `convex_passes` and x2 lies less than `convex_drop` off
/// x1's tangent plane: an edge, not the drop behind a silhouette.
inline bool isCrease(const cv::Vec3f& x1, const cv::Vec3f& n1, const cv::Vec3f& x2, const cv::Vec3f& n2,
                     float cos_crease, bool convex_passes, float convex_drop = std::numeric_limits<float>::infinity()) {
  if (n1.dot(n2) > cos_crease) return false;
  if (!convex_passes) return true;
  const cv::Vec3f d = x2 - x1;
  return !(d.dot(n2 - n1) > 0.0f && std::abs(d.dot(n1)) < convex_drop);
}

/// Whether a point (camera frame, z <= 0 = invalid) and its normal (NaN = invalid) are measured.
inline bool validPoint(const cv::Vec3f& x, const cv::Vec3f& n) { return x[2] > 0.0f && !std::isnan(n[0]); }

/// Whether two neighbouring points (camera frame, z <= 0 = invalid) with
/// normals facing the camera (NaN = invalid) lie on one continuous surface:
/// neither lies further than the window off the other's tangent plane, and
/// the surface does not bend by more than `cos_crease` between them (a
/// convex bend passes when `convex_passes`).
inline bool sameSurface(const cv::Vec3f& x1, const cv::Vec3f& n1, const cv::Vec3f& x2, const cv::Vec3f& n2,
                        float depth_step, float cos_crease, bool convex_passes,
                        float tan_incidence = std::numeric_limits<float>::infinity()) {
  if (!validPoint(x1, n1) || !validPoint(x2, n2)) return false;
  return depthContinuous(x1, n1, x2, n2, depth_step, tan_incidence) &&
         !isCrease(x1, n1, x2, n2, cos_crease, convex_passes);
}

/// The soft mask (CV_8UC1, round(255 p)) with its outline moved to the
/// geometry: binary mask = bytes above `mask_threshold` (a probability);
/// `vertex` CV_32FC3 camera-frame points (NaN x or z <= 0 = invalid),
/// `normal` CV_32FC3 (NaN = invalid). Returns the mask unchanged when
/// `config.enabled` is false or the binary mask is empty.
cv::Mat geometricOutline(const cv::Mat& soft_mask, double mask_threshold, const cv::Mat& vertex,
                         const cv::Mat& normal, const GeometricOutlineConfig& config);

/// The surface the outline follows, in the camera frame, within `region`
/// of the image; everywhere else it is invalid (z = 0). Reused from frame to
/// frame, so that only the region is written.
struct SurfaceImage {
  cv::Mat vertex;  ///< CV_32FC3
  cv::Mat normal;  ///< CV_32FC3, facing the camera
  cv::Rect region;
};

/// Fills `surface` inside `region` at `camera_to_world`: at pixels of the
/// point index map, its surfel's position and normal (fused over many frames,
/// so far less noisy than one depth image); at the others, and where the
/// surfel's depth differs from the frame's by more than `occlusion_margin`
/// (metres at 1 m, times z^2 beyond: a surfel behind the surface seen through
/// a gap of the index map), the frame's own `frame_vertex` / `frame_normal`.
void surfaceGeometry(const map::SurfelMap& map, const map::RenderedModel& index_map, const Pose& camera_to_world,
                     const cv::Mat& frame_vertex, const cv::Mat& frame_normal, float occlusion_margin,
                     const cv::Rect& region, SurfaceImage& surface);

/// The part of the image that outlining these soft masks reads: their binary
/// masks' boxes, widened by what growth and the crease test reach.
cv::Rect outlineRegion(const std::vector<cv::Mat>& soft_masks, double mask_threshold,
                       const GeometricOutlineConfig& config);

}  // namespace instamap::semantics
