#include "instamap/tracking/rgb_features.hpp"

#include <cmath>

#include <opencv2/imgproc.hpp>

namespace instamap::tracking {
namespace {

// Base features; the change features follow them (see withChanges).
const std::vector<std::string> kBase = {
    "grad_mean_l0",  "grad_mean_l1",    "grad_mean_l2", "grad_share_l0", "grad_share_l1", "grad_share_l2",
    "laplacian_var", "intensity_mean",  "saturated_share", "dark_share",  "entropy",       "valid_depth_share"};
// Which base features get a change term, by index.
const std::vector<int> kChanged = {0, 6, 7, 10};

}  // namespace

const std::vector<std::string>& rgbFeatureNames() {
  static const std::vector<std::string> names = [] {
    std::vector<std::string> n = kBase;
    for (int k : kChanged) n.push_back("d_" + kBase[static_cast<std::size_t>(k)]);
    return n;
  }();
  return names;
}

double histogramEntropy(const cv::Mat& grey) {
  std::array<double, 256> h{};
  for (int v = 0; v < grey.rows; ++v) {
    const std::uint8_t* r = grey.ptr<std::uint8_t>(v);
    for (int u = 0; u < grey.cols; ++u) h[r[u]] += 1.0;
  }
  const double n = static_cast<double>(grey.total());
  double e = 0.0;
  for (double c : h)
    if (c > 0) e -= c / n * std::log2(c / n);
  return e;
}

std::vector<double> frameFeatures(const cv::Mat& rgb, const cv::Mat& depth, const RgbFeatureConfig& c) {
  cv::Mat grey;
  cv::cvtColor(rgb, grey, cv::COLOR_BGR2GRAY);
  std::vector<double> f;
  // Gradient statistics on the tracker's intensity scale ([0, 1], per pixel), per level.
  cv::Mat level;
  grey.convertTo(level, CV_32F, 1.0 / 255.0);
  std::array<double, 3> mean{}, share{};
  for (int l = 0; l < 3; ++l) {
    if (l > 0) cv::resize(level, level, cv::Size(level.cols / 2, level.rows / 2), 0, 0, cv::INTER_AREA);
    cv::Mat gx, gy, mag;
    cv::Sobel(level, gx, CV_32F, 1, 0, 3, 1.0 / 8.0);  // /8: central-difference scale
    cv::Sobel(level, gy, CV_32F, 0, 1, 3, 1.0 / 8.0);
    cv::magnitude(gx, gy, mag);
    mean[static_cast<std::size_t>(l)] = cv::mean(mag)[0];
    share[static_cast<std::size_t>(l)] =
        static_cast<double>(cv::countNonZero(mag > c.min_gradient)) / static_cast<double>(mag.total());
  }
  f.insert(f.end(), mean.begin(), mean.end());
  f.insert(f.end(), share.begin(), share.end());
  // Blur: variance of the Laplacian (of [0, 1] intensity).
  cv::Mat lap;
  cv::Laplacian(grey, lap, CV_32F, 1, 1.0 / 255.0);
  cv::Scalar lm, ls;
  cv::meanStdDev(lap, lm, ls);
  f.push_back(ls[0] * ls[0]);
  // Exposure.
  const double n = static_cast<double>(grey.total());
  f.push_back(cv::mean(grey)[0] / 255.0);
  f.push_back(static_cast<double>(cv::countNonZero(grey >= c.saturated_level)) / n);
  f.push_back(static_cast<double>(cv::countNonZero(grey <= c.dark_level)) / n);
  f.push_back(histogramEntropy(grey));
  f.push_back(depth.empty() ? 0.0 : static_cast<double>(cv::countNonZero(depth)) / static_cast<double>(depth.total()));
  return f;
}

std::vector<double> withChanges(const std::vector<double>& current, const std::vector<double>& previous) {
  std::vector<double> out = current;
  for (int k : kChanged) {
    const auto i = static_cast<std::size_t>(k);
    out.push_back(previous.empty() ? 0.0 : std::abs(current[i] - previous[i]));
  }
  return out;
}

}  // namespace instamap::tracking
