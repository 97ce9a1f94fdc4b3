#include "instamap/eval/trajectory_plot.hpp"

#include <algorithm>
#include <cstdio>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "instamap/core/error.hpp"
#include "instamap/io/image_file.hpp"

namespace instamap::eval {
namespace {

struct Axes {
  cv::Rect box;
  double x0, x1, y0, y1;
  cv::Point map(double x, double y) const {
    const double u = (x - x0) / (x1 - x0), v = (y - y0) / (y1 - y0);
    return {box.x + static_cast<int>(u * box.width), box.y + box.height - static_cast<int>(v * box.height)};
  }
};

void frame(cv::Mat& img, const Axes& a, const std::string& title, const std::string& xl,
           const std::string& yl) {
  cv::rectangle(img, a.box, cv::Scalar(80, 80, 80), 1);
  cv::putText(img, title, {a.box.x, a.box.y - 12}, cv::FONT_HERSHEY_SIMPLEX, 0.6, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.3g", a.x0);
  cv::putText(img, buf, {a.box.x, a.box.y + a.box.height + 18}, cv::FONT_HERSHEY_SIMPLEX, 0.45, {60, 60, 60}, 1, cv::LINE_AA);
  std::snprintf(buf, sizeof buf, "%.3g", a.x1);
  cv::putText(img, buf, {a.box.x + a.box.width - 40, a.box.y + a.box.height + 18}, cv::FONT_HERSHEY_SIMPLEX, 0.45, {60, 60, 60}, 1, cv::LINE_AA);
  std::snprintf(buf, sizeof buf, "%.3g", a.y0);
  cv::putText(img, buf, {a.box.x - 55, a.box.y + a.box.height}, cv::FONT_HERSHEY_SIMPLEX, 0.45, {60, 60, 60}, 1, cv::LINE_AA);
  std::snprintf(buf, sizeof buf, "%.3g", a.y1);
  cv::putText(img, buf, {a.box.x - 55, a.box.y + 12}, cv::FONT_HERSHEY_SIMPLEX, 0.45, {60, 60, 60}, 1, cv::LINE_AA);
  cv::putText(img, xl, {a.box.x + a.box.width / 2 - 30, a.box.y + a.box.height + 36}, cv::FONT_HERSHEY_SIMPLEX, 0.5, {0, 0, 0}, 1, cv::LINE_AA);
  cv::putText(img, yl, {a.box.x - 55, a.box.y + a.box.height / 2}, cv::FONT_HERSHEY_SIMPLEX, 0.5, {0, 0, 0}, 1, cv::LINE_AA);
}

void polyline(cv::Mat& img, const Axes& a, const std::vector<double>& x, const std::vector<double>& y,
              const cv::Scalar& colour) {
  for (std::size_t i = 1; i < x.size(); ++i) {
    cv::line(img, a.map(x[i - 1], y[i - 1]), a.map(x[i], y[i]), colour, 2, cv::LINE_AA);
  }
}

}  // namespace

void plotAte(const AteResult& ate, const std::filesystem::path& png, const std::string& title) {
  cv::Mat img(560, 1200, CV_8UC3, cv::Scalar(255, 255, 255));
  const auto n = static_cast<std::size_t>(ate.gt_xyz.cols());
  // Top view: the two ground-truth axes with the largest extent.
  Eigen::Vector3d lo = ate.gt_xyz.rowwise().minCoeff(), hi = ate.gt_xyz.rowwise().maxCoeff();
  lo = lo.cwiseMin(ate.est_xyz_aligned.rowwise().minCoeff());
  hi = hi.cwiseMax(ate.est_xyz_aligned.rowwise().maxCoeff());
  const Eigen::Vector3d ext = hi - lo;
  int ax = 0, ay = 1;
  if (ext[2] > std::min(ext[0], ext[1])) {
    if (ext[0] < ext[1]) ax = 2; else ay = 2;
  }
  if (ax > ay) std::swap(ax, ay);
  const double half = 0.55 * std::max({ext[ax], ext[ay], 1e-3});
  const double mx = 0.5 * (lo[ax] + hi[ax]), my = 0.5 * (lo[ay] + hi[ay]);
  Axes top{cv::Rect(80, 50, 440, 440), mx - half, mx + half, my - half, my + half};
  const char* names = "xyz";
  frame(img, top, "top view (metres)", std::string(1, names[ax]), std::string(1, names[ay]));
  std::vector<double> gx(n), gy(n), ex(n), ey(n), t(n);
  for (std::size_t i = 0; i < n; ++i) {
    const auto c = static_cast<Eigen::Index>(i);
    gx[i] = ate.gt_xyz(ax, c);
    gy[i] = ate.gt_xyz(ay, c);
    ex[i] = ate.est_xyz_aligned(ax, c);
    ey[i] = ate.est_xyz_aligned(ay, c);
    t[i] = ate.gt_stamps[i] - ate.gt_stamps[0];
  }
  polyline(img, top, gx, gy, cv::Scalar(40, 40, 40));
  polyline(img, top, ex, ey, cv::Scalar(30, 100, 230));

  // Per-axis error over time.
  double emax = 1e-6;
  std::vector<std::vector<double>> err(3, std::vector<double>(n));
  for (std::size_t i = 0; i < n; ++i) {
    for (int k = 0; k < 3; ++k) {
      const auto c = static_cast<Eigen::Index>(i);
      err[static_cast<std::size_t>(k)][i] = ate.est_xyz_aligned(k, c) - ate.gt_xyz(k, c);
      emax = std::max(emax, std::abs(err[static_cast<std::size_t>(k)][i]));
    }
  }
  Axes errs{cv::Rect(680, 50, 480, 440), 0.0, std::max(t.back(), 1e-3), -1.1 * emax, 1.1 * emax};
  frame(img, errs, "error per axis (metres)", "time (s)", "");
  cv::line(img, errs.map(errs.x0, 0), errs.map(errs.x1, 0), cv::Scalar(200, 200, 200), 1);
  const cv::Scalar colours[3] = {{60, 60, 220}, {60, 170, 60}, {220, 100, 40}};
  for (int k = 0; k < 3; ++k) polyline(img, errs, t, err[static_cast<std::size_t>(k)], colours[k]);

  char buf[160];
  std::snprintf(buf, sizeof buf, "%s  ATE RMSE %.4f m (%zu pairs)   black: ground truth, orange: estimate;  x red, y green, z blue",
                title.c_str(), ate.rmse, ate.pairs);
  cv::putText(img, buf, {20, 540}, cv::FONT_HERSHEY_SIMPLEX, 0.5, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
  if (png.extension() != ".png") throw InputError(png, "the plot is written as PNG: name it FILE.png");
  io::writeImage(png, img);
}

}  // namespace instamap::eval
