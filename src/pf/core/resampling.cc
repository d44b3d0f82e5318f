#include "pf/core/resampling.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace hmc::pf {

double normalize_log_weights(std::span<const double> log_w, std::span<double> w) {
  if (w.size() != log_w.size()) throw std::invalid_argument("normalize_log_weights: size mismatch");
  double max_lw = -std::numeric_limits<double>::infinity();
  for (double lw : log_w) {
    if (std::isfinite(lw)) max_lw = std::max(max_lw, lw);
  }
  const std::size_t n = w.size();
  if (!std::isfinite(max_lw)) {
    std::fill(w.begin(), w.end(), 1.0 / static_cast<double>(n));
    return max_lw;
  }
  double sum = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    w[i] = std::isfinite(log_w[i]) ? std::exp(log_w[i] - max_lw) : 0.0;
    sum += w[i];
  }
  const double inv = 1.0 / sum;  // sum >= 1: the maximum contributes exp(0)
  for (double& v : w) v *= inv;
  return max_lw;
}

double effective_sample_size(std::span<const double> w) {
  double s2 = 0.0;
  for (double v : w) s2 += v * v;
  return s2 > 0.0 ? 1.0 / s2 : 0.0;
}

namespace {

// Walks sorted positions u[k] (k-th value from `next(k)`) through the cumulative weights.
template <typename Next>
void walk_sorted(std::span<const double> w, std::span<int> ancestors, Next next) {
  const int n = static_cast<int>(w.size());
  if (n == 0) throw std::invalid_argument("resample: no weights");
  int j = 0;
  double cum = w[0];
  for (std::size_t k = 0; k < ancestors.size(); ++k) {
    const double u = next(k);
    while (u >= cum && j < n - 1) cum += w[++j];
    ancestors[k] = j;
  }
}

}  // namespace

void systematic_resample(std::span<const double> w, RandomStream& rng, std::span<int> ancestors) {
  const double m = static_cast<double>(ancestors.size());
  const double u0 = rng.uniform() / m;
  walk_sorted(w, ancestors, [&](std::size_t k) { return u0 + static_cast<double>(k) / m; });
}

void multinomial_resample(std::span<const double> w, RandomStream& rng, std::span<int> ancestors) {
  // Sorted uniforms: U_(k) = E_1 + .. + E_k / (E_1 + .. + E_{M+1}) with E exponential. The
  // running sum is formed without the normaliser first, so draw the total by summing ahead.
  const std::size_t m = ancestors.size();
  double total = 0.0;
  {
    RandomStream ahead = rng;
    for (std::size_t k = 0; k <= m; ++k) total -= std::log(ahead.uniform_open());
  }
  double running = 0.0;
  walk_sorted(w, ancestors, [&](std::size_t) {
    running -= std::log(rng.uniform_open());
    return running / total;
  });
  rng.uniform_open();  // keep the stream where `ahead` left it
}

void multinomial_counts(std::span<const double> w, int total, RandomStream& rng,
                        std::span<int> counts) {
  if (counts.size() != w.size()) throw std::invalid_argument("multinomial_counts: size mismatch");
  std::fill(counts.begin(), counts.end(), 0);
  // Sequential binomial-free formulation: walk the same sorted uniforms as above.
  double sum_e = 0.0;
  {
    RandomStream ahead = rng;
    for (int k = 0; k <= total; ++k) sum_e -= std::log(ahead.uniform_open());
  }
  const int n = static_cast<int>(w.size());
  int j = 0;
  double cum = w[0];
  double running = 0.0;
  for (int k = 0; k < total; ++k) {
    running -= std::log(rng.uniform_open());
    const double u = running / sum_e;
    while (u >= cum && j < n - 1) cum += w[++j];
    ++counts[j];
  }
  rng.uniform_open();
}

int find_in_cumulative(std::span<const double> cumulative, double u) {
  const auto it = std::upper_bound(cumulative.begin(), cumulative.end(), u);
  if (it == cumulative.end()) return static_cast<int>(cumulative.size()) - 1;
  return static_cast<int>(it - cumulative.begin());
}

}  // namespace hmc::pf
