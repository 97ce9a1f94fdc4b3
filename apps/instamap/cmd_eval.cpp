#include <cstdio>
#include <iostream>

#include "args.hpp"
#include "commands.hpp"
#include "instamap/core/error.hpp"
#include "instamap/eval/eval_json.hpp"
#include "instamap/eval/trajectory_files.hpp"
#include "instamap/eval/trajectory_metrics.hpp"
#include "instamap/eval/reconstruction_error.hpp"
#include "instamap/eval/segmentation_iou.hpp"
#include "instamap/eval/trajectory_plot.hpp"
#include "instamap/io/run_folder.hpp"
#include "instamap/io/trajectory_io.hpp"
#include "instamap/util/json.hpp"

namespace instamap::cli {
namespace {

/// --json and --plot files may not overwrite an input or land inside an input folder.
void checkOutputs(const std::vector<std::string>& outputs, const std::vector<std::string>& inputs) {
  std::vector<std::filesystem::path> in;
  for (const auto& i : inputs)
    if (!i.empty()) in.emplace_back(i);
  for (const auto& o : outputs)
    if (!o.empty()) io::checkOutputFile(o, in);
}

int evalAte(const ArgList& argv) {
  std::string gt, est, json_out, plot;
  double max_dt = 0.02, offset = 0.0, scale = 1.0;
  Args a("eval ate", "Absolute trajectory error as the TUM RGB-D benchmark's evaluate_ate.py computes it:\n"
                     "timestamp association, Horn alignment without scale, translational RMSE.");
  a.positional("GT", "ground-truth trajectory (TUM format)", &gt)
      .positional("EST", "estimated trajectory (TUM format)", &est)
      .option("--max-dt", "S", "maximum timestamp difference of a matched pair (s)", &max_dt)
      .option("--offset", "S", "time offset added to the estimate's timestamps (s)", &offset)
      .option("--scale", "F", "scale applied to the estimate", &scale)
      .option("--json", "FILE", "write all figures as JSON", &json_out)
      .option("--plot", "FILE.png", "plot the aligned estimate over the ground truth", &plot);
  if (!a.parse(argv)) return 0;
  if (!(max_dt > 0)) throw UsageError("--max-dt must be positive");
  eval::AteOptions o;
  o.max_dt = max_dt;
  o.offset = offset;
  o.scale = scale;
  checkOutputs({json_out, plot}, {gt, est});
  const Trajectory g = eval::readNonEmptyTrajectory(gt), e = eval::readNonEmptyTrajectory(est);
  const eval::AteResult r = eval::ateOfTrajectories(g, e, o, gt, est);
  std::printf("ATE RMSE: %.6f m (%zu pairs)\n  mean %.6f  median %.6f  max %.6f  min %.6f\n", r.rmse, r.pairs, r.mean,
              r.median, r.max, r.min);
  if (!json_out.empty()) json::writeFile(json_out, eval::ateToJson(r, gt, est));
  if (!plot.empty()) eval::plotAte(r, plot, std::filesystem::path(est).filename().string());
  return 0;
}

int evalRpe(const ArgList& argv) {
  std::string gt, est, unit = "s", json_out;
  double delta = 1.0, offset = 0.0, scale = 1.0;
  Args a("eval rpe", "Relative pose error as the TUM RGB-D benchmark's evaluate_rpe.py --fixed_delta\n"
                     "computes it (all pairs, no random subsampling).");
  a.positional("GT", "ground-truth trajectory (TUM format)", &gt)
      .positional("EST", "estimated trajectory (TUM format)", &est)
      .option("--delta", "D", "pose pair distance", &delta)
      .option("--delta-unit", "s|frames", "unit of --delta", &unit)
      .option("--offset", "S", "time offset added to the estimate's timestamps (s)", &offset)
      .option("--scale", "F", "scale applied to the estimate", &scale)
      .option("--json", "FILE", "write all figures as JSON", &json_out);
  if (!a.parse(argv)) return 0;
  eval::RpeOptions o;
  const std::optional<eval::DeltaUnit> u = eval::parseDeltaUnit(unit);
  if (!u) throw UsageError("--delta-unit: expected s or frames, got '" + unit + "'");
  o.unit = *u;
  if (!(delta > 0)) throw UsageError("--delta must be positive");
  o.delta = delta;
  o.offset = offset;
  o.scale = scale;
  checkOutputs({json_out}, {gt, est});
  const Trajectory g = eval::readNonEmptyTrajectory(gt), e = eval::readNonEmptyTrajectory(est);
  const eval::RpeResult r = eval::rpeOfTrajectories(g, e, o, gt, est);
  std::printf("RPE translation RMSE: %.6f m, rotation RMSE: %.6f deg (%zu pairs, delta %g %s)\n", r.trans_rmse,
              r.rot_rmse_deg, r.pairs, delta, unit.c_str());
  std::printf("  translation mean %.6f median %.6f max %.6f m\n  rotation mean %.6f median %.6f max %.6f deg\n",
              r.trans_mean, r.trans_median, r.trans_max, r.rot_mean_deg, r.rot_median_deg, r.rot_max_deg);
  if (!json_out.empty()) json::writeFile(json_out, eval::rpeToJson(r, o));
  return 0;
}

int evalIou(const ArgList& argv) {
  std::string seq, run, json_out, predictions;
  int min_pixels = 1;
  Args a("eval iou", "2D instance IoU against SEQUENCE/labels: masks reprojected from the map (RUN_DIR/masks)\n"
                     "and single-frame predictions (soft mask > 0.5). Map instances are matched one-to-one to\n"
                     "ground-truth instances (Hungarian on total overlap); each prediction is matched to the\n"
                     "ground-truth object of largest IoU. Means are over (frame, visible object) pairs.");
  a.positional("SEQUENCE", "sequence folder with labels/ and instances.json", &seq)
      .positional("RUN_DIR", "output folder of instamap run (masks/)", &run)
      .option("--predictions", "DIR", "single-frame predictions (default SEQUENCE/predictions)", &predictions)
      .option("--min-pixels", "N", "an object counts in a frame when it covers at least N pixels", &min_pixels)
      .option("--json", "FILE", "write all figures as JSON", &json_out);
  if (!a.parse(argv)) return 0;
  if (min_pixels < 1) throw UsageError("--min-pixels must be at least 1");
  eval::IouOptions o;
  o.predictions = predictions;
  o.min_gt_pixels = static_cast<std::size_t>(min_pixels);
  const std::filesystem::path run_dir(run);
  checkOutputs({json_out}, {seq, predictions, (run_dir / "masks").string(), (run_dir / "report.json").string()});
  const eval::IouResult r = eval::evaluateIou(seq, run, o);
  std::printf("mean IoU single-frame: %.3f  map: %.3f  (%zu objects, %zu frames)\n", r.single_frame, r.map,
              r.objects.size(), r.frames);
  std::printf("  %-6s %-12s %-8s %-7s %-13s %-7s %-10s %-7s %s\n", "gt id", "class", "map id", "frames", "single-frame",
              "map", "precision", "recall", "instances");
  for (const auto& ob : r.objects) {
    std::printf("  %-6d %-12s %-8d %-7d %-13.3f %-7.3f %-10.3f %-7.3f %d\n", ob.gt_id, ob.gt_class.c_str(), ob.map_id,
                ob.frames, ob.single_frame, ob.map, ob.map_precision, ob.map_recall, ob.map_instances);
  }
  if (!json_out.empty()) json::writeFile(json_out, eval::iouToJson(r));
  return 0;
}

int evalRecon(const ArgList& argv) {
  std::string run, models, gt, json_out;
  bool no_icp = false;
  double icp_distance = 0.02;
  Args a("eval recon", "Object reconstruction error: each object of RUN_DIR (instances.json, objects/*.ply) is\n"
                       "brought into the ground-truth frame by the ATE alignment of RUN_DIR/trajectory.txt,\n"
                       "refined by ICP against its model (the nearest by centroid), and scored by the mean\n"
                       "distance of its points to the model surface (point-to-triangle for meshes).");
  a.positional("RUN_DIR", "output folder of instamap run with detections", &run)
      .positional("MODELS_DIR", "ground-truth models: <name>.ply meshes or <name>/points.xyz", &models)
      .option("--gt-trajectory", "FILE", "ground-truth trajectory (TUM format)", &gt)
      .option("--no-icp", "score after the trajectory alignment only", &no_icp)
      .option("--icp-max-distance", "M", "ICP correspondence distance (m)", &icp_distance)
      .option("--json", "FILE", "write all figures as JSON", &json_out);
  if (!a.parse(argv)) return 0;
  if (gt.empty()) throw UsageError("missing --gt-trajectory FILE");
  if (!(icp_distance > 0)) throw UsageError("--icp-max-distance must be positive");
  eval::ReconOptions o;
  o.icp = !no_icp;
  o.icp_max_distance = icp_distance;
  const std::filesystem::path run_dir(run);
  checkOutputs({json_out}, {models, gt, (run_dir / "objects").string(), (run_dir / "instances.json").string(),
                            (run_dir / "trajectory.txt").string()});
  const eval::ReconResult r = eval::evaluateReconstruction(run, models, gt, o);
  std::printf("  %-5s %-12s %-10s %-9s %-12s %s\n", "id", "class", "model", "points", "aligned mm", "after ICP mm");
  for (const auto& ob : r.objects) {
    std::printf("  %-5d %-12s %-10s %-9zu %-12.2f %.2f\n", ob.id, ob.class_name.c_str(), ob.model.c_str(), ob.points,
                ob.mean_before_icp_mm, ob.mean_mm);
  }
  std::printf("mean reconstruction error: %.2f mm (%zu objects, %zu without a model nearby)\n", r.mean_mm,
              r.objects.size(), r.unmatched.size());
  if (!json_out.empty()) json::writeFile(json_out, eval::reconToJson(r));
  eval::requireMatchedObject(r, run, models);
  return 0;
}

}  // namespace

int cmdEval(const ArgList& argv) {
  const char* usage = "usage: instamap eval <ate|rpe|iou|recon> ... [--help]";
  if (argv.empty()) throw UsageError(std::string("missing evaluation kind; ") + usage);
  const ArgList rest(argv.begin() + 1, argv.end());
  if (argv[0] == "ate") return evalAte(rest);
  if (argv[0] == "rpe") return evalRpe(rest);
  if (argv[0] == "iou") return evalIou(rest);
  if (argv[0] == "recon") return evalRecon(rest);
  if (argv[0] == "--help" || argv[0] == "-h") {
    std::cout << usage << "\n\n  ate   absolute trajectory error (TUM evaluate_ate.py)\n"
              << "  rpe   relative pose error (TUM evaluate_rpe.py --fixed_delta)\n"
              << "  iou   2D instance IoU of reprojected map masks and single-frame predictions\n"
              << "  recon object reconstruction error against ground-truth models\n";
    return 0;
  }
  throw UsageError("unknown evaluation '" + argv[0] + "'; " + usage);
}

}  // namespace instamap::cli
