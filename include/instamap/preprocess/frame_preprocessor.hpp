#pragma once
/// Turns a raw RGB-D frame into what tracking and fusion use: metric depth
/// (raw, for fusion), a 3-level pyramid of vertex maps (raw depth) and normal
/// maps (bilateral-filtered depth), and an intensity pyramid with gradients.
#include <array>
#include <cstdint>

#include <opencv2/core.hpp>

#include "instamap/core/camera.hpp"

namespace instamap::preprocess {

struct PreprocessConfig {
  double min_depth = 0.3;            ///< metres; closer is invalid
  double max_depth = 3.0;            ///< metres; farther is invalid (depth cutoff)
  int bilateral_radius = 2;          ///< half window (pixels) at level 0
  double bilateral_sigma_space = 4.5;  ///< pixels
  double bilateral_sigma_depth = 0.03; ///< metres
  double pyramid_depth_gate = 0.03;  ///< metres: 2x2 block members farther than this from the first valid one are dropped
  int levels = 3;                    ///< pyramid levels (fixed at 3 by the tracker)
  bool simd = true;                  ///< SIMD bilateral filter rows and pyramid vertex/normal maps (false: the scalar references)
};

constexpr int kLevels = 3;

struct Level {
  Intrinsics K;
  cv::Mat depth;      ///< CV_32F metres (raw, block-averaged), 0 = invalid
  cv::Mat vertex;     ///< CV_32FC3 camera frame from the raw depth, NaN x = invalid
  cv::Mat normal;     ///< CV_32FC3 camera frame from the filtered depth, facing the camera, NaN x = invalid
  cv::Mat intensity;  ///< CV_32F in [0, 1]
  cv::Mat grad_x, grad_y;  ///< CV_32F, d intensity / d pixel
};

struct FramePyramid {
  cv::Mat raw_depth;  ///< CV_32F metres, unfiltered, range-gated (fusion input)
  cv::Mat filtered_depth;  ///< CV_32F metres, bilateral-filtered raw_depth (level 0; the normals' source)
  cv::Mat colour;     ///< CV_8UC3 BGR
  std::array<Level, kLevels> levels;
};

// ---- per-pixel kernels (pure) ----------------------------------------------

/// Bilateral-filtered depth at (u, v) of a CV_32F metric depth image; 0 when
/// the centre is invalid. Invalid neighbours are ignored. Averages inverse
/// depth (with range weights on depth), which is exact on planes.
float bilateralDepthAt(const cv::Mat& depth, int u, int v, int radius, float inv_2ss, float inv_2sd);

/// Normal at (u, v) from the cross product of central differences of the
/// vertex map, oriented towards the camera; NaN when a neighbour is invalid.
cv::Vec3f normalAt(const cv::Mat& vertex, int u, int v);

/// Luma in [0, 1] from 8-bit BGR (ITU-R BT.601 weights).
inline float luma(const cv::Vec3b& bgr) {
  return (0.114f * bgr[0] + 0.587f * bgr[1] + 0.299f * bgr[2]) * (1.0f / 255.0f);
}

// ---- whole images ----------------------------------------------------------

/// Raw depth (CV_16UC1, sensor units) to metres, invalid outside [min, max].
cv::Mat depthToMetres(const cv::Mat& raw, double units_per_metre, double min_depth, double max_depth);
cv::Mat bilateralFilterDepth(const cv::Mat& depth, const PreprocessConfig& config);
/// 2x2 block average of valid depths within the gate of the block's first valid one.
cv::Mat downsampleDepth(const cv::Mat& depth, float gate);
/// Vertices (CV_32FC3, camera frame, NaN where depth is invalid); `simd`
/// false: the scalar reference (also under INSTAMAP_SIMD=scalar).
cv::Mat vertexMap(const cv::Mat& depth, const Intrinsics& K, bool simd = true);
/// normalAt for every pixel; `simd` false: normalAt alone (inner pixels in
/// SIMD lanes otherwise, with the same bits).
cv::Mat normalMap(const cv::Mat& vertex, bool simd = true);
/// Central-difference gradients (half the difference of the neighbours).
void gradients(const cv::Mat& intensity, cv::Mat& gx, cv::Mat& gy);

class FramePreprocessor {
public:
  FramePreprocessor(const PreprocessConfig& config, const Intrinsics& K, double depth_units_per_metre);
  /// rgb CV_8UC3 and depth CV_16UC1 of the same size.
  FramePyramid process(const cv::Mat& rgb, const cv::Mat& depth) const;
  const PreprocessConfig& config() const { return config_; }

private:
  PreprocessConfig config_;
  Intrinsics K_;
  double depth_scale_;
};

}  // namespace instamap::preprocess
