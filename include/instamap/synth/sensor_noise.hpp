#pragma once
/// Kinect-like depth and colour noise, as small pure functions.
#include <random>

#include "instamap/core/depth_noise.hpp"

namespace instamap::synth {

struct KinectNoiseConfig {
  double min_depth = 0.4;          ///< closer returns are invalid (m)
  double max_depth = 5.0;          ///< farther returns are invalid (m)
  double sigma_base = kAxialSigmaBase;            ///< axial sigma at 0.4 m (m)
  double sigma_quadratic = kAxialSigmaQuadratic;  ///< sigma growth per (z - 0.4 m)^2
  double grazing_start_deg = 70.0; ///< dropout probability ramps from here...
  double grazing_full_deg = 82.0;  ///< ...to certain dropout here
  double random_dropout = 0.003;   ///< dropout probability of any pixel
  double colour_sigma = 2.5;       ///< colour noise, 8-bit units
};

/// Axial standard deviation at depth z (grows with the square of distance).
inline double depthSigma(const KinectNoiseConfig& c, double z) {
  return axialDepthSigma(z, c.sigma_base, c.sigma_quadratic);
}

/// Probability that a return at the given incidence angle is lost.
double dropoutProbability(const KinectNoiseConfig& c, double incidence_deg);

/// Noisy depth in metres, or 0 for a dropout. cos_incidence = |n . ray|.
double noisyDepth(const KinectNoiseConfig& c, double z, double cos_incidence, std::mt19937_64& rng);

/// Depth in metres to the sensor's units with quantisation and range (0 = invalid).
inline unsigned short quantiseDepth(double z_m, double units_per_metre) {
  const double v = z_m * units_per_metre + 0.5;
  return (z_m <= 0.0 || v >= 65535.0) ? 0 : static_cast<unsigned short>(v);
}

}  // namespace instamap::synth
