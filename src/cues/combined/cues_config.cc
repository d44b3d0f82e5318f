#include "cues/combined/cues_config.h"

#include <stdexcept>
#include <system_error>

namespace hmc::cues {
namespace {

std::string allowed_names() {
  std::string s;
  for (const auto n : kCueNames) {
    if (!s.empty()) s += ", ";
    s += n;
  }
  return s;
}

std::string_view trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t')) s.remove_suffix(1);
  return s;
}

void add_name(CueSet& set, std::string_view name) {
  for (int i = 0; i < kCueCount; ++i) {
    if (kCueNames[i] == name) {
      if (set.on[i]) {
        throw std::invalid_argument("cue '" + std::string(name) + "' is listed twice");
      }
      set.on[i] = true;
      return;
    }
  }
  throw std::invalid_argument("unknown cue '" + std::string(name) +
                              "'; use a comma-separated list of: " + allowed_names());
}

}  // namespace

std::string CueSet::to_string() const {
  std::string s;
  for (int i = 0; i < kCueCount; ++i) {
    if (!on[i]) continue;
    if (!s.empty()) s += ',';
    s += kCueNames[i];
  }
  return s;
}

CueSet parse_cue_set(std::string_view text) {
  CueSet set;
  bool any = false;
  while (true) {
    const std::size_t comma = text.find(',');
    const std::string_view name = trim(text.substr(0, comma));
    if (name.empty()) {
      throw std::invalid_argument(
          "empty entry in the cue list; use e.g. ed,sd,3d (allowed: " + allowed_names() + ")");
    }
    add_name(set, name);
    any = true;
    if (comma == std::string_view::npos) break;
    text.remove_prefix(comma + 1);
  }
  if (!any) throw std::invalid_argument("the cue list is empty; use e.g. ed,sd,3d");
  return set;
}

CueSet cue_set_from_names(const std::vector<std::string>& names) {
  if (names.empty()) {
    throw std::invalid_argument("the cue list is empty; use e.g. [ed, sd, 3d]");
  }
  CueSet set;
  for (const std::string& n : names) add_name(set, trim(n));
  return set;
}

void CuesConfig::validate() const {
  try {
    (void)cue_set_from_names(cues);
  } catch (const std::invalid_argument& e) {
    throw config::ConfigError(std::string("cues: ") + e.what());
  }
}

std::filesystem::path skin_model_path(const CuesConfig& config,
                                      const std::filesystem::path& config_dir) {
  const std::filesystem::path p(config.sd.skin_model);
  return p.is_absolute() ? p : config_dir / p;
}

void resolve_skin_model(CuesConfig& config, const std::filesystem::path& config_dir,
                        const std::filesystem::path& data_dir) {
  const std::filesystem::path p(config.sd.skin_model);
  if (p.is_absolute() || data_dir.empty()) return;
  std::error_code ec;
  if (std::filesystem::exists(config_dir / p, ec)) return;
  const std::filesystem::path shared = std::filesystem::absolute(data_dir / p, ec);
  if (!ec && std::filesystem::exists(shared, ec)) config.sd.skin_model = shared.string();
}

}  // namespace hmc::cues
