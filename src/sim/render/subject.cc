#include "sim/render/subject.h"

#include <algorithm>

namespace hmc::sim {

std::filesystem::path subject_file(const std::filesystem::path& config_dir, int id) {
  return config_dir / "subjects" / ("subject" + std::to_string(id) + ".yaml");
}

SubjectConfig load_subject(const std::filesystem::path& config_dir, int id,
                           const std::vector<std::string>& sets) {
  const std::filesystem::path file = subject_file(config_dir, id);
  if (!std::filesystem::exists(file)) {
    std::vector<std::string> known;
    const std::filesystem::path dir = config_dir / "subjects";
    if (std::filesystem::is_directory(dir)) {
      for (const auto& e : std::filesystem::directory_iterator(dir)) {
        const std::string stem = e.path().stem().string();
        if (e.path().extension() == ".yaml" && stem.rfind("subject", 0) == 0) {
          known.push_back(stem.substr(7));
        }
      }
    }
    std::sort(known.begin(), known.end());
    std::string list;
    for (const auto& k : known) list += (list.empty() ? "" : ", ") + k;
    throw config::ConfigError("unknown subject " + std::to_string(id) + " (no " + file.string() +
                              "); subjects there are: " + (list.empty() ? "none" : list));
  }
  return config::load<SubjectConfig>(file, sets);
}

}  // namespace hmc::sim
