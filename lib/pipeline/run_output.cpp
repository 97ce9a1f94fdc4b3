#include "instamap/pipeline/run_output.hpp"

#include "instamap/core/error.hpp"
#include "instamap/eval/trajectory_metrics.hpp"
#include "instamap/io/image_file.hpp"
#include "instamap/io/trajectory_io.hpp"
#include "instamap/io/surfel_ply.hpp"
#include "instamap/report/map_views.hpp"
#include "instamap/report/view_page.hpp"
#include "instamap/semantics/instance_export.hpp"
#include "instamap/util/json.hpp"

namespace instamap::pipeline {
namespace {

void makeDir(const std::filesystem::path& dir) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) throw InputError(dir, "cannot create folder: " + ec.message());
}

/// instances.json, objects/<id>_<class>.ply and map_instances.ply; the ids written.
std::vector<int> writeInstanceOutputs(const std::filesystem::path& out, const Mapper& mapper) {
  const auto& m = mapper.map();
  const auto summaries = semantics::summarizeInstances(m, mapper.instances(), mapper.config().semantics.min_observations);
  std::vector<int> ids;
  for (const auto& s : summaries) ids.push_back(s.id);
  const semantics::OutputInstances shown(ids);
  json::writeFile(out / "instances.json", semantics::instancesToJson(summaries, mapper.instances().classes()));
  makeDir(out / "objects");
  for (const auto& s : summaries) {
    io::writeSurfelPly(out / "objects" / semantics::objectFileName(s), m,
                       [&](std::size_t i) { return m.isStable(i) && m.objectInstance(i) == s.id; });
  }
  io::writeSurfelPly(out / "map_instances.ply", m, {},
                     [&](std::size_t i) { return semantics::instanceColour(shown(m.objectInstance(i))); });
  return ids;
}

json::Value vec3Json(const Eigen::Vector3f& v) {
  return json::Array{static_cast<double>(v.x()), static_cast<double>(v.y()), static_cast<double>(v.z())};
}

/// map_rgb.png (and with semantics map_instances.png) from an overview pose;
/// the camera and the pose for report.json.
void writeMapViews(const std::filesystem::path& dir, const Mapper& mapper, const std::vector<RunFrame>& frames,
                   const std::vector<int>* output_ids, json::Value& rep) {
  const auto& m = mapper.map();
  std::vector<Eigen::Vector3f> pts;
  pts.reserve(m.size());
  for (std::size_t i = 0; i < m.slots(); ++i)
    if (m.alive[i]) pts.push_back(m.position[i]);
  std::vector<Pose> cams;
  cams.reserve(frames.size());
  for (const auto& f : frames) cams.push_back(f.pose);
  const Intrinsics& K = mapper.renderer().intrinsics();
  const int w = mapper.renderer().width(), h = mapper.renderer().height();
  const report::ViewPoint vp = report::overviewViewPoint(pts, cams, K, w, h);
  const semantics::OutputInstances shown = output_ids ? semantics::OutputInstances(*output_ids) : semantics::OutputInstances::all();
  const report::MapViews views = report::renderMapViews(m, shown, K, w, h, vp.camera_to_world, mapper.frames());
  io::writeImage(dir / "map_rgb.png", views.rgb);
  if (output_ids) io::writeImage(dir / "map_instances.png", views.instances);
  rep.set("camera", report::cameraJson(K, w, h));
  json::Value view;
  view.set("eye", vec3Json(vp.eye));
  view.set("target", vec3Json(vp.target));
  view.set("up", vec3Json(vp.up));
  json::Array pose;
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) pose.emplace_back(vp.camera_to_world.matrix()(r, c));
  view.set("camera_to_world", pose);
  rep.set("overview_view", view);
}

}  // namespace

RunOutputSummary writeRunOutputs(const std::filesystem::path& dir, const Mapper& mapper, const RunReport& report,
                                 const std::vector<RunFrame>& frames, const RunOutputOptions& options) {
  RunOutputSummary summary;
  summary.surfels_written = io::writeSurfelPly(dir / "map.ply", mapper.map());
  json::Value rep = report.toJson(mapper, options.interrupted);
  if (!options.sequence.empty()) rep.set("sequence", options.sequence);
  std::vector<int> ids;
  if (options.semantic) {
    std::size_t relabelled = 0;  // mask pixels the depth gate changed
    ids = writeInstanceOutputs(dir, mapper);
    summary.objects = ids.size();
    if (options.masks) {
      makeDir(dir / "masks");
      const semantics::OutputInstances output(ids);
      // At the poses the final map was deformed with (the online ones when
      // no loop closure moved it), checked against what each frame measured.
      const std::vector<Pose>& deformed = mapper.finalTrajectory();
      const semantics::MaskDepthGateConfig gate = mapper.maskGate();
      for (std::size_t i = 0; i < frames.size(); ++i) {
        const RunFrame& f = frames[i];
        const Pose& pose = deformed.size() == frames.size() ? deformed[i] : f.pose;
        const cv::Mat mask = semantics::renderInstanceMask(mapper.renderer(), mapper.map(), pose, mapper.frames(),
                                                           output, mapper.depthEdges(i), gate, &relabelled);
        io::writeImage(dir / "masks" / (f.stem + ".png"), mask);
      }
    }
    json::Value sem = report.semanticsJson(mapper, options.skipped_detection_frames);
    json::Value gate;
    gate.set("enabled", mapper.maskGate().enabled);
    gate.set("depth_edge_bytes", mapper.depthEdgeBytes());
    if (options.masks) gate.set("mask_pixels_relabelled", relabelled);
    sem.set("mask_depth_gate", gate);
    rep.set("semantics", sem);
  }
  writeMapViews(dir, mapper, frames, options.semantic ? &ids : nullptr, rep);
  // The poses after every loop-closure deformation (trajectory.txt is the online estimate).
  Trajectory final_traj;
  std::vector<std::string> final_stamps;
  const std::vector<Pose>& deformed = mapper.finalTrajectory();
  for (std::size_t i = 0; i < frames.size() && i < deformed.size(); ++i) {
    final_traj.push_back({frames[i].timestamp, deformed[i]});
    final_stamps.push_back(frames[i].stamp_text);
  }
  io::writeTrajectory(dir / "trajectory_final.txt", final_traj, final_stamps);
  if (options.ground_truth != nullptr) {
    Trajectory est;
    for (const auto& f : frames) est.push_back({f.timestamp, f.pose});
    auto ateOf = [&](const Trajectory& t, const char* name) {
      json::Value ate;
      try {
        const eval::AteResult a = eval::computeAte(*options.ground_truth, t);
        ate.set("rmse", a.rmse);
        ate.set("mean", a.mean);
        ate.set("max", a.max);
        ate.set("pairs", a.pairs);
        ate.set("trajectory", name);
      } catch (const std::exception& e) {
        ate.set("error", e.what());  // e.g. too few frames matched in time
      }
      return ate;
    };
    rep.set("ate", ateOf(est, "trajectory.txt"));
    rep.set("ate_final", ateOf(final_traj, "trajectory_final.txt"));
  }
  report.writeFrameTimes(dir / "frame_times.csv");
  json::writeFile(dir / "report.json", rep);
  if (options.report_max_points > 0) {
    report::ViewPageConfig vc;
    vc.max_points = options.report_max_points;
    vc.require_finished = false;  // the folder is marked complete after this
    report::writeViewPage(dir, dir / "report.html", vc);
  }
  return summary;
}

}  // namespace instamap::pipeline
