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
  const int n = set.size();
  const auto w = set.weights();
  out.dim = space.dim;
  double pos_var = 0.0;
  int pos_count = 0;
  for (int d = 0; d < space.dim; ++d) {
    const auto x = set.component(d);
    if (space.angle[d]) {
      double s = 0.0, c = 0.0;
      for (int i = 0; i < n; ++i) {
        s += w[i] * std::sin(x[i]);
        c += w[i] * std::cos(x[i]);
      }
      out.mean[d] = std::atan2(s, c);
      const double r = std::min(1.0, std::hypot(s, c));
      out.spread[d] = r > 0.0 ? std::sqrt(-2.0 * std::log(r)) : M_PI;
    } else {
      double m = 0.0;
      for (int i = 0; i < n; ++i) m += w[i] * x[i];
      double v = 0.0;
      for (int i = 0; i < n; ++i) v += w[i] * (x[i] - m) * (x[i] - m);
      out.mean[d] = m;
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

void joint_estimate(const ParticleSet& set, const model::BodyModel& body,
                    std::array<Eigen::Vector3d, model::kJointCount>& mean,
                    std::array<double, model::kJointCount>& spread) {
  if (set.dim() != model::kStateDim) {
    throw std::invalid_argument("joint_estimate: the particle set is not the 14-DOF body");
  }
  const auto w = set.weights();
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
