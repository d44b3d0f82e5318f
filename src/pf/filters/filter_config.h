// Configuration of the particle filter (the `filter:` section of the tracker config).
#pragma once

#include <array>
#include <cstdint>
#include <string_view>
#include <vector>

#include "core/config.h"
#include "pf/filters/upright_prior.h"

namespace hmc::pf {

/// The filters of the paper's comparison (names as in config and on the command line).
enum class FilterKind { kSir, kQrs, kPartitioned, kQrsPartitioned, kPartitionedQrs, kApf };
inline constexpr std::array<config::EnumName<FilterKind>, 6> kFilterNames{{
    {"sir", FilterKind::kSir},
    {"qrs", FilterKind::kQrs},
    {"partitioned", FilterKind::kPartitioned},
    {"qrs-partitioned", FilterKind::kQrsPartitioned},
    {"partitioned-qrs", FilterKind::kPartitionedQrs},
    {"apf", FilterKind::kApf},
}};

/// Resampling scheme of sir, partitioned and apf (the QMC filters resample through their
/// Sobol points; partitioned-qrs draws multinomial counts as in the paper's Table I).
enum class Resampling { kSystematic, kMultinomial };
inline constexpr std::array<config::EnumName<Resampling>, 2> kResamplingNames{{
    {"systematic", Resampling::kSystematic},
    {"multinomial", Resampling::kMultinomial},
}};

struct FilterConfig {
  /// Filter strategy: sir, qrs, partitioned, qrs-partitioned, partitioned-qrs, apf.
  FilterKind filter = FilterKind::kPartitionedQrs;
  /// Particles per layer when `budget` is 0, count. The paper ran 400; twice that costs a few
  /// ms a frame and finds the likelihood's best mode more often (docs/experiments.md).
  int particles = 800;
  /// Likelihood evaluations per frame, count; when > 0 it sets the particles per layer as
  /// budget / layers (layers: 1 for sir/qrs, 2 for the partitioned ones, apf_layers for apf),
  /// so all filters compare at equal cost. 0 uses `particles`.
  int budget = 0;
  /// Resampling scheme: systematic or multinomial.
  Resampling resampling = Resampling::kSystematic;
  /// Random-walk standard deviation of the torso position per frame, m.
  double sigma_translation_m = 0.05;
  /// Random-walk standard deviation of every angle per frame, rad.
  double sigma_rotation_rad = 0.2;
  /// Per-DOF random-walk standard deviation in State order, m or rad; empty uses the two above.
  /// The torso turns and leans far slower than the arms swing, and a still torso makes no
  /// moving edges, so its yaw walks 0.1 rad and its pitch and roll 0.05 rad a frame: a faster
  /// walk on the lean let the pelvis swing sideways under a well-placed head.
  std::vector<double> sigma{0.05, 0.05, 0.05, 0.1, 0.05, 0.05, 0.2,
                            0.2,  0.2,  0.2,  0.2, 0.2,  0.2,  0.2};
  /// First state index of the second partition (arms) of the partitioned filters, index.
  int partition_split = 6;
  /// Standard deviation of a Gaussian prior on the body's torso pitch and roll around upright,
  /// added to the cue log-likelihood (the cues barely see a still pelvis), rad; 0 = none.
  /// Without one the lean drifts and swings the pelvis in depth; too strong a one stops people
  /// bending over, too weak a one lets the torso fall over on people raising their arms.
  double upright_prior_sd_rad = 0.5;
  /// The same prior's standard deviation on a forward pitch (people bend forward to pick
  /// things up, and rarely lean back or sideways), rad; 0 = upright_prior_sd_rad. Weaker than
  /// the sideways one: symmetric at this width, upright torsos settled leaning sideways.
  double upright_prior_forward_sd_rad = 0.8;
  /// The lean prior upright_prior_sd_rad and upright_prior_forward_sd_rad describe.
  UprightPrior upright_prior() const {
    return {upright_prior_sd_rad, upright_prior_forward_sd_rad};
  }
  /// Annealing layers of the APF, count.
  int apf_layers = 4;
  /// Target survival rate of each APF layer (Deutscher & Reid's alpha), fraction of N.
  double apf_survival_rate = 0.5;
  /// Largest annealing exponent beta of the APF, unitless (1 = the plain likelihood).
  double apf_max_beta = 1.0;
  /// Seed of every random stream, unitless.
  std::uint64_t seed = 1;
  /// Radius of the mode the estimate is taken over, in the units of the first three state
  /// components (the torso position, m): the mean is that of the particles within it of the
  /// likeliest mode (pf::mode_weights), not of the whole set; 0 = the whole set.
  double estimate_mode_radius = 0.3;
  /// The estimate averages that mode's particles with their weights raised to this power
  /// (pf::temper_weights), unitless: 1 = the posterior mean, 0 = the particles' plain mean.
  /// One frame's weights follow the likelihood's narrow peaks, so tempering them beats both the
  /// likeliest particle and the weighted mean. At 0 the arms lag a frame (their plain mean is
  /// the prediction) and fast motion suffers.
  double estimate_weight_power = 0.25;
  /// Share of the particles drawn from the detection proposals when searching or lost, fraction.
  double reinit_share = 0.2;
  /// Share of the particles whose masked components are redrawn from the tracking proposals
  /// while tracking (StepContext::tracking_proposals), fraction; 0 = none.
  double tracking_proposal_share = 0.2;

  template <typename Archive>
  void serialize(Archive& a) {
    a("filter", filter, kFilterNames);
    a("particles", particles, config::Range{2, 1e6});
    a("budget", budget, config::Range{0, 1e8});
    a("resampling", resampling, kResamplingNames);
    a("sigma_translation_m", sigma_translation_m, config::Range{0.0, 1.0});
    a("sigma_rotation_rad", sigma_rotation_rad, config::Range{0.0, 3.2});
    a("sigma", sigma, config::Range{0.0, 3.2});
    a("partition_split", partition_split, config::Range{1, 31});
    a("upright_prior_sd_rad", upright_prior_sd_rad, config::Range{0.0, 10.0});
    a("upright_prior_forward_sd_rad", upright_prior_forward_sd_rad, config::Range{0.0, 10.0});
    a("apf_layers", apf_layers, config::Range{1, 50});
    a("apf_survival_rate", apf_survival_rate, config::Range{0.01, 0.99});
    a("apf_max_beta", apf_max_beta, config::Range{0.001, 1000.0});
    a("seed", seed);
    a("estimate_mode_radius", estimate_mode_radius, config::Range{0.0, 1e6});
    a("estimate_weight_power", estimate_weight_power, config::Range{0.0, 1.0});
    a("reinit_share", reinit_share, config::Range{0.0, 1.0});
    a("tracking_proposal_share", tracking_proposal_share, config::Range{0.0, 1.0});
  }
  /// Cross-field checks; throws config::ConfigError naming the field.
  void validate() const;

  /// Likelihood layers per frame of the configured filter.
  int layers() const;
  /// Particles per layer implied by particles/budget.
  int particles_per_layer() const;
};

/// The filter's config name ("sir", ...).
std::string_view filter_name(FilterKind kind);

}  // namespace hmc::pf
