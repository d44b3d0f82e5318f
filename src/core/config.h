// Strict YAML configuration: one struct per module, loaded and dumped through a single
// `serialize` member so the schema is written once.
//
// A config struct declares its fields with in-class defaults and a `///` line giving units,
// and lists them once:
//
//   struct GazeConfig {
//     /// Half-width of the dead zone around the image centre, rad.
//     double deadband_rad = 0.05;
//     template <typename Archive>
//     void serialize(Archive& a) { a("deadband_rad", deadband_rad, Range{0.0, 0.5}); }
//     void validate() const;  // optional: cross-field checks, throw ConfigError
//   };
//
// The `///` line is the field's only documentation: the build reads it into a doc table
// (tools/gen-config-docs.py, core/config_doc.h) for `hmc-track --print-config` and
// docs/config.md, and a test fails for a key without one. A field right below a documented one
// of the same type, with no blank line or comment between, shares its doc (a group such as
// `/// Distance range, m.` over min_distance_m and max_distance_m).
//
// Loading is strict: an unknown key, a value of the wrong type or out of range, or an enum
// name that is not allowed, throws ConfigError naming the file, the key path, the line and
// what is allowed. Thread-safety: all functions are reentrant; nothing is shared.
#pragma once

#include <yaml-cpp/yaml.h>

#include <array>
#include <cmath>
#include <concepts>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <set>
#include <sstream>
#include <stdexcept>
#include <string>
#include <string_view>
#include <type_traits>
#include <utility>
#include <vector>

namespace hmc::config {

/// Any problem with configuration. The message says which file and key, and what to do.
class ConfigError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Inclusive numeric range for a field.
struct Range {
  double min;
  double max;
};

/// One allowed name of an enum field.
template <typename E>
struct EnumName {
  std::string_view name;
  E value;
};

template <typename T>
concept Serializable = requires(T& t) {
  t.serialize(std::declval<class Loader&>());
};

template <typename T>
concept HasValidate = requires(const T& t) {
  t.validate();
};

template <typename T>
struct IsVector : std::false_type {};
template <typename T, typename A>
struct IsVector<std::vector<T, A>> : std::true_type {};

template <typename T>
struct IsArray : std::false_type {};
template <typename T, std::size_t N>
struct IsArray<std::array<T, N>> : std::true_type {};

template <typename T>
struct IsOptional : std::false_type {};
template <typename T>
struct IsOptional<std::optional<T>> : std::true_type {};

/// Reads a YAML map into a config struct; see the file comment.
class Loader {
 public:
  /// `source` names the file (or "--set") for messages; `prefix` is the key path of `node`.
  Loader(const YAML::Node& node, std::string source, std::string prefix,
         const std::set<std::string>* overridden = nullptr);

  template <typename T>
  void operator()(std::string_view key, T& value) {
    const YAML::Node child = find(key);
    if (child) read(child, join(key), value);
  }

  template <typename T>
  requires std::is_arithmetic_v<T>
  void operator()(std::string_view key, T& value, Range range) {
    const YAML::Node child = find(key);
    if (!child) return;
    const std::string path = join(key);
    read(child, path, value);
    check_range(child, path, static_cast<double>(value), range);
  }

  /// Numeric vectors and arrays with an element range.
  template <typename T>
  requires(IsVector<T>::value || IsArray<T>::value) void operator()(std::string_view key, T& value,
                                                                    Range range) {
    const YAML::Node child = find(key);
    if (!child) return;
    const std::string path = join(key);
    read(child, path, value);
    for (const auto& v : value) check_range(child, path, static_cast<double>(v), range);
  }

  template <typename E, std::size_t N>
  void operator()(std::string_view key, E& value, const std::array<EnumName<E>, N>& names) {
    const YAML::Node child = find(key);
    if (!child) return;
    const std::string path = join(key);
    std::string text;
    read(child, path, text);
    for (const auto& n : names) {
      if (n.name == text) {
        value = n.value;
        return;
      }
    }
    std::string allowed;
    for (const auto& n : names) allowed += (allowed.empty() ? "" : ", ") + std::string(n.name);
    fail(child, path, "'" + text + "' is not allowed; use one of: " + allowed);
  }

  /// Throws for every key of the node that no field claimed.
  void reject_unknown_keys() const;

