#pragma once

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <vector>

namespace instamap::util {

/// Sorts 64-bit keys by their bits [first_bit, first_bit + bits), stably
/// (keys equal there keep their order): least significant digit first, 11
/// bits a pass. `tmp` is scratch, kept by the caller between calls.
inline void radixSort(std::vector<std::uint64_t>& v, int first_bit, int bits, std::vector<std::uint64_t>& tmp) {
  constexpr int kDigit = 11;
  constexpr std::size_t kBuckets = std::size_t{1} << kDigit;
  tmp.resize(v.size());
  std::vector<std::size_t> count(kBuckets + 1);
  for (int shift = first_bit; shift < first_bit + bits; shift += kDigit) {
    const int digit = first_bit + bits - shift < kDigit ? first_bit + bits - shift : kDigit;
    const std::uint64_t mask = (std::uint64_t{1} << digit) - 1;
    std::fill(count.begin(), count.end(), 0);
    for (const std::uint64_t x : v) ++count[((x >> shift) & mask) + 1];
    for (std::size_t b = 0; b < kBuckets; ++b) count[b + 1] += count[b];
    for (const std::uint64_t x : v) tmp[count[(x >> shift) & mask]++] = x;
    v.swap(tmp);
  }
}

}  // namespace instamap::util
