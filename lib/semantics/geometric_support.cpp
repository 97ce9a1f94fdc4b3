#include "instamap/semantics/geometric_support.hpp"

#include <cmath>
#include <vector>

#include <opencv2/imgproc.hpp>

namespace instamap::semantics {

cv::Mat geometricSupport(const cv::Mat& mask, const cv::Mat& depth, const cv::Mat& normal,
                         const GeometricSupportConfig& config) {
  cv::Mat reached = cv::Mat::zeros(mask.size(), CV_8UC1);
  const cv::Rect box = cv::boundingRect(mask);
  if (box.empty()) return reached;
  cv::Mat core;
  const int e = std::max(0, config.core_erosion_px);
  cv::erode(mask(box), core, cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(2 * e + 1, 2 * e + 1)));
  if (cv::countNonZero(core) == 0) core = mask(box).clone();
  const auto step = static_cast<float>(config.depth_step);
  const auto cos_crease = static_cast<float>(std::cos(config.crease_deg * 3.14159265358979323846 / 180.0));
  std::vector<cv::Point> queue;
  for (int v = 0; v < core.rows; ++v)
    for (int u = 0; u < core.cols; ++u)
      if (core.at<std::uint8_t>(v, u) && depth.at<float>(v + box.y, u + box.x) > 0.0f) {
        reached.at<std::uint8_t>(v + box.y, u + box.x) = 255;
        queue.emplace_back(u + box.x, v + box.y);
      }
  const cv::Point dirs[4] = {{1, 0}, {-1, 0}, {0, 1}, {0, -1}};
  for (std::size_t q = 0; q < queue.size(); ++q) {
    const cv::Point p = queue[q];
    const float z = depth.at<float>(p);
    const cv::Vec3f& n = normal.at<cv::Vec3f>(p);
    for (const cv::Point& d : dirs) {
      const cv::Point r = p + d;
      if (!box.contains(r) || !mask.at<std::uint8_t>(r) || reached.at<std::uint8_t>(r)) continue;
      if (!continuousSurface(z, depth.at<float>(r), n, normal.at<cv::Vec3f>(r), step, cos_crease)) continue;
      reached.at<std::uint8_t>(r) = 255;
      queue.push_back(r);
    }
  }
  return reached;
}

}  // namespace instamap::semantics
