#include "pipeline/tracker/tracker_config.h"

namespace hmc::pipeline {

TrackerConfig load_tracker_config(const std::filesystem::path& file,
                                  const std::vector<std::string>& sets) {
  return config::load<TrackerConfig>(file, sets);
}

}  // namespace hmc::pipeline
