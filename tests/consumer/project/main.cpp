// A downstream program: uses instamap's public headers and library only.
#include <iostream>

#include <instamap/eval/trajectory_metrics.hpp>
#include <instamap/synth/camera_path.hpp>

int main() {
  instamap::Trajectory gt, est;
  for (int i = 0; i < 30; ++i) {
    const double t = i / 30.0;
    const instamap::Pose p = instamap::synth::cameraPose({}, t);
    gt.push_back({t, p});
    est.push_back({t, Eigen::Translation3d(1, 2, 3) * p});
  }
  const auto r = instamap::eval::computeAte(gt, est);
  std::cout << "consumer ok: ATE " << std::fixed << r.rmse << " m (" << r.pairs << " pairs)\n";
  return r.rmse < 1e-9 ? 0 : 1;
}
