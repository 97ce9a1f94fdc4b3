#include "instamap/synth/renderer.hpp"

#include <cmath>
#include <random>

#include <opencv2/imgproc.hpp>

namespace instamap::synth {

std::uint64_t mixSeed(std::uint64_t a, std::uint64_t b, std::uint64_t c) {
  auto split = [](std::uint64_t x) {
    x += 0x9E3779B97F4A7C15ull;
    x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
    x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
    return x ^ (x >> 31);
  };
  return split(split(split(a) ^ b) ^ c);
}

RenderedFrame render(const Scene& scene, const Pose& T_wc, const RenderConfig& cfg, std::uint64_t seed) {
  RenderedFrame out;
  out.rgb.create(cfg.height, cfg.width, CV_8UC3);
  out.depth.create(cfg.height, cfg.width, CV_16UC1);
  out.labels.create(cfg.height, cfg.width, CV_16UC1);
  out.depth_true.create(cfg.height, cfg.width, CV_32FC1);
  const Eigen::Matrix3d R = T_wc.linear();
  const Eigen::Vector3d origin = T_wc.translation();
  cv::Mat colour_f(cfg.height, cfg.width, CV_32FC3);

#pragma omp parallel for schedule(dynamic, 8)
  for (int v = 0; v < cfg.height; ++v) {
    // One generator per row: identical output whatever the thread count.
    std::mt19937_64 rng(mixSeed(seed, static_cast<std::uint64_t>(v), 0x5eed));
    auto* rgb = colour_f.ptr<cv::Vec3f>(v);
    auto* depth = out.depth.ptr<std::uint16_t>(v);
    auto* label = out.labels.ptr<std::uint16_t>(v);
    auto* dtrue = out.depth_true.ptr<float>(v);
    for (int u = 0; u < cfg.width; ++u) {
      const Eigen::Vector3d ray_c((u - cfg.K.cx) / cfg.K.fx, (v - cfg.K.cy) / cfg.K.fy, 1.0);
      const Eigen::Vector3d dir = (R * ray_c).normalized();
      Hit hit;
      if (!scene.cast(origin, dir, hit)) {
        rgb[u] = cv::Vec3f(0, 0, 0);
        depth[u] = 0;
        label[u] = 0;
        dtrue[u] = 0.0f;
        continue;
      }
      const Eigen::Vector3d p = origin + hit.t * dir;
      const double z = hit.t / ray_c.norm();  // depth along the optical axis
      const Eigen::Vector3f c = scene.shade(hit, p) * 255.0f;
      label[u] = static_cast<std::uint16_t>(scene.primitives[static_cast<std::size_t>(hit.primitive)].instance);
      dtrue[u] = static_cast<float>(z);
      double zm = z;
      if (cfg.noise) zm = noisyDepth(cfg.kinect, z, std::abs(hit.normal.dot(dir)), rng);
      depth[u] = quantiseDepth(zm, cfg.depth_units_per_metre);
      rgb[u] = cv::Vec3f(c.z(), c.y(), c.x());  // BGR
    }
  }
  if (cfg.optics_blur_sigma > 0.0) {
    cv::GaussianBlur(colour_f, colour_f, cv::Size(0, 0), cfg.optics_blur_sigma);
  }
  if (cfg.noise && cfg.kinect.colour_sigma > 0.0) {
    // Sensor noise comes after the optics.
#pragma omp parallel for
    for (int v = 0; v < cfg.height; ++v) {
      std::mt19937_64 rng(mixSeed(seed, static_cast<std::uint64_t>(v), 0xc0102));
      std::normal_distribution<float> noise(0.0f, static_cast<float>(cfg.kinect.colour_sigma));
      auto* rgb = colour_f.ptr<cv::Vec3f>(v);
      for (int u = 0; u < cfg.width; ++u)
        for (int k = 0; k < 3; ++k) rgb[u][k] += noise(rng);
    }
  }
  colour_f.convertTo(out.rgb, CV_8UC3);  // rounds and saturates
  return out;
}

}  // namespace instamap::synth
