#pragma once
/// The axial depth noise of a structured-light or time-of-flight RGB-D
/// camera (Nguyen, Izadi, Lovell 2012): sigma(z) = base + quadratic (z - 0.4 m)^2.
/// The simulated sensor draws its noise from it; the semantic masks' depth
/// gate takes its agreement window from it.

namespace instamap {

inline constexpr double kAxialSigmaBase = 0.0012;       ///< metres, at 0.4 m
inline constexpr double kAxialSigmaQuadratic = 0.0019;  ///< growth per (z - 0.4 m)^2

/// Axial standard deviation (metres) at depth z (metres), in T's precision.
template <typename T>
inline T axialDepthSigma(T z, T base = static_cast<T>(kAxialSigmaBase),
                         T quadratic = static_cast<T>(kAxialSigmaQuadratic)) {
  const T d = z - static_cast<T>(0.4);
  return base + quadratic * d * d;
}

}  // namespace instamap
