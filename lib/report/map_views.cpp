#include "instamap/report/map_views.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <tuple>

#include "instamap/map/splat_renderer.hpp"

namespace instamap::report {
namespace {

constexpr float kPi = 3.14159265358979f;

/// The `trim` and 1 - `trim` quantiles of one coordinate over a subsample of
/// at most ~200k points (deterministic stride).
std::pair<float, float> trimmedRange(const std::vector<Eigen::Vector3f>& pts, int axis, double trim) {
  const std::size_t stride = std::max<std::size_t>(1, pts.size() / 200000);
  std::vector<float> v;
  v.reserve(pts.size() / stride + 1);
  for (std::size_t i = 0; i < pts.size(); i += stride) v.push_back(pts[i][axis]);
  const auto at = [&v](double q) {
    const std::size_t k = std::min(v.size() - 1, static_cast<std::size_t>(q * static_cast<double>(v.size() - 1) + 0.5));
    std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(k), v.end());
    return v[k];
  };
  const float lo = at(trim), hi = at(1.0 - trim);
  return {lo, hi};
}

Eigen::Vector3f horizontal(const Eigen::Vector3f& v, const Eigen::Vector3f& up) { return v - v.dot(up) * up; }

}  // namespace

Eigen::Vector3f worldUp(const std::vector<Pose>& cameras) {
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  for (const Pose& p : cameras) sum -= p.linear().col(1);
  if (sum.norm() < 1e-9) return -Eigen::Vector3f::UnitY();
  return sum.normalized().cast<float>();
}

Pose lookAt(const Eigen::Vector3f& eye, const Eigen::Vector3f& target, const Eigen::Vector3f& up) {
  const Eigen::Vector3d f = (target - eye).cast<double>().normalized();
  const Eigen::Vector3d x = (-up.cast<double>()).cross(f).normalized();  // right = down x forward
  const Eigen::Vector3d y = f.cross(x);                                   // down
  Pose p = Pose::Identity();
  p.linear().col(0) = x;
  p.linear().col(1) = y;
  p.linear().col(2) = f;
  p.translation() = eye.cast<double>();
  return p;
}

