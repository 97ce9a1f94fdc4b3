#pragma once
/// Which SIMD code the per-pixel kernels run. The kernels are written once
/// with Google Highway and compiled for every instruction set Highway targets
/// on the build's architecture (x86: SSSE3, SSE4, AVX2, AVX-512; Arm: NEON,
/// SVE; plus a portable 128-bit emulation); at the first call Highway picks
/// the best one this CPU supports (runtime dispatch), so an installed library
/// never relies on -march=native.
///
/// The environment variable INSTAMAP_SIMD, read once per process, overrides it:
///   - unset or "auto": the best supported target;
///   - "scalar": every kernel runs its plain C++ reference instead (the code
///     the SIMD kernels are tested against, in double where they use float);
///   - a Highway target name ("AVX2", "SSE4", "EMU128", ...): the best
///     supported target no better than that one.
/// An unknown value is an InputError naming the variable.
#include <string>

namespace instamap::simd {

/// True unless INSTAMAP_SIMD=scalar. Applies the target cap on first use.
bool enabled();

/// The name of the target the kernels dispatch to ("AVX2", ...), or
/// "scalar" when INSTAMAP_SIMD=scalar.
std::string dispatchedTarget();

/// Every target compiled into this build, best first (for --version and tests).
std::string compiledTargets();

}  // namespace instamap::simd
