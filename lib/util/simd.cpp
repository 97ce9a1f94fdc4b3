#include "instamap/util/simd.hpp"

#include <cstdlib>
#include <cstring>
#include <strings.h>
#include <mutex>

#include <hwy/highway.h>
#include <hwy/targets.h>

#include "instamap/core/error.hpp"

namespace instamap::simd {
namespace {

/// The best target of `targets` (the lowest set bit: Highway orders targets
/// from best to worst by increasing bit).
std::int64_t best(std::int64_t targets) { return targets & -targets; }

/// Reads INSTAMAP_SIMD once and caps Highway's targets accordingly; true when
/// it asks for the scalar references. Highway's choice of target is itself
/// process-wide state, so this is too.
bool scalarRequested() {
  static bool scalar = false;
  static std::once_flag once;
  std::call_once(once, [] {
    const char* env = std::getenv("INSTAMAP_SIMD");
    if (env == nullptr || *env == '\0' || std::strcmp(env, "auto") == 0) return;
    if (std::strcmp(env, "scalar") == 0) {
      scalar = true;
      return;
    }
    for (std::int64_t t = HWY_TARGETS; t != 0; t &= t - 1) {
      const std::int64_t target = best(t);
      if (strcasecmp(env, hwy::TargetName(target)) == 0) {
        hwy::DisableTargets(target - 1);  // every better target
        return;
      }
    }
    throw InputError("INSTAMAP_SIMD=" + std::string(env) + ": unknown; use auto, scalar or one of " + compiledTargets());
  });
  return scalar;
}

}  // namespace

bool enabled() { return !scalarRequested(); }

std::string dispatchedTarget() {
  if (!enabled()) return "scalar";
  return hwy::TargetName(best(hwy::SupportedTargets() & HWY_TARGETS));
}

std::string compiledTargets() {
  std::string out;
  for (std::int64_t t = HWY_TARGETS; t != 0; t &= t - 1) {
    if (!out.empty()) out += ' ';
    out += hwy::TargetName(best(t));
  }
  return out;
}

}  // namespace instamap::simd
