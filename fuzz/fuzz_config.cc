// The tracker config (pipeline/tracker/tracker_config.h) as hmc-track reads it: a YAML file and
// `--set key.path=value` overrides. The input is the file's text, then optionally a line
// `#--set` and one override per line after it. Documented errors: config::ConfigError. A
// config that loads must dump to YAML that loads again (an exception there is a finding).
#include <string>
#include <string_view>
#include <vector>

#include "core/config.h"
#include "fuzz_util.h"
#include "pipeline/tracker/tracker_config.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string_view bytes(reinterpret_cast<const char*>(data), size);
  constexpr std::string_view kMarker = "\n#--set\n";
  std::string_view file = bytes;
  std::vector<std::string> sets;
  if (const std::size_t at = bytes.find(kMarker); at != std::string_view::npos) {
    file = bytes.substr(0, at + 1);
    std::string_view rest = bytes.substr(at + kMarker.size());
    while (!rest.empty()) {
      std::size_t end = rest.find('\n');
      if (end == std::string_view::npos) end = rest.size();
      sets.emplace_back(rest.substr(0, end));
      rest.remove_prefix(end == rest.size() ? end : end + 1);
    }
  }
  const auto path = hmc::fuzz::write_temp(
      "config.yaml", reinterpret_cast<const uint8_t*>(file.data()), file.size());
  for (const std::string& s : sets) {
    try {
      (void)hmc::config::parse_override(s);
    } catch (const hmc::config::ConfigError&) {
    }
  }
  hmc::pipeline::TrackerConfig config;
  try {
    config = hmc::pipeline::load_tracker_config(path, sets);
  } catch (const hmc::config::ConfigError&) {
    return 0;
  }
  const std::string dumped = hmc::config::dump(config);
  (void)hmc::config::load_string<hmc::pipeline::TrackerConfig>(dumped, "dumped");
  return 0;
}
