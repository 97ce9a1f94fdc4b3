#include "instamap/synth/sequence_writer.hpp"

#include <chrono>
#include <cstdio>
#include <fstream>
#include <vector>

#include <opencv2/imgcodecs.hpp>

#include "instamap/core/error.hpp"
#include "instamap/io/image_file.hpp"
#include "instamap/io/run_folder.hpp"
#include "instamap/util/atomic_file.hpp"
#include "instamap/io/ply.hpp"
#include "instamap/io/trajectory_io.hpp"
#include "instamap/util/json.hpp"

namespace fs = std::filesystem;

namespace instamap::synth {
namespace {

void makeDir(const fs::path& d) {
  std::error_code ec;
  fs::create_directories(d, ec);
  if (ec) throw InputError(d, "cannot create folder: " + ec.message());
}

void writePng(const fs::path& file, const cv::Mat& img) { io::writeImage(file, img, {cv::IMWRITE_PNG_COMPRESSION, 1}); }

}  // namespace

Intrinsics syntheticIntrinsics(int width, int height) {
  const double s = width / 640.0;
  return {525.0 * s, 525.0 * s, (width - 1) / 2.0, (height - 1) / 2.0};
}

std::string frameStamp(const SynthConfig& c, int i) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.6f", c.start_time + i / c.fps);
  return buf;
}

