// The particle population: structure of arrays, sized once.
//
// Component d of particle i is x(d, i); each component is a contiguous array of capacity()
// doubles, so the dynamics and estimates stream through memory. Beside the states the set keeps
// the normalised weights, the last full log-likelihood of each particle and the log-likelihood of
// the first partition (the partitioned filters divide it out again; see filters/filter.h).
// Resampling gathers into a back buffer sized at construction and swaps, so nothing allocates
// after the constructor.
//
// Units are those of the state space (metres and radians for the 14-DOF body).
// Thread-safety: thread-compatible. Distinct particles may be written from different threads
// at once (the filters do so inside tbb::parallel_for); gather() and resize() are not
// concurrent with anything.
#pragma once

#include <cstddef>
#include <span>
#include <vector>

namespace hmc::pf {

/// Largest state dimension the filters support (the body uses 14).
inline constexpr int kMaxDim = 32;

class ParticleSet {
 public:
  /// `dim` components per particle (1..kMaxDim), room for `capacity` particles; the size starts
  /// at `capacity` with uniform weights and zero states. Throws std::invalid_argument.
  ParticleSet(int dim, int capacity);

  int dim() const { return dim_; }
  int size() const { return size_; }
  int capacity() const { return capacity_; }
  /// Changes the number of live particles (<= capacity); never allocates.
  void resize(int size);

  double& x(int d, int i) { return x_[static_cast<std::size_t>(d) * capacity_ + i]; }
  double x(int d, int i) const { return x_[static_cast<std::size_t>(d) * capacity_ + i]; }
  /// Component d of every live particle.
  std::span<double> component(int d) {
    return {x_.data() + static_cast<std::size_t>(d) * capacity_, static_cast<std::size_t>(size_)};
  }
  std::span<const double> component(int d) const {
    return {x_.data() + static_cast<std::size_t>(d) * capacity_, static_cast<std::size_t>(size_)};
  }

  /// Copies particle i into out[0..dim).
  void load(int i, double* out) const {
    for (int d = 0; d < dim_; ++d) out[d] = x(d, i);
  }
  /// Writes in[0..dim) into particle i.
  void store(int i, const double* in) {
    for (int d = 0; d < dim_; ++d) x(d, i) = in[d];
  }

  /// Normalised importance weights (sum 1 after a filter step).
  std::span<double> weights() { return {w_.data(), static_cast<std::size_t>(size_)}; }
  std::span<const double> weights() const { return {w_.data(), static_cast<std::size_t>(size_)}; }
  /// Last full-model log-likelihood per particle.
  std::span<double> log_likelihoods() { return {ll_.data(), static_cast<std::size_t>(size_)}; }
  std::span<const double> log_likelihoods() const {
    return {ll_.data(), static_cast<std::size_t>(size_)};
  }
  /// Log-likelihood under the first partition's mask (partitioned filters only).
  std::span<double> partial_log_likelihoods() {
    return {pll_.data(), static_cast<std::size_t>(size_)};
  }

  void set_uniform_weights();

  /// Replaces particle i by old particle ancestors[i] for i < ancestors.size() (states and
  /// log-likelihoods), and sets the size to ancestors.size(). Weights become uniform.
  void gather(std::span<const int> ancestors);

 private:
  int dim_;
  int capacity_;
  int size_;
  std::vector<double> x_, back_;
  std::vector<double> w_, ll_, pll_, ll_back_, pll_back_;
};

}  // namespace hmc::pf
