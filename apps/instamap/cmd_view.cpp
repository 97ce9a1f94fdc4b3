#include <cstdio>

#include "args.hpp"
#include "commands.hpp"
#include "instamap/report/view_page.hpp"

namespace instamap::cli {

int cmdView(const ArgList& argv) {
  std::string run_dir, out;
  int max_points = 2000000;
  bool quiet = false;
  Args a("view", "Write the viewer page of a run folder: one self-contained HTML file (nothing to install, no\n"
                 "network needed) with the map in 3D (colour by RGB, instance, class, p_o, confidence or\n"
                 "stable/unstable), the trajectory, the instance list, the run's figures and plots.\n"
                 "An existing file is replaced only when it is a page instamap wrote.");
  a.positional("RUN_DIR", "output folder of instamap run", &run_dir)
      .option("--out", "FILE.html", "the page (default RUN_DIR/view.html)", &out)
      .option("--max-points", "N", "point budget: larger maps are subsampled to about N points", &max_points)
      .option("--quiet", "no summary output", &quiet);
  if (!a.parse(argv)) return 0;
  if (max_points < 1) throw UsageError("--max-points must be at least 1");
  const std::filesystem::path page = out.empty() ? std::filesystem::path(run_dir) / "view.html" : std::filesystem::path(out);
  report::ViewPageConfig cfg;
  cfg.max_points = static_cast<std::size_t>(max_points);
  const report::ViewPageSummary s = report::writeViewPage(run_dir, page, cfg);
  if (!quiet) {
    std::printf("wrote %s: %zu of %zu points, %zu instances, %.1f MB\n", page.string().c_str(), s.points_shown,
                s.points_in_map, s.instances, static_cast<double>(s.bytes) / 1e6);
  }
  return 0;
}

}  // namespace instamap::cli
