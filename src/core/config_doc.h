// The config reference: every key of a config struct tree with its type, value, allowed range
// or names and its doc line, as commented YAML (hmc-track --print-config) or as a Markdown
// reference (docs/config.md).
//
// The doc lines are the structs' own `///` comments. A build step (tools/gen-config-docs.py)
// reads them from the headers and writes a DocTable, keyed by struct type and key (for the
// tracker: pipeline/tracker/config_docs.h). `describe` walks a config through its `serialize`
// member, so the keys, ranges and enum names are the ones the loader uses.
//
//   const std::vector<KeyInfo> keys = describe(config, docs);
//   std::string yaml = format_yaml(keys);  // loads back with config::load_string
//
// Thread-safety: all functions are reentrant; nothing is shared.
#pragma once

#include <array>
#include <charconv>
#include <optional>
#include <string>
#include <string_view>
#include <type_traits>
#include <typeindex>
#include <typeinfo>
#include <vector>

#include "core/config.h"

namespace hmc::config {

/// One key's doc: its field's `///` comment as one paragraph.
struct KeyDoc {
  std::string_view key;
  std::string_view doc;
};

/// One config struct's docs, as tools/gen-config-docs.py read them.
struct StructDoc {
  std::type_index type;
  std::string_view name;    ///< qualified C++ name, e.g. hmc::pf::FilterConfig
  std::string_view header;  ///< the header defining it, from the repository root
  std::string_view doc;     ///< the struct's own `///` comment (may be empty)
  std::vector<KeyDoc> keys;
};

using DocTable = std::vector<StructDoc>;

/// The entry of `type`, or nullptr.
const StructDoc* find_struct(const DocTable& docs, std::type_index type);

/// One key of a described config, in serialize order (a section before its keys).
struct KeyInfo {
  std::string path;      ///< dotted key path, e.g. "filter.particles"
  int depth = 0;         ///< 0 for a top-level key
  bool section = false;  ///< a map of keys (a nested config struct)
  std::string type;      ///< "int", "float", "bool", "string", "enum", "float[3]", "list of float"
  std::string value;     ///< the value as YAML flow text (empty for a section)
  std::string range;     ///< "[min, max]" when the key has a range, else empty
  std::vector<std::string> names;  ///< an enum's allowed names
  std::string doc;                 ///< the `///` doc line; empty when the field has none
  std::string struct_name;         ///< sections: the struct's qualified C++ name
  std::string header;              ///< sections: the header defining it
};

/// The key of `keys` at dotted `path` (e.g. "filter.particles"). Throws std::out_of_range
/// naming the path when there is none.
const KeyInfo& find_key(const std::vector<KeyInfo>& keys, std::string_view path);

/// The YAML flow text of one value: numbers that read back exactly (shortest round trip, a
/// float always with a '.' or an exponent), quoted strings where YAML needs it, `[a, b]` lists.
std::string yaml_value(bool value);
std::string yaml_value(double value);
std::string yaml_value(float value);
std::string yaml_value(long long value);
std::string yaml_value(unsigned long long value);
std::string yaml_value(const std::string& value);

namespace detail {

template <typename T>
std::string type_name() {
  if constexpr (std::is_same_v<T, bool>) {
    return "bool";
  } else if constexpr (std::is_integral_v<T>) {
    return "int";
  } else if constexpr (std::is_floating_point_v<T>) {
    return "float";
  } else if constexpr (std::is_same_v<T, std::string>) {
    return "string";
  } else if constexpr (IsVector<T>::value) {
    return "list of " + type_name<typename T::value_type>();
  } else if constexpr (IsArray<T>::value) {
    return type_name<typename T::value_type>() + "[" + std::to_string(std::tuple_size_v<T>) + "]";
  } else if constexpr (IsOptional<T>::value) {
    return type_name<typename T::value_type>() + " or null";
  } else if constexpr (Serializable<T>) {
    return "map";
  } else {
    static_assert(sizeof(T) == 0, "config_doc: a field type describe() cannot name");
  }
}

/// A struct inside a list, as a YAML flow map (what config::Dumper writes).
template <typename T>
std::string dump_flow(const T& value) {
  YAML::Node n(YAML::NodeType::Map);
  Dumper d(n);
  const_cast<T&>(value).serialize(d);
  n.SetStyle(YAML::EmitterStyle::Flow);
  YAML::Emitter out;
  out << n;
  return out.c_str();
}

template <typename T>
std::string value_text(const T& value) {
  if constexpr (std::is_same_v<T, bool>) {
    return yaml_value(value);
  } else if constexpr (std::is_integral_v<T> && std::is_signed_v<T>) {
    return yaml_value(static_cast<long long>(value));
  } else if constexpr (std::is_integral_v<T>) {
    return yaml_value(static_cast<unsigned long long>(value));
  } else if constexpr (std::is_floating_point_v<T>) {
    return yaml_value(value);
  } else if constexpr (std::is_same_v<T, std::string>) {
    return yaml_value(value);
  } else if constexpr (IsVector<T>::value || IsArray<T>::value) {
    std::string out = "[";
    for (const auto& v : value) {
      if (out.size() > 1) out += ", ";
      out += value_text(v);
    }
    return out + "]";
  } else if constexpr (IsOptional<T>::value) {
    return value ? value_text(*value) : std::string("null");
  } else if constexpr (Serializable<T>) {
    return dump_flow(value);
  } else {
    static_assert(sizeof(T) == 0, "config_doc: a field type describe() cannot write");
  }
}

/// "[min, max]" in the field's own number format.
template <typename T>
std::string range_text(Range r) {
  if constexpr (std::is_integral_v<T>) {
    return "[" + yaml_value(static_cast<long long>(r.min)) + ", " +
           yaml_value(static_cast<long long>(r.max)) + "]";
  } else {
    return "[" + yaml_value(r.min) + ", " + yaml_value(r.max) + "]";
  }
}

template <typename T>
struct ElementOf {
  using type = T;
};
template <typename T>
requires(IsVector<T>::value || IsArray<T>::value) struct ElementOf<T> {
  using type = typename T::value_type;
};

}  // namespace detail

/// The archive `describe` passes to serialize; see the file comment.
class Describer {
 public:
  Describer(const DocTable& docs, std::type_index owner, std::string prefix, int depth,
            std::vector<KeyInfo>& out)
      : docs_(docs),
        owner_(find_struct(docs, owner)),
        prefix_(std::move(prefix)),
        depth_(depth),
        out_(out) {}

