#include "instamap/io/camera_config.hpp"

#include <cmath>
#include <fstream>
#include <sstream>
#include <vector>

#include "instamap/core/error.hpp"
#include "instamap/io/tum_list.hpp"

namespace instamap::io {
namespace {

void checkDepthScale(const std::string& where, double scale) {
  if (!(scale > 0.0) || !std::isfinite(scale)) {
    throw InputError(where + ": depth scale must be a positive number of units per metre");
  }
}

void checkIntrinsics(const std::string& where, const Intrinsics& K) {
  const std::string p = K.problem(0, 0);
  if (!p.empty()) throw InputError(where + ": bad intrinsics: " + p);
}

}  // namespace

Intrinsics parseIntrinsicsFlag(const std::string& text) {
  std::vector<double> v;
  std::stringstream ss(text);
  for (std::string item; std::getline(ss, item, ',');) {
    double x = 0.0;
    if (!parseFiniteDouble(item, x)) {
      throw InputError("--intrinsics: '" + item + "' is not a finite number (expected fx,fy,cx,cy)");
    }
    v.push_back(x);
  }
  if (v.size() != 4) throw InputError("--intrinsics: expected 4 values fx,fy,cx,cy");
  Intrinsics K{v[0], v[1], v[2], v[3]};
  checkIntrinsics("--intrinsics", K);
  return K;
}

CameraModel resolveCamera(const std::filesystem::path& dir, const CameraOverrides& overrides) {
  CameraModel cam;
  bool have_k = false, have_scale = false;
  std::string k_source, scale_source;
  if (overrides.intrinsics) {
    checkIntrinsics("--intrinsics", *overrides.intrinsics);
    cam.K = *overrides.intrinsics;
    have_k = true;
    k_source = "--intrinsics";
  }
  if (overrides.depth_units_per_metre) {
    checkDepthScale("--depth-scale", *overrides.depth_units_per_metre);
    cam.depth_units_per_metre = *overrides.depth_units_per_metre;
    have_scale = true;
    scale_source = "--depth-scale";
  }
  const std::filesystem::path camera_txt = dir / "camera.txt";
  if ((!have_k || !have_scale) && std::filesystem::exists(camera_txt)) {
    std::ifstream in(camera_txt);
    if (!in) throw InputError(camera_txt, "cannot open file");
    std::vector<double> v;
    std::string line;
    while (std::getline(in, line)) {
      std::istringstream ls(line);
      std::string tok;
      if (!(ls >> tok) || tok[0] == '#') continue;
      do {
        double x = 0.0;
        if (!parseFiniteDouble(tok, x)) {
          throw InputError(camera_txt, "'" + tok + "' is not a finite number (expected fx fy cx cy [depth_units_per_m])");
        }
        v.push_back(x);
      } while (ls >> tok);
    }
    if (v.size() != 4 && v.size() != 5) {
      throw InputError(camera_txt, "expected 4 or 5 numbers (fx fy cx cy [depth_units_per_m]), found " +
                                       std::to_string(v.size()));
    }
    if (!have_k) {
      cam.K = {v[0], v[1], v[2], v[3]};
      checkIntrinsics(camera_txt.string(), cam.K);
      have_k = true;
      k_source = camera_txt.string();
    }
    if (!have_scale && v.size() == 5) {
      checkDepthScale(camera_txt.string(), v[4]);
      cam.depth_units_per_metre = v[4];
      have_scale = true;
      scale_source = camera_txt.string();
    }
  }
  if (!have_k) {
    // TUM's published intrinsics of the three Kinects (the ROS defaults differ).
    const std::string name = std::filesystem::absolute(dir).lexically_normal().string();
    if (name.find("freiburg1") != std::string::npos) {
      cam.K = {517.3, 516.5, 318.6, 255.3};
      k_source = "TUM freiburg1 (folder name)";
    } else if (name.find("freiburg2") != std::string::npos) {
      cam.K = {520.9, 521.0, 325.1, 249.7};
      k_source = "TUM freiburg2 (folder name)";
    } else if (name.find("freiburg3") != std::string::npos) {
      cam.K = {535.4, 539.2, 320.1, 247.6};
      k_source = "TUM freiburg3 (folder name)";
    } else {
      cam.K = Intrinsics{};
      k_source = "default";
    }
  }
  if (!have_scale) scale_source = "default";
  cam.source = "intrinsics from " + k_source + ", depth scale from " + scale_source;
  return cam;
}

}  // namespace instamap::io
