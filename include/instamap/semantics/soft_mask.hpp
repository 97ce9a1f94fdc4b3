#pragma once
/// Soft masks as detectors deliver them (CV_8UC1, value = round(255 p)) and
/// the probability threshold that makes them binary.
#include <cmath>
#include <cstdint>

namespace instamap::semantics {

/// The largest soft-mask byte (round(255 p)) that is not above the
/// probability threshold: bytes > this value are in the binary mask.
inline double maskByteCut(double threshold) { return std::floor(255.0 * threshold); }

/// Whether a soft-mask byte exceeds the probability threshold.
inline bool maskByteAbove(std::uint8_t value, double threshold) {
  return static_cast<double>(value) > maskByteCut(threshold);
}

}  // namespace instamap::semantics
