// libFuzzer target: the learned photometric weight's model file.
#include <cmath>

#include "fuzz_support.hpp"
#include "instamap/core/error.hpp"
#include "instamap/tracking/rgb_weight.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto file = instamap::fuzz::writeInput("model.json", data, size);
  try {
    const auto m = instamap::tracking::readRgbWeightModel(file);
    // An accepted model gives a probability in [0, 1] for any finite features.
    const std::vector<double> f(m.features.size(), 0.5);
    const double p = m.probability(f);
    if (!(p >= 0.0 && p <= 1.0)) __builtin_trap();
  } catch (const instamap::InputError&) {
  }
  return 0;
}
