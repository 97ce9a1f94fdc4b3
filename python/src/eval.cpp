// instamap.eval: the CLI's evaluations, returning what `--json` writes.
#include <cmath>

#include <Eigen/Geometry>
#include <pybind11/stl.h>
#include <pybind11/stl/filesystem.h>

#include "arrays.hpp"
#include "bindings.hpp"
#include "instamap/eval/eval_json.hpp"
#include "instamap/eval/trajectory_files.hpp"

namespace instamap::python {
namespace {

/// A trajectory argument: a TUM file's path, or an (N, 8) float64 array of
/// rows t tx ty tz qx qy qz qw. `name` receives what error messages call it.
Trajectory trajectoryArg(const py::handle& obj, const char* what, std::string& name) {
  if (py::isinstance<py::array>(obj)) {
    const py::array a = checkedArray<double>(obj, what, {-1, 8});
    const auto v = a.unchecked<double, 2>();
    Trajectory t;
    for (py::ssize_t i = 0; i < v.shape(0); ++i) {
      Eigen::Quaterniond q(v(i, 7), v(i, 4), v(i, 5), v(i, 6));
      bool finite = true;
      for (py::ssize_t k = 0; k < 8; ++k) finite = finite && std::isfinite(v(i, k));
      if (!finite) throw py::value_error(std::string(what) + ": row " + std::to_string(i) + " is not finite");
      if (q.norm() < 1e-12) throw py::value_error(std::string(what) + ": row " + std::to_string(i) + " has a zero quaternion");
      q.normalize();
      StampedPose sp;
      sp.timestamp = v(i, 0);
      sp.pose.linear() = q.toRotationMatrix();
      sp.pose.translation() = Eigen::Vector3d(v(i, 1), v(i, 2), v(i, 3));
      t.push_back(sp);
    }
    if (t.empty()) throw py::value_error(std::string(what) + ": trajectory has no poses");
    name = what;
    return t;
  }
  std::filesystem::path p;
  try {
    p = py::cast<std::filesystem::path>(obj);
  } catch (const py::cast_error&) {
    throw py::type_error(std::string(what) + ": expected a TUM trajectory file's path or an (N, 8) float64 array");
  }
  name = p.string();
  return eval::readNonEmptyTrajectory(p);
}

}  // namespace

void bindEval(py::module_& m) {
  py::module_ e = m.def_submodule("_eval");
  e.def("ate", [](const py::handle& gt, const py::handle& est, double max_dt, double offset, double scale) {
    if (!(max_dt > 0)) throw py::value_error("max_dt: must be positive");
    if (!std::isfinite(offset)) throw py::value_error("offset: must be finite");
    if (!(std::isfinite(scale) && scale > 0)) throw py::value_error("scale: must be positive");
    std::string gn, en;
    const Trajectory g = trajectoryArg(gt, "gt", gn), t = trajectoryArg(est, "est", en);
    eval::AteOptions o;
    o.max_dt = max_dt;
    o.offset = offset;
    o.scale = scale;
    py::gil_scoped_release unlocked;
    return eval::ateToJson(eval::ateOfTrajectories(g, t, o, gn, en), gn, en).dump(-1);
  }, py::arg("gt"), py::arg("est"), py::arg("max_dt") = 0.02, py::arg("offset") = 0.0, py::arg("scale") = 1.0);

  e.def("rpe", [](const py::handle& gt, const py::handle& est, double delta, const std::string& unit, double offset,
                  double scale) {
    eval::RpeOptions o;
    const std::optional<eval::DeltaUnit> u = eval::parseDeltaUnit(unit);
    if (!u) throw py::value_error("delta_unit: expected 's' or 'frames', got '" + unit + "'");
    o.unit = *u;
    if (!(delta > 0)) throw py::value_error("delta: must be positive");
    if (!std::isfinite(offset)) throw py::value_error("offset: must be finite");
    if (!(std::isfinite(scale) && scale > 0)) throw py::value_error("scale: must be positive");
    o.delta = delta;
    o.offset = offset;
    o.scale = scale;
    std::string gn, en;
    const Trajectory g = trajectoryArg(gt, "gt", gn), t = trajectoryArg(est, "est", en);
    py::gil_scoped_release unlocked;
    return eval::rpeToJson(eval::rpeOfTrajectories(g, t, o, gn, en), o).dump(-1);
  }, py::arg("gt"), py::arg("est"), py::arg("delta") = 1.0, py::arg("delta_unit") = "s", py::arg("offset") = 0.0,
     py::arg("scale") = 1.0);

  e.def("iou", [](const std::filesystem::path& sequence, const std::filesystem::path& run_dir,
                  const std::filesystem::path& predictions, int min_pixels) {
    if (min_pixels < 1) throw py::value_error("min_pixels: must be at least 1");
    eval::IouOptions o;
    o.predictions = predictions;
    o.min_gt_pixels = static_cast<std::size_t>(min_pixels);
    py::gil_scoped_release unlocked;
    return eval::iouToJson(eval::evaluateIou(sequence, run_dir, o)).dump(-1);
  }, py::arg("sequence"), py::arg("run_dir"), py::arg("predictions") = std::filesystem::path(),
     py::arg("min_pixels") = 1);

  e.def("recon", [](const std::filesystem::path& run_dir, const std::filesystem::path& models,
                    const std::filesystem::path& gt_trajectory, bool icp, double icp_max_distance) {
    if (!(icp_max_distance > 0)) throw py::value_error("icp_max_distance: must be positive");
    eval::ReconOptions o;
    o.icp = icp;
    o.icp_max_distance = icp_max_distance;
    py::gil_scoped_release unlocked;
    const eval::ReconResult r = eval::evaluateReconstruction(run_dir, models, gt_trajectory, o);
    eval::requireMatchedObject(r, run_dir, models);  // as `instamap eval recon` reports it
    return eval::reconToJson(r).dump(-1);
  }, py::arg("run_dir"), py::arg("models"), py::arg("gt_trajectory"), py::arg("icp") = true,
     py::arg("icp_max_distance") = 0.02);
}

}  // namespace instamap::python
