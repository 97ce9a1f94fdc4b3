#include "instamap/eval/segmentation_iou.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include <opencv2/imgcodecs.hpp>

#include "instamap/core/error.hpp"
#include "instamap/io/run_folder.hpp"
#include "instamap/util/json.hpp"
#include "instamap/io/predictions.hpp"
#include "instamap/io/sequence.hpp"
#include "instamap/semantics/instance_fusion.hpp"
#include "instamap/semantics/segmenter.hpp"

namespace fs = std::filesystem;

namespace instamap::eval {

std::vector<int> hungarianMaximize(const Eigen::MatrixXd& weight) {
  // Square cost matrix (minimisation of max - w), potentials method.
  const int rows = static_cast<int>(weight.rows()), cols = static_cast<int>(weight.cols());
  const int n = std::max(rows, cols);
  std::vector<int> result(static_cast<std::size_t>(rows), -1);
  if (rows == 0 || cols == 0) return result;
  const double top = std::max(weight.maxCoeff(), 0.0);
  auto cost = [&](int r, int c) { return r < rows && c < cols ? top - std::max(weight(r, c), 0.0) : top; };
  const double inf = std::numeric_limits<double>::infinity();
  std::vector<double> u(static_cast<std::size_t>(n + 1)), v(static_cast<std::size_t>(n + 1));
  std::vector<int> p(static_cast<std::size_t>(n + 1)), way(static_cast<std::size_t>(n + 1));
  for (int i = 1; i <= n; ++i) {
    p[0] = i;
    int j0 = 0;
    std::vector<double> minv(static_cast<std::size_t>(n + 1), inf);
    std::vector<char> used(static_cast<std::size_t>(n + 1), 0);
    do {
      used[static_cast<std::size_t>(j0)] = 1;
      const int i0 = p[static_cast<std::size_t>(j0)];
      double delta = inf;
      int j1 = 0;
      for (int j = 1; j <= n; ++j) {
        if (used[static_cast<std::size_t>(j)]) continue;
        const double cur = cost(i0 - 1, j - 1) - u[static_cast<std::size_t>(i0)] - v[static_cast<std::size_t>(j)];
        if (cur < minv[static_cast<std::size_t>(j)]) {
          minv[static_cast<std::size_t>(j)] = cur;
          way[static_cast<std::size_t>(j)] = j0;
        }
        if (minv[static_cast<std::size_t>(j)] < delta) {
          delta = minv[static_cast<std::size_t>(j)];
          j1 = j;
        }
      }
      for (int j = 0; j <= n; ++j) {
        if (used[static_cast<std::size_t>(j)]) {
          u[static_cast<std::size_t>(p[static_cast<std::size_t>(j)])] += delta;
          v[static_cast<std::size_t>(j)] -= delta;
        } else {
          minv[static_cast<std::size_t>(j)] -= delta;
        }
      }
      j0 = j1;
    } while (p[static_cast<std::size_t>(j0)] != 0);
    do {
      const int j1 = way[static_cast<std::size_t>(j0)];
      p[static_cast<std::size_t>(j0)] = p[static_cast<std::size_t>(j1)];
      j0 = j1;
    } while (j0);
  }
  for (int j = 1; j <= n; ++j) {
    const int r = p[static_cast<std::size_t>(j)] - 1, c = j - 1;
    if (r < rows && c < cols && weight(r, c) > 0) result[static_cast<std::size_t>(r)] = c;
  }
  return result;
}

std::map<std::pair<int, int>, std::size_t> jointLabelCounts(const cv::Mat& a, const cv::Mat& b) {
  cv::Mat A, B;
  a.convertTo(A, CV_32S);
  b.convertTo(B, CV_32S);
  std::map<std::pair<int, int>, std::size_t> out;
  for (int v = 0; v < A.rows; ++v) {
    const int* ra = A.ptr<int>(v);
    const int* rb = B.ptr<int>(v);
    int last_a = -1, last_b = -1;
    std::size_t run = 0;
    for (int u = 0; u < A.cols; ++u) {
      if (ra[u] == last_a && rb[u] == last_b) {
        ++run;
        continue;
      }
      if (run) out[{last_a, last_b}] += run;
      last_a = ra[u];
      last_b = rb[u];
      run = 1;
    }
    if (run) out[{last_a, last_b}] += run;
  }
  return out;
}

namespace {

cv::Mat readLabels(const fs::path& file, cv::Size size) {
  if (!fs::exists(file)) throw InputError(file, "label image not found");
  cv::Mat m = cv::imread(file.string(), cv::IMREAD_UNCHANGED);
  if (m.empty()) throw InputError(file, "cannot decode label image");
  if (m.type() != CV_16UC1 && m.type() != CV_8UC1) throw InputError(file, "label image must be 8- or 16-bit single-channel");
  if (!size.empty() && m.size() != size) throw InputError(file, "label image size differs from the sequence's");
  return m;
}

struct FrameCounts {
  std::map<std::pair<int, int>, std::size_t> map_gt;  // (map id, gt id)
  std::map<int, std::size_t> gt_area, map_area;
  std::map<int, double> single;  // gt id -> best single-frame IoU
};

}  // namespace

IouResult evaluateIou(const fs::path& sequence, const fs::path& run_dir, const IouOptions& options) {
  const io::Sequence seq = io::Sequence::open(sequence);
  const semantics::GroundTruthInstances gt = semantics::readGroundTruthInstances(sequence / "instances.json");
  const fs::path pred_dir = options.predictions.empty() ? sequence / "predictions" : options.predictions;
  if (!fs::is_directory(pred_dir)) throw InputError(pred_dir, "predictions folder not found");
  // A run that was killed left masks of an unknown set of frames: refused. A
  // finished (or interrupted) run processed its first frames_processed frames,
  // and each of them must have its mask.
  const std::string state = io::outputState(run_dir, "run");
  if (state == "running") {
    throw InputError(run_dir, "the run did not finish (killed or failed: its marker still says running); "
                              "its masks are incomplete");
  }
  if (!fs::is_directory(run_dir / "masks")) throw InputError(run_dir / "masks", "no reprojected masks (run with detections, without --no-masks)");
  std::vector<FrameCounts> frames;
  std::map<int, int> map_index, gt_index;  // id -> matrix row / column
  cv::Size size;
  const double cut = semantics::maskByteCut(options.mask_threshold);
  std::size_t expected = seq.size();
  if (fs::exists(run_dir / "report.json")) {
    const json::Value report = json::parseFile(run_dir / "report.json");
    try {
      const double n = report.numberAt("frames_processed");
      if (!(n >= 0.0 && n == std::floor(n))) throw std::runtime_error("'frames_processed' must be a whole number");
      expected = n < static_cast<double>(expected) ? static_cast<std::size_t>(n) : expected;
    } catch (const std::runtime_error& e) {
      throw InputError(run_dir / "report.json", e.what());
    }
  } else if (!state.empty()) {
    throw InputError(run_dir / "report.json", "not found: the run's outputs are incomplete");
  }
  for (std::size_t i = 0; i < expected; ++i) {
    const std::string& stem = seq.info(i).stem;
    const fs::path mask_file = run_dir / "masks" / (stem + ".png");
    if (!fs::exists(mask_file)) {
      throw InputError(mask_file, "missing: the run processed frame " + std::to_string(i) + " of " +
                                      sequence.string() + " but has no mask for it (another sequence's run?)");
    }
    const cv::Mat map_mask = readLabels(mask_file, size);
    size = map_mask.size();
    const cv::Mat labels = readLabels(sequence / "labels" / (stem + ".png"), size);
    FrameCounts fc;
    for (const auto& [ab, n] : jointLabelCounts(map_mask, labels)) {
      if (ab.second != 0) fc.gt_area[ab.second] += n;
      if (ab.first != 0) fc.map_area[ab.first] += n;
      if (ab.first != 0 && ab.second != 0) fc.map_gt[ab] += n;
    }
    for (auto it = fc.gt_area.begin(); it != fc.gt_area.end();) {
      it = it->second < options.min_gt_pixels ? fc.gt_area.erase(it) : std::next(it);
    }
    for (const auto& [id, n] : fc.gt_area) {
      if (id >= static_cast<int>(gt.instance_class.size()) || gt.instance_class[static_cast<std::size_t>(id)] < 0)
        throw InputError(sequence / "labels" / (stem + ".png"), "label " + std::to_string(id) + " is not in instances.json");
      fc.single[id] = 0.0;
      gt_index.emplace(id, 0);
    }
    for (const auto& [id, n] : fc.map_area) map_index.emplace(id, 0);
    // Single-frame predictions: each matched to the ground-truth object of largest IoU.
    if (const auto pred = io::readPredictions(pred_dir, stem, size)) {
      for (const auto& inst : pred->instances) {
        cv::Mat bin = inst.mask > cut;
        cv::Mat bin16;
        bin.convertTo(bin16, CV_16U, 1.0 / 255.0);
        std::size_t area = 0;
        std::map<int, std::size_t> inter;
        for (const auto& [ab, n] : jointLabelCounts(bin16, labels)) {
          if (ab.first == 0) continue;
          area += n;
          if (ab.second != 0) inter[ab.second] += n;
        }
        int best = 0;
        double best_iou = 0.0;
        for (const auto& [id, n] : inter) {
          const auto ga = fc.gt_area.find(id);
          if (ga == fc.gt_area.end()) continue;
          const double iou = iouFromCounts(n, area, ga->second);
          if (iou > best_iou) {
            best_iou = iou;
            best = id;
          }
        }
        if (best != 0) fc.single[best] = std::max(fc.single[best], best_iou);
      }
    }
    frames.push_back(std::move(fc));
  }
  if (frames.empty()) throw InputError(run_dir / "masks", "no mask matches a frame of " + sequence.string());
  int k = 0;
  for (auto& [id, idx] : map_index) idx = k++;
  k = 0;
  for (auto& [id, idx] : gt_index) idx = k++;
  Eigen::MatrixXd overlap = Eigen::MatrixXd::Zero(static_cast<Eigen::Index>(map_index.size()), static_cast<Eigen::Index>(gt_index.size()));
  for (const auto& fc : frames)
    for (const auto& [ab, n] : fc.map_gt)
      if (gt_index.count(ab.second)) overlap(map_index[ab.first], gt_index[ab.second]) += static_cast<double>(n);
  const std::vector<int> assign = hungarianMaximize(overlap);
  std::map<int, int> map_of_gt;  // gt id -> map id
  for (const auto& [mid, row] : map_index) {
    const int col = assign[static_cast<std::size_t>(row)];
    if (col < 0) continue;
    for (const auto& [gid, c] : gt_index)
      if (c == col) map_of_gt[gid] = mid;
  }
  IouResult res;
  res.frames = frames.size();
  std::map<int, ObjectIou> per;
  double sum_single = 0, sum_map = 0;
  for (const auto& fc : frames) {
    for (const auto& [gid, area] : fc.gt_area) {
      ObjectIou& o = per[gid];
      o.gt_id = gid;
      const auto mm = map_of_gt.find(gid);
      double iou = 0.0;
      if (mm != map_of_gt.end()) {
        o.map_id = mm->second;
        const auto inter = fc.map_gt.find({mm->second, gid});
        const auto ma = fc.map_area.find(mm->second);
        iou = iouFromCounts(inter == fc.map_gt.end() ? 0 : inter->second, ma == fc.map_area.end() ? 0 : ma->second, area);
      }
      const double single = fc.single.at(gid);
      o.single_frame += single;
      o.map += iou;
      ++o.frames;
      sum_single += single;
      sum_map += iou;
      ++res.pairs;
    }
  }
  // Precision and recall of the matched instance over all frames, and how
  // many map instances have this object as their largest overlap.
  std::map<int, double> inter_total, map_total, gt_total;
  std::map<int, std::map<int, double>> by_map;  // map id -> gt id -> pixels
  for (const auto& fc : frames) {
    for (const auto& [ab, n] : fc.map_gt) by_map[ab.first][ab.second] += static_cast<double>(n);
    for (const auto& [mid, n] : fc.map_area) map_total[mid] += static_cast<double>(n);
    for (const auto& [gid, n] : fc.gt_area) gt_total[gid] += static_cast<double>(n);
  }
  for (const auto& [gid, mid] : map_of_gt) {
    const auto it = by_map[mid].find(gid);
    inter_total[gid] = it == by_map[mid].end() ? 0.0 : it->second;
  }
  std::map<int, int> fragments;
  for (const auto& [mid, row] : by_map) {
    int best = 0;
    double most = 0.0;
    for (const auto& [gid, n] : row)
      if (gid != 0 && n > most) {
        most = n;
        best = gid;
      }
    if (best != 0) ++fragments[best];
  }
  for (auto& [gid, o] : per) {
    if (map_of_gt.count(gid)) {
      const double mt = map_total[map_of_gt[gid]], gtt = gt_total[gid];
      o.map_precision = mt > 0 ? inter_total[gid] / mt : 0.0;
      o.map_recall = gtt > 0 ? inter_total[gid] / gtt : 0.0;
    }
    o.map_instances = fragments[gid];
    o.area_fraction = o.frames > 0 && size.area() > 0
                          ? gt_total[gid] / (static_cast<double>(o.frames) * static_cast<double>(size.area()))
                          : 0.0;
    o.gt_class = gt.classes[static_cast<std::size_t>(gt.instance_class[static_cast<std::size_t>(gid)])];
    o.single_frame /= o.frames;
    o.map /= o.frames;
    res.objects.push_back(o);
  }
  if (res.pairs) {
    res.single_frame = sum_single / static_cast<double>(res.pairs);
    res.map = sum_map / static_cast<double>(res.pairs);
  }
  return res;
}

}  // namespace instamap::eval
