// The tracker config's doc table, which the build generates from the config structs' own `///`
// lines (tools/gen-config-docs.py): every key has a doc line, each is the struct's own text, and
// the commented YAML hmc-track --print-config writes loads back to the same config.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "core/config.h"
#include "pipeline/tracker/config_docs.h"

namespace hmc::pipeline {
namespace {

namespace fs = std::filesystem;
using config::find_key;
using config::KeyInfo;

/// The header that declares `key` (its section's struct, or the root's for a top-level key).
std::string header_of(const std::vector<KeyInfo>& keys, const KeyInfo& key) {
  const auto dot = key.path.rfind('.');
  if (dot == std::string::npos) return "src/pipeline/tracker/tracker_config.h";
  const std::string parent = key.path.substr(0, dot);
  for (const KeyInfo& k : keys) {
    if (k.path == parent) return k.header;
  }
  return "?";
}

std::string read_text(const fs::path& file) {
  std::ifstream in(file);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

/// The header's `///` comments as one line of text, each comment line's text joined by spaces.
std::string doc_comments(const std::string& header_text) {
  std::string out;
  std::istringstream in(header_text);
  std::string line;
  while (std::getline(in, line)) {
    const auto at = line.find("///");
    if (at == std::string::npos) continue;
    std::string text = line.substr(at + 3);
    if (!text.empty() && text[0] == '<') text.erase(0, 1);
    const auto first = text.find_first_not_of(' ');
    out += (first == std::string::npos ? std::string() : text.substr(first)) + " ";
  }
  return out;
}

TEST(ConfigDoc, EveryKeyOfTheTrackerConfigHasADocLine) {
  const std::vector<KeyInfo> keys = describe_tracker_config(TrackerConfig{});
  ASSERT_GT(keys.size(), 200u);
  std::string missing;
  for (const KeyInfo& k : keys) {
    if (k.doc.empty()) missing += "  " + k.path + "  (" + header_of(keys, k) + ")\n";
  }
  EXPECT_TRUE(missing.empty())
      << "these config keys have no `///` doc line. Add one, with the unit, right above the "
         "field in its config struct (for a section, above the field or its struct), then "
         "regenerate docs/config.md:\n"
      << missing;
}

TEST(ConfigDoc, EverySectionIsAStructTheGeneratorFound) {
  for (const KeyInfo& k : describe_tracker_config(TrackerConfig{})) {
    if (!k.section) continue;
    EXPECT_FALSE(k.struct_name.empty())
        << k.path << ": its struct is not in the doc table; tools/gen-config-docs.py reads "
        << "config structs defined in headers under src/ only";
    EXPECT_TRUE(fs::exists(fs::path(HMC_SOURCE_DIR) / k.header)) << k.path << ": " << k.header;
  }
}

TEST(ConfigDoc, EachDocLineIsTheStructsOwnComment) {
  const std::vector<KeyInfo> keys = describe_tracker_config(TrackerConfig{});
  std::map<std::string, std::string> comments;  // header -> its `///` text
  for (const KeyInfo& k : keys) {
    if (k.doc.empty()) continue;
    const std::string header = header_of(keys, k);
    if (!comments.count(header)) {
      comments[header] = doc_comments(read_text(fs::path(HMC_SOURCE_DIR) / header));
    }
    const bool in_header = comments[header].find(k.doc) != std::string::npos;
    // A section may take its struct's doc, which lives in the struct's own header.
    const bool in_struct_header =
        k.section && doc_comments(read_text(fs::path(HMC_SOURCE_DIR) / k.header)).find(k.doc) !=
                         std::string::npos;
    EXPECT_TRUE(in_header || in_struct_header) << k.path << ": '" << k.doc << "'";
  }
}

TEST(ConfigDoc, KeysTakeTheDocOfTheirFieldAndAGroupSharesOne) {
  const std::vector<KeyInfo> keys = describe_tracker_config(TrackerConfig{});
  // The key "3d" is the field blobs3d; its keys are Blobs3DConfig's.
  EXPECT_NE(find_key(keys, "cues.3d").doc.find("Cue 3d"), std::string::npos);
  EXPECT_NE(find_key(keys, "cues.3d.sigma").doc.find(", m."), std::string::npos);
  EXPECT_NE(find_key(keys, "cues.sd.sigma").doc.find(", px."), std::string::npos);
  // `/// Distance range of a person ..., m.` above min_distance_m and max_distance_m.
  EXPECT_EQ(find_key(keys, "person.max_distance_m").doc,
            find_key(keys, "person.min_distance_m").doc);
  // The same doc goes no further than the group: the next field has its own.
  EXPECT_NE(find_key(keys, "person.max_depth_m").doc, find_key(keys, "person.max_distance_m").doc);
  EXPECT_EQ(find_key(keys, "filter.particles").range, "[2, 1000000]");
  EXPECT_EQ(find_key(keys, "filter.filter").names.size(), 6u);
}

TEST(ConfigDoc, PrintedYamlLoadsBackToTheSameConfig) {
  TrackerConfig c;
  c.filter.particles = 123;
  c.filter.sigma.assign(14, 0.2);
  c.filter.sigma[0] = 0.1 + 0.2;
  c.filter.sigma[1] = 1.0 / 3.0;
  c.cues.cues = {"ed", "c"};
  c.log.file = "a file: with # marks";
  c.init.lean_proposals_rad = {-0.25, 0.0, 1e-9, 3.1};
  c.run.mode = RunMode::kRealtime;
  for (const TrackerConfig& config : {TrackerConfig{}, c}) {
    const std::string yaml = config::format_yaml(describe_tracker_config(config), {"title"});
    const TrackerConfig back = config::load_string<TrackerConfig>(yaml, "printed");
    EXPECT_EQ(config::dump(back), config::dump(config));
  }
}

}  // namespace
}  // namespace hmc::pipeline
