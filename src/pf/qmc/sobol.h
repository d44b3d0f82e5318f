// Sobol low-discrepancy points, unscrambled and randomised.
//
// Sobol: Joe & Kuo's direction numbers (new-joe-kuo-6.21201, as shipped in SciPy) for
// kSobolMaxDim dimensions with 32-bit precision, so up to 2^32 points. Points are in Gray-code
// order, the order of scipy.stats.qmc.Sobol(d, scramble=False): point i is the digital XOR of the
// direction numbers selected by the bits of gray(i) = i ^ (i >> 1). Each point is computed
// directly from its index (no running state), so any subset can be generated in parallel.
//
// Randomisation: Owen (nested uniform) scrambling with the hash of Burley, "Practical
// Hash-based Owen Scrambling", JCGT 9(4), 2020: bit-reverse, an invertible hash whose bit k only
// depends on bits <= k, reverse back. Every dimension gets its own 32-bit seed. A scrambled
// Sobol set stays a (t, m, s)-net, and each point is uniform on [0,1)^d.
//
// Thread-safety: Sobol and SobolScramble are immutable after construction; all members are const.
#pragma once

#include <array>
#include <cstdint>
#include <span>

#include "pf/core/random.h"

namespace hmc::pf {

inline constexpr int kSobolMaxDim = 32;
inline constexpr int kSobolBits = 32;

/// Primitive polynomial (SciPy's encoding: bit pattern 1 a_1 .. a_{s-1} 1) and initial direction
/// numbers m_1..m_s of one dimension.
struct SobolDirectionEntry {
  std::uint32_t poly;
  std::array<std::uint32_t, 8> m;
};
/// The first kSobolMaxDim rows of the Joe-Kuo table (dimension 1 is van der Corput).
extern const std::array<SobolDirectionEntry, kSobolMaxDim> kSobolDirectionTable;

class Sobol {
 public:
  /// Direction numbers for `dim` dimensions (1..kSobolMaxDim); throws std::invalid_argument.
  explicit Sobol(int dim);

  int dim() const { return dim_; }

  /// Component d of point `index` as a 32-bit integer (value = integer * 2^-32).
  std::uint32_t component_bits(std::uint32_t index, int d) const {
    std::uint32_t g = index ^ (index >> 1);
    std::uint32_t v = 0;
    for (int k = 0; g != 0; ++k, g >>= 1) {
      if (g & 1u) v ^= directions_[d][k];
    }
    return v;
  }
  /// Point `index` in [0,1)^dim into out[0..dim).
  void point(std::uint32_t index, std::span<double> out) const;

  /// Direction number v_{d,k} (k = 0 is the most significant bit).
  std::uint32_t direction(int d, int k) const { return directions_[d][k]; }

 private:
  int dim_;
  std::array<std::array<std::uint32_t, kSobolBits>, kSobolMaxDim> directions_{};
};

/// Burley's nested uniform scramble of one 32-bit coordinate.
std::uint32_t owen_scramble(std::uint32_t bits, std::uint32_t seed);

/// Per-dimension scrambling seeds for one randomised point set, drawn from one stream key.
class SobolScramble {
 public:
  SobolScramble() = default;
  /// Seeds for dimensions 0..dim from (seed, frame, particle, stage).
  SobolScramble(int dim, RandomStream rng);

  /// Scrambled component d of point `index` of `sobol`, as bits.
  std::uint32_t bits(const Sobol& sobol, std::uint32_t index, int d) const {
    return owen_scramble(sobol.component_bits(index, d), seeds_[d]);
  }
  /// Scrambled value in [0, 1).
  double uniform(const Sobol& sobol, std::uint32_t index, int d) const {
    return static_cast<double>(bits(sobol, index, d)) * 0x1.0p-32;
  }
  /// The same point moved to the centre of its 2^-32 cell, so strictly inside (0, 1), then mapped
  /// to N(0, 1) by the inverse normal CDF (inverse_normal_cdf_fast).
  double normal(const Sobol& sobol, std::uint32_t index, int d) const {
    return inverse_normal_cdf_fast((static_cast<double>(bits(sobol, index, d)) + 0.5) * 0x1.0p-32);
  }

 private:
  std::array<std::uint32_t, kSobolMaxDim> seeds_{};
};

}  // namespace hmc::pf
