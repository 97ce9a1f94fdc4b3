#include "instamap/semantics/instance_extent.hpp"

#include <algorithm>
#include <cstdint>

#include <omp.h>

#include <opencv2/imgproc.hpp>

namespace instamap::semantics {
namespace {

void widen(std::vector<FootprintEntry>& list, int id, float z_min, float z_max) {
  for (auto& e : list) {
    if (e.id == id) {
      e.z_min = std::min(e.z_min, z_min);
      e.z_max = std::max(e.z_max, z_max);
      return;
    }
  }
  list.push_back({id, z_min, z_max});
}

}  // namespace

InstanceFootprints InstanceFootprints::project(const map::SurfelMap& map, const Pose& camera_to_world,
                                               const Intrinsics& K, cv::Size image, const ExtentConfig& config) {
  InstanceFootprints f;
  f.config_ = config;
  const int c = std::max(1, config.cell_px);
  f.grid_ = cv::Size((image.width + c - 1) / c, (image.height + c - 1) / c);
  const std::size_t cells = static_cast<std::size_t>(f.grid_.area());
  const Eigen::Matrix3f R = camera_to_world.linear().transpose().cast<float>();
  const Eigen::Vector3f t = (-camera_to_world.linear().transpose() * camera_to_world.translation()).cast<float>();
  const auto fx = static_cast<float>(K.fx), fy = static_cast<float>(K.fy), cx = static_cast<float>(K.cx),
             cy = static_cast<float>(K.cy);
  // The whole map is scanned (object surfels are not indexed apart), so the
  // slots are shared among the threads, each with its own grid, merged after:
  // depth ranges are minima and maxima, the same in any order.
  const auto n = static_cast<std::int64_t>(map.slots());
  std::vector<std::vector<std::vector<FootprintEntry>>> local(static_cast<std::size_t>(omp_get_max_threads()));
#pragma omp parallel
  {
    auto& raw = local[static_cast<std::size_t>(omp_get_thread_num())];
    raw.resize(cells);
#pragma omp for schedule(static)
    for (std::int64_t j = 0; j < n; ++j) {
      const auto i = static_cast<std::size_t>(j);
      if (map.instance[i] == 0 || !map.alive[i]) continue;
      const int id = map.objectInstance(i);
      if (id == 0) continue;
      const Eigen::Vector3f p = R * map.position[i] + t;
      if (p.z() <= 0.05f) continue;
      const float u = fx * p.x() / p.z() + cx, v = fy * p.y() / p.z() + cy;
      const int k = footprintCell(u, v, c, f.grid_);
      if (k >= 0) widen(raw[static_cast<std::size_t>(k)], id, p.z(), p.z());
    }
  }
  std::vector<std::vector<FootprintEntry>> raw(cells);
  for (const auto& grid : local)
    for (std::size_t k = 0; k < grid.size(); ++k)
      for (const auto& e : grid[k]) widen(raw[k], e.id, e.z_min, e.z_max);
  // Dilate by one cell: surfels are sparse at grazing angles and far away.
  f.cells_.assign(raw.size(), {});
  for (int y = 0; y < f.grid_.height; ++y)
    for (int x = 0; x < f.grid_.width; ++x)
      for (const auto& e : raw[static_cast<std::size_t>(y * f.grid_.width + x)])
        for (int dy = -1; dy <= 1; ++dy)
          for (int dx = -1; dx <= 1; ++dx) {
            const int xx = x + dx, yy = y + dy;
            if (xx < 0 || yy < 0 || xx >= f.grid_.width || yy >= f.grid_.height) continue;
            widen(f.cells_[static_cast<std::size_t>(yy * f.grid_.width + xx)], e.id, e.z_min, e.z_max);
          }
  for (auto& list : f.cells_) {
    std::sort(list.begin(), list.end(), [](const FootprintEntry& a, const FootprintEntry& b) { return a.id < b.id; });
    for (const auto& e : list) ++f.cell_count_[e.id];
  }
  return f;
}

std::map<int, double> InstanceFootprints::explained(const cv::Mat& mask, const cv::Mat& depth) const {
  std::map<int, std::size_t> hits;
  std::size_t valid = 0;
  const int c = std::max(1, config_.cell_px);
  const auto margin = static_cast<float>(config_.depth_margin);
  const cv::Rect box = cv::boundingRect(mask);
  for (int v = box.y; v < box.y + box.height; ++v) {
    const std::uint8_t* m = mask.ptr<std::uint8_t>(v);
    const float* z = depth.ptr<float>(v);
    for (int u = box.x; u < box.x + box.width; ++u) {
      if (!m[u] || !(z[u] > 0.0f)) continue;
      ++valid;
      const int k = footprintCell(u, v, c, grid_);
      if (k < 0) continue;
      for (const auto& e : cells_[static_cast<std::size_t>(k)])
        if (depthWithin(e, z[u], margin)) ++hits[e.id];
    }
  }
  std::map<int, double> out;
  for (const auto& [id, n] : hits) out[id] = static_cast<double>(n) / static_cast<double>(valid);
  return out;
}

std::map<int, double> InstanceFootprints::inside(const cv::Mat& mask) const {
  const int c = std::max(1, config_.cell_px);
  std::map<int, std::size_t> covered;
  // Cells outside the mask's bounding box cannot be half covered.
  const cv::Rect box = cv::boundingRect(mask);
  if (box.empty()) return {};
  const int y1 = std::min(grid_.height, (box.y + box.height + c - 1) / c);
  const int x1 = std::min(grid_.width, (box.x + box.width + c - 1) / c);
  for (int y = box.y / c; y < y1; ++y)
    for (int x = box.x / c; x < x1; ++x) {
      const auto& list = cells_[static_cast<std::size_t>(y * grid_.width + x)];
      if (list.empty()) continue;
      const cv::Rect r = cv::Rect(x * c, y * c, c, c) & cv::Rect(0, 0, mask.cols, mask.rows);
      if (r.area() == 0 || 2 * cv::countNonZero(mask(r)) < r.area()) continue;
      for (const auto& e : list) ++covered[e.id];
    }
  std::map<int, double> out;
  for (const auto& [id, n] : covered) out[id] = static_cast<double>(n) / static_cast<double>(cell_count_.at(id));
  return out;
}

}  // namespace instamap::semantics
