#include "instamap/semantics/instance_fusion.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <stdexcept>

#include <opencv2/imgproc.hpp>

#include "instamap/semantics/instance_association.hpp"
#include "instamap/util/simd.hpp"
#include "semantic_kernel.hpp"

namespace instamap::semantics {

cv::Mat labelIndexMap(const map::SurfelMap& map, const map::RenderedModel& index_map) {
  cv::Mat out(index_map.index.size(), CV_32S);
#pragma omp parallel for schedule(static)
  for (int v = 0; v < out.rows; ++v) {
    const int* idx = index_map.index.ptr<int>(v);
    int* o = out.ptr<int>(v);
    for (int u = 0; u < out.cols; ++u) o[u] = idx[u] < 0 ? 0 : map.objectInstance(static_cast<std::size_t>(idx[u]));
  }
  return out;
}

map::PixelSemantics pixelSemantics(const std::vector<cv::Mat>& soft_masks, const std::vector<int>& ids,
                                   double mask_threshold, cv::Size size, const std::vector<cv::Rect>* boxes, bool simd) {
  cv::Mat best = cv::Mat::zeros(size, CV_8UC1);
  map::PixelSemantics s;
  s.instance = cv::Mat::zeros(size, CV_32S);
  // A byte exceeds the cut (maskByteAbove) when it exceeds the cut's integer part.
  const int cut = static_cast<int>(std::clamp(maskByteCut(mask_threshold), -1.0, 255.0));
  const bool vectorised = simd && simd::enabled();
  for (std::size_t k = 0; k < soft_masks.size(); ++k) {
    CV_Assert(soft_masks[k].type() == CV_8UC1 && soft_masks[k].size() == size);
    // Only the mask's non-zero box can change anything (0 never wins or exceeds the cut).
    const cv::Rect box = boxes ? (*boxes)[k] : cv::boundingRect(soft_masks[k]);
    if (box.empty()) continue;
    for (int v = box.y; v < box.y + box.height; ++v) {
      const std::uint8_t* m = soft_masks[k].ptr<std::uint8_t>(v) + box.x;
      std::uint8_t* b = best.ptr<std::uint8_t>(v) + box.x;
      std::int32_t* inst = s.instance.ptr<std::int32_t>(v) + box.x;
      if (vectorised) {
        detail::maskMaxRowSimd(m, box.width, ids[k], cut, b, inst);
      } else {
        detail::maskMaxRow(m, box.width, ids[k], cut, b, inst);
      }
    }
  }
  best.convertTo(s.p_object, CV_32F, 1.0 / 255.0);
  return s;
}

std::vector<std::uint8_t> detectedInstances(const std::vector<int>& instance_of, const InstanceTable& table,
                                            int established) {
  std::vector<std::uint8_t> d(table.size() + 1, 0);
  for (const auto& r : table.records())
    if (r.observations < established) d[static_cast<std::size_t>(r.id)] = 1;
  for (int id : instance_of)
    if (id > 0 && static_cast<std::size_t>(id) <= table.size()) d[static_cast<std::size_t>(id)] = 1;
  return d;
}

InstanceFusionResult InstanceFusion::apply(const FrameSegmentation& seg, const cv::Mat& rendered, int frame,
                                           InstanceTable& table) const {
  return apply(seg, rendered, frame, table, nullptr, nullptr, nullptr, nullptr);
}

InstanceFusionResult InstanceFusion::apply(const FrameSegmentation& seg, const cv::Mat& rendered, int frame,
                                           InstanceTable& table, const InstanceFootprints* footprints,
                                           const cv::Mat* depth, const cv::Mat* normal, const cv::Mat* vertex) const {
  if (!table.setClasses(seg.classes)) throw std::invalid_argument("InstanceFusion: the class list differs from earlier frames'");
  InstanceFusionResult r;
  r.instance_of.assign(seg.instances.size(), 0);
  // Every detection scoring enough counts for p_object; those with a large
  // enough binary mask also take part in the association.
  std::vector<cv::Mat> soft, binary;
  std::vector<cv::Rect> soft_box;  // non-zero box of each soft mask
  std::vector<std::size_t> soft_of, used;  // detection index of each soft / binary mask
  const double cut = maskByteCut(config_.mask_threshold);
  for (std::size_t k = 0; k < seg.instances.size(); ++k) {
    const io::PredictedInstance& d = seg.instances[k];
    if (d.score < config_.min_score) continue;
    if (config_.outline.enabled && vertex && normal) {
      soft.push_back(geometricOutline(d.mask, config_.mask_threshold, *vertex, *normal, config_.outline));
    } else {
      soft.push_back(d.mask);
    }
    soft_of.push_back(k);
    const cv::Rect box = cv::boundingRect(soft.back());  // thresholded only where non-zero
    soft_box.push_back(box);
    cv::Mat b = cv::Mat::zeros(soft.back().size(), CV_8UC1);
    if (!box.empty()) cv::threshold(soft.back()(box), b(box), cut, 255, cv::THRESH_BINARY);
    if (box.empty() || cv::countNonZero(b(box)) < config_.min_mask_pixels) continue;
    binary.push_back(std::move(b));
    used.push_back(k);
  }
  const OverlapCounts counts = countOverlaps(binary, rendered);
  const bool extent = config_.extent_association && footprints && depth;
  std::vector<int> joined;
  std::vector<std::map<int, double>> inside(binary.size());
  ExtentEvidence ev;
  std::vector<int> mask_class(binary.size(), 0);
  if (extent) {
    ev.explained.resize(binary.size());
    ev.same_class.resize(binary.size());
    for (std::size_t b = 0; b < binary.size(); ++b) {
      const auto& p = seg.instances[used[b]].class_probs;
      mask_class[b] = static_cast<int>(std::max_element(p.begin(), p.end()) - p.begin());
      ev.explained[b] = footprints->explained(binary[b], *depth);
      inside[b] = footprints->inside(binary[b]);
      for (const auto& [id, E] : ev.explained[b]) {
        ev.same_class[b][id] = table.argmaxClass(id) == mask_class[b];
        // An instance lying mostly inside the mask is the same object seen more fully.
        const auto in = inside[b].find(id);
        if (ev.same_class[b][id] && in != inside[b].end() && in->second >= config_.merge_inside && E > 0.1) {
          ev.explained[b][id] = std::max(E, config_.extent_threshold + 1e-9);
        }
      }
    }
    joined = associateMasksWithExtent(counts, ev, config_.overlap_threshold, config_.extent_threshold);
  } else {
    joined = associateMasks(counts, config_.overlap_threshold);
  }
  for (std::size_t b = 0; b < used.size(); ++b) {
    const io::PredictedInstance& d = seg.instances[used[b]];
    if (joined[b] != 0) {
      table.observe(joined[b], d.class_probs, frame);
      r.instance_of[used[b]] = joined[b];
      ++r.matched;
    } else {
      r.instance_of[used[b]] = table.create(d.class_probs, frame);
      ++r.created;
    }
  }
  if (extent) {
    // Instances that one detection spans, of its class and not detected apart
    // in this frame, are one object: merged into the instance the mask joined.
    std::map<int, bool> detected;
    for (int id : joined) detected[id] = id != 0;
    std::map<int, int> merged;  // from -> into, within this frame
    for (std::size_t b = 0; b < used.size(); ++b) {
      const int a = joined[b];
      if (a == 0 || merged.count(a)) continue;
      for (const auto& [id, in] : inside[b]) {
        if (id == a || detected[id] || merged.count(id) || in < config_.merge_inside) continue;
        const auto e = ev.explained[b].find(id);
        if (e == ev.explained[b].end() || e->second < 0.05 || table.argmaxClass(id) != table.argmaxClass(a)) continue;
        table.merge(a, id);
        merged[id] = a;
        r.merges.emplace_back(id, a);
      }
    }
  }
  std::vector<int> ids;
  for (std::size_t k : soft_of) ids.push_back(r.instance_of[k]);
  r.pixels = pixelSemantics(soft, ids, config_.mask_threshold, rendered.size(), &soft_box, config_.simd);
  if (config_.skip_missed_frames) {
    r.pixels.detected = detectedInstances(r.instance_of, table, config_.skip_missed_after);
  }
  return r;
}

}  // namespace instamap::semantics
