#include <cstdio>
#include <iostream>

#include "args.hpp"
#include "commands.hpp"
#include "instamap/eval/trajectory_metrics.hpp"
#include "instamap/eval/trajectory_plot.hpp"
#include "instamap/io/run_folder.hpp"
#include "instamap/io/trajectory_io.hpp"
#include "instamap/synth/sequence_writer.hpp"
#include "instamap/util/json.hpp"

namespace instamap::cli {

int cmdDemo(const ArgList& argv) {
  std::string work = "instamap-demo";
  int frames = 300;
  Args a("demo", "The main job on the built-in scene: synthesise it (kinect noise), map it with\n"
                 "'instamap run', evaluate the trajectory against the ground truth, print a summary\n"
                 "and write the trajectory plot; the run folder's report.html shows the map in 3D.");
  a.option("--work", "DIR", "work folder: new, empty, or an earlier demo's (which is replaced)", &work)
      .option("--frames", "N", "number of frames", &frames);
  if (!a.parse(argv)) return 0;
  if (frames < 3) throw UsageError("--frames: at least 3 are needed to evaluate a trajectory");
  // The demo owns its work folder: an earlier demo's synthetic/ and run/ are
  // replaced; any other non-empty folder is refused.
  io::OutputFolder folder = io::OutputFolder::prepare(work, io::demoLayout(), {}, true);
  const std::filesystem::path dir = folder.dir(), seq = dir / "synthetic", out = dir / "run";
  synth::SynthConfig cfg;
  cfg.frames = frames;
  std::cout << "1/3 synthesising " << frames << " frames into " << seq.string() << '\n';
  const auto s = synth::writeSyntheticSequence(seq, cfg);
  std::cout << "2/3 mapping\n";
  const int rc = cmdRun({seq.string(), "--out", out.string()});
  if (rc != 0) return rc;
  std::cout << "3/3 evaluating\n";
  const Trajectory gt = io::readTrajectory(seq / "groundtruth.txt");
  const auto ate = eval::computeAte(gt, io::readTrajectory(out / "trajectory.txt"));
  const auto ate_final = eval::computeAte(gt, io::readTrajectory(out / "trajectory_final.txt"));
  eval::plotAte(ate, dir / "trajectory.png", "instamap demo");
  folder.finish();
  const auto report = json::parseFile(out / "report.json");
  const auto& t = report.at("time_per_frame_ms");
  const double total_med = t.at("total").at("median").asNumber();
  std::printf("\n  %-28s %s\n", "sequence", seq.string().c_str());
  std::printf("  %-28s %d (synthesised in %.1f s)\n", "frames", s.frames, s.seconds);
  std::printf("  %-28s %.4f m (%zu pairs), max %.4f m\n", "ATE RMSE", ate.rmse, ate.pairs, ate.max);
  std::printf("  %-28s %.4f m (trajectory_final.txt, after %.0f loop closures)\n", "ATE RMSE after loops", ate_final.rmse,
              report.at("loop_closure").at("accepted").asNumber());
  std::printf("  %-28s %.0f\n", "frames lost", report.at("frames_lost").asNumber());
  std::printf("  %-28s %.0f (stable %.0f)\n", "surfels", report.at("surfels").at("total").asNumber(),
              report.at("surfels").at("stable").asNumber());
  std::printf("  %-28s %.1f ms (%.1f fps)\n", "median time per frame", total_med, 1000.0 / total_med);
  std::printf("  %-28s %.1f ms\n", "median tracking + fusion", t.at("track_plus_fuse").at("median").asNumber());
  std::printf("  %-28s %s\n", "outputs", out.string().c_str());
  std::printf("  %-28s %s\n", "trajectory plot", (dir / "trajectory.png").string().c_str());
  std::printf("  %-28s %s (open it in a browser)\n", "report and 3D view", (out / "report.html").string().c_str());
  return 0;
}

}  // namespace instamap::cli
