#pragma once
/// Reprojected masks checked against what each frame measured (issue 10).
///
/// A mask rendered from the map labels a pixel with the nearest disc that
/// covers it. At an object's silhouette the discs overhang by up to their
/// radius (about 1.4 pixels of the view they were measured from), over what
/// lies behind: the frame's own depth there shows the table 10 cm farther,
/// not the object. The gate gives such a pixel the label of the rendered
/// surface at the depth the frame measured there: the nearest pixel within
/// `radius_px` whose rendered depth agrees with it (0 if none). So a mask
/// labels the surfaces the frame saw, as the map knows them.
///
/// Overhang can only happen where the frame's depth jumps, so a frame keeps
/// its measured depth only there (`DepthEdges`): in bands `radius_px` wide
/// around its depth edges, as runs of pixels in the sensor's own units. About
/// 8 % of a 640x480 frame in 2.5 bytes a pixel, so a whole sequence's records
/// fit in memory until the masks are rendered from the final map.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

#include <opencv2/core.hpp>

#include "instamap/core/depth_noise.hpp"

namespace instamap::semantics {

struct MaskDepthGateConfig {
  bool enabled = true;   ///< false: masks are the plain reprojection (the paper's)
  int radius_px = 2;     ///< how far the overhang may reach, and where a pixel's own surface is looked for (1..8)
  /// Two depths agree within this many standard deviations of the sensor's
  /// axial noise, sigma(z) = 0.0012 + 0.0019 (z - 0.4)^2 metres (Nguyen et
  /// al. 2012, the Kinect model the simulated sensor uses too).
  double depth_sigmas = 3.0;
  /// A frame keeps its depth within radius_px of a depth edge: a hole at
  /// least two pixels wide, or where the inverse depth bends by more than this
  /// many sigma (second difference along a row or a column, in depth units:
  /// z^2 |w(u-1) - 2 w(u) + w(u+1)|, w = 1/z). A plane is affine in 1/z, so a
  /// table seen at a grazing angle is no edge; on the bilateral-filtered
  /// depth, noise passes it less than once in 10^4 tests.
  double edge_sigmas = 6.0;
  /// The depth edges' inverse depth and seeds in SIMD lanes (false: the
  /// scalar reference; the same edges either way).
  bool simd = true;
};

using instamap::axialDepthSigma;  // core/depth_noise.hpp

/// Whether a rendered depth and a measured one (metres, both > 0) are the same surface.
inline bool depthsAgree(float rendered, float measured, float sigmas) {
  return std::abs(measured - rendered) <= sigmas * axialDepthSigma<float>(measured);
}

/// A frame's measured depth at the pixels near a depth edge: runs of
/// consecutive measured pixels within one image row.
struct DepthEdges {
  int width = 0, height = 0;
  float metres_per_unit = 0.0f;            ///< the sensor's depth unit
  std::vector<std::uint32_t> run_start;    ///< row-major index of each run's first pixel, increasing
  std::vector<std::uint16_t> run_length;   ///< pixels in each run
  std::vector<std::uint16_t> depth;        ///< every recorded pixel's depth in sensor units (> 0), run after run

  std::size_t pixels() const { return depth.size(); }
  std::size_t bytes() const {
    return run_start.capacity() * sizeof(std::uint32_t) + run_length.capacity() * sizeof(std::uint16_t) +
           depth.capacity() * sizeof(std::uint16_t);
  }
  /// Calls f(pixel index, metres) for every recorded pixel, in row order.
  template <class F>
  void forEach(F&& f) const {
    std::size_t k = 0;
    for (std::size_t r = 0; r < run_start.size(); ++r)
      for (std::uint32_t j = 0; j < run_length[r]; ++j, ++k) f(run_start[r] + j, metres_per_unit * static_cast<float>(depth[k]));
  }
};

/// The pixels of `depth` (CV_16U, `units_per_metre`, 0 = none) within
/// config.radius_px (Chebyshev) of a depth edge of `smooth` (CV_32F metres,
/// 0 = none: the same depth, or a filtered one, see edge_sigmas), with
/// `depth`'s values.
DepthEdges recordDepthEdges(const cv::Mat& depth, double units_per_metre, const cv::Mat& smooth,
                            const MaskDepthGateConfig& config);

/// The depth-edge seeds that recordDepthEdges widens by radius_px (CV_8U,
/// 1 = seed): pixels of `smooth` (CV_32F metres, 0 = none) with depth where
/// 1/z bends by more than edge_sigmas (see MaskDepthGateConfig) along the
/// row or the column, or beside a hole at least two pixels wide (holes of one
/// pixel are bridged). `simd`: the lanes decide the inner pixels whose four
/// neighbours are measured (false: the scalar reference; the same seeds).
cv::Mat depthEdgeSeeds(const cv::Mat& smooth, double edge_sigmas, bool simd = true);

/// Relabels `mask` (CV_16U, rendered with `rendered_depth`, CV_32F, 0 =
/// empty) at the recorded pixels where the rendered surface is not the one
/// measured: each takes the label of the nearest pixel within radius_px
/// (ties: first in row order) whose rendered depth agrees with the measured
/// depth, or 0. Labels are read from the mask as rendered. Returns the number
/// of pixels whose label changed.
std::size_t gateMaskByDepth(cv::Mat& mask, const cv::Mat& rendered_depth, const DepthEdges& edges,
                            const MaskDepthGateConfig& config);

}  // namespace instamap::semantics
