#include <cstdio>
#include <iostream>

#include "args.hpp"
#include "commands.hpp"
#include "instamap/core/error.hpp"
#include "instamap/eval/trajectory_metrics.hpp"
#include "instamap/eval/trajectory_plot.hpp"
#include "instamap/io/trajectory_io.hpp"
#include "instamap/util/json.hpp"

namespace instamap::cli {
namespace {

Trajectory readNonEmpty(const std::string& file) {
  Trajectory t = io::readTrajectory(file);
  if (t.empty()) throw InputError(std::filesystem::path(file), "trajectory has no poses");
  return t;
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
  const Trajectory g = readNonEmpty(gt), e = readNonEmpty(est);
  eval::AteResult r;
  try {
    r = eval::computeAte(g, e, o);
  } catch (const std::invalid_argument& ex) {
    throw InputError(est + ": " + ex.what() + " (ground truth " + gt + ")");
  }
  std::printf("ATE RMSE: %.6f m (%zu pairs)\n  mean %.6f  median %.6f  max %.6f  min %.6f\n", r.rmse, r.pairs, r.mean,
              r.median, r.max, r.min);
  if (!json_out.empty()) {
    json::Value j;
    j.set("ground_truth", gt);
    j.set("estimate", est);
    j.set("pairs", r.pairs);
    j.set("rmse_m", r.rmse);
    j.set("mean_m", r.mean);
    j.set("median_m", r.median);
    j.set("max_m", r.max);
    j.set("min_m", r.min);
    json::Array T;
    for (int i = 0; i < 4; ++i)
      for (int k = 0; k < 4; ++k) T.emplace_back(r.alignment.matrix()(i, k));
    j.set("alignment_row_major", T);
    json::writeFile(json_out, j);
  }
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
  if (unit == "s") {
    o.unit = eval::DeltaUnit::Seconds;
  } else if (unit == "frames" || unit == "f") {
    o.unit = eval::DeltaUnit::Frames;
  } else {
    throw UsageError("--delta-unit: expected s or frames, got '" + unit + "'");
  }
  if (!(delta > 0)) throw UsageError("--delta must be positive");
  o.delta = delta;
  o.offset = offset;
  o.scale = scale;
  const Trajectory g = readNonEmpty(gt), e = readNonEmpty(est);
  eval::RpeResult r;
  try {
    r = eval::computeRpe(g, e, o);
  } catch (const std::invalid_argument& ex) {
    throw InputError(est + ": " + ex.what() + " (ground truth " + gt + ")");
  }
  std::printf("RPE translation RMSE: %.6f m, rotation RMSE: %.6f deg (%zu pairs, delta %g %s)\n", r.trans_rmse,
              r.rot_rmse_deg, r.pairs, delta, unit.c_str());
  std::printf("  translation mean %.6f median %.6f max %.6f m\n  rotation mean %.6f median %.6f max %.6f deg\n",
              r.trans_mean, r.trans_median, r.trans_max, r.rot_mean_deg, r.rot_median_deg, r.rot_max_deg);
  if (!json_out.empty()) {
    json::Value j;
    j.set("pairs", r.pairs);
    j.set("delta", delta);
    j.set("delta_unit", unit);
    j.set("trans_rmse_m", r.trans_rmse);
    j.set("trans_mean_m", r.trans_mean);
    j.set("trans_median_m", r.trans_median);
    j.set("trans_max_m", r.trans_max);
    j.set("rot_rmse_deg", r.rot_rmse_deg);
    j.set("rot_mean_deg", r.rot_mean_deg);
    j.set("rot_median_deg", r.rot_median_deg);
    j.set("rot_max_deg", r.rot_max_deg);
    json::writeFile(json_out, j);
  }
  return 0;
}

}  // namespace

int cmdEval(const ArgList& argv) {
  const char* usage = "usage: instamap eval <ate|rpe> ... [--help]";
  if (argv.empty()) throw UsageError(std::string("missing evaluation kind; ") + usage);
  const ArgList rest(argv.begin() + 1, argv.end());
  if (argv[0] == "ate") return evalAte(rest);
  if (argv[0] == "rpe") return evalRpe(rest);
  if (argv[0] == "--help" || argv[0] == "-h") {
    std::cout << usage << "\n\n  ate   absolute trajectory error (TUM evaluate_ate.py)\n"
              << "  rpe   relative pose error (TUM evaluate_rpe.py --fixed_delta)\n";
    return 0;
  }
  throw UsageError("unknown evaluation '" + argv[0] + "'; " + usage);
}

}  // namespace instamap::cli
