// Weights, effective sample size and resampling schemes.
//
// All functions are pure (the random ones read only the stream they are given) and serial: they
// are O(N) and run once per layer, so the parallel parts of a filter stay the dynamics and the
// likelihood. Thread-safety: reentrant.
#pragma once

#include <span>

#include "pf/core/random.h"

namespace hmc::pf {

/// Turns log-weights into normalised weights (max-subtracted, so no overflow). Non-finite
/// log-weights get weight 0; if no weight is positive the weights become uniform. Returns the
/// largest finite log-weight (-inf when there is none).
double normalize_log_weights(std::span<const double> log_w, std::span<double> w);

/// Effective sample size 1 / sum(w^2) of normalised weights, in particles (1..N).
double effective_sample_size(std::span<const double> w);

/// Systematic resampling: ancestors.size() ordered draws u0 + k/M through the cumulative
/// weights, with u0 uniform in [0, 1/M). Ancestors come out sorted.
void systematic_resample(std::span<const double> w, RandomStream& rng, std::span<int> ancestors);

/// Multinomial resampling: ancestors.size() independent draws from the weights. Uses sorted
/// uniforms from exponential spacings, so it is O(N + M); ancestors come out sorted.
void multinomial_resample(std::span<const double> w, RandomStream& rng, std::span<int> ancestors);

/// Multinomial offspring counts: counts[j] = number of the `total` draws that picked j
/// (Table I step 5: C_j). counts.size() must equal w.size().
void multinomial_counts(std::span<const double> w, int total, RandomStream& rng,
                        std::span<int> counts);

/// Index of the first j with cumulative[j] > u (cumulative is increasing, ends at ~1); clamps to
/// the last index.
int find_in_cumulative(std::span<const double> cumulative, double u);

}  // namespace hmc::pf