  /// Throws ConfigError with file, key path and line.
  [[noreturn]] void fail(const YAML::Node& node, const std::string& path,
                         const std::string& what) const;

 private:
  YAML::Node find(std::string_view key);
  std::string join(std::string_view key) const;
  std::string where(const std::string& path) const;
  void check_range(const YAML::Node& node, const std::string& path, double v, Range r) const;

  void read(const YAML::Node& node, const std::string& path, bool& value);
  void read(const YAML::Node& node, const std::string& path, std::string& value);

  template <typename T>
  requires(std::is_arithmetic_v<T> && !std::is_same_v<T, bool>) void read(const YAML::Node& node,
                                                                          const std::string& path,
                                                                          T& value) {
    if (!node.IsScalar()) fail(node, path, "must be a number");
    try {
      if constexpr (std::is_integral_v<T>) {
        const double d = node.as<double>();
        if (d != std::floor(d)) throw YAML::BadConversion(node.Mark());
        value = node.as<T>();
      } else {
        value = node.as<T>();
      }
    } catch (const YAML::Exception&) {
      fail(node, path,
           std::string("must be ") + (std::is_integral_v<T> ? "an integer" : "a number") +
               ", got '" + node.Scalar() + "'");
    }
    if constexpr (std::is_floating_point_v<T>) {
      if (!std::isfinite(value)) fail(node, path, "must be finite");
    }
  }

  template <typename T>
  requires IsVector<T>::value void read(const YAML::Node& node, const std::string& path, T& value) {
    if (!node.IsSequence()) fail(node, path, "must be a list, e.g. [a, b, c]");
    value.clear();
    value.resize(node.size());
    for (std::size_t i = 0; i < node.size(); ++i) {
      read(node[i], path + "[" + std::to_string(i) + "]", value[i]);
    }
  }

  template <typename T>
  requires IsArray<T>::value void read(const YAML::Node& node, const std::string& path, T& value) {
    if (!node.IsSequence() || node.size() != value.size()) {
      fail(node, path, "must be a list of exactly " + std::to_string(value.size()) + " values");
    }
    for (std::size_t i = 0; i < value.size(); ++i) {
      read(node[i], path + "[" + std::to_string(i) + "]", value[i]);
    }
  }

  template <typename T>
  requires IsOptional<T>::value void read(const YAML::Node& node, const std::string& path,
                                          T& value) {
    if (node.IsNull()) {
      value.reset();
      return;
    }
    typename T::value_type inner{};
    if (value) inner = *value;
    read(node, path, inner);
    value = std::move(inner);
  }

  template <typename T>
  requires Serializable<T>
  void read(const YAML::Node& node, const std::string& path, T& value) {
    if (!node.IsMap()) fail(node, path, "must be a map of keys");
    Loader child(node, source_, path, overridden_);
    value.serialize(child);
    child.reject_unknown_keys();
    if constexpr (HasValidate<T>) {
      try {
        value.validate();
      } catch (const ConfigError& e) {
        throw ConfigError(where(path) + ": " + e.what());
      }
    }
  }

  YAML::Node node_;
  std::string source_;
  std::string prefix_;
  const std::set<std::string>* overridden_;
  std::vector<std::string> claimed_;
};

/// Writes a config struct to YAML (for the start-up dump and for round trips).
class Dumper {
 public:
  explicit Dumper(YAML::Node& node) : node_(node) {}

  template <typename T, typename... Extra>
  void operator()(std::string_view key, const T& value, const Extra&... extra) {
    node_[std::string(key)] = to_node(value, extra...);
  }

 private:
  template <typename T>
  static YAML::Node to_node(const T& value) {
    if constexpr (Serializable<T>) {
      YAML::Node n(YAML::NodeType::Map);
      Dumper d(n);
      const_cast<T&>(value).serialize(d);
      return n;
    } else if constexpr (IsVector<T>::value || IsArray<T>::value) {
      YAML::Node n(YAML::NodeType::Sequence);
      for (const auto& v : value) n.push_back(to_node(v));
      n.SetStyle(YAML::EmitterStyle::Flow);
      return n;
    } else if constexpr (IsOptional<T>::value) {
      return value ? to_node(*value) : YAML::Node(YAML::NodeType::Null);
    } else {
      return YAML::Node(value);
    }
  }
  template <typename T>
  static YAML::Node to_node(const T& value, Range) {
    return to_node(value);
  }
  template <typename E, std::size_t N>
  static YAML::Node to_node(const E& value, const std::array<EnumName<E>, N>& names) {
    for (const auto& n : names) {
      if (n.value == value) return YAML::Node(std::string(n.name));
    }
    return YAML::Node("?");
  }

