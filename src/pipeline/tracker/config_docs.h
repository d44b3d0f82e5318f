// The doc table of the tracker's config: TrackerConfig and every config struct under it, each
// key with its field's `///` doc line. The build writes the table from the headers
// (tools/gen-config-docs.py, run by src/pipeline/tracker.cmake), so the structs' own comments
// are the only copy of the docs; hmc-track --print-config and docs/config.md show them.
#pragma once

#include <vector>

#include "core/config_doc.h"
#include "pipeline/tracker/tracker_config.h"

namespace hmc::pipeline {

/// The generated table (tracker_config_docs.cc in the build tree).
const config::DocTable& tracker_config_docs();

/// Every key of `config` in serialize order, with its type, value, range and doc line.
inline std::vector<config::KeyInfo> describe_tracker_config(const TrackerConfig& config) {
  return config::describe(config, tracker_config_docs());
}

}  // namespace hmc::pipeline