SynthSummary writeSyntheticSequence(const fs::path& out, const SynthConfig& cfg) {
  if (cfg.frames < 1) throw InputError("--frames: must be at least 1");
  if (cfg.width < kMinImageSide || cfg.height < kMinImageSide || cfg.width > kMaxImageSide || cfg.height > kMaxImageSide) {
    throw InputError("synthetic image size " + std::to_string(cfg.width) + "x" + std::to_string(cfg.height) +
                     " is outside " + std::to_string(kMinImageSide) + ".." + std::to_string(kMaxImageSide) +
                     " pixels per side");
  }
  if (!(cfg.colour_baseline >= -0.2 && cfg.colour_baseline <= 0.2)) {
    throw InputError("synthetic colour baseline " + std::to_string(cfg.colour_baseline) + " m is outside [-0.2, 0.2]");
  }
  if (!(cfg.colour_focal_scale >= 0.5 && cfg.colour_focal_scale <= 2.0)) {
    throw InputError("synthetic colour focal scale " + std::to_string(cfg.colour_focal_scale) + " is outside [0.5, 2]");
  }
  // A new or empty folder only: a sequence is never written over anything.
  io::OutputFolder folder = io::OutputFolder::prepare(out, io::sequenceLayout(), {}, false);
  const auto t0 = std::chrono::steady_clock::now();
  for (const char* sub : {"rgb", "depth", "labels", "models", "predictions"}) makeDir(out / sub);
  const Scene scene = makeDefaultScene();
  RenderConfig rc;
  rc.width = cfg.width;
  rc.height = cfg.height;
  rc.K = syntheticIntrinsics(cfg.width, cfg.height);
  rc.noise = cfg.noise;
  rc.kinect = cfg.kinect;

  const std::vector<Stretch> plan = planStretches(cfg.frames, cfg.stretches, cfg.seed);
  std::vector<Pose> poses(static_cast<std::size_t>(cfg.frames));
  std::vector<int> detections(static_cast<std::size_t>(cfg.frames), 0);
  std::vector<std::string> stamps(static_cast<std::size_t>(cfg.frames));
  for (int i = 0; i < cfg.frames; ++i) {
    poses[static_cast<std::size_t>(i)] = cameraPose(cfg.path, i / cfg.fps);
    stamps[static_cast<std::size_t>(i)] = frameStamp(cfg, i);
  }
  // Frames in parallel (rendering and PNG encoding); within a frame the
  // renderer's own loop then runs on the calling thread.
  std::string error;
#pragma omp parallel for schedule(dynamic, 1)
  for (int i = 0; i < cfg.frames; ++i) {
    try {
      const auto idx = static_cast<std::size_t>(i);
      RenderedFrame f = render(scene, poses[idx], rc, mixSeed(cfg.seed, static_cast<std::uint64_t>(i), 1));
      cv::Mat detector_labels = f.labels;
      if (cfg.colour_baseline != 0.0 || cfg.colour_focal_scale != 1.0) {
        // The colour camera's own view (unregistered colour); the same noise seed.
        const Pose colour_pose = poses[idx] * Eigen::Translation3d(cfg.colour_baseline, 0.0, 0.0);
        RenderConfig crc = rc;
        crc.K.fx *= cfg.colour_focal_scale;
        crc.K.fy *= cfg.colour_focal_scale;
        const RenderedFrame c = render(scene, colour_pose, crc, mixSeed(cfg.seed, static_cast<std::uint64_t>(i), 1));
        f.rgb = c.rgb;
        detector_labels = c.labels;
      }
      applyStretch(f.rgb, plan[idx], mixSeed(cfg.seed, static_cast<std::uint64_t>(i), 3));
      const std::string& stem = stamps[idx];
      writePng(out / "rgb" / (stem + ".png"), f.rgb);
      writePng(out / "depth" / (stem + ".png"), f.depth);
      writePng(out / "labels" / (stem + ".png"), f.labels);
      if (cfg.write_predictions) {
        const io::FramePredictions fp = simulateDetections(
            detector_labels, scene.instance_class, scene.classes, cfg.detector, mixSeed(cfg.seed, static_cast<std::uint64_t>(i), 2));
        io::writePredictions(out / "predictions", stem, fp);
        detections[idx] = static_cast<int>(fp.instances.size());
      }
    } catch (const std::exception& e) {
#pragma omp critical(instamap_synth_error)
      if (error.empty()) error = e.what();
    }
  }
  if (!error.empty()) throw InputError(error);

  // Ground-truth models, instance table, camera, then the lists.
  json::Value instances;
  instances = json::Value(json::Object{});
  for (const Primitive& p : scene.primitives) {
    if (p.instance == 0) continue;
    io::writeMeshPly(out / "models" / (std::to_string(p.instance) + ".ply"), meshOf(p));
    instances.set(std::to_string(p.instance), scene.classes[static_cast<std::size_t>(scene.instance_class[static_cast<std::size_t>(p.instance)])]);
  }
  json::Array classes;
  for (const auto& c : scene.classes) classes.emplace_back(c);
  json::Value table;
  table.set("classes", classes);
  table.set("instances", instances);
  json::writeFile(out / "instances.json", table);
  if (cfg.stretches.any()) {
    util::AtomicFile st(out / "stretches.txt");
    st.stream() << "# frame kind (hard photometric stretches; none = unchanged)\n";
    for (int i = 0; i < cfg.frames; ++i) st.stream() << i << ' ' << stretchName(plan[static_cast<std::size_t>(i)]) << '\n';
    st.commit();
  }
  {
    util::AtomicFile cam(out / "camera.txt");
    cam.stream().precision(10);
    const double f = 1.0 + cfg.calibration_error;  // the camera as the user believes it to be
    cam.stream() << f * rc.K.fx << ' ' << f * rc.K.fy << ' ' << rc.K.cx << ' ' << rc.K.cy << ' ' << rc.depth_units_per_metre << '\n';
    cam.commit();
  }
  {
    util::AtomicFile rgb(out / "rgb.txt"), depth(out / "depth.txt"), assoc(out / "associations.txt");
    rgb.stream() << "# color images\n# synthetic sequence written by instamap synth (seed " << cfg.seed << ")\n# timestamp filename\n";
    depth.stream() << "# depth maps\n# synthetic sequence written by instamap synth (seed " << cfg.seed << ")\n# timestamp filename\n";
    for (const auto& s : stamps) {
      rgb.stream() << s << " rgb/" << s << ".png\n";
      depth.stream() << s << " depth/" << s << ".png\n";
      assoc.stream() << s << " rgb/" << s << ".png " << s << " depth/" << s << ".png\n";
    }
    rgb.commit();
    depth.commit();
    assoc.commit();
  }
  {
    Trajectory gt;
    for (std::size_t i = 0; i < poses.size(); ++i) gt.push_back({std::stod(stamps[i]), poses[i]});
    io::writeTrajectory(out / "groundtruth.txt", gt, stamps);
  }
  folder.finish();
  SynthSummary s;
  s.frames = cfg.frames;
  s.objects = scene.instanceCount();
  for (int d : detections) s.detections += d;
  s.dir = out;
  s.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return s;
}

}  // namespace instamap::synth