  template <typename T>
  void operator()(std::string_view key, const T& value) {
    add(key, value);
  }

  template <typename T>
  void operator()(std::string_view key, const T& value, Range range) {
    add(key, value).range = detail::range_text<typename detail::ElementOf<T>::type>(range);
  }

  template <typename E, std::size_t N>
  void operator()(std::string_view key, const E& value, const std::array<EnumName<E>, N>& names) {
    KeyInfo& k = start(key);
    k.type = "enum";
    k.value = yaml_value(std::string(enum_name(value, names)));
    for (const auto& n : names) k.names.emplace_back(n.name);
  }

 private:
  KeyInfo& start(std::string_view key);

  template <typename T>
  KeyInfo& add(std::string_view key, const T& value) {
    if constexpr (Serializable<T>) {
      const std::size_t index = out_.size();
      {
        KeyInfo& k = start(key);
        k.section = true;
        k.type = "map";
        if (const StructDoc* s = find_struct(docs_, typeid(T))) {
          k.struct_name = s->name;
          k.header = s->header;
        }
      }
      Describer child(docs_, typeid(T), out_[index].path, depth_ + 1, out_);
      const_cast<T&>(value).serialize(child);
      return out_[index];
    } else {
      KeyInfo& k = start(key);
      k.type = detail::type_name<T>();
      k.value = detail::value_text(value);
      return k;
    }
  }

  const DocTable& docs_;
  const StructDoc* owner_;
  std::string prefix_;
  int depth_;
  std::vector<KeyInfo>& out_;
};

/// Every key of `config`, in serialize order, with the docs of `docs`.
template <typename T>
std::vector<KeyInfo> describe(const T& config, const DocTable& docs) {
  std::vector<KeyInfo> out;
  Describer d(docs, typeid(T), "", 0, out);
  const_cast<T&>(config).serialize(d);
  return out;
}

/// The paths of the keys without a doc line (a section counts too).
std::vector<std::string> undocumented(const std::vector<KeyInfo>& keys);

/// Commented YAML that config::load reads back to the same values: each key with its doc line
/// above it and its range or allowed names after it. `title` lines open the file as comments.
std::string format_yaml(const std::vector<KeyInfo>& keys, const std::vector<std::string>& title);

/// A Markdown reference: one table per section (key, type, value, allowed, doc), the
/// top-level sections first in a contents table. `intro` is written under the `# heading`;
/// `value_column` heads the value column ("default" for a reference of the defaults).
std::string format_markdown(const std::vector<KeyInfo>& keys, const std::string& heading,
                            const std::string& intro, const std::string& value_column);

}  // namespace hmc::config
