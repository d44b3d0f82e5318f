#include "core/config.h"

#include <yaml-cpp/depthguard.h>

#include <algorithm>
#include <stdexcept>
#include <unordered_set>

#include "core/files.h"

namespace hmc::config {

Loader::Loader(const YAML::Node& node, std::string source, std::string prefix,
               const std::set<std::string>* overridden)
    : node_(node),
      source_(std::move(source)),
      prefix_(std::move(prefix)),
      overridden_(overridden) {}

YAML::Node Loader::find(std::string_view key) {
  claimed_.emplace_back(key);
  const YAML::Node& const_node = node_;
  return const_node[std::string(key)];
}

std::string Loader::join(std::string_view key) const {
  return prefix_.empty() ? std::string(key) : prefix_ + "." + std::string(key);
}

std::string Loader::where(const std::string& path) const {
  if (overridden_ != nullptr && overridden_->count(path) > 0) {
    return source_ + ": key '" + path + "' (set with --set)";
  }
  return source_ + ": key '" + path + "'";
}

void Loader::fail(const YAML::Node& node, const std::string& path, const std::string& what) const {
  std::string line;
  if (node && node.Mark().line >= 0 && (overridden_ == nullptr || !overridden_->count(path))) {
    line = " (line " + std::to_string(node.Mark().line + 1) + ")";
  }
  throw ConfigError(where(path) + line + " " + what);
}

void Loader::check_range(const YAML::Node& node, const std::string& path, double v, Range r) const {
  if (v < r.min || v > r.max) {
    std::ostringstream msg;
    msg << "= " << v << " is out of range; allowed: [" << r.min << ", " << r.max << "]";
    fail(node, path, msg.str());
  }
}

void Loader::reject_unknown_keys() const {
  for (auto it = node_.begin(); it != node_.end(); ++it) {
    // A complex key (`? level: info`, `[a, b]: 1`) threw YAML::TypedBadConversion from as<>,
    // which aborted the tools (found by fuzz/fuzz_config.cc).
    if (!it->first.IsScalar()) {
      fail(it->first, prefix_.empty() ? "<top level>" : prefix_,
           "holds a key that is a list or map, not a name");
    }
    const std::string key = it->first.as<std::string>();
    if (std::find(claimed_.begin(), claimed_.end(), key) != claimed_.end()) continue;
    std::string allowed;
    for (const auto& k : claimed_) allowed += (allowed.empty() ? "" : ", ") + k;
    fail(it->first, join(key), "is not a known key (misspelt?); allowed here: " + allowed);
  }
}

void Loader::read(const YAML::Node& node, const std::string& path, bool& value) {
  if (!node.IsScalar()) fail(node, path, "must be true or false");
  const std::string& s = node.Scalar();
  if (s == "true" || s == "True" || s == "yes" || s == "on") {
    value = true;
  } else if (s == "false" || s == "False" || s == "no" || s == "off") {
    value = false;
  } else {
    fail(node, path, "must be true or false, got '" + s + "'");
  }
}

void Loader::read(const YAML::Node& node, const std::string& path, std::string& value) {
  if (!node.IsScalar()) fail(node, path, "must be a string");
  value = node.Scalar();
}

Override parse_override(std::string_view text) {
  const auto eq = text.find('=');
  if (eq == std::string_view::npos || eq == 0) {
    throw ConfigError("--set '" + std::string(text) + "': expected key.path=value");
  }
  Override o;
  std::string_view key = text.substr(0, eq);
  o.text = std::string(text.substr(eq + 1));
  std::size_t start = 0;
  while (start <= key.size()) {
    const auto dot = key.find('.', start);
    const auto part =
        key.substr(start, dot == std::string_view::npos ? key.size() - start : dot - start);
    if (part.empty()) {
      throw ConfigError("--set '" + std::string(text) + "': empty component in key path");
    }
    o.path.emplace_back(part);
    if (dot == std::string_view::npos) break;
    start = dot + 1;
  }
  return o;
}

std::set<std::string> apply_overrides(YAML::Node& root, const std::vector<std::string>& sets) {
  std::set<std::string> paths;
  for (const auto& s : sets) {
    const Override o = parse_override(s);
    if (!root.IsMap() && !root.IsNull()) {
      throw ConfigError("--set '" + s + "': the config's top level is not a map of keys");
    }
    const YAML::Node value = parse_yaml(o.text, "--set '" + s + "'");
    // Walk with fresh handles: yaml-cpp node assignment rebinds, so copy-and-descend is safe
    // only through operator[] on a map we own.
    std::vector<YAML::Node> chain{root};
    std::string dotted;
    for (std::size_t i = 0; i + 1 < o.path.size(); ++i) {
      YAML::Node parent = chain.back();
      dotted += (dotted.empty() ? "" : ".") + o.path[i];
      if (!parent[o.path[i]] || !parent[o.path[i]].IsMap()) {
        if (parent[o.path[i]] && !parent[o.path[i]].IsNull()) {
          throw ConfigError("--set '" + s + "': '" + dotted + "' is not a map");
        }
        parent[o.path[i]] = YAML::Node(YAML::NodeType::Map);
      }
      chain.push_back(parent[o.path[i]]);
      paths.insert(dotted);
    }
    chain.back()[o.path.back()] = value;
    dotted += (dotted.empty() ? "" : ".") + o.path.back();
    paths.insert(dotted);
  }
  return paths;
}

namespace {

// yaml-cpp keeps the first of two equal keys in a map and drops the second without a word, so
// `filter:` given twice would lose a whole block. Aliases can make a tree exponentially larger
// than its text; `budget` bounds the nodes visited.
void reject_duplicate_keys(const YAML::Node& node, const std::string& source, std::size_t& budget) {
  if (budget == 0) {
    throw ConfigError(source + ": more than a million YAML nodes once aliases are expanded; " +
                      "write the values out instead of nesting aliases");
  }
  --budget;
  if (node.IsSequence()) {
    for (const YAML::Node& child : node) reject_duplicate_keys(child, source, budget);
  } else if (node.IsMap()) {
    std::unordered_set<std::string> seen;
    for (auto it = node.begin(); it != node.end(); ++it) {
      if (it->first.IsScalar() && !seen.insert(it->first.Scalar()).second) {
        throw ConfigError(source + ": line " + std::to_string(it->first.Mark().line + 1) +
                          ": key '" + it->first.Scalar() +
                          "' appears twice in the same map; merge the two into one");
      }
      reject_duplicate_keys(it->second, source, budget);
    }
  }
}

}  // namespace

YAML::Node parse_yaml(const std::string& text, const std::string& source) {
  YAML::Node root;
  try {
    root = YAML::Load(text);
  } catch (const YAML::DeepRecursion& e) {
    throw ConfigError(source + ": line " + std::to_string(e.mark.line + 1) + ": nested more than " +
                      std::to_string(e.depth() - 1) +
                      " levels deep, which the YAML parser refuses; flatten it");
  } catch (const YAML::Exception& e) {
    throw ConfigError(source + ": YAML syntax error at line " + std::to_string(e.mark.line + 1) +
                      ": " + e.msg);
  }
  std::size_t budget = 1'000'000;
  reject_duplicate_keys(root, source, budget);
  return root;
}

YAML::Node read_yaml_file(const std::filesystem::path& file) {
  std::string text;
  try {
    text = read_file(file, "YAML file");
  } catch (const std::runtime_error& e) {
    throw ConfigError(e.what());
  }
  return parse_yaml(text, file.string());
}

}  // namespace hmc::config
