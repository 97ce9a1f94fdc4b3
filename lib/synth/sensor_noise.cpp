#include "instamap/synth/sensor_noise.hpp"

#include <algorithm>
#include <cmath>

namespace instamap::synth {

double dropoutProbability(const KinectNoiseConfig& c, double incidence_deg) {
  if (incidence_deg <= c.grazing_start_deg) return c.random_dropout;
  if (incidence_deg >= c.grazing_full_deg) return 1.0;
  const double f = (incidence_deg - c.grazing_start_deg) / (c.grazing_full_deg - c.grazing_start_deg);
  return std::clamp(c.random_dropout + f * f, 0.0, 1.0);
}

double noisyDepth(const KinectNoiseConfig& c, double z, double cos_incidence, std::mt19937_64& rng) {
  std::uniform_real_distribution<double> uni(0.0, 1.0);
  const double incidence = std::acos(std::clamp(cos_incidence, 0.0, 1.0)) * 180.0 / M_PI;
  if (uni(rng) < dropoutProbability(c, incidence)) return 0.0;
  std::normal_distribution<double> gauss(0.0, depthSigma(c, z));
  const double zn = z + gauss(rng);
  return (zn < c.min_depth || zn > c.max_depth) ? 0.0 : zn;
}

}  // namespace instamap::synth
