#include "instamap/tracking/colour_registration.hpp"

#include <algorithm>
#include <cmath>

#include "../util/median.hpp"

namespace instamap::tracking {

RegistrationTest registrationTest(const cv::Mat& grad_x, const cv::Mat& grad_y, const cv::Mat& depth,
                                  const ColourRegistrationConfig& config) {
  CV_Assert(grad_x.type() == CV_32F && grad_y.type() == CV_32F && depth.type() == CV_32F &&
            grad_x.size() == depth.size() && grad_y.size() == depth.size());
  const int W = depth.cols, H = depth.rows, S = std::max(1, config.search_px);
  RegistrationTest out;
  if (W <= 2 * S + 2 || H <= 2 * S + 2) return out;
  cv::Mat G(H, W, CV_32F);
  for (int v = 0; v < H; ++v) {
    const float* gx = grad_x.ptr<float>(v);
    const float* gy = grad_y.ptr<float>(v);
    float* g = G.ptr<float>(v);
    for (int u = 0; u < W; ++u) g[u] = std::sqrt(gx[u] * gx[u] + gy[u] * gy[u]);
  }
  // Depth-edge pixels (far enough from the border for every offset), per quadrant.
  const auto step = static_cast<float>(config.depth_step);
  auto jump = [step](float a, float b) { return a > 0.0f && b > 0.0f && std::abs(a - b) > step * std::min(a, b); };
  // Both pixels of a jump, so that the edges lie where the colour's do,
  // between the two.
  std::vector<int> edges[4];
  for (int v = S; v < H - S; ++v) {
    const float* z = depth.ptr<float>(v);
    const float* up = depth.ptr<float>(v - 1);
    const float* down = depth.ptr<float>(v + 1);
    for (int u = S; u < W - S; ++u) {
      if (jump(z[u], z[u - 1]) || jump(z[u], z[u + 1]) || jump(z[u], up[u]) || jump(z[u], down[u])) {
        edges[(v >= H / 2 ? 2 : 0) + (u >= W / 2 ? 1 : 0)].push_back(v * W + u);
      }
    }
  }
  constexpr std::size_t kMinEdges = 50;
  const int side = 2 * S + 1;
  double sum = 0.0;
  constexpr std::size_t kMaxEdges = 1000;  // a quadrant's edges, evenly thinned (bounds the cost)
  for (std::vector<int>& e : edges) {
    if (e.size() < kMinEdges) continue;
    if (e.size() > kMaxEdges) {
      const std::size_t n = e.size();
      for (std::size_t k = 0; k < kMaxEdges; ++k) e[k] = e[k * n / kMaxEdges];
      e.resize(kMaxEdges);
    }
    std::vector<double> mean(static_cast<std::size_t>(side * side), 0.0);
#pragma omp parallel for schedule(static)
    for (int k = 0; k < side * side; ++k) {
      const int off = (k / side - S) * W + (k % side - S);
      const float* g = G.ptr<float>();
      double acc = 0.0;
      for (const int p : e) acc += static_cast<double>(g[p + off]);
      mean[static_cast<std::size_t>(k)] = acc / static_cast<double>(e.size());
    }
    double best = 0.0, all = 0.0;
    for (const double m : mean) {
      best = std::max(best, m);
      all += m;
    }
    all /= static_cast<double>(mean.size());
    if (!(best > 0.0) || best < config.min_peak_contrast * all) continue;  // no peak: no evidence
    sum += mean[static_cast<std::size_t>(S * side + S)] / best;
    ++out.quadrants;
  }
  if (out.quadrants > 0) {
    out.evidence = true;
    out.score = sum / out.quadrants;
  }
  return out;
}

double registrationFactor(double score, const ColourRegistrationConfig& config) {
  if (score >= config.registered_above) return 1.0;
  if (score <= config.unregistered_below) return 0.0;
  return (score - config.unregistered_below) / (config.registered_above - config.unregistered_below);
}

void ColourRegistration::add(const RegistrationTest& t) {
  if (!t.evidence) return;
  const auto window = static_cast<std::size_t>(std::max(1, config_.window));
  if (recent_.size() < window) {
    recent_.push_back(t.score);
  } else {
    recent_[tests_ % window] = t.score;
  }
  ++tests_;
}

double ColourRegistration::median() const { return recent_.empty() ? 1.0 : util::median(recent_); }

double ColourRegistration::factor() const {
  if (!config_.enabled || tests_ < static_cast<std::size_t>(std::max(1, config_.min_tests))) return 1.0;
  return registrationFactor(median(), config_);
}

}  // namespace instamap::tracking
