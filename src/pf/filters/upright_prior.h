// The filters' prior on the torso lean around upright (FilterConfig::upright_prior_sd_rad, and
// upright_prior_forward_sd_rad on a forward pitch),
// shared by the cue likelihood adapter (pf/filters/likelihood.h) and the offline oracle
// (pipeline/eval/oracle.h), so that the oracle scores states exactly as the filter weights them.
// Units: radians in, log units out. Thread-safety: immutable value type.
#pragma once

namespace hmc::pf {

/// A zero-mean Gaussian prior on the torso pitch and roll, in log units, 0 at upright: sd_rad
/// on the roll and on a backward pitch, forward_sd_rad on a forward (positive) pitch.
struct UprightPrior {
  double sd_rad = 0.0;          ///< 0: no prior
  double forward_sd_rad = 0.0;  ///< 0: sd_rad

  double log_prior(double pitch, double roll) const {
    if (sd_rad <= 0.0) return 0.0;
    // Multiplied by the reciprocal, as the filter always did, so weights stay bit-identical.
    const double inv_two_var = 1.0 / (2.0 * sd_rad * sd_rad);
    if (forward_sd_rad <= 0.0 || pitch <= 0.0)
      return -((pitch * pitch + roll * roll) * inv_two_var);
    const double inv_two_var_forward = 1.0 / (2.0 * forward_sd_rad * forward_sd_rad);
    return -(pitch * pitch * inv_two_var_forward + roll * roll * inv_two_var);
  }
};

}  // namespace hmc::pf
