#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

namespace instamap::util {

/// Bits that hold the values 0 .. values - 1 (0 for at most one value).
inline int bitsFor(std::size_t values) {
  int b = 0;
  while (b < 64 && (std::size_t{1} << b) < values) ++b;
  return b;
}

/// Sorts 64-bit keys by their bits [first_bit, first_bit + bits), stably
/// (keys equal there keep their order): least significant digit first, 11
/// bits a pass. Large inputs are sorted by the OpenMP threads together (each
/// counts and moves a fixed part of the keys), with the same result as one
/// thread. `tmp` is scratch, kept by the caller between calls.
void radixSort(std::vector<std::uint64_t>& v, int first_bit, int bits, std::vector<std::uint64_t>& tmp);

}  // namespace instamap::util
