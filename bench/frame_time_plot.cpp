// Per-frame time plot for docs/benchmarks.md: the SLAM frame (preprocess +
// predict + track + fuse, from frame_times.csv) of one or more runs over
// their frames, with the 33 ms real-time line.
// Usage: instamap_bench_frame_time_plot OUT.png LABEL=RUN_DIR [LABEL=RUN_DIR ...]
#include <algorithm>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

namespace {

struct Series {
  std::string label;
  std::vector<double> ms;
};

/// The SLAM frame time of every row of RUN_DIR/frame_times.csv.
std::vector<double> readSlamTimes(const std::string& dir) {
  const std::string path = dir + "/frame_times.csv";
  std::ifstream in(path);
  if (!in) throw std::runtime_error(path + ": cannot be read");
  std::string line;
  std::getline(in, line);
  std::vector<std::string> names;
  {
    std::stringstream ss(line);
    for (std::string c; std::getline(ss, c, ',');) names.push_back(c);
  }
  const char* wanted[] = {"preprocess_ms", "predict_ms", "track_ms", "fuse_ms"};
  std::vector<std::size_t> cols;
  for (const char* w : wanted) {
    const auto it = std::find(names.begin(), names.end(), w);
    if (it == names.end()) throw std::runtime_error(path + ": no column " + w);
    cols.push_back(static_cast<std::size_t>(it - names.begin()));
  }
  std::vector<double> out;
  while (std::getline(in, line)) {
    std::vector<std::string> cells;
    std::stringstream ss(line);
    for (std::string c; std::getline(ss, c, ',');) cells.push_back(c);
    double sum = 0.0;
    for (const std::size_t c : cols) {
      if (c >= cells.size()) throw std::runtime_error(path + ": short row '" + line + "'");
      sum += std::stod(cells[c]);
    }
    out.push_back(sum);
  }
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 3) {
    std::cerr << "usage: instamap_bench_frame_time_plot OUT.png LABEL=RUN_DIR [LABEL=RUN_DIR ...]\n";
    return 2;
  }
  try {
    std::vector<Series> series;
    for (int a = 2; a < argc; ++a) {
      const std::string arg = argv[a];
      const auto eq = arg.find('=');
      if (eq == std::string::npos) throw std::runtime_error("'" + arg + "': expected LABEL=RUN_DIR");
      series.push_back({arg.substr(0, eq), readSlamTimes(arg.substr(eq + 1))});
    }
    std::size_t frames = 0;
    double top = 50.0;
    for (const auto& s : series) {
      frames = std::max(frames, s.ms.size());
      for (const double v : s.ms) top = std::max(top, v);
    }
    top = std::min(top, 600.0);  // clip rare spikes so the bulk stays readable
    const int W = 1000, H = 500, L = 70, R = 20, T = 30, B = 50;
    cv::Mat img(H, W, CV_8UC3, cv::Scalar(255, 255, 255));
    auto X = [&](double f) { return static_cast<int>(L + f / std::max<double>(1.0, static_cast<double>(frames - 1)) * (W - L - R)); };
    auto Y = [&](double ms) { return static_cast<int>(H - B - std::min(ms, top) / top * (H - T - B)); };
    const cv::Scalar grey(200, 200, 200), black(0, 0, 0);
    for (double ms = 0; ms <= top; ms += 50) {
      cv::line(img, {L, Y(ms)}, {W - R, Y(ms)}, grey, 1);
      cv::putText(img, std::to_string(static_cast<int>(ms)), {5, Y(ms) + 5}, cv::FONT_HERSHEY_SIMPLEX, 0.45, black, 1, cv::LINE_AA);
    }
    for (std::size_t f = 0; f < frames; f += 100) {
      cv::line(img, {X(static_cast<double>(f)), T}, {X(static_cast<double>(f)), H - B}, grey, 1);
      cv::putText(img, std::to_string(f), {X(static_cast<double>(f)) - 10, H - B + 20}, cv::FONT_HERSHEY_SIMPLEX, 0.45, black, 1, cv::LINE_AA);
    }
    cv::line(img, {L, Y(33)}, {W - R, Y(33)}, cv::Scalar(0, 0, 220), 2);
    cv::putText(img, "33 ms target", {W - R - 120, Y(33) - 6}, cv::FONT_HERSHEY_SIMPLEX, 0.45, cv::Scalar(0, 0, 220), 1, cv::LINE_AA);
    const cv::Scalar colours[] = {{180, 110, 30}, {40, 150, 40}, {30, 120, 230}, {150, 60, 150}};
    for (std::size_t k = 0; k < series.size(); ++k) {
      const cv::Scalar c = colours[k % 4];
      const auto& v = series[k].ms;
      for (std::size_t f = 1; f < v.size(); ++f)
        cv::line(img, {X(static_cast<double>(f - 1)), Y(v[f - 1])}, {X(static_cast<double>(f)), Y(v[f])}, c, 1, cv::LINE_AA);
      const int ly = T + 18 * static_cast<int>(k) + 10;
      cv::line(img, {L + 10, ly}, {L + 40, ly}, c, 2);
      cv::putText(img, series[k].label, {L + 48, ly + 5}, cv::FONT_HERSHEY_SIMPLEX, 0.45, black, 1, cv::LINE_AA);
    }
    cv::putText(img, "frame", {W / 2, H - 12}, cv::FONT_HERSHEY_SIMPLEX, 0.5, black, 1, cv::LINE_AA);
    cv::putText(img, "ms: preprocess + predict + track + fuse", {L, 20}, cv::FONT_HERSHEY_SIMPLEX, 0.5, black, 1, cv::LINE_AA);
    if (!cv::imwrite(argv[1], img)) throw std::runtime_error(std::string(argv[1]) + ": cannot be written");
  } catch (const std::exception& e) {
    std::cerr << "instamap_bench_frame_time_plot: error: " << e.what() << '\n';
    return 1;
  }
  return 0;
}
