#include "pf/filters/filter_config.h"

#include <gtest/gtest.h>

#include <string>

#include "pf/filters/filter.h"

namespace hmc::pf {
namespace {

std::string error_of(const std::string& yaml) {
  try {
    config::load_string<FilterConfig>(yaml, "filter.yaml");
  } catch (const config::ConfigError& e) {
    return e.what();
  }
  return "";
}

TEST(FilterConfig, DefaultsAreThePapersAndValid) {
  const FilterConfig c;
  EXPECT_NO_THROW(c.validate());
  EXPECT_EQ(c.sigma_translation_m, 0.05);
  EXPECT_EQ(c.sigma_rotation_rad, 0.2);
  EXPECT_EQ(c.partition_split, 6);
}

TEST(FilterConfig, BudgetSetsParticlesPerLayer) {
  auto c = config::load_string<FilterConfig>("filter: sir\nbudget: 1000\n");
  EXPECT_EQ(c.particles_per_layer(), 1000);
  c.filter = FilterKind::kPartitionedQrs;
  EXPECT_EQ(c.particles_per_layer(), 500);
  c.filter = FilterKind::kApf;
  c.apf_layers = 3;
  EXPECT_EQ(c.particles_per_layer(), 333);
  c.budget = 0;
  EXPECT_EQ(c.particles_per_layer(), c.particles);
}

TEST(FilterConfig, StrictLoadingNamesTheKey) {
  EXPECT_NE(error_of("filtre: sir\n").find("filtre"), std::string::npos);
  const std::string bad_name = error_of("filter: kalman\n");
  EXPECT_NE(bad_name.find("partitioned-qrs"), std::string::npos) << bad_name;
  EXPECT_NE(error_of("apf_survival_rate: 1.5\n").find("apf_survival_rate"), std::string::npos);
  EXPECT_NE(error_of("sigma: [0.1, 0.2]\n").find("sigma"), std::string::npos);
  EXPECT_NE(error_of("filter: apf\napf_layers: 5\nbudget: 9\n").find("budget"), std::string::npos);
}

TEST(FilterConfig, EveryCommandLineNameBuildsThatFilter) {
  const StateSpace space = StateSpace::toy(4, 0.1, 2);
  for (const auto& entry : kFilterNames) {
    const auto filter = make_filter(entry.name, FilterConfig{}, space);
    EXPECT_EQ(filter->name(), entry.name);
    EXPECT_EQ(filter->kind(), entry.value);
  }
  EXPECT_THROW(make_filter("condensation", FilterConfig{}, space), config::ConfigError);
}

TEST(FilterConfig, BodySpaceTakesTheSigmas) {
  FilterConfig c;
  const StateSpace s = body_space(c, model::JointLimits{});
  EXPECT_EQ(s.sigma[model::kTorsoZ], 0.05);
  EXPECT_EQ(s.sigma[model::kElbowR], 0.2);
  c.sigma.assign(14, 0.01);
  c.sigma[3] = 0.3;
  const StateSpace t = body_space(c, model::JointLimits{});
  EXPECT_EQ(t.sigma[0], 0.01);
  EXPECT_EQ(t.sigma[3], 0.3);
}

}  // namespace
}  // namespace hmc::pf
