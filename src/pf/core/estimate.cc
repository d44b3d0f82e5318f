#include "pf/core/estimate.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include "pf/core/resampling.h"

namespace hmc::pf {

model::State Estimate::state() const {
  if (dim != model::kStateDim) {
    throw std::logic_error("Estimate::state: the estimate has " + std::to_string(dim) +
                           " components, not the body's " + std::to_string(model::kStateDim));
  }
  model::State x;
  for (int d = 0; d < dim; ++d) x[d] = mean[d];
  return x;
}

void compute_estimate(const ParticleSet& set, const StateSpace& space, Estimate& out) {
  compute_estimate(set, set.weights(), space, out);
}

void compute_estimate(const ParticleSet& set, std::span<const double> mean_weights,
                      const StateSpace& space, Estimate& out) {
  const int n = set.size();
  if (static_cast<int>(mean_weights.size()) != n) {
    throw std::invalid_argument("compute_estimate: " + std::to_string(mean_weights.size()) +
                                " mean weights for " + std::to_string(n) + " particles");
  }
  const auto w = set.weights();
  const auto& mw = mean_weights;
  out.dim = space.dim;
  double pos_var = 0.0;
  int pos_count = 0;
  for (int d = 0; d < space.dim; ++d) {
    const auto x = set.component(d);
    if (space.angle[d]) {
      double s = 0.0, c = 0.0, ms = 0.0, mc = 0.0;
      for (int i = 0; i < n; ++i) {
        const double sin_x = std::sin(x[i]), cos_x = std::cos(x[i]);
        s += w[i] * sin_x;
        c += w[i] * cos_x;
        ms += mw[i] * sin_x;
        mc += mw[i] * cos_x;
      }
      out.mean[d] = std::atan2(ms, mc);
      const double r = std::min(1.0, std::hypot(s, c));
      out.spread[d] = r > 0.0 ? std::sqrt(-2.0 * std::log(r)) : M_PI;
    } else {
      double m = 0.0, mode_mean = 0.0;
      for (int i = 0; i < n; ++i) {
        m += w[i] * x[i];
        mode_mean += mw[i] * x[i];
      }
      double v = 0.0;
      for (int i = 0; i < n; ++i) v += w[i] * (x[i] - m) * (x[i] - m);
      out.mean[d] = mode_mean;
      out.spread[d] = std::sqrt(v);
      pos_var += v;
      ++pos_count;
    }
  }
  out.position_spread = pos_count > 0 ? std::sqrt(pos_var / pos_count) : 0.0;
  out.ess = effective_sample_size(w);
  const auto ll = set.log_likelihoods();
  double mean_ll = 0.0;
  double max_ll = -std::numeric_limits<double>::infinity();
  for (int i = 0; i < n; ++i) {
    if (!std::isfinite(ll[i])) {
      if (w[i] > 0.0) mean_ll = -std::numeric_limits<double>::infinity();
      continue;
    }
    mean_ll += w[i] * ll[i];
    max_ll = std::max(max_ll, ll[i]);
  }
  out.mean_log_likelihood = mean_ll;
  out.max_log_likelihood = max_ll;
}

void temper_weights(std::span<double> w, double power) {
  if (power == 1.0) return;
  double sum = 0.0;
  for (double& v : w) sum += (v = v > 0.0 ? std::pow(v, power) : 0.0);
  if (!(sum > 0.0)) return;
  const double inv = 1.0 / sum;
  for (double& v : w) v *= inv;
}

void mode_weights(const ParticleSet& set, int position_dims, double radius, std::span<double> out) {
  const int n = set.size();
  if (static_cast<int>(out.size()) != n || position_dims < 1 || position_dims > set.dim()) {
    throw std::invalid_argument("mode_weights: needs one output per particle and 1.." +
                                std::to_string(set.dim()) + " position components");
  }
  const auto w = set.weights();
  const auto ll = set.log_likelihoods();
  std::copy(w.begin(), w.end(), out.begin());
  int best = -1;
  for (int i = 0; i < n; ++i) {
    if (std::isfinite(ll[i]) && (best < 0 || ll[i] > ll[best])) best = i;
  }
  if (radius <= 0.0 || best < 0) return;
  const double r2 = radius * radius;
  std::array<double, kMaxDim> centre{};
  for (int d = 0; d < position_dims; ++d) centre[d] = set.x(d, best);
  auto inside = [&](int i) {
    double s = 0.0;
    for (int d = 0; d < position_dims; ++d)
      s += (set.x(d, i) - centre[d]) * (set.x(d, i) - centre[d]);
    return s <= r2;
  };
  // A flat kernel converges in finitely many steps; the cap only bounds a cycle between balls.
  constexpr int kMaxShifts = 20;
  for (int step = 0; step < kMaxShifts; ++step) {
    std::array<double, kMaxDim> next{};
    double mass = 0.0;
    for (int i = 0; i < n; ++i) {
      if (!inside(i)) continue;
      mass += w[i];
      for (int d = 0; d < position_dims; ++d) next[d] += w[i] * set.x(d, i);
    }
    if (!(mass > 0.0)) return;
    double moved = 0.0;
    for (int d = 0; d < position_dims; ++d) {
      next[d] /= mass;
      moved += (next[d] - centre[d]) * (next[d] - centre[d]);
      centre[d] = next[d];
    }
    if (moved <= 1e-6 * r2) break;
  }
  double mass = 0.0;
  for (int i = 0; i < n; ++i) {
    out[i] = inside(i) ? w[i] : 0.0;
    mass += out[i];
  }
  if (!(mass > 0.0)) {
    std::copy(w.begin(), w.end(), out.begin());
    return;
  }
  for (double& v : out) v /= mass;
}

void joint_estimate(const ParticleSet& set, const model::BodyModel& body,
                    std::array<Eigen::Vector3d, model::kJointCount>& mean,
                    std::array<double, model::kJointCount>& spread) {
  joint_estimate(set, set.weights(), body, mean, spread);
}

void joint_estimate(const ParticleSet& set, std::span<const double> weights,
                    const model::BodyModel& body,
                    std::array<Eigen::Vector3d, model::kJointCount>& mean,
                    std::array<double, model::kJointCount>& spread) {
  if (set.dim() != model::kStateDim) {
    throw std::invalid_argument("joint_estimate: the particle set is not the 14-DOF body");
  }
  if (static_cast<int>(weights.size()) != set.size()) {
    throw std::invalid_argument("joint_estimate: " + std::to_string(weights.size()) +
                                " weights for " + std::to_string(set.size()) + " particles");
  }
  const auto& w = weights;
  // Sums are taken relative to particle 0's joints (shifted data), so E|p - m|^2 does not
  // cancel catastrophically for joints metres away from the origin.
  std::array<Eigen::Vector3d, model::kJointCount> reference;
  std::array<Eigen::Vector3d, model::kJointCount> sum;
  std::array<double, model::kJointCount> sum_sq{};
  for (auto& s : sum) s.setZero();
  model::State x;
  model::Pose pose;
  for (int i = 0; i < set.size(); ++i) {
    set.load(i, x.data());
    body.pose(x, pose);
    if (i == 0) reference = pose.joints;
    for (int j = 0; j < model::kJointCount; ++j) {
      const Eigen::Vector3d delta = pose.joints[j] - reference[j];
      sum[j] += w[i] * delta;
      sum_sq[j] += w[i] * delta.squaredNorm();
    }
  }
  for (int j = 0; j < model::kJointCount; ++j) {
    mean[j] = reference[j] + sum[j];
    spread[j] = std::sqrt(std::max(0.0, sum_sq[j] - sum[j].squaredNorm()));
  }
}

}  // namespace hmc::pf
