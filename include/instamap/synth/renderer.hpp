#pragma once
/// Ray-cast RGB-D rendering of a Scene, parallel over pixels.
#include <cstdint>

#include <opencv2/core.hpp>

#include "instamap/core/camera.hpp"
#include "instamap/core/pose.hpp"
#include "instamap/synth/scene.hpp"
#include "instamap/synth/sensor_noise.hpp"

namespace instamap::synth {

struct RenderedFrame {
  cv::Mat rgb;     ///< CV_8UC3 BGR
  cv::Mat depth;   ///< CV_16UC1, sensor units
  cv::Mat labels;  ///< CV_16UC1 instance ids (of the noiseless scene)
  cv::Mat depth_true;  ///< CV_32FC1 metres, noiseless (0 = no hit)
};

struct RenderConfig {
  int width = 640;
  int height = 480;
  Intrinsics K;
  double depth_units_per_metre = 5000.0;
  bool noise = true;
  KinectNoiseConfig kinect;
  double optics_blur_sigma = 0.6;  ///< Gaussian blur of colour (lens), pixels; 0 = off
};

/// Renders the scene from a camera-to-world pose. `seed` makes the noise
/// deterministic (independent of the thread count).
RenderedFrame render(const Scene& scene, const Pose& camera_to_world, const RenderConfig& config,
                     std::uint64_t seed);

/// Mixes integers into one well-spread 64-bit seed.
std::uint64_t mixSeed(std::uint64_t a, std::uint64_t b, std::uint64_t c = 0);

}  // namespace instamap::synth
