#include "instamap/semantics/geometric_outline.hpp"

#include <cmath>
#include <limits>
#include <vector>

#include <opencv2/imgproc.hpp>

namespace instamap::semantics {

cv::Mat geometricOutline(const cv::Mat& soft, double mask_threshold, const cv::Mat& vertex, const cv::Mat& normal,
                         const GeometricOutlineConfig& config) {
  if (!config.enabled) return soft;
  const double cut = maskByteCut(mask_threshold);
  cv::Mat mask;
  cv::threshold(soft, mask, cut, 255, cv::THRESH_BINARY);
  const cv::Rect tight = cv::boundingRect(mask);
  if (tight.empty()) return soft;
  const int g = std::max(0, config.grow_px);
  const cv::Rect box = (tight + cv::Size(2 * g, 2 * g) - cv::Point(g, g)) & cv::Rect(0, 0, soft.cols, soft.rows);
  // Where the outline may go: the mask, widened by grow_px.
  cv::Mat allowed;
  if (g > 0) {
    cv::dilate(mask(box), allowed, cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(2 * g + 1, 2 * g + 1)));
  } else {
    allowed = mask(box);
  }
  cv::Mat core;
  const int e = std::max(0, config.core_erosion_px);
  cv::erode(mask(box), core, cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(2 * e + 1, 2 * e + 1)));
  int core_pixels = cv::countNonZero(core);
  if (core_pixels == 0) {
    core = mask(box).clone();
    core_pixels = cv::countNonZero(core);
  }
  const auto step = static_cast<float>(config.depth_step);
  constexpr double kRad = 3.14159265358979323846 / 180.0;
  const auto cos_crease = static_cast<float>(std::cos(config.crease_deg * kRad));
  const float tan_incidence = config.edge_incidence_deg >= 90.0 ? std::numeric_limits<float>::infinity()
                                                                 : static_cast<float>(std::tan(config.edge_incidence_deg * kRad));
  cv::Mat reached = cv::Mat::zeros(box.size(), CV_8UC1);
  std::vector<cv::Point> queue;
  double core_sum = 0.0;
  for (int v = 0; v < box.height; ++v)
    for (int u = 0; u < box.width; ++u) {
      if (!core.at<std::uint8_t>(v, u)) continue;
      core_sum += soft.at<std::uint8_t>(v + box.y, u + box.x);
      if (!(vertex.at<cv::Vec3f>(v + box.y, u + box.x)[2] > 0.0f)) continue;
      reached.at<std::uint8_t>(v, u) = 255;
      queue.emplace_back(u, v);
    }
  // Distance to the core: outside it, every step must lead away from it.
  cv::Mat from_core;
  cv::distanceTransform(~core, from_core, cv::DIST_L2, cv::DIST_MASK_5);
  const auto fill = static_cast<std::uint8_t>(std::lround(core_sum / core_pixels));
  const cv::Point dirs[4] = {{1, 0}, {-1, 0}, {0, 1}, {0, -1}};
  const cv::Rect local(0, 0, box.width, box.height);
  const cv::Rect image(0, 0, soft.cols, soft.rows);
  const int reach = std::max(1, config.crease_reach_px) - 1;  // beyond p itself
  // Within the detected mask a convex edge (a box's) is part of the object;
  // beyond it, only when the config says so.
  const cv::Mat in_mask = mask(box);
  auto convexPasses = [&](cv::Point r) { return config.convex_passes || in_mask.at<std::uint8_t>(r) != 0; };
  // From local point p, up to `reach` steps along d: the furthest valid image point (p's own at worst).
  auto furthestValid = [&](cv::Point p, cv::Point d) {
    cv::Point best = p + box.tl();
    for (int k = 1; k <= reach; ++k) {
      const cv::Point q = p + box.tl() + k * d;
      if (!image.contains(q) || !validPoint(vertex.at<cv::Vec3f>(q), normal.at<cv::Vec3f>(q))) break;
      best = q;
    }
    return best;
  };
  for (std::size_t q = 0; q < queue.size(); ++q) {
    const cv::Point p = queue[q];
    const cv::Vec3f& x = vertex.at<cv::Vec3f>(p + box.tl());
    const cv::Vec3f& n = normal.at<cv::Vec3f>(p + box.tl());
    if (!validPoint(x, n)) continue;  // a seed without a normal: no step from it can be judged
    for (const cv::Point& d : dirs) {
      const cv::Point r = p + d;
      if (!local.contains(r) || !allowed.at<std::uint8_t>(r) || reached.at<std::uint8_t>(r)) continue;
      if (!(from_core.at<float>(r) > from_core.at<float>(p))) continue;  // outwards only
      const cv::Point b = r + box.tl();
      const cv::Vec3f& xb = vertex.at<cv::Vec3f>(b);
      const cv::Vec3f& nb = normal.at<cv::Vec3f>(b);
      if (!validPoint(xb, nb) || !depthContinuous(x, n, xb, nb, step, tan_incidence)) continue;
      // The crease test looks back along the step's direction: the new point
      // against the one up to `reach` pixels behind it, so a smoothed crease
      // stops growth where its turn adds up, and a sharp one right at it.
      const cv::Point a = furthestValid(p, -d);
      if (isCrease(vertex.at<cv::Vec3f>(a), normal.at<cv::Vec3f>(a), xb, nb, cos_crease, convexPasses(r),
                   depthWindow(step, xb[2]))) {
        continue;
      }
      reached.at<std::uint8_t>(r) = 255;
      queue.push_back(r);
    }
  }
  cv::Mat out = soft.clone();
  for (int v = 0; v < box.height; ++v) {
    const auto* a = allowed.ptr<std::uint8_t>(v);
    const auto* in = reached.ptr<std::uint8_t>(v);
    const auto* m = in_mask.ptr<std::uint8_t>(v);
    const auto* x = vertex.ptr<cv::Vec3f>(v + box.y) + box.x;
    const auto* n = normal.ptr<cv::Vec3f>(v + box.y) + box.x;
    auto* o = out.ptr<std::uint8_t>(v + box.y) + box.x;
    for (int u = 0; u < box.width; ++u) {
      if (!a[u]) continue;
      if (in[u]) {
        o[u] = std::max(o[u], fill);
      } else if (!m[u] || validPoint(x[u], n[u])) {
        o[u] = 0;  // beyond the outline (a mask pixel without geometry keeps its detection)
      }
    }
  }
  return out;
}

