#pragma once
/// The median of a few values (the upper of the two middle ones for an even
/// count; 0 for none). Internal to the library.
#include <algorithm>
#include <cstddef>
#include <vector>

namespace instamap::util {

inline double median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  const auto mid = v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2);
  std::nth_element(v.begin(), mid, v.end());
  return *mid;
}

}  // namespace instamap::util
