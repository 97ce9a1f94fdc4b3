#include "instamap/semantics/instance_association.hpp"

#include <algorithm>
#include <stdexcept>
#include <tuple>

#include <opencv2/imgproc.hpp>

namespace instamap::semantics {

OverlapCounts countOverlaps(const std::vector<cv::Mat>& masks, const cv::Mat& rendered) {
  if (rendered.type() != CV_32S) throw std::invalid_argument("countOverlaps: rendered instances must be CV_32S");
  OverlapCounts c;
  c.intersection.resize(masks.size());
  for (int v = 0; v < rendered.rows; ++v) {
    const int* r = rendered.ptr<int>(v);
    for (int u = 0; u < rendered.cols; ++u)
      if (r[u] != 0) ++c.rendered[r[u]];
  }
  for (std::size_t k = 0; k < masks.size(); ++k) {
    const cv::Mat& m = masks[k];
    if (m.size() != rendered.size() || m.type() != CV_8UC1)
      throw std::invalid_argument("countOverlaps: masks must be CV_8UC1 of the rendered map's size");
    if (c.rendered.empty()) continue;
    const cv::Rect box = cv::boundingRect(m);
    for (int v = box.y; v < box.y + box.height; ++v) {
      const int* r = rendered.ptr<int>(v);
      const std::uint8_t* mr = m.ptr<std::uint8_t>(v);
      for (int u = box.x; u < box.x + box.width; ++u)
        if (mr[u] && r[u] != 0) ++c.intersection[k][r[u]];
    }
  }
  return c;
}

std::vector<int> associateMasks(const OverlapCounts& counts, double threshold) {
  std::vector<std::tuple<double, int, std::size_t>> pairs;  // (U, instance, mask)
  for (std::size_t k = 0; k < counts.intersection.size(); ++k) {
    for (const auto& [id, inter] : counts.intersection[k]) {
      const auto it = counts.rendered.find(id);
      const double U = overlapRatio(inter, it == counts.rendered.end() ? 0 : it->second);
      if (U > threshold) pairs.emplace_back(U, id, k);
    }
  }
  // Largest U first; equal U: lower instance id, then lower mask index.
  std::sort(pairs.begin(), pairs.end(), [](const auto& a, const auto& b) {
    if (std::get<0>(a) != std::get<0>(b)) return std::get<0>(a) > std::get<0>(b);
    if (std::get<1>(a) != std::get<1>(b)) return std::get<1>(a) < std::get<1>(b);
    return std::get<2>(a) < std::get<2>(b);
  });
  std::vector<int> out(counts.intersection.size(), 0);
  std::map<int, bool> taken;
  for (const auto& [U, id, k] : pairs) {
    if (out[k] != 0 || taken[id]) continue;
    out[k] = id;
    taken[id] = true;
  }
  return out;
}

std::vector<int> associateMasksWithExtent(const OverlapCounts& counts, const ExtentEvidence& extent, double u_threshold,
                                          double e_threshold) {
  struct Pair {
    double e, u;
    int id;
    std::size_t k;
  };
  std::vector<Pair> pairs;
  for (std::size_t k = 0; k < counts.intersection.size(); ++k) {
    std::map<int, Pair> cand;
    for (const auto& [id, inter] : counts.intersection[k]) {
      const auto it = counts.rendered.find(id);
      const double U = overlapRatio(inter, it == counts.rendered.end() ? 0 : it->second);
      if (U > u_threshold) cand[id] = {0.0, U, id, k};
    }
    if (k < extent.explained.size()) {
      for (const auto& [id, E] : extent.explained[k]) {
        auto c = cand.find(id);
        if (c != cand.end()) {
          c->second.e = E;
          continue;
        }
        const auto& same = extent.same_class[k];
        const auto s = same.find(id);
        if (E > e_threshold && s != same.end() && s->second) cand[id] = {E, 0.0, id, k};
      }
    }
    for (const auto& [id, p] : cand) pairs.push_back(p);
  }
  std::sort(pairs.begin(), pairs.end(), [](const Pair& a, const Pair& b) {
    if (a.e != b.e) return a.e > b.e;
    if (a.u != b.u) return a.u > b.u;
    if (a.id != b.id) return a.id < b.id;
    return a.k < b.k;
  });
  std::vector<int> out(counts.intersection.size(), 0);
  std::map<int, bool> taken;
  for (const auto& p : pairs) {
    if (out[p.k] != 0 || taken[p.id]) continue;
    out[p.k] = p.id;
    taken[p.id] = true;
  }
  return out;
}

}  // namespace instamap::semantics