void surfaceGeometry(const map::SurfelMap& map, const map::RenderedModel& index_map, const Pose& camera_to_world,
                     const cv::Mat& frame_vertex, const cv::Mat& frame_normal, float occlusion_margin,
                     const cv::Rect& region, SurfaceImage& surface) {
  if (surface.vertex.size() != frame_vertex.size()) {
    surface.vertex = cv::Mat::zeros(frame_vertex.size(), CV_32FC3);
    surface.normal = cv::Mat(frame_vertex.size(), CV_32FC3, cv::Scalar::all(std::nanf("")));
    surface.region = {};
  }
  surface.vertex(surface.region).setTo(cv::Scalar::all(0));  // the last frame's region
  const cv::Rect roi = region & cv::Rect(0, 0, frame_vertex.cols, frame_vertex.rows);
  surface.region = roi;
  if (roi.empty()) return;
  frame_vertex(roi).copyTo(surface.vertex(roi));
  frame_normal(roi).copyTo(surface.normal(roi));
  const Eigen::Isometry3f world_to_camera = camera_to_world.inverse().cast<float>();
  const Eigen::Matrix3f R = world_to_camera.linear();
#pragma omp parallel for schedule(static)
  for (int v = roi.y; v < roi.y + roi.height; ++v) {
    const int* idx = index_map.index.ptr<int>(v);
    auto* x = surface.vertex.ptr<cv::Vec3f>(v);
    auto* n = surface.normal.ptr<cv::Vec3f>(v);
    for (int u = roi.x; u < roi.x + roi.width; ++u) {
      if (idx[u] < 0) continue;
      const auto i = static_cast<std::size_t>(idx[u]);
      const Eigen::Vector3f p = world_to_camera * map.position[i];
      // A point index map shows surfels behind the surface through its gaps
      // (each surfel owns one pixel); where the frame measured something
      // else, the frame's point is the surface.
      const float z = x[u][2];
      if (!(z > 0.0f) || std::abs(p.z() - z) > depthWindow(occlusion_margin, z)) continue;
      Eigen::Vector3f m = R * map.normal[i];
      if (m.dot(p) > 0.0f) m = -m;
      x[u] = {p.x(), p.y(), p.z()};
      n[u] = {m.x(), m.y(), m.z()};
    }
  }
}

cv::Rect outlineRegion(const std::vector<cv::Mat>& soft_masks, double mask_threshold,
                       const GeometricOutlineConfig& config) {
  const double cut = maskByteCut(mask_threshold);
  cv::Rect region;
  cv::Mat binary;
  for (const cv::Mat& m : soft_masks) {
    cv::threshold(m, binary, cut, 255, cv::THRESH_BINARY);
    region |= cv::boundingRect(binary);
  }
  if (region.empty()) return region;
  const int g = std::max(0, config.grow_px) + std::max(1, config.crease_reach_px) + 1;
  return region + cv::Size(2 * g, 2 * g) - cv::Point(g, g);
}

}  // namespace instamap::semantics
