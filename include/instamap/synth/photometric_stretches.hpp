#pragma once
/// Stretches of frames where the colour image stops being useful for
/// registration, so that the learned photometric weight has both classes to
/// learn from: sudden exposure changes, motion blur, and low-texture views
/// (contrast crushed towards the image mean, standing in for a camera facing
/// a plain wall; the geometry is unchanged). Depth is never altered.
#include <cstdint>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

namespace instamap::synth {

enum class Stretch : int { None = 0, Exposure = 1, Blur = 2, LowTexture = 3 };

struct StretchConfig {
  bool exposure = false;      ///< per-frame gain jumps in [0.35, 2.0]
  bool blur = false;          ///< linear motion blur of 9..25 px at a random angle
  bool low_texture = false;   ///< contrast times 0.06 around the mean
  int length = 20;            ///< frames per stretch
  double fraction = 0.35;     ///< share of stretch-sized blocks (after the first) that are hard
  bool any() const { return exposure || blur || low_texture; }
};

/// The stretch kind of every frame, from a seed. The first block is never hard
/// (the map needs a start).
std::vector<Stretch> planStretches(int frames, const StretchConfig& config, std::uint64_t seed);

/// Applies one frame's degradation to an 8-bit BGR image in place.
void applyStretch(cv::Mat& bgr, Stretch kind, std::uint64_t seed);

const char* stretchName(Stretch kind);

}  // namespace instamap::synth
