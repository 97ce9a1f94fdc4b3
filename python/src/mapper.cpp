// instamap.Mapper: the mapping pipeline frame by frame from numpy arrays,
// detections in memory, the map as numpy arrays, and save() writing what
// `instamap run` writes.
#include <algorithm>
#include <atomic>
#include <cmath>
#include <mutex>
#include <optional>

#include <opencv2/imgproc.hpp>
#include <pybind11/stl.h>

#include "arrays.hpp"
#include "masks.hpp"
#include "bindings.hpp"
#include "instamap/core/error.hpp"
#include "instamap/io/run_folder.hpp"
#include "instamap/io/trajectory_io.hpp"
#include "instamap/io/tum_list.hpp"
#include "instamap/pipeline/mapper.hpp"
#include "instamap/pipeline/run_output.hpp"
#include "instamap/pipeline/run_report.hpp"
#include "instamap/semantics/instance_export.hpp"

namespace instamap::python {
namespace {

/// Everything a Python Mapper owns. Arrays that view the map hold a
/// shared_ptr to it, so they outlive the Python object safely; while any
/// exists, process() refuses to change the map (as bytearray refuses to
/// resize with live buffer exports).
struct MapperState {
  MapperState(const pipeline::MapperConfig& config, const CameraModel& cam, int w, int h,
              std::unique_ptr<tracking::RgbWeightProvider> weight)
      : mapper(config, cam, w, h, std::move(weight)), camera(cam), width(w), height(h) {}
  pipeline::Mapper mapper;
  CameraModel camera;
  int width, height;
  pipeline::RunReport report;
  std::vector<pipeline::RunFrame> frames;
  std::vector<std::string> classes;        // given, or fixed by the first detections
  bool classes_given = false;
  std::optional<bool> semantic;            // nullopt: on with the first detections
  std::atomic<long> exports{0};
  std::mutex busy;                         // one process()/save() at a time
  cv::Mat bgr;                             // reused RGB -> BGR buffer
  std::vector<cv::Mat> mask_pool;          // reused 8-bit masks of float32 detections
};
using StatePtr = std::shared_ptr<MapperState>;

std::string itemName(const char* what, std::size_t k, const char* field) {
  return std::string(what) + "[" + std::to_string(k) + "]." + field;
}

/// uint8 masks are used in place (the pipeline reads masks only during the
/// call); float32 masks are checked and converted later (convertMasks).
cv::Mat parseMask(const py::handle& obj, const std::string& name, int w, int h, std::size_t k,
                  std::vector<FloatMask>& pending) {
  if (!py::isinstance<py::array>(obj)) {
    throw py::type_error(name + ": expected a numpy array (float32 in [0, 1] or uint8), got " +
                         std::string(py::str(py::type::of(obj).attr("__name__"))));
  }
  const py::array a = py::reinterpret_borrow<py::array>(obj);
  if (a.dtype().is(py::dtype::of<std::uint8_t>())) {
    return matView(checkedArray<std::uint8_t>(a, name.c_str(), {h, w}), CV_8UC1);
  }
  if (!a.dtype().is(py::dtype::of<float>())) {
    throw py::type_error(name + ": expected dtype float32 (p in [0, 1]) or uint8 (round(255 p)), got " +
                         std::string(py::str(a.dtype())));
  }
  pending.push_back({matView(checkedArray<float>(a, name.c_str(), {h, w}), CV_32FC1), k, name});
  return cv::Mat();  // filled by convertMasks
}

std::vector<double> parseProbs(const py::handle& obj, const std::string& name) {
  std::vector<double> v;
  try {
    v = py::cast<std::vector<double>>(obj);
  } catch (const py::cast_error&) {
    throw py::type_error(name + ": expected a sequence of numbers");
  }
  return v;
}

/// One frame's detections from Python: a list of (mask, class_probs, score)
/// tuples or {"mask", "class_probs", "score"} dicts, or a dict with the
/// predictions format's fields ("classes", "instances", optional "weight").
/// Checked as readPredictions checks a file.
io::FramePredictions parseDetections(const py::handle& obj, MapperState& s, std::vector<FloatMask>& pending) {
  const char* what = "detections";
  io::FramePredictions fp;
  py::handle items = obj;
  if (py::isinstance<py::dict>(obj)) {
    const py::dict d = py::reinterpret_borrow<py::dict>(obj);
    for (auto kv : d) {
      const std::string key = py::str(kv.first);
      if (key != "classes" && key != "instances" && key != "weight") {
        throw py::value_error(std::string(what) + ": unknown field '" + key + "' (expected classes, instances, weight)");
      }
    }
    if (!d.contains("instances")) throw py::value_error(std::string(what) + ": the dict needs an 'instances' list");
    items = d["instances"];
    if (d.contains("classes")) {
      try {
        fp.classes = py::cast<std::vector<std::string>>(d["classes"]);
      } catch (const py::cast_error&) {
        throw py::type_error(std::string(what) + "['classes']: expected a list of strings");
      }
    }
    if (d.contains("weight") && !d["weight"].is_none()) {
      double w = 0;
      try {
        w = py::cast<double>(d["weight"]);
      } catch (const py::cast_error&) {
        throw py::type_error(std::string(what) + "['weight']: expected a number");
      }
      if (!(std::isfinite(w) && w >= 0)) throw py::value_error(std::string(what) + "['weight']: must be a non-negative number");
      fp.weight = w;
    }
  }
  if (!py::isinstance<py::list>(items) && !py::isinstance<py::tuple>(items)) {
    throw py::type_error(std::string(what) + ": expected a list of (mask, class_probs, score) or a dict with 'instances'");
  }
  const py::sequence seq = py::reinterpret_borrow<py::sequence>(items);
  for (std::size_t k = 0; k < seq.size(); ++k) {
    const py::handle e = seq[k];
    py::object mask, probs, score = py::float_(1.0);
    if (py::isinstance<py::dict>(e)) {
      const py::dict d = py::reinterpret_borrow<py::dict>(e);
      if (!d.contains("mask") || !d.contains("class_probs")) {
        throw py::value_error(std::string(what) + "[" + std::to_string(k) + "]: needs 'mask' and 'class_probs'");
      }
      mask = d["mask"];
      probs = d["class_probs"];
      if (d.contains("score")) score = d["score"];
    } else if ((py::isinstance<py::tuple>(e) || py::isinstance<py::list>(e)) && (py::len(e) == 2 || py::len(e) == 3)) {
      const py::sequence t = py::reinterpret_borrow<py::sequence>(e);
      mask = t[0];
      probs = t[1];
      if (py::len(e) == 3) score = t[2];
    } else {
      throw py::type_error(std::string(what) + "[" + std::to_string(k) +
                           "]: expected (mask, class_probs, score) or a dict with 'mask' and 'class_probs'");
    }
    io::PredictedInstance inst;
    inst.mask = parseMask(mask, itemName(what, k, "mask"), s.width, s.height, k, pending);
    inst.class_probs = parseProbs(probs, itemName(what, k, "class_probs"));
    try {
      inst.score = py::cast<double>(score);
    } catch (const py::cast_error&) {
      throw py::type_error(itemName(what, k, "score") + ": expected a number");
    }
    if (!std::isfinite(inst.score)) throw py::value_error(itemName(what, k, "score") + ": must be a finite number");
    fp.instances.push_back(std::move(inst));
  }
  // The class list: the frame's own, else the one given to the Mapper or
  // fixed earlier, else generic names sized by the first detection.
  if (fp.classes.empty()) {
    if (!s.classes.empty()) {
      fp.classes = s.classes;
    } else if (!fp.instances.empty()) {
      fp.classes.push_back("background");
      for (std::size_t c = 1; c < fp.instances[0].class_probs.size(); ++c) fp.classes.push_back("class_" + std::to_string(c));
    }
  }
  if (!fp.classes.empty() && fp.classes.size() < 2) {
    throw py::value_error(std::string(what) + ": 'classes' needs background and at least one class");
  }
  if (!s.classes.empty() && !fp.classes.empty() && fp.classes != s.classes) {
    throw py::value_error(std::string(what) + ": 'classes' differs from the " +
                          (s.classes_given ? "Mapper's classes" : "first detections' classes"));
  }
  for (std::size_t k = 0; k < fp.instances.size(); ++k) {
    const auto& p = fp.instances[k].class_probs;
    const std::string name = itemName(what, k, "class_probs");
    if (p.size() != fp.classes.size()) {
      throw py::value_error(name + ": has " + std::to_string(p.size()) + " entries but there are " +
                            std::to_string(fp.classes.size()) + " classes");
    }
    double sum = 0;
    for (double v : p) {
      if (!(v >= 0.0 && v <= 1.0)) throw py::value_error(name + ": class probability outside [0, 1]");
      sum += v;
    }
    if (std::abs(sum - 1.0) > io::kClassProbSumTolerance) throw py::value_error(name + ": class_probs sum to " + std::to_string(sum) + ", not 1");
  }
  return fp;
}

py::array poseArray(const Pose& pose) {
  py::array_t<double> a({4, 4});
  auto m = a.mutable_unchecked<2>();
  for (int i = 0; i < 4; ++i)
    for (int k = 0; k < 4; ++k) m(i, k) = pose.matrix()(i, k);
  return std::move(a);
}

/// A read-only numpy view of one SoA field; the capsule keeps the state alive
/// and counts as an export until the array is gone.
template <typename T>
py::array fieldView(const StatePtr& s, const T* data, std::size_t n, std::size_t components) {
  auto keep = std::make_unique<StatePtr>(s);
  ++s->exports;
  py::capsule owner(keep.get(), [](void* p) {
    auto* sp = static_cast<StatePtr*>(p);
    --(*sp)->exports;
    std::default_delete<StatePtr>()(sp);
  });
  keep.release();
  std::vector<py::ssize_t> shape = {static_cast<py::ssize_t>(n)};
  std::vector<py::ssize_t> strides = {static_cast<py::ssize_t>(components * sizeof(T))};
  if (components > 1) {
    shape.push_back(static_cast<py::ssize_t>(components));
    strides.push_back(sizeof(T));
  }
  static const T kEmpty{};
  py::array a(py::dtype::of<T>(), shape, strides, n ? data : &kEmpty, owner);
  a.attr("setflags")(py::arg("write") = false);
  return a;
}

/// Applies a loop closure accepted at the last frame (Mapper::flush), so
/// that what Python reads is the map and trajectory after it. Under s->busy.
void settle(const StatePtr& s) {
  if (const auto applied = s->mapper.flush()) s->report.addLoopApplied(*applied);
}

py::dict surfelView(const StatePtr& s) {
  std::lock_guard<std::mutex> lock(s->busy);
  settle(s);
  const map::SurfelMap& m = s->mapper.map();
  const std::size_t n = m.slots();
  static_assert(sizeof(Eigen::Vector3f) == 3 * sizeof(float), "Vector3f must be packed");
  py::dict d;
  d["positions"] = fieldView<float>(s, n ? m.position[0].data() : nullptr, n, 3);
  d["normals"] = fieldView<float>(s, n ? m.normal[0].data() : nullptr, n, 3);
  d["colours"] = fieldView<float>(s, n ? m.colour[0].data() : nullptr, n, 3);
  d["confidence"] = fieldView<float>(s, m.confidence.data(), n, 1);
  d["radius"] = fieldView<float>(s, m.radius.data(), n, 1);
  d["label"] = fieldView<std::int32_t>(s, m.instance.data(), n, 1);
  d["p_o"] = fieldView<float>(s, m.p_object.data(), n, 1);
  d["init_time"] = fieldView<std::int32_t>(s, m.init_time.data(), n, 1);
  d["last_update"] = fieldView<std::int32_t>(s, m.last_update.data(), n, 1);
  d["alive"] = fieldView<std::uint8_t>(s, m.alive.data(), n, 1);
  return d;
}

template <typename T, typename F>
py::array gather(const std::vector<std::size_t>& live, std::size_t components, F value) {
  std::vector<py::ssize_t> shape = {static_cast<py::ssize_t>(live.size())};
  if (components > 1) shape.push_back(static_cast<py::ssize_t>(components));
  py::array_t<T> a(shape);
  T* out = a.mutable_data();
  for (std::size_t j = 0; j < live.size(); ++j) value(live[j], out + j * components);
  return std::move(a);
}

py::dict surfelCopy(const StatePtr& s) {
  std::lock_guard<std::mutex> lock(s->busy);
  settle(s);
  const map::SurfelMap& m = s->mapper.map();
  std::vector<std::size_t> live;
  live.reserve(m.size());
  for (std::size_t i = 0; i < m.slots(); ++i)
    if (m.alive[i]) live.push_back(i);
  auto vec3 = [&](const std::vector<Eigen::Vector3f>& v) {
    return gather<float>(live, 3, [&](std::size_t i, float* o) {
      for (int c = 0; c < 3; ++c) o[c] = v[i][c];
    });
  };
  auto scalar = [&](const auto& v) {
    using T = typename std::decay_t<decltype(v)>::value_type;
    return gather<T>(live, 1, [&](std::size_t i, T* o) { *o = v[i]; });
  };
  py::dict d;
  d["positions"] = vec3(m.position);
  d["normals"] = vec3(m.normal);
  d["colours"] = vec3(m.colour);
  d["confidence"] = scalar(m.confidence);
  d["radius"] = scalar(m.radius);
  d["instance"] = gather<std::int32_t>(live, 1, [&](std::size_t i, std::int32_t* o) { *o = m.objectInstance(i); });
  d["label"] = scalar(m.instance);
  d["p_o"] = scalar(m.p_object);
  d["init_time"] = scalar(m.init_time);
  d["last_update"] = scalar(m.last_update);
  d["index"] = gather<std::int64_t>(live, 1, [&](std::size_t i, std::int64_t* o) { *o = static_cast<std::int64_t>(i); });
  return d;
}

py::list instanceList(const StatePtr& s, std::optional<int> min_observations) {
  std::lock_guard<std::mutex> lock(s->busy);
  settle(s);
  const auto& mapper = s->mapper;
  const int min_obs = min_observations.value_or(mapper.config().semantics.min_observations);
  const auto summaries = semantics::summarizeInstances(mapper.map(), mapper.instances(), min_obs);
  py::list out;
  for (const auto& sm : summaries) {
    const semantics::InstanceRecord* rec = mapper.instances().find(sm.id);
    py::dict d;
    d["id"] = sm.id;
    d["class"] = sm.class_name;
    d["class_index"] = sm.class_index;
    d["class_probs"] = py::array_t<float>(static_cast<py::ssize_t>(sm.class_probs.size()), sm.class_probs.data());
    d["observations"] = sm.observations;
    d["surfels"] = sm.surfels;
    d["first_frame"] = rec ? rec->first_frame : 0;
    d["last_frame"] = rec ? rec->last_frame : 0;
    d["bbox_min"] = py::array_t<float>(3, sm.box_min.data());
    d["bbox_max"] = py::array_t<float>(3, sm.box_max.data());
    out.append(d);
  }
  return out;
}

py::dict resultTimes(const pipeline::StageTimes& t) {
  py::dict d;
  d["preprocess"] = t.preprocess;
  d["predict"] = t.predict;
  d["track"] = t.track;
  d["fuse"] = t.fuse;
  d["semantics"] = t.semantics;
  d["loop"] = t.loop;
  d["total"] = t.total;
  return d;
}

pipeline::FrameResult process(const StatePtr& s, const py::handle& rgb, const py::handle& depth,
                              const py::handle& detections, const py::handle& timestamp,
                              std::optional<std::string> stem, std::optional<double> weight) {
  const py::array rgb_a = checkedArray<std::uint8_t>(rgb, "rgb", {s->height, s->width, 3});
  const py::array depth_a = checkedArray<std::uint16_t>(depth, "depth", {s->height, s->width});
  std::optional<io::FramePredictions> det;
  std::vector<FloatMask> pending;
  if (!detections.is_none()) det = parseDetections(detections, *s, pending);
  if (weight && !(std::isfinite(*weight) && *weight >= 0)) throw py::value_error("weight: must be a non-negative number");
  std::optional<double> pw = weight;
  if (!pw && det) pw = det->weight;
  // The trajectory time: a number, or the text a sequence list gave (written verbatim).
  std::optional<double> stamp;
  std::string stamp_text;
  if (py::isinstance<py::str>(timestamp)) {
    stamp_text = py::cast<std::string>(timestamp);
    double v = 0;
    if (!io::parseFiniteDouble(stamp_text, v)) throw py::value_error("timestamp: '" + stamp_text + "' is not a finite number");
    stamp = v;
  } else if (!timestamp.is_none()) {
    try {
      stamp = py::cast<double>(timestamp);
    } catch (const py::cast_error&) {
      throw py::type_error("timestamp: expected a number or its text");
    }
    if (!std::isfinite(*stamp)) throw py::value_error("timestamp: must be finite");
  }
  const cv::Mat rgb_m = matView(rgb_a, CV_8UC3), depth_m = matView(depth_a, CV_16UC1);
  pipeline::FrameResult r;
  {
    py::gil_scoped_release unlocked;
    std::lock_guard<std::mutex> lock(s->busy);
    if (det) convertMasks(pending, *det, s->mask_pool);
    // Views are made under the same lock, so none can appear while the map changes.
    if (const long views = s->exports.load(); views > 0) {
      throw py::buffer_error("process: " + std::to_string(views) +
                             " numpy arrays from surfel_view() still share the map's memory; delete them (or copy "
                             "what you need with numpy.array) before the map changes");
    }
    if (!s->mapper.semantic() && (s->semantic.value_or(false) || (!s->semantic && det))) s->mapper.enableSemantics();
    if (det && s->classes.empty() && !det->classes.empty()) s->classes = det->classes;
    cv::cvtColor(rgb_m, s->bgr, cv::COLOR_RGB2BGR);  // the pipeline's images are in OpenCV's order
    r = s->mapper.process(s->bgr, depth_m, pw, det ? &*det : nullptr, stamp);
    if (!isValidPose(r.pose, 1e-6)) {
      throw InputError("frame " + std::to_string(r.index) + ": tracking produced an invalid pose");
    }
    s->report.add(r);
    pipeline::RunFrame f;
    f.timestamp = stamp.value_or(static_cast<double>(r.index));
    f.stamp_text = stamp_text;
    char buf[32];
    std::snprintf(buf, sizeof buf, "%06d", r.index);
    f.stem = stem.value_or(buf);
    f.pose = r.pose;
    s->frames.push_back(std::move(f));
  }
  return r;
}

Trajectory trajectoryOf(const std::vector<pipeline::RunFrame>& frames) {
  Trajectory t;
  for (const auto& f : frames) t.push_back({f.timestamp, f.pose});
  return t;
}

void save(const StatePtr& s, const std::string& dir, bool overwrite, bool masks) {
  py::gil_scoped_release unlocked;
  std::lock_guard<std::mutex> lock(s->busy);
  if (s->frames.empty()) throw std::invalid_argument("save: no frame has been processed");
  settle(s);
  io::OutputFolder folder = io::OutputFolder::prepare(dir, io::runLayout(), {}, overwrite);
  std::vector<std::string> stamps;
  for (const auto& f : s->frames) stamps.push_back(f.stamp_text);
  io::writeTrajectory(folder.dir() / "trajectory.txt", trajectoryOf(s->frames), stamps);
  pipeline::RunOutputOptions o;
  o.semantic = s->mapper.semantic();
  o.masks = masks;
  pipeline::writeRunOutputs(folder.dir(), s->mapper, s->report, s->frames, o);
  folder.finish();
}

}  // namespace

void bindMapper(py::module_& m) {
  py::class_<pipeline::FrameResult>(m, "FrameResult", "What Mapper.process returns for one frame.")
      .def_readonly("index", &pipeline::FrameResult::index, "frame index (0-based)")
      .def_property_readonly("pose", [](const pipeline::FrameResult& r) { return poseArray(r.pose); },
                             "camera-to-world pose, 4x4 float64")
      .def_readonly("lost", &pipeline::FrameResult::lost, "tracking failed: the pose is the prediction")
      .def_readonly("lost_reason", &pipeline::FrameResult::lost_reason)
      .def_readonly("w_rgb", &pipeline::FrameResult::w_rgb, "photometric weight used")
      .def_readonly("w_rgb_nominal", &pipeline::FrameResult::w_rgb_nominal,
                    "the weight provider's w_rgb, before the colour check's factor (pipeline.colour_check)")
      .def_readonly("colour_registration", &pipeline::FrameResult::colour_registration,
                    "the colour registration test's score at this frame (1 = registered), -1 = not tested")
      .def_property_readonly("times", [](const pipeline::FrameResult& r) { return resultTimes(r.times); },
                             "per-stage times in ms: preprocess, predict, track, fuse, semantics, loop, total")
      .def_readonly("keyframe", &pipeline::FrameResult::keyframe, "id of the keyframe this frame became, -1 = none")
      .def_readonly("relocalised_after", &pipeline::FrameResult::relocalised_after,
                    "tracking resumed here by relocalisation after the frames since this index were lost (-1 = not)")
      .def_readonly("time_gap", &pipeline::FrameResult::time_gap,
                    "seconds since the previous frame when the timestamps showed a gap (the frame was relocalised, not "
                    "tracked), 0 = none")
      .def_property_readonly("semantics", [](const pipeline::FrameResult& r) {
        py::dict d;
        d["detections"] = r.semantics.detections;
        d["matched"] = r.semantics.matched;
        d["created"] = r.semantics.created;
        d["merged"] = r.semantics.merged;
        d["refined"] = r.semantics.refinement.assigned;
        return d;
      })
      .def_property_readonly("track", [](const pipeline::FrameResult& r) {
        py::dict d;
        d["iterations"] = r.track.iterations;
        d["icp_inliers"] = r.track.icp_inliers;
        d["rgb_inliers"] = r.track.rgb_inliers;
        d["icp_rmse"] = r.track.icp_rmse;
        d["rgb_rmse"] = r.track.rgb_rmse;
        return d;
      })
      .def("__repr__", [](const pipeline::FrameResult& r) {
        return "<FrameResult " + std::to_string(r.index) + (r.lost ? " lost: " + r.lost_reason : std::string()) +
               ", " + std::to_string(r.times.total) + " ms>";
      });

  py::class_<MapperState, StatePtr>(m, "_Mapper")
      .def(py::init([](const CameraModel& camera, int width, int height, const std::string& config_json,
                       const std::string& config_file, const std::string& rgb_weight,
                       std::optional<std::vector<std::string>> classes, std::optional<bool> semantic) {
             const std::string size_problem = imageSizeProblem(width, height);
             if (!size_problem.empty()) throw py::value_error("width, height: " + size_problem);
             const std::string cam_problem = camera.K.problem(width, height);
             if (!cam_problem.empty()) throw py::value_error("camera: " + cam_problem);
             const pipeline::MapperConfig cfg = makeConfig(config_json, config_file);
             auto weight = tracking::makeRgbWeightProvider(rgb_weight, cfg.pipeline.rgb_weight, "rgb_weight");
             auto s = std::make_shared<MapperState>(cfg, camera, width, height, std::move(weight));
             if (classes) {
               if (classes->size() < 2) throw py::value_error("classes: needs background and at least one class");
               s->classes = *classes;
               s->classes_given = true;
             }
             s->semantic = semantic;
             if (semantic.value_or(false)) s->mapper.enableSemantics();
             return s;
           }),
           py::arg("camera"), py::arg("width"), py::arg("height"), py::arg("config_json") = "",
           py::arg("config_file") = "", py::arg("rgb_weight") = "", py::arg("classes") = py::none(),
           py::arg("semantic") = py::none())
      .def("process", &process, py::arg("rgb"), py::arg("depth"), py::arg("detections") = py::none(),
           py::arg("timestamp") = py::none(), py::arg("stem") = py::none(), py::arg("weight") = py::none())
      .def("surfel_view", &surfelView)
      .def("surfels", &surfelCopy)
      .def("instances", &instanceList, py::arg("min_observations") = py::none())
      .def("save", &save, py::arg("dir"), py::arg("overwrite") = false, py::arg("masks") = true)
      .def("report", [](const StatePtr& s) {
        std::lock_guard<std::mutex> lock(s->busy);
        settle(s);
        json::Value rep = s->report.toJson(s->mapper, false);
        if (s->mapper.semantic()) rep.set("semantics", s->report.semanticsJson(s->mapper, 0));
        return rep.dump(-1);
      })
      .def("config_json", [](const StatePtr& s) { return pipeline::configToJson(s->mapper.config()).dump(-1); })
      .def("trajectory", [](const StatePtr& s) {
        std::lock_guard<std::mutex> lock(s->busy);
        return trajectoryArray(trajectoryOf(s->frames));
      })
      .def("final_trajectory", [](const StatePtr& s) {
        std::lock_guard<std::mutex> lock(s->busy);
        settle(s);
        // The same frames' poses after every loop-closure deformation (trajectory_final.txt).
        Trajectory t;
        const auto& deformed = s->mapper.finalTrajectory();
        for (std::size_t i = 0; i < s->frames.size() && i < deformed.size(); ++i) t.push_back({s->frames[i].timestamp, deformed[i]});
        return trajectoryArray(t);
      })
      .def_property_readonly("frames", [](const StatePtr& s) { return s->frames.size(); })
      .def_property_readonly("pose", [](const StatePtr& s) { return poseArray(s->mapper.pose()); })
      .def_property_readonly("camera", [](const StatePtr& s) { return s->camera; })
      .def_property_readonly("width", [](const StatePtr& s) { return s->width; })
      .def_property_readonly("height", [](const StatePtr& s) { return s->height; })
      .def_property_readonly("semantic", [](const StatePtr& s) { return s->mapper.semantic(); })
      .def_property_readonly("classes", [](const StatePtr& s) { return s->classes; })
      .def_property_readonly("surfel_count", [](const StatePtr& s) { return s->mapper.map().size(); })
      .def_property_readonly("views", [](const StatePtr& s) { return s->exports.load(); },
                             "numpy arrays from surfel_view() still alive");
}

}  // namespace instamap::python
