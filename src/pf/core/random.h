// Counter-based random numbers for the particle filters.
//
// Every random number a filter uses is a pure function of (seed, frame, particle, stage, draw):
// a stream is opened for one key and hands out the blocks of Philox4x32-10 (Salmon, Moraes,
// Dror, Shaw, "Parallel random numbers: as easy as 1, 2, 3", SC'11) for consecutive counters.
// No state is shared between particles, so a parallel loop gives bit-identical results for any
// thread count or scheduling.
//
// Thread-safety: RandomStream is a small value type owned by one thread; the free functions are
// pure.
#pragma once

#include <array>
#include <cstdint>

namespace hmc::pf {

/// One Philox4x32-10 block: 128 random bits for a 128-bit counter under a 64-bit key.
std::array<std::uint32_t, 4> philox4x32(std::array<std::uint32_t, 4> counter,
                                        std::array<std::uint32_t, 2> key);

/// A 64-bit finaliser (SplitMix64's), for deriving keys and scrambling seeds.
constexpr std::uint64_t mix64(std::uint64_t z) {
  z += 0x9e3779b97f4a7c15ULL;
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

/// Inverse of the standard normal CDF, for p in (0, 1). Acklam's rational approximation refined
/// by one Halley step on erfc, relative error below 1e-13 over [1e-300, 1 - 2^-53]; antisymmetric
/// about p = 0.5. Returns -inf/+inf at 0/1 (and below/above).
double inverse_normal_cdf(double p);
/// Acklam's approximation alone: relative error below 1.2e-9, several times cheaper. The
/// dynamics draw their noise through it, where that precision is plenty.
double inverse_normal_cdf_fast(double p);

/// Particle index used for draws that belong to the whole population (resampling, scrambling).
inline constexpr std::uint32_t kPopulation = 0xffffffffu;

/// A stream of random numbers for one (seed, frame, particle, stage) key.
class RandomStream {
 public:
  RandomStream(std::uint64_t seed, std::uint64_t frame, std::uint32_t particle,
               std::uint32_t stage);

  std::uint32_t next_u32() {
    if (pos_ == 4) refill();
    return buf_[pos_++];
  }
  std::uint64_t next_u64() {
    const std::uint64_t hi = next_u32();
    return (hi << 32) | next_u32();
  }
  /// Uniform in [0, 1) with 53 random bits.
  double uniform() { return static_cast<double>(next_u64() >> 11) * 0x1.0p-53; }
  /// Uniform in (0, 1): never 0, never 1.
  double uniform_open() { return (static_cast<double>(next_u64() >> 11) + 0.5) * 0x1.0p-53; }
  /// Standard normal by inversion (one uniform per normal, so draws stay aligned with keys),
  /// through inverse_normal_cdf_fast.
  double normal() { return inverse_normal_cdf_fast(uniform_open()); }

 private:
  void refill();

  std::array<std::uint32_t, 2> key_;
  std::array<std::uint32_t, 4> counter_;
  std::array<std::uint32_t, 4> buf_{};
  int pos_ = 4;
};

}  // namespace hmc::pf
