// Per-frame quality of detection masks against a synthetic sequence's ground
// truth, as detected and after semantics::geometricOutline (issue 10). A
// development tool for the outline's rule: it needs no mapping, so a setting
// is judged on a few hundred frames in seconds; the map's numbers come from
// scripts/bench-instances.sh. It outlines on the frame's own (noisy) depth and
// normals; the mapper uses the fused map's surface where it has one, so the
// pipeline's outlines are better than these.
//
// Usage: instamap_bench_mask_quality SEQ [--config FILE] [--stride N]
//   SEQ: a folder written by `instamap synth` (labels/, predictions/);
//   --config: a run config; its semantics.outline* settings are used (on even
//   when the file leaves semantics.outline off).
// Prints, per ground-truth object and as a mean over objects, the pixel
// precision, recall and IoU summed over the frames.
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <iostream>
#include <map>
#include <string>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "instamap/io/predictions.hpp"
#include "instamap/io/sequence.hpp"
#include "instamap/pipeline/config.hpp"
#include "instamap/preprocess/frame_preprocessor.hpp"
#include "instamap/semantics/geometric_outline.hpp"
#include "instamap/util/json.hpp"

using namespace instamap;

namespace {

struct Counts {
  double tp = 0, fp = 0, fn = 0;
  void add(const cv::Mat& mask, const cv::Mat& gt) {
    const double m = cv::countNonZero(mask), g = cv::countNonZero(gt), both = cv::countNonZero(mask & gt);
    tp += both;
    fp += m - both;
    fn += g - both;
  }
  double precision() const { return tp / std::max(1.0, tp + fp); }
  double recall() const { return tp / std::max(1.0, tp + fn); }
  double iou() const { return tp / std::max(1.0, tp + fp + fn); }
};

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    std::cerr << "usage: instamap_bench_mask_quality SEQ [--config FILE] [--stride N]\n";
    return 2;
  }
  const std::filesystem::path dir = argv[1];
  pipeline::MapperConfig config;
  int stride = 3;
  std::string dump;  // --dump DIR: colour-coded masks of every evaluated frame (green TP, red FP, blue FN)
  for (int i = 2; i + 1 < argc; i += 2) {
    const std::string a = argv[i];
    if (a == "--config") {
      pipeline::applyConfigJson(config, json::parseFile(argv[i + 1]), argv[i + 1]);
    } else if (a == "--dump") {
      dump = argv[i + 1];
    } else if (a == "--stride") {
      stride = std::max(1, std::atoi(argv[i + 1]));
    } else {
      std::cerr << "unknown option " << a << "\n";
      return 2;
    }
  }
  try {
    const io::Sequence seq = io::Sequence::open(dir);
    const preprocess::FramePreprocessor pre(config.preprocess, seq.camera().K, seq.camera().depth_units_per_metre);
    semantics::GeometricOutlineConfig outline = config.semantics.association.outline;
    outline.enabled = true;
    const double threshold = config.semantics.association.mask_threshold;
    const double cut = semantics::maskByteCut(threshold);
    std::map<int, Counts> raw, refined;
    double outline_ms = 0.0;
    int outlines = 0;
    for (std::size_t f = 0; f < seq.size(); f += static_cast<std::size_t>(stride)) {
      const io::Frame frame = seq.load(f);
      const cv::Mat labels = cv::imread((dir / "labels" / (frame.info.stem + ".png")).string(), cv::IMREAD_UNCHANGED);
      const auto pred = io::readPredictions(dir / "predictions", frame.info.stem, frame.rgb.size());
      if (!pred || labels.empty()) continue;
      const preprocess::FramePyramid pyr = pre.process(frame.rgb, frame.depth);
      for (const auto& d : pred->instances) {
        const cv::Mat before = d.mask > cut;
        // The ground-truth object it detects: the label covering most of it.
        std::map<int, int> votes;
        for (int v = 0; v < labels.rows; ++v)
          for (int u = 0; u < labels.cols; ++u)
            if (before.at<std::uint8_t>(v, u) && labels.at<std::uint16_t>(v, u)) ++votes[labels.at<std::uint16_t>(v, u)];
        if (votes.empty()) continue;  // a false positive
        int id = 0, best = 0;
        for (const auto& [k, n] : votes)
          if (n > best) best = n, id = k;
        const cv::Mat gt = labels == id;
        const auto t0 = std::chrono::steady_clock::now();
        const cv::Mat after =
            semantics::geometricOutline(d.mask, threshold, pyr.levels[0].vertex, pyr.levels[0].normal, outline) > cut;
        outline_ms += std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
        ++outlines;
        if (!dump.empty()) {
          cv::Mat vis(gt.rows, 2 * gt.cols, CV_8UC3, cv::Scalar(0, 0, 0));
          for (int side = 0; side < 2; ++side) {
            const cv::Mat& m = side ? after : before;
            cv::Mat half = vis(cv::Rect(side * gt.cols, 0, gt.cols, gt.rows));
            frame.rgb.copyTo(half);
            half *= 0.4;
            half.setTo(cv::Scalar(0, 255, 0), m & gt);
            half.setTo(cv::Scalar(0, 0, 255), m & ~gt);
            half.setTo(cv::Scalar(255, 0, 0), ~m & gt);
          }
          // The object's box and 20 px around it, both sides, enlarged 4x.
          const cv::Rect box = (cv::boundingRect(gt | before) + cv::Size(40, 40) - cv::Point(20, 20)) &
                               cv::Rect(0, 0, gt.cols, gt.rows);
          cv::Mat crop, big, nvis;
          pyr.levels[0].normal.convertTo(nvis, CV_8UC3, 127.5, 127.5);
          nvis.setTo(cv::Scalar(0, 0, 0), pyr.levels[0].normal != pyr.levels[0].normal);
          cv::Mat zvis;
          pyr.levels[0].depth.convertTo(zvis, CV_8U, 255.0 / 2.0, 0);
          cv::cvtColor(zvis, zvis, cv::COLOR_GRAY2BGR);
          std::vector<cv::Mat> parts{vis(box), vis(box + cv::Point(gt.cols, 0)), nvis(box), zvis(box)};
          cv::hconcat(parts, crop);
          cv::resize(crop, big, cv::Size(), 4, 4, cv::INTER_NEAREST);
          cv::imwrite(dump + "/" + frame.info.stem + "_" + std::to_string(id) + ".png", big);
        }
        raw[id].add(before, gt);
        refined[id].add(after, gt);
      }
    }
    std::printf("outline: %.3f ms per mask (%d masks)\n", outline_ms / std::max(1, outlines), outlines);
    std::printf("object  detected: prec  rec   IoU   outlined: prec  rec   IoU\n");
    double mean[6] = {};
    for (const auto& [id, c] : raw) {
      const Counts& r = refined[id];
      std::printf("%6d            %.3f %.3f %.3f           %.3f %.3f %.3f\n", id, c.precision(), c.recall(), c.iou(),
                  r.precision(), r.recall(), r.iou());
      const double v[6] = {c.precision(), c.recall(), c.iou(), r.precision(), r.recall(), r.iou()};
      for (int k = 0; k < 6; ++k) mean[k] += v[k] / static_cast<double>(raw.size());
    }
    std::printf("  mean            %.3f %.3f %.3f           %.3f %.3f %.3f\n", mean[0], mean[1], mean[2], mean[3],
                mean[4], mean[5]);
  } catch (const std::exception& e) {
    std::cerr << "instamap_bench_mask_quality: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
