#include "instamap/loop/fern_database.hpp"

#include <algorithm>
#include <random>
#include <stdexcept>

#include <opencv2/imgproc.hpp>

namespace instamap::loop {

FernDatabase::FernDatabase(const FernConfig& config) : config_(config) {
  if (config.ferns < 1 || config.width < 1 || config.height < 1 || !(config.min_depth < config.max_depth)) {
    throw std::invalid_argument("FernDatabase: invalid configuration");
  }
  std::mt19937 rng(static_cast<std::uint32_t>(config.seed));
  std::uniform_int_distribution<int> u(0, config.width - 1), v(0, config.height - 1), c(0, 255);
  std::uniform_real_distribution<double> d(config.min_depth, config.max_depth);
  ferns_.resize(static_cast<std::size_t>(config.ferns));
  for (Fern& f : ferns_) {
    f.u = u(rng);
    f.v = v(rng);
    f.r = static_cast<std::uint8_t>(c(rng));
    f.g = static_cast<std::uint8_t>(c(rng));
    f.b = static_cast<std::uint8_t>(c(rng));
    f.depth = static_cast<float>(d(rng));
  }
  table_.resize(ferns_.size() * 16);
}

FernCode FernDatabase::encode(const cv::Mat& bgr, const cv::Mat& depth) const {
  if (bgr.type() != CV_8UC3 || depth.type() != CV_32F || bgr.size() != depth.size()) {
    throw std::invalid_argument("FernDatabase::encode: expected CV_8UC3 colour and CV_32F depth of one size");
  }
  const cv::Size size(config_.width, config_.height);
  cv::Mat small_bgr, small_depth;
  cv::resize(bgr, small_bgr, size, 0, 0, cv::INTER_AREA);
  // Nearest for depth: averaging would mix invalid zeros into valid depths.
  cv::resize(depth, small_depth, size, 0, 0, cv::INTER_NEAREST);
  FernCode code(ferns_.size());
  for (std::size_t k = 0; k < ferns_.size(); ++k) {
    const Fern& f = ferns_[k];
    const cv::Vec3b c = small_bgr.at<cv::Vec3b>(f.v, f.u);
    const float z = small_depth.at<float>(f.v, f.u);
    code[k] = static_cast<std::uint8_t>((c[2] >= f.r ? 1 : 0) | (c[1] >= f.g ? 2 : 0) | (c[0] >= f.b ? 4 : 0) |
                                        (z > 0.0f && z >= f.depth ? 8 : 0));
  }
  return code;
}

double FernDatabase::dissimilarity(const FernCode& a, const FernCode& b) {
  if (a.size() != b.size() || a.empty()) throw std::invalid_argument("FernDatabase::dissimilarity: codes of different ferns");
  std::size_t differ = 0;
  for (std::size_t k = 0; k < a.size(); ++k) differ += a[k] != b[k];
  return static_cast<double>(differ) / static_cast<double>(a.size());
}

int FernDatabase::add(const FernCode& code) {
  if (code.size() != ferns_.size()) throw std::invalid_argument("FernDatabase::add: code of other ferns");
  const int id = static_cast<int>(count_++);
  for (std::size_t k = 0; k < code.size(); ++k) table_[k * 16 + code[k]].push_back(id);
  return id;
}

std::vector<FernDatabase::Match> FernDatabase::nearest(const FernCode& code, std::size_t k) const {
  if (code.size() != ferns_.size()) throw std::invalid_argument("FernDatabase::nearest: code of other ferns");
  std::vector<int> same(count_, 0);
  for (std::size_t f = 0; f < code.size(); ++f)
    for (const int id : table_[f * 16 + code[f]]) ++same[static_cast<std::size_t>(id)];
  std::vector<Match> all(count_);
  const double m = static_cast<double>(code.size());
  for (std::size_t i = 0; i < count_; ++i) all[i] = {static_cast<int>(i), 1.0 - same[i] / m};
  const std::size_t n = std::min(k, all.size());
  std::partial_sort(all.begin(), all.begin() + static_cast<std::ptrdiff_t>(n), all.end(), [](const Match& a, const Match& b) {
    return a.dissimilarity < b.dissimilarity || (a.dissimilarity == b.dissimilarity && a.id < b.id);
  });
  all.resize(n);
  return all;
}

}  // namespace instamap::loop
