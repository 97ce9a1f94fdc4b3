// libFuzzer target: YCB-Video's meta.mat (MATLAB v5, read through matio) as
// far as instamap interprets it: variables, their classes, sizes and values.
#include <cmath>

#include "fuzz_support.hpp"
#include "instamap/core/error.hpp"
#include "instamap/io/ycb_video.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto file = instamap::fuzz::writeInput("meta.mat", data, size);
  try {
    const auto m = instamap::io::readYcbMeta(file);
    if (!(m.K.fx > 0 && m.factor_depth > 0)) __builtin_trap();
  } catch (const instamap::InputError&) {
  }
  return 0;
}
