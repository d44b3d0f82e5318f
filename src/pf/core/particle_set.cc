#include "pf/core/particle_set.h"

#include <stdexcept>
#include <string>

namespace hmc::pf {

ParticleSet::ParticleSet(int dim, int capacity) : dim_(dim), capacity_(capacity), size_(capacity) {
  if (dim < 1 || dim > kMaxDim) {
    throw std::invalid_argument("ParticleSet: dimension " + std::to_string(dim) +
                                " is outside 1.." + std::to_string(kMaxDim));
  }
  if (capacity < 1) {
    throw std::invalid_argument("ParticleSet: capacity must be at least 1, got " +
                                std::to_string(capacity));
  }
  const std::size_t n = static_cast<std::size_t>(dim) * capacity;
  x_.assign(n, 0.0);
  back_.assign(n, 0.0);
  w_.assign(capacity, 1.0 / capacity);
  ll_.assign(capacity, 0.0);
  pll_.assign(capacity, 0.0);
  ll_back_.assign(capacity, 0.0);
  pll_back_.assign(capacity, 0.0);
}

void ParticleSet::resize(int size) {
  if (size < 1 || size > capacity_) {
    throw std::invalid_argument("ParticleSet::resize: " + std::to_string(size) +
                                " is outside 1..capacity " + std::to_string(capacity_));
  }
  size_ = size;
}

void ParticleSet::set_uniform_weights() {
  const double w = 1.0 / size_;
  for (int i = 0; i < size_; ++i) w_[i] = w;
}

void ParticleSet::gather(std::span<const int> ancestors) {
  const int n = static_cast<int>(ancestors.size());
  if (n < 1 || n > capacity_) {
    throw std::invalid_argument("ParticleSet::gather: " + std::to_string(n) +
                                " ancestors do not fit capacity " + std::to_string(capacity_));
  }
  for (int d = 0; d < dim_; ++d) {
    const double* src = x_.data() + static_cast<std::size_t>(d) * capacity_;
    double* dst = back_.data() + static_cast<std::size_t>(d) * capacity_;
    for (int i = 0; i < n; ++i) dst[i] = src[ancestors[i]];
  }
  for (int i = 0; i < n; ++i) {
    ll_back_[i] = ll_[ancestors[i]];
    pll_back_[i] = pll_[ancestors[i]];
  }
  x_.swap(back_);
  ll_.swap(ll_back_);
  pll_.swap(pll_back_);
  size_ = n;
  set_uniform_weights();
}

}  // namespace hmc::pf
