// Portable random numbers for the simulated world: uniforms and Gaussians
// built from the raw 64-bit output of std::mt19937_64 (whose sequence the C++
// standard fixes), so that the same seed gives the same serves and the same
// camera noise on every machine and standard library.
#pragma once

#include <cmath>
#include <cstdint>
#include <random>

namespace robotenis::host_sim {

/// A uniform number in [0, 1): the top 53 bits of one draw.
inline double uniform01(std::mt19937_64& g) {
  constexpr double kScale = 1.0 / 9007199254740992.0;  // 2^-53
  return static_cast<double>(g() >> 11U) * kScale;
}

/// A uniform number in [lo, hi) (lo when lo == hi).
inline double uniform(std::mt19937_64& g, double lo, double hi) { return lo + (hi - lo) * uniform01(g); }

/// Two independent standard normal numbers (Box-Muller) from two draws.
inline void gaussian_pair(std::mt19937_64& g, double& z0, double& z1) {
  constexpr double kTwoPi = 6.283185307179586;
  const double u1 = 1.0 - uniform01(g);  // (0, 1]: the logarithm stays finite
  const double u2 = uniform01(g);
  const double r = std::sqrt(-2.0 * std::log(u1));
  z0 = r * std::cos(kTwoPi * u2);
  z1 = r * std::sin(kTwoPi * u2);
}

}  // namespace robotenis::host_sim
