#include <gtest/gtest.h>

#include <omp.h>

#include <algorithm>
#include <random>

#include "../../lib/util/radix_sort.hpp"

using instamap::util::radixSort;

namespace {

/// Keys with few distinct values in the sorted bits, so that stability shows.
std::vector<std::uint64_t> randomKeys(std::size_t n, unsigned seed) {
  std::mt19937_64 rng(seed);
  std::vector<std::uint64_t> v(n);
  for (auto& x : v) x = (rng() % 5000) << 32 | (rng() & 0xFFFFFFFFu);
  return v;
}

}  // namespace

TEST(RadixSort, SortsByTheGivenBitsStablyAsStdStableSortDoes) {
  // Sizes below and above the parallel threshold, on one and on two threads.
  const int before = omp_get_max_threads();
  for (const std::size_t n : {std::size_t{0}, std::size_t{1}, std::size_t{1000}, std::size_t{200'000}}) {
    for (const int threads : {1, 2}) {
      omp_set_num_threads(threads);
      std::vector<std::uint64_t> v = randomKeys(n, 7), tmp;
      std::vector<std::uint64_t> want = v;
      std::stable_sort(want.begin(), want.end(), [](std::uint64_t a, std::uint64_t b) { return a >> 32 < b >> 32; });
      radixSort(v, 32, 13, tmp);  // 5000 < 2^13: two passes, the second of 2 bits
      EXPECT_EQ(v, want) << n << " keys, " << threads << " threads";
    }
  }
  omp_set_num_threads(before);
}

TEST(RadixSort, IgnoresTheBitsAboveTheSortedOnes) {
  // Bits 32+ differ, bits [0, 12) are sorted: the high bits must not reorder equal keys.
  std::vector<std::uint64_t> v{std::uint64_t{9} << 40 | 3, std::uint64_t{1} << 40 | 3, 2, std::uint64_t{5} << 40 | 1};
  std::vector<std::uint64_t> tmp;
  radixSort(v, 0, 12, tmp);
  const std::vector<std::uint64_t> want{std::uint64_t{5} << 40 | 1, 2, std::uint64_t{9} << 40 | 3, std::uint64_t{1} << 40 | 3};
  EXPECT_EQ(v, want);
}

TEST(RadixSort, SortsInATeamSmallerThanItAsksFor) {
  // Called inside a parallel region the sort's own team has one thread
  // (nesting is off), while omp_get_max_threads() may still say more.
  std::vector<std::uint64_t> v = randomKeys(200'000, 11), tmp;
  std::vector<std::uint64_t> want = v;
  std::stable_sort(want.begin(), want.end(), [](std::uint64_t a, std::uint64_t b) { return a >> 32 < b >> 32; });
#pragma omp parallel num_threads(2)
  {
#pragma omp single
    radixSort(v, 32, 13, tmp);
  }
  EXPECT_EQ(v, want);
}
