#pragma once
/// Model prediction: renders surfels from a pose into vertex, normal, colour,
/// surfel-index and instance-label maps, with a z-buffer and disc coverage.
/// Only surfels in cells the frustum can see are touched.
#include <array>
#include <atomic>
#include <cstdint>
#include <memory>
#include <vector>

#include <opencv2/core.hpp>

#include "instamap/core/camera.hpp"
#include "instamap/core/pose.hpp"
#include "instamap/map/surfel_map.hpp"
#include "instamap/preprocess/frame_preprocessor.hpp"

namespace instamap::map {

struct RenderConfig {
  double near = 0.2;            ///< metres
  double far = 4.0;             ///< metres; culling distance
  int max_splat_radius_px = 6;  ///< clamp of a disc's projected radius at level 0
  bool simd = true;             ///< the discs' projection and pixels and the point index maps' centre projections in SIMD lanes (false: the scalar references)
};

enum class SurfelFilter {
  StableActive,  ///< model prediction for tracking
  Active,        ///< fusion association (stable and unstable)
  StableInactive,  ///< loop closure: stable surfels outside the active window
  Stable,        ///< the confirmed map (exported masks): stable surfels, active or not
  All            ///< everything (e.g. relocalisation, which needs every surface it can get)
};

/// Depth along the ray through pixel (u, v) where it meets the disc (camera
/// frame, ray (x, y, 1)); negative when the ray misses the disc or the disc
/// faces away from the camera.
inline float rayDiscDepth(float x, float y, const Eigen::Vector3f& centre, const Eigen::Vector3f& n, float radius) {
  // Written out operation by operation, in the order the SIMD splat
  // (splat_simd.cpp) evaluates it, so that both give the same bits.
  const float nd = n.x() * x + n.y() * y + n.z();
  const float np = n.x() * centre.x() + n.y() * centre.y() + n.z() * centre.z();
  if (np >= 0.0f || nd > -1e-4f) return -1.0f;  // back-facing or grazing
  const float t = np / nd;
  const float hx = t * x - centre.x(), hy = t * y - centre.y(), hz = t - centre.z();
  return hx * hx + hy * hy + hz * hz <= radius * radius ? t : -1.0f;
}

struct ModelLevel {
  cv::Mat vertex;     ///< CV_32FC3 world frame, NaN x = empty
  cv::Mat normal;     ///< CV_32FC3 world frame
  cv::Mat intensity;  ///< CV_32F [0, 1]
  cv::Mat grad_x, grad_y;
  cv::Mat depth;      ///< CV_32F camera-frame z, 0 = empty
};

struct RenderedModel {
  Pose pose = Pose::Identity();  ///< camera-to-world pose rendered from
  cv::Mat index;     ///< CV_32S surfel index, -1 = empty (level 0)
  cv::Mat instance;  ///< CV_32S instance label (level 0)
  cv::Mat colour;    ///< CV_8UC3 BGR (level 0)
  cv::Mat centre_px; ///< CV_32FC2 sub-pixel projection of the indexed surfel's centre (point index maps only)
  cv::Mat confidence; ///< CV_32F the indexed surfel's confidence (point index maps only; 0 = empty)
  std::array<ModelLevel, preprocess::kLevels> levels;
  std::size_t surfels_considered = 0;  ///< after culling
  /// renderPoints(..., hidden_every > 0) only: the drawn surfels (of the
  /// frame's share of slots) that lost their pixel to a nearer one, as
  /// pixel << 32 | slot, in no particular order. The surfel at `index` there
  /// is the one in front of it.
  std::vector<std::uint64_t> hidden;
};

class SplatRenderer {
public:
  SplatRenderer(const RenderConfig& config, const Intrinsics& K, int width, int height);

  /// Renders discs at level 0 (and, with pyramid, subsamples levels 1..2
  /// with intensity gradients, as tracking needs). With an occluder (a
  /// CV_32F depth image at the render size, 0 = unknown), pixels whose
  /// rendered depth lies more than occluder_margin behind it are left empty:
  /// surfaces the camera cannot see there (loop closure renders the
  /// inactive map behind the measured frame).
  RenderedModel render(const SurfelMap& map, const Pose& camera_to_world, SurfelFilter filter, int now,
                       bool pyramid, const cv::Mat* occluder = nullptr, float occluder_margin = 0.0f) const;

  /// Index map for fusion: each surfel at the one pixel its centre projects
  /// to (nearest wins), so that neighbouring pixels can find their own surfel.
  /// Fills index, centre_px, confidence, levels[0].depth (the surfel centre's
  /// z) and levels[0].normal (world frame) only, so that fusion reads its
  /// 3x3 windows from these planes instead of from scattered surfels.
  /// With hidden_every = k > 0, also lists the surfels that the nearest one
  /// of their pixel hides (RenderedModel::hidden), among the slots i with
  /// i % k == now % k: each surfel every k-th frame, a share per frame.
  /// Fusion merges redundant layers from it.
  RenderedModel renderPoints(const SurfelMap& map, const Pose& camera_to_world, SurfelFilter filter, int now,
                             int hidden_every = 0) const;

  /// The index planes of renderPoints() for two filters at once (one cull,
  /// one pass over the surfels; each CV_32S, -1 where empty): what the loop
  /// closure's merge step compares, at half the cost of two renderPoints().
  std::array<cv::Mat, 2> renderPointIndices(const SurfelMap& map, const Pose& camera_to_world, SurfelFilter first,
                                            SurfelFilter second, int now) const;

  const Intrinsics& intrinsics() const { return K_; }
  int width() const { return width_; }
  int height() const { return height_; }

private:
  void cull(const SurfelMap& map, const Pose& camera_to_world, RenderedModel& out) const;
  /// Depth buffer k (width x height keys), allocated once and kept.
  std::uint64_t* zbuffer(std::size_t k) const;
  RenderConfig config_;
  Intrinsics K_;
  int width_, height_;
  /// One depth buffer per thread (and per filter): each thread keeps the
  /// nearest key of the discs it draws with plain stores, and the buffers
  /// are then merged by a per-pixel minimum. The minimum does not depend on
  /// the order, so this gives what one buffer with atomic minima gives,
  /// without a locked compare-exchange per drawn pixel.
  mutable std::vector<std::unique_ptr<std::uint64_t[]>> zbuffers_;
  mutable std::vector<std::uint32_t> candidates_;
  mutable std::vector<std::vector<std::uint64_t>> drawn_;  ///< renderPoints(hidden_every > 0): each thread's drawn surfels (pixel << 32 | slot)
  mutable std::vector<std::vector<std::uint64_t>> marks_;  ///< cull(): a bit per slot and thread, to put candidates_ in memory order
  mutable std::vector<std::size_t> mark_counts_;            ///< cull(): candidates before each thread's range of words
  std::vector<float> ray_x_, ray_y_;  ///< (x - cx) / fx per column, (y - cy) / fy per row
};

}  // namespace instamap::map
