#pragma once
/// Writes a complete synthetic RGB-D sequence in the TUM layout, with ground
/// truth poses, instance labels, object models and simulated predictions.
#include <cstdint>
#include <filesystem>
#include <string>

#include "instamap/synth/camera_path.hpp"
#include "instamap/synth/detector_sim.hpp"
#include "instamap/synth/photometric_stretches.hpp"
#include "instamap/synth/renderer.hpp"

namespace instamap::synth {

struct SynthConfig {
  int frames = 300;             ///< number of frames (30 Hz)
  std::uint64_t seed = 1;       ///< noise and detector randomness
  bool noise = true;            ///< kinect noise model; false = exact depth and colour
  int width = 640;
  int height = 480;
  double fps = 30.0;
  double start_time = 1000000000.0;  ///< timestamp of frame 0 (s)
  bool write_predictions = true;
  CameraPathConfig path;
  /// Relative error of the focal lengths written into camera.txt (the images
  /// are rendered with the true ones): 0.01 makes a tracker using camera.txt
  /// drift as a slightly miscalibrated real camera does. [-0.5, 0.5]
  double calibration_error = 0.0;
  /// Colour seen from a camera this many metres to the right of the depth
  /// camera (along its x axis, same orientation and intrinsics), as with a
  /// Kinect v1 whose depth is not registered to colour (e.g. 7-Scenes): each
  /// rgb/ image lies off its depth image by a parallax of f b / z pixels. The
  /// simulated detector sees the colour camera's view, as a detector run on
  /// the colour image would; depth, labels/ and the ground-truth poses are
  /// the depth camera's. 0 = registered. [-0.2, 0.2]
  double colour_baseline = 0.0;
  /// The colour camera's focal lengths are this times the depth camera's
  /// (about the same principal point); camera.txt keeps the depth camera's,
  /// as for a Kinect v1 used unregistered (colour about 525 px, depth 585 px:
  /// 0.9). 1 = the same. [0.5, 2]
  double colour_focal_scale = 1.0;
  DetectorSimConfig detector;
  KinectNoiseConfig kinect;
  StretchConfig stretches;      ///< hard photometric stretches (off by default); listed in stretches.txt
};

struct SynthSummary {
  int frames = 0;
  int objects = 0;
  int detections = 0;
  double seconds = 0.0;
  std::filesystem::path dir;
};

/// Renders and writes the sequence into `out` (created if needed). Lists
/// (rgb.txt, depth.txt, associations.txt, groundtruth.txt) are written last,
/// so an interrupted run never looks complete. Throws InputError.
SynthSummary writeSyntheticSequence(const std::filesystem::path& out, const SynthConfig& config);

/// Intrinsics used for a width x height synthetic camera (525 at 640x480, scaled).
Intrinsics syntheticIntrinsics(int width, int height);

/// Timestamp text of frame i ("%.6f").
std::string frameStamp(const SynthConfig& config, int i);

}  // namespace instamap::synth
