#include "instamap/semantics/boundary_refinement.hpp"

#include <algorithm>

#include "instamap/semantics/instance_fusion.hpp"
#include "../util/row_chunks.hpp"

namespace instamap::semantics {
namespace {

/// Instance of the nearest non-zero pixel of `labels` (CV_32S) within
/// Chebyshev radius r of (u, v), by Euclidean pixel distance; 0 when none.
int nearestLabel(const cv::Mat& labels, int u, int v, int r) {
  int best = 0, best_d2 = 1 << 30;
  for (int y = std::max(0, v - r); y <= std::min(labels.rows - 1, v + r); ++y) {
    const int* row = labels.ptr<int>(y);
    for (int x = std::max(0, u - r); x <= std::min(labels.cols - 1, u + r); ++x) {
      const int d2 = (x - u) * (x - u) + (y - v) * (y - v);
      if (row[x] != 0 && d2 < best_d2) {
        best_d2 = d2;
        best = row[x];
      }
    }
  }
  return best;
}

}  // namespace

RefineOutcome refineStep(RefineState& s, float pixel_p_object, bool object_pixel_nearby, const RefinementConfig& c) {
  ++s.frames;
  if (pixel_p_object > static_cast<float>(c.pixel_threshold) && object_pixel_nearby) ++s.theta;
  if (s.frames < c.window) return RefineOutcome::None;
  const RefineOutcome o = s.theta >= c.sigma ? RefineOutcome::Assign : RefineOutcome::Reset;
  s = RefineState{};
  return o;
}

RefinementStats BoundaryRefiner::apply(map::SurfelMap& map, const map::RenderedModel& index_map,
                                       const map::PixelSemantics& sem) const {
  RefinementStats st;
  if (!config_.enabled) return st;
  const cv::Mat& index = index_map.index;
  // Each surfel sits at one pixel of the index map, so the rows' candidates
  // take their window step in parallel. Those whose window ends in an
  // assignment are then assigned in pixel order: the map's labels, read
  // where the frame has no instance nearby, include the ones assigned before.
  // (The steps leave refine_frames below kRefinedSurfel, window <= 254, so
  // they change no surfel's objectInstance.)
  assign_.resize(static_cast<std::size_t>(index.rows));
  std::size_t candidates = 0, reset = 0;
#pragma omp parallel for schedule(static, util::kRowChunk) reduction(+ : candidates, reset)
  for (int v = 0; v < index.rows; ++v) {
    std::vector<int>& assign = assign_[static_cast<std::size_t>(v)];
    assign.clear();
    const int* idx = index.ptr<int>(v);
    for (int u = 0; u < index.cols; ++u) {
      if (idx[u] < 0) continue;
      const auto i = static_cast<std::size_t>(idx[u]);
      if (!map.alive[i] || map.refine_frames[i] == map::kRefinedSurfel) continue;
      if (!isBoundaryCandidate(map.p_object[i], config_)) {
        map.refine_count[i] = map.refine_frames[i] = 0;  // theta starts at 0 when it becomes a candidate
        continue;
      }
      ++candidates;
      RefineState s{map.refine_count[i], map.refine_frames[i]};
      const bool nearby = nearestLabel(sem.instance, u, v, config_.neighbourhood_px) != 0;
      const RefineOutcome o = refineStep(s, sem.p_object.at<float>(v, u), nearby, config_);
      map.refine_count[i] = static_cast<std::uint8_t>(s.theta);
      map.refine_frames[i] = static_cast<std::uint8_t>(s.frames);
      if (o == RefineOutcome::Reset) ++reset;
      if (o == RefineOutcome::Assign) assign.push_back(u);
    }
  }
  st.candidates = candidates;
  st.reset = reset;
  cv::Mat map_labels;  // built on first need: labels of the map's object surfels in view
  for (int v = 0; v < index.rows; ++v) {
    for (const int u : assign_[static_cast<std::size_t>(v)]) {
      const auto i = static_cast<std::size_t>(index.ptr<int>(v)[u]);
      int id = nearestLabel(sem.instance, u, v, config_.assign_radius_px);
      if (id == 0) {
        if (map_labels.empty()) map_labels = labelIndexMap(map, index_map);
        id = nearestLabel(map_labels, u, v, config_.assign_radius_px);
      }
      if (id == 0) {
        ++st.reset;  // no instance close enough: the window starts again
        continue;
      }
      map.instance[i] = id;
      map.label_votes[i] = 1;
      map.refine_frames[i] = map::kRefinedSurfel;
      ++st.assigned;
    }
  }
  return st;
}

}  // namespace instamap::semantics
