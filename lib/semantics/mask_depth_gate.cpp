#include "instamap/semantics/mask_depth_gate.hpp"

#include <algorithm>
#include <utility>

#include <opencv2/imgproc.hpp>

#include "instamap/util/simd.hpp"
#include "../preprocess/bilateral_kernel.hpp"
#include "semantic_kernel.hpp"

namespace instamap::semantics {
namespace {

/// Offsets of a (2r + 1)^2 window, nearest first (ties in row order), without the centre.
std::vector<std::pair<int, int>> offsetsByDistance(int r) {
  std::vector<std::pair<int, int>> o;
  for (int dv = -r; dv <= r; ++dv)
    for (int du = -r; du <= r; ++du)
      if (du != 0 || dv != 0) o.emplace_back(du, dv);
  std::stable_sort(o.begin(), o.end(), [](const auto& a, const auto& b) {
    return a.first * a.first + a.second * a.second < b.first * b.first + b.second * b.second;
  });
  return o;
}

}  // namespace

cv::Mat depthEdgeSeeds(const cv::Mat& smooth, double edge_sigmas, bool simd) {
  CV_Assert(smooth.type() == CV_32F);
  const int W = smooth.cols, H = smooth.rows;
  const auto k = static_cast<float>(edge_sigmas);
  const bool vectorised = simd && simd::enabled();
  // Inverse depth, 0 where there is none.
  cv::Mat inv(H, W, CV_32F);
#pragma omp parallel for schedule(static)
  for (int v = 0; v < H; ++v) {
    const float* z = smooth.ptr<float>(v);
    float* w = inv.ptr<float>(v);
    if (vectorised) {
      preprocess::detail::inverseDepthSimd(z, W, w);
      continue;
    }
    for (int u = 0; u < W; ++u) w[u] = z[u] > 0.0f ? 1.0f / z[u] : 0.0f;
  }
  // Seeds: where 1/z bends, or beside a hole at least two pixels wide.
  // Smaller holes (a sensor's dropouts) are bridged: the second difference
  // takes the nearest valid pixel one or two steps away on either side.
  cv::Mat seed(H, W, CV_8U, cv::Scalar(0));
#pragma omp parallel for schedule(static)
  for (int v = 0; v < H; ++v) {
    const float* row[5];
    for (int d = -2; d <= 2; ++d) row[d + 2] = inv.ptr<float>(std::clamp(v + d, 0, H - 1));
    const float* w = row[2];
    const float* z = smooth.ptr<float>(v);
    std::uint8_t* s = seed.ptr<std::uint8_t>(v);
    const bool inner_v = v >= 2 && v < H - 2;
    // The lanes decide the inner pixels whose four neighbours are measured;
    // the loop below takes the rest (kSeedUndecided, the borders, the tail).
    const int lanes = vectorised && inner_v ? detail::depthEdgeSeedRowSimd(row[1], w, row[3], z, W, k, s) : 0;
    for (int u = 0; u < W; ++u) {
      if (u >= 2 && u < 2 + lanes && s[u] != detail::kSeedUndecided) continue;
      if (!(w[u] > 0.0f)) continue;
      const float limit = k * axialDepthSigma<float>(z[u]) * w[u] * w[u];
      const bool inner = inner_v && u >= 2 && u < W - 2;
      if (inner && w[u - 1] > 0.0f && w[u + 1] > 0.0f && row[1][u] > 0.0f && row[3][u] > 0.0f) {
        // The common case: all four neighbours measured.
        s[u] = std::abs(w[u - 1] - 2.0f * w[u] + w[u + 1]) > limit ||
               std::abs(row[1][u] - 2.0f * w[u] + row[3][u]) > limit;
        continue;
      }
      bool edge = false;
      // Along the row (axis 0) and the column (axis 1).
      for (int axis = 0; axis < 2 && !edge; ++axis) {
        float side[2] = {0.0f, 0.0f};
        int step[2] = {0, 0};
        bool outside = false;
        for (int dir = 0; dir < 2; ++dir) {
          const int sign = dir == 0 ? -1 : 1;
          for (int d = 1; d <= 2 && step[dir] == 0; ++d) {
            const int x = axis == 0 ? u + sign * d : u, y = axis == 0 ? v : v + sign * d;
            if (x < 0 || x >= W || y < 0 || y >= H) {
              outside = true;
              break;
            }
            const float q = axis == 0 ? w[x] : row[2 + sign * d][x];
            if (q > 0.0f) {
              side[dir] = q;
              step[dir] = d;
            }
          }
        }
        if (outside) continue;
        if (step[0] == 0 || step[1] == 0) {
          edge = true;  // a hole two pixels wide or more
        } else {
          const float bend =
              (side[0] - w[u]) / static_cast<float>(step[0]) + (side[1] - w[u]) / static_cast<float>(step[1]);
          edge = std::abs(bend) > limit;
        }
      }
      s[u] = edge ? 1 : 0;
    }
  }
  return seed;
}

DepthEdges recordDepthEdges(const cv::Mat& depth, double units_per_metre, const cv::Mat& smooth,
                            const MaskDepthGateConfig& config) {
  CV_Assert(depth.type() == CV_16U && smooth.type() == CV_32F && depth.size() == smooth.size() && units_per_metre > 0.0);
  DepthEdges e;
  e.width = depth.cols;
  e.height = depth.rows;
  e.metres_per_unit = static_cast<float>(1.0 / units_per_metre);
  const int W = depth.cols, H = depth.rows;
  const cv::Mat seed = depthEdgeSeeds(smooth, config.edge_sigmas, config.simd);
  const int r = std::max(1, config.radius_px);
  cv::Mat near_edge;
  cv::dilate(seed, near_edge, cv::getStructuringElement(cv::MORPH_RECT, cv::Size(2 * r + 1, 2 * r + 1)));
  for (int v = 0; v < H; ++v) {
    const std::uint16_t* z = depth.ptr<std::uint16_t>(v);
    const std::uint8_t* n = near_edge.ptr<std::uint8_t>(v);
    bool open = false;
    for (int u = 0; u < W; ++u) {
      if (n[u] == 0 || z[u] == 0) {
        open = false;
        continue;
      }
      if (!open || e.run_length.back() == 0xFFFF) {
        e.run_start.push_back(static_cast<std::uint32_t>(v * W + u));
        e.run_length.push_back(0);
        open = true;
      }
      ++e.run_length.back();
      e.depth.push_back(z[u]);
    }
  }
  e.run_start.shrink_to_fit();
  e.run_length.shrink_to_fit();
  e.depth.shrink_to_fit();
  return e;
}

std::size_t gateMaskByDepth(cv::Mat& mask, const cv::Mat& rendered_depth, const DepthEdges& edges,
                            const MaskDepthGateConfig& config) {
  CV_Assert(mask.type() == CV_16U && rendered_depth.type() == CV_32F && mask.size() == rendered_depth.size());
  if (edges.depth.empty()) return 0;
  CV_Assert(edges.width == mask.cols && edges.height == mask.rows);
  const auto sigmas = static_cast<float>(config.depth_sigmas);
  const auto offsets = offsetsByDistance(std::max(1, config.radius_px));
  std::vector<std::pair<std::uint32_t, std::uint16_t>> changes;
  edges.forEach([&](std::uint32_t pixel, float zm) {
    const int u = static_cast<int>(pixel % static_cast<std::uint32_t>(mask.cols));
    const int v = static_cast<int>(pixel / static_cast<std::uint32_t>(mask.cols));
    const float zr = rendered_depth.at<float>(v, u);
    if (!(zr > 0.0f) || depthsAgree(zr, zm, sigmas)) return;  // nothing rendered, or the measured surface
    std::uint16_t label = 0;
    for (const auto& [du, dv] : offsets) {
      const int x = u + du, y = v + dv;
      if (x < 0 || y < 0 || x >= mask.cols || y >= mask.rows) continue;
      const float zq = rendered_depth.at<float>(y, x);
      if (zq > 0.0f && depthsAgree(zq, zm, sigmas)) {
        label = mask.at<std::uint16_t>(y, x);
        break;
      }
    }
    if (label != mask.at<std::uint16_t>(v, u)) changes.emplace_back(pixel, label);
  });
  const auto W = static_cast<std::uint32_t>(mask.cols);
  for (const auto& [p, label] : changes) mask.at<std::uint16_t>(static_cast<int>(p / W), static_cast<int>(p % W)) = label;
  return changes.size();
}

}  // namespace instamap::semantics
