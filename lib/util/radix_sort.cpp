#include "radix_sort.hpp"

#include <omp.h>

#include <algorithm>
#include <cstddef>

namespace instamap::util {

void radixSort(std::vector<std::uint64_t>& v, int first_bit, int bits, std::vector<std::uint64_t>& tmp) {
  constexpr int kDigit = 11;
  constexpr std::size_t kBuckets = std::size_t{1} << kDigit;
  // Below this, one thread sorts faster than the threads meet.
  constexpr std::size_t kParallelFrom = std::size_t{1} << 15;
  const std::size_t n = v.size();
  tmp.resize(n);
  const int threads = n < kParallelFrom ? 1 : std::max(1, omp_get_max_threads());
  // count[t * kBuckets + d]: keys of thread t's part with digit d, then where
  // the first of them goes (buckets in order, inside a bucket the parts in order).
  std::vector<std::size_t> count(static_cast<std::size_t>(threads) * kBuckets);
  for (int shift = first_bit; shift < first_bit + bits; shift += kDigit) {
    const int digit = std::min(kDigit, first_bit + bits - shift);
    const std::uint64_t mask = (std::uint64_t{1} << digit) - 1;
    const std::uint64_t* in = v.data();
    std::uint64_t* out = tmp.data();
#pragma omp parallel num_threads(threads)
    {
      // The team may have fewer threads than asked for (OMP_DYNAMIC, nesting).
      const auto T = static_cast<std::size_t>(omp_get_num_threads());
      const auto t = static_cast<std::size_t>(omp_get_thread_num());
      const std::size_t lo = n * t / T, hi = n * (t + 1) / T;
      std::size_t* c = count.data() + t * kBuckets;
      std::fill(c, c + kBuckets, std::size_t{0});
      for (std::size_t k = lo; k < hi; ++k) ++c[(in[k] >> shift) & mask];
#pragma omp barrier
#pragma omp single
      {
        std::size_t at = 0;
        for (std::size_t d = 0; d < kBuckets; ++d) {
          for (std::size_t p = 0; p < T; ++p) {
            const std::size_t m = count[p * kBuckets + d];
            count[p * kBuckets + d] = at;
            at += m;
          }
        }
      }  // the single's barrier: every part's places are known
      for (std::size_t k = lo; k < hi; ++k) out[c[(in[k] >> shift) & mask]++] = in[k];
    }
    v.swap(tmp);
  }
}

}  // namespace instamap::util