  YAML::Node& node_;
};

/// Name of an enum value from its table (for logs and dumps).
template <typename E, std::size_t N>
std::string_view enum_name(E value, const std::array<EnumName<E>, N>& names) {
  for (const auto& n : names) {
    if (n.value == value) return n.name;
  }
  return "?";
}

/// Parses an enum value from its table; throws ConfigError listing the allowed names.
template <typename E, std::size_t N>
E parse_enum(std::string_view text, const std::array<EnumName<E>, N>& names,
             std::string_view what) {
  std::string allowed;
  for (const auto& n : names) {
    if (n.name == text) return n.value;
    allowed += (allowed.empty() ? "" : ", ") + std::string(n.name);
  }
  throw ConfigError(std::string(what) + ": '" + std::string(text) +
                    "' is not allowed; use one of: " + allowed);
}

/// A parsed `--set key.path=value` override.
struct Override {
  std::vector<std::string> path;
  std::string text;  ///< the value as written, parsed as YAML (so `[1, 2]` is a list)
};

/// Parses "a.b.c=value"; throws ConfigError for a malformed override.
Override parse_override(std::string_view text);

/// Applies overrides to a YAML tree in place, creating maps as needed. Returns the dotted key
/// paths that were overridden, so messages can say a bad key came from --set.
std::set<std::string> apply_overrides(YAML::Node& root, const std::vector<std::string>& sets);

/// Parses YAML text; throws ConfigError naming `source` and the line for a syntax error, nesting
/// deeper than the parser allows, or a key given twice in one map (yaml-cpp keeps the first).
YAML::Node parse_yaml(const std::string& text, const std::string& source);

/// Reads a YAML file as parse_yaml() does; throws ConfigError naming the file if it is missing,
/// a directory, unreadable or malformed.
YAML::Node read_yaml_file(const std::filesystem::path& file);

/// Loads `T` from a YAML node strictly. `source` names where the node came from.
template <typename T>
void load_node(const YAML::Node& node, const std::string& source, T& out,
               const std::set<std::string>* overridden = nullptr) {
  if (!node || node.IsNull()) return;
  if (!node.IsMap()) throw ConfigError(source + ": top level must be a map of keys");
  Loader loader(node, source, "", overridden);
  out.serialize(loader);
  loader.reject_unknown_keys();
  if constexpr (HasValidate<T>) {
    try {
      out.validate();
    } catch (const ConfigError& e) {
      throw ConfigError(source + ": " + e.what());
    }
  }
}

/// `value` once its validate() passed, for member initialisers that need a valid config
/// before the constructor body runs; throws what validate() throws.
template <typename T>
T validated(T value) {
  value.validate();
  return value;
}

/// Loads `T` from its defaults, then `file` (if not empty), then `--set` overrides.
template <typename T>
T load(const std::filesystem::path& file, const std::vector<std::string>& sets = {}) {
  YAML::Node root = file.empty() ? YAML::Node(YAML::NodeType::Map) : read_yaml_file(file);
  if (root.IsNull()) root = YAML::Node(YAML::NodeType::Map);
  const std::set<std::string> overridden = apply_overrides(root, sets);
  T out{};
  load_node(root, file.empty() ? std::string("--set") : file.string(), out, &overridden);
  return out;
}

/// Parses `T` from YAML text (tests, embedded defaults).
template <typename T>
T load_string(const std::string& yaml_text, const std::string& source = "<string>") {
  const YAML::Node root = parse_yaml(yaml_text, source);
  T out{};
  load_node(root, source, out);
  return out;
}

/// The effective config as YAML text.
template <typename T>
std::string dump(const T& value) {
  YAML::Node root(YAML::NodeType::Map);
  Dumper d(root);
  const_cast<T&>(value).serialize(d);
  YAML::Emitter out;
  out << root;
  return out.c_str();
}

}  // namespace hmc::config
