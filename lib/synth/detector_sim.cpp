#include "instamap/synth/detector_sim.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <map>
#include <random>

#include <opencv2/imgproc.hpp>

namespace instamap::synth {
namespace {

/// Smooth random field of unit amplitude (low-resolution noise upsampled).
cv::Mat smoothField(cv::Size size, std::mt19937_64& rng) {
  std::normal_distribution<float> g(0.0f, 1.0f);
  cv::Mat coarse(6, 8, CV_32F);
  for (int i = 0; i < coarse.rows; ++i)
    for (int j = 0; j < coarse.cols; ++j) coarse.at<float>(i, j) = g(rng);
  cv::Mat field;
  cv::resize(coarse, field, size, 0, 0, cv::INTER_CUBIC);
  return field;
}

/// Signed distance to the boundary of a binary mask, > 0 inside (pixels).
cv::Mat signedDistance(const cv::Mat& inside) {
  cv::Mat d_in, d_out, outside;
  cv::bitwise_not(inside, outside);
  cv::distanceTransform(inside, d_in, cv::DIST_L2, 3);
  cv::distanceTransform(outside, d_out, cv::DIST_L2, 3);
  return d_in - d_out;
}

std::vector<double> classProbabilities(int true_class, int num_classes, bool confuse, std::mt19937_64& rng) {
  std::uniform_real_distribution<double> uni(0.0, 1.0);
  std::vector<double> p(static_cast<std::size_t>(num_classes), 0.0);
  int top = true_class;
  if (confuse && num_classes > 2) {
    std::uniform_int_distribution<int> other(1, num_classes - 2);
    top = other(rng);
    if (top >= true_class) ++top;
  }
  const double p_top = 0.5 + 0.45 * uni(rng);
  double rest = 1.0 - p_top, sum_w = 0.0;
  std::vector<double> w(p.size());
  for (std::size_t c = 0; c < p.size(); ++c) {
    w[c] = static_cast<int>(c) == top ? 0.0 : uni(rng) * (static_cast<int>(c) == true_class ? 3.0 : 1.0);
    sum_w += w[c];
  }
  for (std::size_t c = 0; c < p.size(); ++c) p[c] = static_cast<int>(c) == top ? p_top : rest * w[c] / sum_w;
  // The rest may exceed p_top for the true class under confusion; keep top the arg-max.
  const std::size_t t = static_cast<std::size_t>(top);
  for (std::size_t c = 0; c < p.size(); ++c) {
    if (c != t && p[c] >= p[t]) std::swap(p[c], p[t]);
  }
  return p;
}

cv::Mat softMask(const cv::Mat& inside_full, const DetectorSimConfig& cfg, float p_max, std::mt19937_64& rng) {
  cv::Mat full = cv::Mat::zeros(inside_full.size(), CV_8UC1);
  const cv::Rect bbox = cv::boundingRect(inside_full);
  if (bbox.empty()) return full;
  // Beyond this margin the ramp rounds to 0: work on the box around the object.
  const int margin = static_cast<int>(std::ceil(std::abs(cfg.boundary_offset_px) + cfg.boundary_wobble_px * 3 +
                                                10 * cfg.boundary_softness_px)) + 2;
  const cv::Rect roi = (bbox + cv::Size(2 * margin, 2 * margin) - cv::Point(margin, margin)) &
                       cv::Rect(0, 0, inside_full.cols, inside_full.rows);
  // Image edges are not object boundaries, in the crop as in the full image.
  const cv::Mat inside = inside_full(roi).clone();
  const cv::Mat sd = signedDistance(inside);
  // Perturbation relative to the object's box, like Mask R-CNN's per-RoI mask.
  const cv::Mat wobble = smoothField(inside.size(), rng);
  cv::Mat mask = full(roi);
  const float off = static_cast<float>(cfg.boundary_offset_px), soft = static_cast<float>(cfg.boundary_softness_px),
              amp = static_cast<float>(cfg.boundary_wobble_px);
  for (int v = 0; v < mask.rows; ++v) {
    const float* d = sd.ptr<float>(v);
    const float* n = wobble.ptr<float>(v);
    auto* m = mask.ptr<std::uint8_t>(v);
    for (int u = 0; u < mask.cols; ++u) {
      // Pixel centres sit half a pixel further from the boundary than the
      // distance transform's count to the nearest pixel across it.
      const float dist = d[u] > 0 ? d[u] - 0.5f : d[u] + 0.5f;
      const float p = softMaskValue(dist + amp * n[u], off, soft, p_max);
      m[u] = static_cast<std::uint8_t>(std::lround(255.0f * p));
    }
  }
  if (cfg.coarse_mask_size > 0) {
    // Mask R-CNN: the mask lives on an N x N grid over the object's box and is
    // pasted back by bilinear upsampling; nothing outside the box.
    const int n = cfg.coarse_mask_size;
    cv::Mat small, up;
    cv::resize(full(bbox), small, cv::Size(n, n), 0, 0, cv::INTER_AREA);
    cv::resize(small, up, bbox.size(), 0, 0, cv::INTER_LINEAR);
    full.setTo(0);
    up.copyTo(full(bbox));
  }
  return full;
}

}  // namespace

DetectorSimConfig detectorModel(const std::string& name) {
  DetectorSimConfig c;
  if (name == "under") return c;
  if (name == "bleed") {
    c.boundary_offset_px = -3.0;
    return c;
  }
  if (name == "coarse") {
    c.boundary_offset_px = 0.0;
    c.boundary_wobble_px = 0.5;
    c.coarse_mask_size = 28;
    return c;
  }
  throw std::invalid_argument("detector model: expected under, bleed or coarse, got '" + name + "'");
}

float softMaskValue(float d, float offset, float softness, float p_max) {
  return p_max / (1.0f + std::exp(-(d - offset) / softness));
}

io::FramePredictions simulateDetections(const cv::Mat& labels, const std::vector<int>& instance_class,
                                        const std::vector<std::string>& classes,
                                        const DetectorSimConfig& cfg, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> uni(0.0, 1.0);
  io::FramePredictions fp;
  fp.classes = classes;
  const int num_classes = static_cast<int>(classes.size());
  const double image_area = static_cast<double>(labels.total());
  std::map<int, int> area;
  for (int v = 0; v < labels.rows; ++v) {
    const auto* l = labels.ptr<std::uint16_t>(v);
    for (int u = 0; u < labels.cols; ++u)
      if (l[u]) ++area[l[u]];
  }
  for (const auto& [id, a] : area) {
    if (id <= 0 || id >= static_cast<int>(instance_class.size())) continue;
    const double frac = a / image_area;
    // Draw every random number whatever the outcome, so one instance's fate
    // does not change the others' draws.
    const double r_miss = uni(rng), r_conf = uni(rng), r_score = uni(rng), r_pmax = uni(rng);
    const std::uint64_t mask_seed = rng();
    if (frac < cfg.min_area_fraction) continue;
    const double miss = frac < 4 * cfg.min_area_fraction ? cfg.small_miss_probability : cfg.miss_probability;
    if (r_miss < miss) continue;
    std::mt19937_64 mrng(mask_seed);
    io::PredictedInstance inst;
    inst.class_probs = classProbabilities(instance_class[static_cast<std::size_t>(id)], num_classes,
                                          r_conf < cfg.confusion_probability, mrng);
    inst.score = 0.7 + 0.29 * r_score;
    const cv::Mat inside = labels == id;
    inst.mask = softMask(inside, cfg, static_cast<float>(0.9 + 0.09 * r_pmax), mrng);
    fp.instances.push_back(std::move(inst));
  }
  // False positives: blobs on background with a random class and a low score.
  std::poisson_distribution<int> n_fp(cfg.false_positive_rate);
  const int fps = n_fp(rng);
  for (int k = 0; k < fps && num_classes > 1; ++k) {
    std::uniform_int_distribution<int> cls(1, num_classes - 1);
    const int c = cls(rng);
    const double scale = std::sqrt(image_area / (640.0 * 480.0));
    const cv::Point centre(static_cast<int>(uni(rng) * labels.cols), static_cast<int>(uni(rng) * labels.rows));
    const cv::Size axes(static_cast<int>((15 + 30 * uni(rng)) * scale) + 1, static_cast<int>((15 + 30 * uni(rng)) * scale) + 1);
    cv::Mat inside = cv::Mat::zeros(labels.size(), CV_8UC1);
    cv::ellipse(inside, centre, axes, 360 * uni(rng), 0, 360, cv::Scalar(255), cv::FILLED);
    io::PredictedInstance inst;
    inst.class_probs = classProbabilities(c, num_classes, false, rng);
    inst.score = 0.5 + 0.2 * uni(rng);
    inst.mask = softMask(inside, cfg, static_cast<float>(0.7 + 0.2 * uni(rng)), rng);
    fp.instances.push_back(std::move(inst));
  }
  return fp;
}

}  // namespace instamap::synth
