#include "instamap/synth/photometric_stretches.hpp"

#include <cmath>
#include <random>

#include <opencv2/imgproc.hpp>

namespace instamap::synth {

std::vector<Stretch> planStretches(int frames, const StretchConfig& c, std::uint64_t seed) {
  std::vector<Stretch> plan(static_cast<std::size_t>(std::max(frames, 0)), Stretch::None);
  std::vector<Stretch> kinds;
  if (c.exposure) kinds.push_back(Stretch::Exposure);
  if (c.blur) kinds.push_back(Stretch::Blur);
  if (c.low_texture) kinds.push_back(Stretch::LowTexture);
  if (kinds.empty() || c.length < 1) return plan;
  std::mt19937_64 rng(seed ^ 0x5DEECE66Dull);
  std::uniform_real_distribution<double> uni(0.0, 1.0);
  for (int start = c.length; start < frames; start += c.length) {
    const double r = uni(rng);
    const auto k = kinds[static_cast<std::size_t>(uni(rng) * static_cast<double>(kinds.size())) % kinds.size()];
    if (r >= c.fraction) continue;
    for (int i = start; i < std::min(frames, start + c.length); ++i) plan[static_cast<std::size_t>(i)] = k;
  }
  return plan;
}

void applyStretch(cv::Mat& bgr, Stretch kind, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> uni(0.0, 1.0);
  switch (kind) {
    case Stretch::None: return;
    case Stretch::Exposure: {
      // A gain far from 1 (auto-exposure overshooting), different each frame.
      const double g = uni(rng) < 0.5 ? 0.35 + 0.3 * uni(rng) : 1.5 + 0.5 * uni(rng);
      bgr.convertTo(bgr, CV_8UC3, g, 0.0);
      return;
    }
    case Stretch::Blur: {
      const int len = 9 + static_cast<int>(uni(rng) * 17.0);
      const double a = uni(rng) * M_PI;
      cv::Mat k = cv::Mat::zeros(len, len, CV_32F);
      const double c = (len - 1) / 2.0;
      cv::line(k, {static_cast<int>(std::lround(c - c * std::cos(a))), static_cast<int>(std::lround(c - c * std::sin(a)))},
               {static_cast<int>(std::lround(c + c * std::cos(a))), static_cast<int>(std::lround(c + c * std::sin(a)))},
               cv::Scalar(1.0), 1);
      k /= cv::sum(k)[0];
      cv::filter2D(bgr, bgr, -1, k, {-1, -1}, 0, cv::BORDER_REFLECT);
      return;
    }
    case Stretch::LowTexture: {
      const cv::Scalar m = cv::mean(bgr);
      cv::Mat f;
      bgr.convertTo(f, CV_32FC3);
      f = (f - m) * 0.06 + m;
      f.convertTo(bgr, CV_8UC3);
      return;
    }
  }
}

const char* stretchName(Stretch kind) {
  switch (kind) {
    case Stretch::Exposure: return "exposure";
    case Stretch::Blur: return "blur";
    case Stretch::LowTexture: return "low_texture";
    default: return "none";
  }
}

}  // namespace instamap::synth
