#include "pf/qmc/sobol.h"

#include <bit>
#include <stdexcept>
#include <string>

namespace hmc::pf {

Sobol::Sobol(int dim) : dim_(dim) {
  if (dim < 1 || dim > kSobolMaxDim) {
    throw std::invalid_argument("Sobol: dimension " + std::to_string(dim) + " is outside 1.." +
                                std::to_string(kSobolMaxDim));
  }
  for (int d = 0; d < dim; ++d) {
    const SobolDirectionEntry& e = kSobolDirectionTable[d];
    std::array<std::uint32_t, kSobolBits> m{};
    const int s = std::bit_width(e.poly) - 1;
    if (s == 0) {
      m.fill(1u);  // van der Corput: all m_k = 1
    } else {
      for (int k = 0; k < s; ++k) m[k] = e.m[k];
      // Joe & Kuo's recurrence: m_k = 2 a_1 m_{k-1} ^ 4 a_2 m_{k-2} ^ .. ^ 2^s m_{k-s} ^ m_{k-s},
      // where a_1..a_{s-1} are the polynomial's inner bits, a_1 the most significant.
      const std::uint32_t a = (e.poly >> 1) & ((1u << (s - 1)) - 1u);
      for (int k = s; k < kSobolBits; ++k) {
        std::uint32_t v = m[k - s] ^ (m[k - s] << s);
        for (int j = 1; j < s; ++j) {
          if ((a >> (s - 1 - j)) & 1u) v ^= m[k - j] << j;
        }
        m[k] = v;
      }
    }
    for (int k = 0; k < kSobolBits; ++k) directions_[d][k] = m[k] << (kSobolBits - 1 - k);
  }
}

void Sobol::point(std::uint32_t index, std::span<double> out) const {
  if (static_cast<int>(out.size()) < dim_) throw std::invalid_argument("Sobol::point: short out");
  for (int d = 0; d < dim_; ++d) out[d] = static_cast<double>(component_bits(index, d)) * 0x1.0p-32;
}

std::uint32_t owen_scramble(std::uint32_t x, std::uint32_t seed) {
  // Reverse so the hash, which carries only upwards, makes high output bits depend on high
  // input bits: the nested uniform structure of Owen scrambling.
  x = ((x >> 1) & 0x55555555u) | ((x & 0x55555555u) << 1);
  x = ((x >> 2) & 0x33333333u) | ((x & 0x33333333u) << 2);
  x = ((x >> 4) & 0x0f0f0f0fu) | ((x & 0x0f0f0f0fu) << 4);
  x = ((x >> 8) & 0x00ff00ffu) | ((x & 0x00ff00ffu) << 8);
  x = (x >> 16) | (x << 16);
  x ^= x * 0x3d20adeau;
  x += seed;
  x *= (seed >> 16) | 1u;
  x ^= x * 0x05526c56u;
  x ^= x * 0x53a22864u;
  x = ((x >> 1) & 0x55555555u) | ((x & 0x55555555u) << 1);
  x = ((x >> 2) & 0x33333333u) | ((x & 0x33333333u) << 2);
  x = ((x >> 4) & 0x0f0f0f0fu) | ((x & 0x0f0f0f0fu) << 4);
  x = ((x >> 8) & 0x00ff00ffu) | ((x & 0x00ff00ffu) << 8);
  x = (x >> 16) | (x << 16);
  return x;
}

SobolScramble::SobolScramble(int dim, RandomStream rng) {
  if (dim < 1 || dim > kSobolMaxDim) throw std::invalid_argument("SobolScramble: bad dimension");
  for (int d = 0; d < dim; ++d) seeds_[d] = rng.next_u32();
}

}  // namespace hmc::pf
