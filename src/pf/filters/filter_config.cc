#include "pf/filters/filter_config.h"

#include <string>

namespace hmc::pf {

std::string_view filter_name(FilterKind kind) { return config::enum_name(kind, kFilterNames); }

int FilterConfig::layers() const {
  switch (filter) {
    case FilterKind::kSir:
    case FilterKind::kQrs:
      return 1;
    case FilterKind::kPartitioned:
    case FilterKind::kQrsPartitioned:
    case FilterKind::kPartitionedQrs:
      return 2;
    case FilterKind::kApf:
      return apf_layers;
  }
  return 1;
}

int FilterConfig::particles_per_layer() const { return budget > 0 ? budget / layers() : particles; }

void FilterConfig::validate() const {
  if (!sigma.empty() && sigma.size() != 14) {
    throw config::ConfigError(
        "sigma: give 14 values in State order (m, rad) or leave it empty, got " +
        std::to_string(sigma.size()));
  }
  if (particles_per_layer() < 2) {
    throw config::ConfigError("budget: " + std::to_string(budget) +
                              " evaluations give fewer than 2 " + "particles per layer for " +
                              std::string(filter_name(filter)) + " (" + std::to_string(layers()) +
                              " layers); raise it");
  }
}

}  // namespace hmc::pf
