#include "pf/core/estimate.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <vector>

#include "model/body_model.h"
#include "pf/core/state_space.h"

namespace hmc::pf {
namespace {

TEST(ComputeEstimate, WeightedMeanAndSpreadOfLinearComponents) {
  ParticleSet set(2, 3);
  const double x0[] = {1.0, 2.0, 4.0}, x1[] = {-1.0, 0.0, 1.0}, w[] = {0.5, 0.25, 0.25};
  for (int i = 0; i < 3; ++i) {
    set.x(0, i) = x0[i];
    set.x(1, i) = x1[i];
    set.weights()[i] = w[i];
    set.log_likelihoods()[i] = -static_cast<double>(i);
  }
  Estimate e;
  compute_estimate(set, StateSpace::toy(2, 0.1, 1), e);
  // Hand-computed: mean 0.5 + 0.5 + 1 = 2; E[x^2] = 0.5 + 1 + 4 = 5.5, var 1.5.
  EXPECT_DOUBLE_EQ(e.mean[0], 2.0);
  EXPECT_DOUBLE_EQ(e.spread[0], std::sqrt(1.5));
  // mean -0.5 + 0 + 0.25 = -0.25; E[x^2] = 0.5 + 0.25 = 0.75, var 0.6875.
  EXPECT_DOUBLE_EQ(e.mean[1], -0.25);
  EXPECT_DOUBLE_EQ(e.spread[1], std::sqrt(0.6875));
  EXPECT_DOUBLE_EQ(e.position_spread, std::sqrt((1.5 + 0.6875) / 2));
  EXPECT_DOUBLE_EQ(e.ess, 1.0 / (0.25 + 0.0625 + 0.0625));
  EXPECT_DOUBLE_EQ(e.mean_log_likelihood, -0.25 - 0.5);
  EXPECT_DOUBLE_EQ(e.max_log_likelihood, 0.0);
}

// Two angles either side of +-pi: the arithmetic mean would be near 0, the right answer is
// near pi. Hand-computed: pi - 0.1 with weight 3/4 and pi + 0.1 (written -pi + 0.1) with 1/4
// average to pi - atan(tan(0.1) / 2); R = sqrt(cos^2 0.1 + sin^2 0.1 / 4).
TEST(ComputeEstimate, CircularMeanWrapsAtPlusMinusPi) {
  ParticleSet set(2, 2);
  set.x(0, 0) = M_PI - 0.1;
  set.x(0, 1) = -M_PI + 0.1;
  set.weights()[0] = 0.75;
  set.weights()[1] = 0.25;
  StateSpace space = StateSpace::toy(2, 0.1, 1);
  space.angle[0] = true;
  Estimate e;
  compute_estimate(set, space, e);
  const double expected = M_PI - std::atan(std::tan(0.1) / 2);
  EXPECT_NEAR(std::remainder(e.mean[0] - expected, 2 * M_PI), 0.0, 1e-12);
  const double r = std::sqrt(std::pow(std::cos(0.1), 2) + std::pow(std::sin(0.1), 2) / 4);
  EXPECT_NEAR(e.spread[0], std::sqrt(-2 * std::log(r)), 1e-12);
  // Only the linear component enters the position spread (both at 0 here).
  EXPECT_DOUBLE_EQ(e.position_spread, 0.0);
}

// Two clusters a metre apart in the first two components: the heavier one around (0, 0) and a
// lighter one around (1, 1) that holds the likeliest particle. The mode weights keep the lighter
// cluster only, so the mean is its mean, not a point between them; the spread, ESS and
// likelihood summary stay those of the whole set.
TEST(ModeWeights, MeanOfTheLikeliestModeNotBetweenModes) {
  ParticleSet set(3, 6);
  const double x0[] = {0.0, 0.1, -0.1, 1.0, 1.1, 0.9};
  const double x1[] = {0.0, -0.1, 0.1, 1.0, 0.9, 1.1};
  const double x2[] = {5.0, 5.0, 5.0, -5.0, -5.0, -5.0};  // outside the position components
  const double w[] = {0.2, 0.2, 0.2, 0.1, 0.2, 0.1};
  const double ll[] = {-2.0, -2.0, -2.0, -1.0, -3.0, -3.0};
  for (int i = 0; i < 6; ++i) {
    set.x(0, i) = x0[i];
    set.x(1, i) = x1[i];
    set.x(2, i) = x2[i];
    set.weights()[i] = w[i];
    set.log_likelihoods()[i] = ll[i];
  }
  std::vector<double> mode(6);
  mode_weights(set, 2, 0.3, mode);
  for (int i = 0; i < 3; ++i) EXPECT_EQ(mode[i], 0.0) << i;
  EXPECT_DOUBLE_EQ(mode[3], 0.25);
  EXPECT_DOUBLE_EQ(mode[4], 0.5);
  EXPECT_DOUBLE_EQ(mode[5], 0.25);

  const StateSpace space = StateSpace::toy(3, 0.1, 1);
  Estimate whole, local;
  compute_estimate(set, space, whole);
  compute_estimate(set, mode, space, local);
  EXPECT_NEAR(whole.mean[0], 0.1 + 0.22 + 0.09, 1e-12)
      << "the plain mean lies between the clusters";
  EXPECT_NEAR(local.mean[0], 1.0 * 0.25 + 1.1 * 0.5 + 0.9 * 0.25, 1e-12);
  EXPECT_NEAR(local.mean[2], -5.0, 1e-12);
  EXPECT_DOUBLE_EQ(local.spread[0], whole.spread[0]);
  EXPECT_DOUBLE_EQ(local.position_spread, whole.position_spread);
  EXPECT_DOUBLE_EQ(local.ess, whole.ess);
  EXPECT_DOUBLE_EQ(local.mean_log_likelihood, whole.mean_log_likelihood);

  // A ball wide enough for both clusters, or no radius, keeps the set's weights.
  for (const double radius : {5.0, 0.0}) {
    mode_weights(set, 2, radius, mode);
    for (int i = 0; i < 6; ++i) EXPECT_DOUBLE_EQ(mode[i], w[i]) << radius << " " << i;
  }
  // No finite log-likelihood: nothing to anchor the mode on, the set's weights.
  for (double& v : set.log_likelihoods()) v = -std::numeric_limits<double>::infinity();
  mode_weights(set, 2, 0.3, mode);
  for (int i = 0; i < 6; ++i) EXPECT_DOUBLE_EQ(mode[i], w[i]) << i;

  std::vector<double> short_out(5);
  EXPECT_THROW(mode_weights(set, 2, 0.3, short_out), std::invalid_argument);
  EXPECT_THROW(mode_weights(set, 4, 0.3, mode), std::invalid_argument);
  EXPECT_THROW(compute_estimate(set, short_out, space, local), std::invalid_argument);
}

TEST(ComputeEstimate, StateNeedsTheBodyDimension) {
  Estimate e;
  e.dim = 4;
  EXPECT_THROW(e.state(), std::logic_error);
  e.dim = model::kStateDim;
  for (int d = 0; d < e.dim; ++d) e.mean[d] = d;
  EXPECT_EQ(e.state()[13], 13.0);
}

TEST(StateSpace, ConstrainClampsBoundsAndWrapsFreeAngles) {
  StateSpace s = StateSpace::toy(3, 0.1, 1);
  s.lower[0] = -1.0;
  s.upper[0] = 2.0;
  s.angle[1] = true;
  EXPECT_EQ(s.constrain(0, 3.0), 2.0);
  EXPECT_EQ(s.constrain(0, -3.0), -1.0);
  EXPECT_NEAR(s.constrain(1, M_PI + 0.5), -M_PI + 0.5, 1e-12);
  EXPECT_NEAR(s.constrain(1, -3 * M_PI - 0.25), M_PI - 0.25, 1e-12);
  EXPECT_EQ(s.constrain(2, 1e9), 1e9);
}

TEST(StateSpace, ValidateNamesTheField) {
  StateSpace s = StateSpace::toy(3, 0.1, 1);
  s.sigma[1] = -1.0;
  try {
    s.validate();
    FAIL() << "negative sigma accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("sigma[1]"), std::string::npos) << e.what();
  }
  EXPECT_THROW(StateSpace::toy(3, 0.1, 3), std::invalid_argument);  // split must be < dim
}

// Tempering flattens the weights the estimate is taken under: power 1 keeps them, 0.5 takes
// square roots, 0 shares equally among the particles of non-zero weight; zeros stay zero.
TEST(TemperWeights, RaisesToThePowerAndRenormalises) {
  const std::vector<double> w{0.64, 0.0, 0.32, 0.04};
  std::vector<double> t = w;
  temper_weights(t, 1.0);
  EXPECT_EQ(t, w);
  temper_weights(t, 0.5);
  const double sum = 0.8 + std::sqrt(0.32) + 0.2;
  EXPECT_DOUBLE_EQ(t[0], 0.8 / sum);
  EXPECT_EQ(t[1], 0.0);
  EXPECT_DOUBLE_EQ(t[2], std::sqrt(0.32) / sum);
  EXPECT_DOUBLE_EQ(t[3], 0.2 / sum);
  t = w;
  temper_weights(t, 0.0);
  for (const int i : {0, 2, 3}) EXPECT_DOUBLE_EQ(t[i], 1.0 / 3.0) << i;
  EXPECT_EQ(t[1], 0.0);
  std::vector<double> zeros(3, 0.0);
  temper_weights(zeros, 0.25);
  for (const double v : zeros) EXPECT_EQ(v, 0.0);
}

TEST(StateSpace, BodySpaceUsesModelLimitsAndAngles) {
  const model::JointLimits limits;
  std::array<double, model::kStateDim> sigma{};
  sigma.fill(0.2);
  const StateSpace s = StateSpace::body(sigma, limits);
  EXPECT_EQ(s.dim, 14);
  EXPECT_EQ(s.partition_split, 6);
  EXPECT_FALSE(s.angle[model::kTorsoZ]);
  EXPECT_TRUE(s.angle[model::kTorsoYaw]);
  EXPECT_EQ(s.constrain(model::kElbowL, -1.0), limits.min[model::kElbowL]);
}

TEST(JointEstimate, IsTheWeightedMeanOfForwardKinematics) {
  const model::BodyModel body;
  const model::State a = body.neutral_state(2.0);
  model::State b = a;
  b[model::kTorsoX] += 0.2;
  b[model::kShoulderLFlex] += 0.5;
  ParticleSet set(model::kStateDim, 2);
  set.store(0, a.data());
  set.store(1, b.data());
  set.weights()[0] = 0.3;
  set.weights()[1] = 0.7;
  std::array<Eigen::Vector3d, model::kJointCount> mean;
  std::array<double, model::kJointCount> spread;
  joint_estimate(set, body, mean, spread);
  const model::Pose pa = body.pose(a), pb = body.pose(b);
  for (int j = 0; j < model::kJointCount; ++j) {
    EXPECT_LT((mean[j] - (0.3 * pa.joints[j] + 0.7 * pb.joints[j])).norm(), 1e-12);
    // Two points: RMS distance to their weighted mean is sqrt(w0 w1) |a - b|.
    EXPECT_NEAR(spread[j], std::sqrt(0.21) * (pa.joints[j] - pb.joints[j]).norm(), 1e-7);
  }
}

}  // namespace
}  // namespace hmc::pf
