#include <iostream>
#include <stdexcept>

#include "args.hpp"
#include "commands.hpp"
#include "instamap/synth/detector_sim.hpp"
#include "instamap/synth/sequence_writer.hpp"

namespace instamap::cli {

int cmdSynth(const ArgList& argv) {
  std::string out, noise = "kinect", stretches, detector = "under", path = "orbit";
  double start_angle = synth::CameraPathConfig{}.start_angle, calibration_error = 0.0, colour_baseline = 0.0,
         colour_focal_scale = 1.0;
  int frames = 300, seed = 1, width = 640, height = 480;
  Args a("synth", "Render the built-in furnished room along a hand-held camera path as a TUM RGB-D\n"
                  "sequence with ground-truth poses, instance labels, object models and simulated\n"
                  "Mask R-CNN predictions.");
  a.positional("OUT", "output folder (created)", &out)
      .option("--frames", "N", "number of frames at 30 Hz", &frames)
      .option("--seed", "S", "seed of the sensor noise and the simulated detector", &seed)
      .option("--noise", "kinect|none", "sensor noise model", &noise)
      .option("--width", "W", "image width (intrinsics scale with it)", &width)
      .option("--height", "H", "image height", &height)
      .option("--stretches", "KINDS", "hard photometric stretches, comma-separated: exposure,blur,low-texture\n"
              "(about a third of 20-frame blocks; listed in stretches.txt)", &stretches)
      .option("--start-angle", "RAD", "azimuth of the camera orbit at frame 0", &start_angle)
      .option("--path", "orbit|loop|room", "orbit: the open hand-held orbit (a full turn takes about 1180 frames);\n"
              "loop: one full turn in --frames frames that returns exactly to its start pose;\n"
              "room: the same closed turn on a 0.9 m circle round the table, facing out at the walls\n"
              "(the first views leave the view until the turn returns: drift builds up along it)", &path)
      .option("--calibration-error", "F", "relative error of the focal lengths written into camera.txt (images use\n"
              "the true ones), e.g. 0.01: a miscalibrated camera, so that tracking drifts", &calibration_error)
      .option("--colour-baseline", "B", "metres between the depth camera and a colour camera to its right: colour not\n"
              "registered to depth, as a raw Kinect v1's (e.g. 0.025); the detector sees the colour view", &colour_baseline)
      .option("--colour-focal-scale", "S", "the colour camera's focal lengths relative to the depth camera's (camera.txt\n"
              "keeps the depth camera's): unregistered colour of another field of view (Kinect v1: 0.9)", &colour_focal_scale)
      .option("--detector", "under|bleed|coarse",
              "error model of the simulated predictions: under-segmenting soft masks, masks bleeding 3 px\n"
              "outwards, or Mask R-CNN-like 28x28 masks upsampled to the box", &detector);
  if (!a.parse(argv)) return 0;
  if (noise != "kinect" && noise != "none") throw UsageError("--noise: expected kinect or none, got '" + noise + "'");
  if (frames < 1) throw UsageError("--frames: must be at least 1");
  if (seed < 0) throw UsageError("--seed: must be non-negative");
  synth::SynthConfig cfg;
  cfg.frames = frames;
  cfg.seed = static_cast<std::uint64_t>(seed);
  cfg.noise = noise == "kinect";
  cfg.width = width;
  cfg.height = height;
  cfg.path.start_angle = start_angle;
  if (path == "loop" || path == "room") cfg.path.loop_period = frames / cfg.fps;
  if (path == "room") {
    cfg.path.face_out = true;
    cfg.path.radius = 0.9;
  } else if (path != "orbit" && path != "loop") {
    throw UsageError("--path: expected orbit, loop or room, got '" + path + "'");
  }
  if (!(calibration_error >= -0.5 && calibration_error <= 0.5)) throw UsageError("--calibration-error: must be in [-0.5, 0.5]");
  cfg.calibration_error = calibration_error;
  if (!(colour_baseline >= -0.2 && colour_baseline <= 0.2)) throw UsageError("--colour-baseline: must be in [-0.2, 0.2] metres");
  cfg.colour_baseline = colour_baseline;
  if (!(colour_focal_scale >= 0.5 && colour_focal_scale <= 2.0)) throw UsageError("--colour-focal-scale: must be in [0.5, 2]");
  cfg.colour_focal_scale = colour_focal_scale;
  try {
    cfg.detector = synth::detectorModel(detector);
  } catch (const std::invalid_argument& e) {
    throw UsageError(std::string("--detector: ") + e.what());
  }
  std::size_t pos = 0;
  while (!stretches.empty() && pos <= stretches.size()) {
    const std::size_t end = std::min(stretches.find(',', pos), stretches.size());
    const std::string k = stretches.substr(pos, end - pos);
    if (k == "exposure") cfg.stretches.exposure = true;
    else if (k == "blur") cfg.stretches.blur = true;
    else if (k == "low-texture") cfg.stretches.low_texture = true;
    else throw UsageError("--stretches: expected exposure, blur or low-texture, got '" + k + "'");
    pos = end + 1;
  }
  const auto s = synth::writeSyntheticSequence(out, cfg);
  std::cout << "synthetic sequence: " << s.dir.string() << "\n  frames " << s.frames << " (" << width << "x" << height
            << ", path " << path << ", noise " << noise << ", seed " << seed << ", detector " << detector << ")\n  objects " << s.objects << ", simulated detections "
            << s.detections << "\n  written in " << s.seconds << " s\n";
  return 0;
}

}  // namespace instamap::cli