ViewPoint overviewViewPoint(const std::vector<Eigen::Vector3f>& points, const std::vector<Pose>& cameras,
                            const Intrinsics& K, int width, int height, const OverviewConfig& config) {
  ViewPoint v;
  v.up = worldUp(cameras);
  if (points.empty()) return v;
  for (int a = 0; a < 3; ++a) std::tie(v.box_min[a], v.box_max[a]) = trimmedRange(points, a, config.trim);
  v.target = 0.5f * (v.box_min + v.box_max);
  const float radius = std::max(0.5f * (v.box_max - v.box_min).norm(), 0.05f);
  // The side the cameras were on: their mean position, else the first
  // camera's, else opposite the mean viewing direction, else any horizontal.
  Eigen::Vector3f side = Eigen::Vector3f::Zero();
  if (!cameras.empty()) {
    Eigen::Vector3d mean = Eigen::Vector3d::Zero(), look = Eigen::Vector3d::Zero();
    for (const Pose& p : cameras) {
      mean += p.translation();
      look += p.linear().col(2);
    }
    mean /= static_cast<double>(cameras.size());
    const Eigen::Vector3f from_mean = horizontal(mean.cast<float>() - v.target, v.up);
    const Eigen::Vector3f from_first = horizontal(cameras.front().translation().cast<float>() - v.target, v.up);
    const Eigen::Vector3f behind = horizontal(-look.cast<float>(), v.up);
    if (from_mean.norm() > 0.1f * radius) {
      side = from_mean.normalized();
    } else if (from_first.norm() > 0.1f * radius) {
      side = from_first.normalized();
    } else if (behind.norm() > 1e-6f) {
      side = behind.normalized();
    }
  }
  if (side.norm() < 0.5f) side = horizontal(std::abs(v.up.x()) < 0.9f ? Eigen::Vector3f::UnitX() : Eigen::Vector3f::UnitZ(), v.up).normalized();
  const float el = static_cast<float>(config.elevation_deg) * kPi / 180.0f;
  const Eigen::Vector3f dir = (std::cos(el) * side + std::sin(el) * v.up).normalized();
  const float half_fov = std::min(std::atan(0.5f * static_cast<float>(width) / static_cast<float>(K.fx)),
                                  std::atan(0.5f * static_cast<float>(height) / static_cast<float>(K.fy)));
  // The bounding sphere always fits; come closer while every point of the
  // trimmed box (a subsample) still projects inside the image.
  const float far_dist = radius / std::sin(half_fov);
  std::vector<Eigen::Vector3f> sample;
  const std::size_t stride = std::max<std::size_t>(1, points.size() / 20000);
  for (std::size_t i = 0; i < points.size(); i += stride) {
    const Eigen::Vector3f& p = points[i];
    if ((p.array() >= v.box_min.array()).all() && (p.array() <= v.box_max.array()).all()) sample.push_back(p);
  }
  auto fits = [&](float dist) {
    const Pose pose = lookAt(v.target + dist * dir, v.target, v.up);
    const Eigen::Matrix3f Rt = pose.linear().transpose().cast<float>();
    const Eigen::Vector3f t = pose.translation().cast<float>();
    for (const auto& p : sample) {
      const Eigen::Vector3f c = Rt * (p - t);
      if (c.z() <= 0.01f) return false;
      const double u = K.fx * static_cast<double>(c.x() / c.z()) + K.cx, w = K.fy * static_cast<double>(c.y() / c.z()) + K.cy;
      if (u < 0 || u >= width || w < 0 || w >= height) return false;
    }
    return true;
  };
  float lo = 0.1f * far_dist, hi = far_dist;
  for (int it = 0; it < 24; ++it) {
    const float mid = 0.5f * (lo + hi);
    (fits(mid) ? hi : lo) = mid;
  }
  const float dist = static_cast<float>(config.margin) * hi;
  v.eye = v.target + dist * dir;
  v.camera_to_world = lookAt(v.eye, v.target, v.up);
  return v;
}

MapViews renderMapViews(const map::SurfelMap& m, const semantics::OutputInstances& shown, const Intrinsics& K,
                        int width, int height, const Pose& pose, int now) {
  // The culling distance must reach past the farthest surfel in view.
  Eigen::Vector3f lo = Eigen::Vector3f::Constant(std::numeric_limits<float>::max()), hi = -lo;
  for (std::size_t i = 0; i < m.slots(); ++i) {
    if (!m.alive[i]) continue;
    lo = lo.cwiseMin(m.position[i]);
    hi = hi.cwiseMax(m.position[i]);
  }
  map::RenderConfig rc;
  rc.near = 0.01;
  rc.far = 1.0;
  if (lo.x() <= hi.x()) {
    const Eigen::Vector3d c = (0.5f * (lo + hi)).cast<double>();
    rc.far = (c - pose.translation()).norm() + 0.5 * static_cast<double>((hi - lo).norm()) + 0.1;
  }
  const map::SplatRenderer renderer(rc, K, width, height);
  const map::RenderedModel r = renderer.render(m, pose, map::SurfelFilter::Stable, now, false);
  MapViews out;
  out.rgb.create(height, width, CV_8UC3);
  out.instances.create(height, width, CV_8UC3);
  for (int v = 0; v < height; ++v) {
    const int* idx = r.index.ptr<int>(v);
    const int* inst = r.instance.ptr<int>(v);
    const cv::Vec3b* col = r.colour.ptr<cv::Vec3b>(v);
    cv::Vec3b* orgb = out.rgb.ptr<cv::Vec3b>(v);
    cv::Vec3b* oins = out.instances.ptr<cv::Vec3b>(v);
    for (int u = 0; u < width; ++u) {
      if (idx[u] < 0) {
        orgb[u] = oins[u] = cv::Vec3b(255, 255, 255);
        continue;
      }
      orgb[u] = col[u];
      const auto c = semantics::instanceColourRgb8(shown(inst[u]));
      oins[u] = cv::Vec3b(c[2], c[1], c[0]);
    }
  }
  return out;
}

}  // namespace instamap::report
