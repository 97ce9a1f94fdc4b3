#include <atomic>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <iostream>
#include <stdexcept>

#include <omp.h>
#include <opencv2/imgcodecs.hpp>
#include <unistd.h>

#include "args.hpp"
#include "commands.hpp"
#include "instamap/core/error.hpp"
#include "instamap/io/camera_config.hpp"
#include "instamap/io/image_file.hpp"
#include "instamap/io/run_folder.hpp"
#include "instamap/io/predictions.hpp"
#include "instamap/io/sequence.hpp"
#include "instamap/io/surfel_ply.hpp"
#include "instamap/io/trajectory_io.hpp"
#include "instamap/pipeline/mapper.hpp"
#include "instamap/pipeline/run_output.hpp"
#include "instamap/pipeline/run_report.hpp"
#include "instamap/semantics/instance_export.hpp"
#include "instamap/semantics/segmenter.hpp"
#include "instamap/synth/detector_sim.hpp"

namespace instamap::cli {
namespace {

// Set by SIGINT/SIGTERM: the loop stops after the current frame and the run
// is reported as interrupted (the trajectory is flushed line by line anyway).
volatile std::sig_atomic_t g_stop = 0;
void onSignal(int) { g_stop = 1; }

void checkPredictionsFolder(const std::filesystem::path& dir) {
  if (std::filesystem::is_directory(dir)) return;
  throw InputError(dir, std::filesystem::exists(dir) ? "is a file, not a predictions folder" : "predictions folder not found");
}

std::unique_ptr<tracking::RgbWeightProvider> makeWeightProvider(const std::string& spec, double default_w) {
  try {
    return tracking::makeRgbWeightProvider(spec, default_w, "--rgb-weight");
  } catch (const std::invalid_argument& e) {
    throw UsageError(e.what());
  }
}

std::unique_ptr<semantics::InstanceSegmenter> makeSegmenter(const std::string& spec, const io::Sequence& seq,
                                                           const std::filesystem::path& pred_dir, bool strict,
                                                           std::uint64_t seed, const std::string& model) {
  if (spec == "none") return nullptr;
  if (spec == "simulated") {
    synth::DetectorSimConfig dc;
    try {
      dc = synth::detectorModel(model);
    } catch (const std::invalid_argument& e) {
      throw UsageError(std::string("--detector: ") + e.what());
    }
    return std::make_unique<semantics::SimulatedSegmenter>(seq.dir(), dc, seed);
  }
  if (spec == "predictions") {
    checkPredictionsFolder(pred_dir);
    return std::make_unique<semantics::PredictionsSegmenter>(pred_dir, strict);
  }
  if (spec.empty()) {  // predictions when the folder exists, else geometry only
    if (!std::filesystem::is_directory(pred_dir)) return nullptr;
    return std::make_unique<semantics::PredictionsSegmenter>(pred_dir, strict);
  }
  throw UsageError("--detections: expected predictions, simulated or none, got '" + spec + "'");
}

}  // namespace

int cmdRun(const ArgList& argv) {
  std::string seq_dir, out, intrinsics, config_file, predictions, rgb_weight;
  double depth_scale = 0.0;
  int frames = 0, threads = 0;
  bool quiet = false, print_config = false, describe = false, strict = false, no_refine = false, no_masks = false,
       no_loop_closure = false;
  bool overwrite = false;
  std::string detections, detector_model = "under";
  int seed = 1;
  int report_points = 1000000;
  Args a("run", "Track and map an RGB-D sequence (TUM layout): writes trajectory.txt (the online estimate,\n"
                "flushed per frame), trajectory_final.txt (every pose after the loop closures),\n"
                "map.ply, report.json and frame_times.csv into --out. With detections (SEQUENCE/predictions,\n"
                "or --detections) it also fuses instances and writes instances.json, objects/*.ply,\n"
                "map_instances.ply and masks/<stem>.png (instance ids reprojected from the final map).\n"
                "It also writes map_rgb.png (and map_instances.png): the final map from an overview pose, and\n"
                "report.html: figures, plots and an interactive 3D view in one file (see instamap view).");
  a.positional("SEQUENCE", "sequence folder", &seq_dir, false)
      .option("--out", "DIR", "output folder: new, empty, or an earlier run (with --overwrite)", &out)
      .option("--intrinsics", "fx,fy,cx,cy", "camera intrinsics (overrides camera.txt)", &intrinsics)
      .option("--depth-scale", "UNITS", "depth units per metre (overrides camera.txt)", &depth_scale)
      .option("--frames", "N", "process only the first N frames (0 = all)", &frames)
      .option("--config", "FILE", "JSON file with parameters (see --print-config)", &config_file)
      .option("--print-config", "print every parameter with its value as JSON and exit", &print_config)
      .option("--describe-config", "print every parameter with its default and meaning, and exit", &describe)
      .option("--threads", "N", "OpenMP threads (0 = all cores)", &threads)
      .option("--rgb-weight", "const:W|predictions|learned[:FILE]",
              "photometric weight: constant (default pipeline.rgb_weight), the predictions' \"weight\" times\n"
              "pipeline.rgb_weight, or a learned model (default: the shipped models/rgb_weight.json); scaled\n"
              "to 0 where colour is found not registered to depth (pipeline.colour_check)", &rgb_weight)
      .option("--predictions", "DIR", "predictions folder (default SEQUENCE/predictions)", &predictions)
      .option("--detections", "predictions|simulated|none",
              "instance detections: the predictions folder (default when it exists), the simulated detector on\n"
              "SEQUENCE/labels, or none", &detections)
      .option("--strict", "invalid predictions are fatal (default: the frame's detections are skipped and counted)", &strict)
      .option("--no-refine", "turn boundary refinement off (ablation)", &no_refine)
      .option("--no-loop-closure", "no local or global loop closure (trajectory_final.txt is then the online estimate)",
              &no_loop_closure)
      .option("--no-masks", "do not write masks/ (reprojected instance masks)", &no_masks)
      .option("--seed", "N", "seed of the simulated detector", &seed)
      .option("--detector", "under|bleed|coarse", "error model of the simulated detector (see instamap synth --help)",
              &detector_model)
      .option("--report-points", "N", "point budget of report.html, the viewer page of the run (0 = no report.html)",
              &report_points)
      .option("--overwrite", "replace an earlier instamap run in --out (only its own files are removed first)", &overwrite)
      .option("--quiet", "no progress or summary output", &quiet);
  if (!a.parse(argv)) return 0;
  pipeline::MapperConfig cfg;
  if (!config_file.empty()) pipeline::loadConfigFile(cfg, config_file);
  if (print_config) {
    std::cout << pipeline::configToJson(cfg).dump(2) << '\n';
    return 0;
  }
  if (describe) {
    std::cout << pipeline::describeConfig(cfg);
    return 0;
  }
  if (seq_dir.empty()) throw UsageError("missing argument SEQUENCE (see --help)");
  if (out.empty()) throw UsageError("missing --out DIR");
  if (frames < 0) throw UsageError("--frames must be non-negative");
  if (report_points < 0) throw UsageError("--report-points must be non-negative");
  applyThreads(threads);
  if (no_refine) cfg.semantics.refinement.enabled = false;
  if (no_loop_closure) cfg.loop_closure.enabled = false;

  io::SequenceOptions so;
  if (!intrinsics.empty()) so.camera.intrinsics = io::parseIntrinsicsFlag(intrinsics);
  if (a.given("--depth-scale")) so.camera.depth_units_per_metre = depth_scale;
  const io::Sequence seq = io::Sequence::open(seq_dir, so);
  const std::filesystem::path pred_dir = predictions.empty() ? seq.dir() / "predictions" : std::filesystem::path(predictions);
  if (!predictions.empty()) checkPredictionsFolder(pred_dir);
  if (a.given("--detector") && detections != "simulated") throw UsageError("--detector goes with --detections simulated");
  auto segmenter = makeSegmenter(detections, seq, pred_dir, strict, static_cast<std::uint64_t>(seed), detector_model);
  auto weight = makeWeightProvider(rgb_weight, cfg.pipeline.rgb_weight);
  const bool want_predicted_weight = rgb_weight == "predictions";
  const std::size_t n = frames > 0 ? std::min<std::size_t>(static_cast<std::size_t>(frames), seq.size()) : seq.size();
  const auto first = seq.load(0);  // fixes and checks the image size and intrinsics
  const auto& K = seq.camera().K;
  if (!quiet) {
    std::cerr << "instamap run: " << seq.dir().string() << ", " << n << " of " << seq.size() << " frames, "
              << first.rgb.cols << "x" << first.rgb.rows << "\n  camera fx " << K.fx << " fy " << K.fy << " cx " << K.cx
              << " cy " << K.cy << ", " << seq.camera().depth_units_per_metre << " units/m (" << seq.camera().source
              << ")\n  photometric weight " << weight->describe() << ", " << omp_get_max_threads() << " threads\n"
              << "  detections: " << (segmenter ? segmenter->describe() : std::string("none (geometry only)"))
              << (segmenter && !cfg.semantics.refinement.enabled ? ", boundary refinement off" : "") << '\n';
  }
  // Nothing is written before the output folder is known to be safe to use.
  std::vector<std::filesystem::path> inputs = {seq.dir(), pred_dir};
  if (!config_file.empty()) inputs.emplace_back(config_file);
  if (rgb_weight.rfind("learned:", 0) == 0) inputs.emplace_back(rgb_weight.substr(8));
  io::OutputFolder folder = io::OutputFolder::prepare(out, io::runLayout(), inputs, overwrite);
  const std::filesystem::path out_dir = folder.dir();
  io::TrajectoryWriter traj(out_dir / "trajectory.txt");
  pipeline::Mapper mapper(cfg, seq.camera(), first.rgb.cols, first.rgb.rows, std::move(weight));
  if (segmenter) mapper.enableSemantics();
  if (no_masks) mapper.keepDepthEdges(false);  // nothing would read them
  std::vector<pipeline::RunFrame> done;  // per processed frame, for the reprojected masks
  pipeline::RunReport report;
  std::signal(SIGINT, onSignal);
  std::signal(SIGTERM, onSignal);
  const bool progress = !quiet && isatty(STDERR_FILENO);
  io::FrameStream stream(seq, 0, n);
  while (!g_stop) {
    std::optional<io::Frame> f = stream.next();
    if (!f) break;
    std::optional<double> pw;
    std::optional<semantics::FrameSegmentation> det;
    if (segmenter) {
      const auto s0 = std::chrono::steady_clock::now();
      det = segmenter->segment({f->index, f->info.stem, f->rgb.size(), &f->rgb});
      report.addDetectionInput(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - s0).count());
    }
    if (want_predicted_weight) {
      if (segmenter) {
        pw = det ? det->weight : std::nullopt;  // a skipped frame was already reported; its weight falls back
      } else {
        try {
          pw = io::readPredictedWeight(pred_dir, f->info.stem);
        } catch (const InputError& e) {
          if (strict) throw;
          std::cerr << "instamap: warning: " << e.what() << " (the frame uses the fallback weight)\n";
        }
      }
    }
    const pipeline::FrameResult r = mapper.process(f->rgb, f->depth, pw, det ? &*det : nullptr, f->info.timestamp);
    done.push_back({f->info.stem, f->info.timestamp, f->info.stamp_text, r.pose});
    if (!isValidPose(r.pose, 1e-6)) throw InputError(f->info.rgb, "tracking produced an invalid pose");
    traj.write(f->info.timestamp, r.pose, f->info.stamp_text);
    report.add(r, stream.lastWaitMs());
    if (progress) {
      const double secs = report.totalSeconds(), fps = static_cast<double>(report.frames()) / std::max(secs, 1e-9);
      std::fprintf(stderr, "\r  frame %zu/%zu  %.1f fps  ETA %.0f s  surfels %zu%s   ", report.frames(), n, fps,
                   static_cast<double>(n - report.frames()) / std::max(fps, 1e-9), mapper.map().size(),
                   r.lost ? "  LOST" : "");
    }
  }
  if (progress) std::fprintf(stderr, "\n");
  if (const auto applied = mapper.flush()) report.addLoopApplied(*applied);  // a closure at the last frame
  const bool interrupted = g_stop != 0;
  std::signal(SIGINT, SIG_DFL);
  std::signal(SIGTERM, SIG_DFL);
  traj.close();
  pipeline::RunOutputOptions oo;
  oo.semantic = segmenter != nullptr;
  oo.masks = !no_masks;
  oo.skipped_detection_frames = segmenter ? segmenter->skippedFrames() : 0;
  oo.interrupted = interrupted;
  oo.sequence = seq.dir().string();
  oo.report_max_points = static_cast<std::size_t>(report_points);
  // The ground truth, when the sequence has one, gives report.json its ATE; a
  // broken file does not stop the run (eval ate reports it in full).
  std::optional<Trajectory> gt;
  if (std::filesystem::exists(seq.dir() / "groundtruth.txt")) {
    try {
      gt = io::readTrajectory(seq.dir() / "groundtruth.txt");
      oo.ground_truth = &*gt;
    } catch (const InputError& e) {
      std::cerr << "instamap run: warning: " << e.what() << " (report.json has no ATE)\n";
    }
  }
  const pipeline::RunOutputSummary written = pipeline::writeRunOutputs(out_dir, mapper, report, done, oo);
  folder.finish(interrupted);
  if (!quiet) {
    std::printf("frames %zu (lost %zu), surfels %zu, median track+fuse %.1f ms, %.1f fps overall\n", report.frames(),
                report.lost(), written.surfels_written, report.medianTrackFuseMs(),
                static_cast<double>(report.frames()) / std::max(report.totalSeconds(), 1e-9));
    if (segmenter) {
      std::printf("instances %zu output (%zu created; output needs surfels and %d detections), frames with skipped "
                  "detections %zu\n", written.objects, mapper.instances().size(), mapper.config().semantics.min_observations,
                  segmenter->skippedFrames());
    }
  }
  if (interrupted) {
    std::cerr << "instamap run: interrupted after " << report.frames() << " frames; results so far are in " << out << '\n';
    return 130;
  }
  return 0;
}

}  // namespace instamap::cli
