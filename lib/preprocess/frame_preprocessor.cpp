#include "instamap/preprocess/frame_preprocessor.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include <opencv2/imgproc.hpp>

#include "instamap/util/simd.hpp"
#include "../util/row_chunks.hpp"
#include "bilateral_kernel.hpp"
#include "pyramid_kernel.hpp"

namespace instamap::preprocess {
namespace {

const float kNaN = std::numeric_limits<float>::quiet_NaN();

}  // namespace

float bilateralDepthAt(const cv::Mat& depth, int u, int v, int radius, float inv_2ss, float inv_2sd) {
  const float d0 = depth.at<float>(v, u);
  if (d0 <= 0.0f) return 0.0f;
  float sum = 0.0f, wsum = 0.0f;
  const int v0 = std::max(0, v - radius), v1 = std::min(depth.rows - 1, v + radius);
  const int u0 = std::max(0, u - radius), u1 = std::min(depth.cols - 1, u + radius);
  for (int y = v0; y <= v1; ++y) {
    const float* row = depth.ptr<float>(y);
    for (int x = u0; x <= u1; ++x) {
      const float d = row[x];
      if (d <= 0.0f) continue;
      const float ds = static_cast<float>((x - u) * (x - u) + (y - v) * (y - v));
      const float dr = (1.0f / d - 1.0f / d0) * d0 * d0;  // ~ d - d0, symmetric in inverse depth
      const float w = std::exp(-ds * inv_2ss - dr * dr * inv_2sd);
      sum += w / d;
      wsum += w;
    }
  }
  // Inverse depth is affine in pixel coordinates over a plane, so its
  // symmetric average leaves planes where they are (averaging depth would
  // bias slanted surfaces, e.g. a floor at grazing angles).
  return wsum / sum;  // wsum >= 1 (the centre)
}

cv::Vec3f normalAt(const cv::Mat& vertex, int u, int v) {
  if (u < 1 || v < 1 || u >= vertex.cols - 1 || v >= vertex.rows - 1) return {kNaN, kNaN, kNaN};
  const cv::Vec3f& l = vertex.at<cv::Vec3f>(v, u - 1);
  const cv::Vec3f& r = vertex.at<cv::Vec3f>(v, u + 1);
  const cv::Vec3f& t = vertex.at<cv::Vec3f>(v - 1, u);
  const cv::Vec3f& b = vertex.at<cv::Vec3f>(v + 1, u);
  if (std::isnan(l[0]) || std::isnan(r[0]) || std::isnan(t[0]) || std::isnan(b[0])) return {kNaN, kNaN, kNaN};
  // In float, operation by operation as the SIMD rows (pyramid_simd.cpp) compute them.
  const cv::Vec3f n = (r - l).cross(b - t);
  const float len = std::sqrt((n[0] * n[0] + n[1] * n[1]) + n[2] * n[2]);
  if (!(len > 0.0f)) return {kNaN, kNaN, kNaN};
  const float inv = 1.0f / len;
  cv::Vec3f nn(n[0] * inv, n[1] * inv, n[2] * inv);
  const cv::Vec3f& p = vertex.at<cv::Vec3f>(v, u);
  if ((nn[0] * p[0] + nn[1] * p[1]) + nn[2] * p[2] > 0.0f) nn = -nn;  // face the camera
  return nn;
}

cv::Mat depthToMetres(const cv::Mat& raw, double units_per_metre, double min_depth, double max_depth) {
  cv::Mat out(raw.size(), CV_32F);
  const float scale = static_cast<float>(1.0 / units_per_metre), lo = static_cast<float>(min_depth),
              hi = static_cast<float>(max_depth);
#pragma omp parallel for
  for (int v = 0; v < raw.rows; ++v) {
    const auto* in = raw.ptr<std::uint16_t>(v);
    float* o = out.ptr<float>(v);
    for (int u = 0; u < raw.cols; ++u) {
      const float d = static_cast<float>(in[u]) * scale;
      o[u] = (d >= lo && d <= hi) ? d : 0.0f;
    }
  }
  return out;
}

cv::Mat bilateralFilterDepth(const cv::Mat& depth, const PreprocessConfig& c) {
  CV_Assert(depth.type() == CV_32F);
  cv::Mat out(depth.size(), CV_32F);
  const float inv_2ss = static_cast<float>(1.0 / (2 * c.bilateral_sigma_space * c.bilateral_sigma_space));
  const float inv_2sd = static_cast<float>(1.0 / (2 * c.bilateral_sigma_depth * c.bilateral_sigma_depth));
  const int R = c.bilateral_radius, side = 2 * R + 1;
  // Spatial weights are the same for every pixel: one table.
  std::vector<float> spatial(static_cast<std::size_t>(side * side));
  for (int y = -R; y <= R; ++y)
    for (int x = -R; x <= R; ++x)
      spatial[static_cast<std::size_t>((y + R) * side + x + R)] = std::exp(-static_cast<float>(x * x + y * y) * inv_2ss);
  // SIMD rows read inverse depth, computed once per pixel instead of once per tap.
  const bool vectorised = c.simd && simd::enabled() && depth.isContinuous();
  cv::Mat inv;
  if (vectorised) {
    inv.create(depth.size(), CV_32F);
#pragma omp parallel for schedule(static)
    for (int v = 0; v < depth.rows; ++v) detail::inverseDepthSimd(depth.ptr<float>(v), depth.cols, inv.ptr<float>(v));
  }
#pragma omp parallel for schedule(static)
  for (int v = 0; v < depth.rows; ++v) {
    float* o = out.ptr<float>(v);
    const bool inner_row = v >= R && v < depth.rows - R;
    const int done = vectorised && inner_row
                         ? detail::bilateralRowSimd(depth.ptr<float>(), inv.ptr<float>(), depth.cols, v, R, spatial.data(), inv_2sd, o)
                         : 0;
    for (int u = 0; u < depth.cols; ++u) {
      if (u >= R && u < R + done) continue;  // filtered by the SIMD row
      const float d0 = depth.at<float>(v, u);
      if (!inner_row || u < R || u >= depth.cols - R || d0 <= 0.0f) {
        o[u] = bilateralDepthAt(depth, u, v, R, inv_2ss, inv_2sd);  // borders and invalid centres
        continue;
      }
      float sum = 0.0f, wsum = 0.0f;
      const float inv0 = 1.0f / d0, scale = d0 * d0;
      for (int y = -R; y <= R; ++y) {
        const float* row = depth.ptr<float>(v + y) + u;
        const float* sw = &spatial[static_cast<std::size_t>((y + R) * side + R)];
        for (int x = -R; x <= R; ++x) {
          const float d = row[x];
          if (d <= 0.0f) continue;
          const float id = 1.0f / d, dr = (id - inv0) * scale;
          const float w = sw[x] * std::exp(-dr * dr * inv_2sd);
          sum += w * id;
          wsum += w;
        }
      }
      o[u] = wsum / sum;  // inverse-depth average, as bilateralDepthAt
    }
  }
  return out;
}

cv::Mat downsampleDepth(const cv::Mat& depth, float gate) {
  cv::Mat out(depth.rows / 2, depth.cols / 2, CV_32F);
#pragma omp parallel for
  for (int v = 0; v < out.rows; ++v) {
    for (int u = 0; u < out.cols; ++u) {
      float ref = 0.0f, sum = 0.0f;
      int n = 0;
      for (int k = 0; k < 4; ++k) {
        const float d = depth.at<float>(2 * v + k / 2, 2 * u + k % 2);
        if (d <= 0.0f) continue;
        if (ref == 0.0f) ref = d;
        if (std::abs(d - ref) > gate) continue;
        sum += d;
        ++n;
      }
      out.at<float>(v, u) = n ? sum / static_cast<float>(n) : 0.0f;
    }
  }
  return out;
}

cv::Mat vertexMap(const cv::Mat& depth, const Intrinsics& K, bool simd) {
  cv::Mat out(depth.size(), CV_32FC3);
  const float fx = static_cast<float>(K.fx), fy = static_cast<float>(K.fy), cx = static_cast<float>(K.cx),
              cy = static_cast<float>(K.cy);
  const bool vectorised = simd && simd::enabled();
#pragma omp parallel for
  for (int v = 0; v < depth.rows; ++v) {
    const float* d = depth.ptr<float>(v);
    auto* o = out.ptr<cv::Vec3f>(v);
    const int done = vectorised ? detail::vertexRowSimd(d, depth.cols, v, fx, fy, cx, cy, o[0].val) : 0;
    for (int u = done; u < depth.cols; ++u) {  // the reference (the whole row, or the SIMD row's tail)
      const float z = d[u];
      o[u] = z > 0.0f ? cv::Vec3f((static_cast<float>(u) - cx) * z / fx, (static_cast<float>(v) - cy) * z / fy, z)
                      : cv::Vec3f(kNaN, kNaN, kNaN);
    }
  }
  return out;
}

cv::Mat normalMap(const cv::Mat& vertex, bool simd) {
  cv::Mat out(vertex.size(), CV_32FC3);
  const bool vectorised = simd && simd::enabled() && vertex.isContinuous();
  const int W = vertex.cols, H = vertex.rows;
#pragma omp parallel for
  for (int v = 0; v < H; ++v) {
    auto* o = out.ptr<cv::Vec3f>(v);
    const int done = vectorised && v >= 1 && v < H - 1
                         ? detail::normalRowSimd(vertex.ptr<cv::Vec3f>(v - 1)[0].val, vertex.ptr<cv::Vec3f>(v)[0].val,
                                                 vertex.ptr<cv::Vec3f>(v + 1)[0].val, W, o[0].val)
                         : 0;
    for (int u = 0; u < W; ++u) {
      if (u >= 1 && u < 1 + done) continue;  // computed by the SIMD row
      o[u] = normalAt(vertex, u, v);
    }
  }
  return out;
}

void gradients(const cv::Mat& I, cv::Mat& gx, cv::Mat& gy) {
  // Zero on the border, central differences inside; each row written once,
  // in parallel (no serial clearing pass first). New buffers, as before:
  // the caller's old ones may be shared.
  gx = cv::Mat(I.size(), CV_32F);
  gy = cv::Mat(I.size(), CV_32F);
  const int H = I.rows, W = I.cols;
#pragma omp parallel for schedule(static, util::kRowChunk)
  for (int v = 0; v < H; ++v) {
    float* ox = gx.ptr<float>(v);
    float* oy = gy.ptr<float>(v);
    if (v == 0 || v == H - 1) {
      std::fill_n(ox, W, 0.0f);
      std::fill_n(oy, W, 0.0f);
      continue;
    }
    const float* r = I.ptr<float>(v);
    const float* up = I.ptr<float>(v - 1);
    const float* dn = I.ptr<float>(v + 1);
    ox[0] = oy[0] = 0.0f;
    for (int u = 1; u < W - 1; ++u) {
      ox[u] = 0.5f * (r[u + 1] - r[u - 1]);
      oy[u] = 0.5f * (dn[u] - up[u]);
    }
    if (W > 1) ox[W - 1] = oy[W - 1] = 0.0f;
  }
}

FramePreprocessor::FramePreprocessor(const PreprocessConfig& config, const Intrinsics& K, double depth_units_per_metre)
    : config_(config), K_(K), depth_scale_(depth_units_per_metre) {}

FramePyramid FramePreprocessor::process(const cv::Mat& rgb, const cv::Mat& depth) const {
  FramePyramid f;
  f.colour = rgb;
  f.raw_depth = depthToMetres(depth, depth_scale_, config_.min_depth, config_.max_depth);
  cv::Mat intensity(rgb.size(), CV_32F);
#pragma omp parallel for
  for (int v = 0; v < rgb.rows; ++v) {
    const auto* c = rgb.ptr<cv::Vec3b>(v);
    float* o = intensity.ptr<float>(v);
    for (int u = 0; u < rgb.cols; ++u) o[u] = luma(c[u]);
  }
  // Normals from the bilateral-filtered depth (smooth); vertices from the
  // raw depth, whose noise is zero-mean, while the filter blends depths
  // across edges and would bias ICP (measured: mm on noise-free frames).
  cv::Mat filtered = bilateralFilterDepth(f.raw_depth, config_), raw = f.raw_depth;
  f.filtered_depth = filtered;
  const auto gate = static_cast<float>(config_.pyramid_depth_gate);
  for (int l = 0; l < kLevels; ++l) {
    Level& L = f.levels[static_cast<std::size_t>(l)];
    L.K = K_.scaled(l);
    if (l > 0) {
      filtered = downsampleDepth(filtered, gate);
      raw = downsampleDepth(raw, gate);
      // 2x2 mean, like the depth: keeps pixel centres where Intrinsics::scaled puts them.
      cv::resize(intensity, intensity, cv::Size(intensity.cols / 2, intensity.rows / 2), 0, 0, cv::INTER_AREA);
    }
    L.depth = raw;
    L.intensity = intensity;
    const bool simd = config_.simd;
    L.vertex = vertexMap(raw, L.K, simd);
    L.normal = normalMap(vertexMap(filtered, L.K, simd), simd);
    gradients(intensity, L.grad_x, L.grad_y);
  }
  return f;
}

}  // namespace instamap::preprocess
