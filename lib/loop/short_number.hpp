#pragma once
// A number in three significant digits, for the one-line reasons the loop
// module gives for refusing a registration or a closure (report.json).
#include <cstdio>
#include <string>

namespace instamap::loop::detail {

inline std::string shortNumber(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.3g", v);
  return b;
}

}  // namespace instamap::loop::detail
