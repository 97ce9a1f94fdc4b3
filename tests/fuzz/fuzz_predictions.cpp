// libFuzzer target: one frame's predictions file (JSON naming mask PNGs). A
// valid 16x16 mask "m.png" lies beside it so that accepted files reach the
// mask checks.
#include <opencv2/imgcodecs.hpp>

#include "fuzz_support.hpp"
#include "instamap/core/error.hpp"
#include "instamap/io/predictions.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const bool mask_written = [] {
    return cv::imwrite((instamap::fuzz::scratch() / "m.png").string(), cv::Mat(16, 16, CV_8UC1, cv::Scalar(200)));
  }();
  (void)mask_written;
  instamap::fuzz::writeInput("f.json", data, size);
  try {
    const auto p = instamap::io::readPredictions(instamap::fuzz::scratch(), "f", cv::Size(16, 16));
    if (p) {
      for (const auto& inst : p->instances)
        if (inst.class_probs.size() != p->classes.size() || inst.mask.size() != cv::Size(16, 16)) __builtin_trap();
    }
    (void)instamap::io::readPredictedWeight(instamap::fuzz::scratch(), "f");
  } catch (const instamap::InputError&) {
  }
  return 0;
}
