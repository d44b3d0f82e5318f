#include "core/config_doc.h"

#include <cctype>
#include <cmath>
#include <stdexcept>
#include <string>
#include <system_error>

namespace hmc::config {

const KeyInfo& find_key(const std::vector<KeyInfo>& keys, std::string_view path) {
  for (const KeyInfo& k : keys) {
    if (k.path == path) return k;
  }
  throw std::out_of_range("no config key '" + std::string(path) + "'");
}

const StructDoc* find_struct(const DocTable& docs, std::type_index type) {
  for (const StructDoc& s : docs) {
    if (s.type == type) return &s;
  }
  return nullptr;
}

std::string yaml_value(bool value) { return value ? "true" : "false"; }

namespace {

template <typename F>
std::string float_text(F value) {
  if (std::isnan(value)) return ".nan";
  if (std::isinf(value)) return value > 0 ? ".inf" : "-.inf";
  // The shortest text that reads back exactly; in fixed notation while that stays short
  // (0.0008 rather than 8e-04), else whichever notation is shorter (1e-09, 1e+300).
  char buf[512];
  auto r = std::to_chars(buf, buf + sizeof(buf), value, std::chars_format::fixed);
  std::string s;
  if (r.ec == std::errc() && r.ptr - buf <= 9) {
    s.assign(buf, r.ptr);
  } else {
    r = std::to_chars(buf, buf + sizeof(buf), value);
    s.assign(buf, r.ptr);
  }
  if (s.find_first_of(".e") == std::string::npos) s += ".0";
  return s;
}

/// The last component of a dotted key path.
std::string key_of(const std::string& path) {
  const auto dot = path.rfind('.');
  return dot == std::string::npos ? path : path.substr(dot + 1);
}

/// `text` broken into lines of at most `width` characters (longer words stay whole).
std::vector<std::string> wrap(const std::string& text, std::size_t width) {
  std::vector<std::string> lines;
  std::string line;
  std::size_t i = 0;
  while (i < text.size()) {
    while (i < text.size() && text[i] == ' ') ++i;
    std::size_t j = i;
    while (j < text.size() && text[j] != ' ') ++j;
    if (j == i) break;
    const std::string word = text.substr(i, j - i);
    if (!line.empty() && line.size() + 1 + word.size() > width) {
      lines.push_back(line);
      line.clear();
    }
    line += (line.empty() ? "" : " ") + word;
    i = j;
  }
  if (!line.empty()) lines.push_back(line);
  return lines;
}

/// What a key allows, for a comment: "range [a, b]" or "one of: x, y".
std::string allowed_text(const KeyInfo& k) {
  if (!k.range.empty()) return "range " + k.range;
  if (k.names.empty()) return "";
  std::string out = "one of: ";
  for (std::size_t i = 0; i < k.names.size(); ++i) {
    if (i > 0) out += ", ";
    out += k.names[i];
  }
  return out;
}

/// Text for a Markdown table cell: no pipes, asterisks or angle brackets read as markup.
std::string cell(const std::string& text) {
  std::string out;
  for (const char c : text) {
    if (c == '|' || c == '*' || c == '<' || c == '>') out += '\\';
    out += c;
  }
  return out;
}

std::string code(const std::string& text) {
  std::string out = "`";
  for (const char c : text) out += c == '|' ? std::string("\\|") : std::string(1, c);
  return out + "`";
}

/// The first sentence of a doc line (up to ". " or the end).
std::string first_sentence(const std::string& doc) {
  const auto end = doc.find(". ");
  return end == std::string::npos ? doc : doc.substr(0, end + 1);
}

/// GitHub's anchor of a heading: lower case, spaces to dashes, other punctuation dropped.
std::string anchor(const std::string& heading) {
  std::string out;
  for (const char c : heading) {
    if (std::isalnum(static_cast<unsigned char>(c)) || c == '-' || c == '_') {
      out += static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    } else if (c == ' ') {
      out += '-';
    }
  }
  return out;
}

/// Index just past the last key inside the section at `i`.
std::size_t section_end(const std::vector<KeyInfo>& keys, std::size_t i) {
  std::size_t j = i + 1;
  while (j < keys.size() && keys[j].depth > keys[i].depth) ++j;
  return j;
}

}  // namespace

std::string yaml_value(double value) { return float_text(value); }
std::string yaml_value(float value) { return float_text(value); }
std::string yaml_value(long long value) { return std::to_string(value); }
std::string yaml_value(unsigned long long value) { return std::to_string(value); }

std::string yaml_value(const std::string& value) {
  YAML::Emitter out;
  out << value;
  return out.c_str();
}

KeyInfo& Describer::start(std::string_view key) {
  KeyInfo k;
  k.path = prefix_.empty() ? std::string(key) : prefix_ + "." + std::string(key);
  k.depth = depth_;
  if (owner_ != nullptr) {
    for (const KeyDoc& d : owner_->keys) {
      if (d.key == key) {
        k.doc = std::string(d.doc);
        break;
      }
    }
  }
  out_.push_back(std::move(k));
  return out_.back();
}

std::vector<std::string> undocumented(const std::vector<KeyInfo>& keys) {
  std::vector<std::string> out;
  for (const KeyInfo& k : keys) {
    if (k.doc.empty()) out.push_back(k.path);
  }
  return out;
}

std::string format_yaml(const std::vector<KeyInfo>& keys, const std::vector<std::string>& title) {
  constexpr std::size_t kWidth = 100;
  std::string out;
  for (const std::string& line : title) out += line.empty() ? "#\n" : "# " + line + "\n";
  for (std::size_t i = 0; i < keys.size(); ++i) {
    const KeyInfo& k = keys[i];
    const std::string indent(2 * static_cast<std::size_t>(k.depth), ' ');
    if (k.depth == 0 && (i > 0 || !title.empty())) out += "\n";
    const std::size_t width = kWidth > indent.size() + 12 ? kWidth - indent.size() - 2 : 10;
    for (const std::string& line : wrap(k.doc, width)) out += indent + "# " + line + "\n";
    out += indent + yaml_value(key_of(k.path)) + ":";
    if (k.section) {
      if (section_end(keys, i) == i + 1) out += " {}";
    } else {
      out += " " + k.value;
      const std::string allowed = allowed_text(k);
      if (!allowed.empty()) out += "  # " + allowed;
    }
    out += "\n";
  }
  return out;
}

std::string format_markdown(const std::vector<KeyInfo>& keys, const std::string& heading,
                            const std::string& intro, const std::string& value_column) {
  std::string out = "# " + heading + "\n\n";
  if (!intro.empty()) out += intro + "\n\n";

  const std::string table_head = "| key | type | " + value_column +
                                 " | allowed | description |\n| --- | --- | --- | --- | --- |\n";
  auto row = [&](const KeyInfo& k) {
    std::string allowed = k.range;
    for (std::size_t n = 0; n < k.names.size(); ++n) {
      if (n > 0) allowed += ", ";
      allowed += code(k.names[n]);
    }
    std::string doc = cell(k.doc);
    if (k.section) {
      if (!doc.empty()) doc += ' ';
      doc += "See [" + k.path + "](#" + anchor(k.path) + ").";
    }
    std::string line = "| " + code(k.path) + " | " + k.type + " | ";
    if (!k.section) line += code(k.value);
    line += " | ";
    line += allowed;
    line += " | ";
    line += doc;
    line += " |\n";
    return line;
  };

  // Contents: the top-level sections.
  bool top_level_keys = false;
  std::string contents = "| section | what it holds | struct |\n| --- | --- | --- |\n";
  for (const KeyInfo& k : keys) {
    if (k.depth != 0) continue;
    if (!k.section) {
      top_level_keys = true;
      continue;
    }
    contents += "| [" + code(k.path) + "](#" + anchor(k.path) + ") | " +
                cell(first_sentence(k.doc)) + " | " +
                (k.struct_name.empty() ? std::string() : code(k.struct_name)) + " |\n";
  }
  out += contents + "\n";

  if (top_level_keys) {
    out += "## Top-level keys\n\n" + table_head;
    for (const KeyInfo& k : keys) {
      if (k.depth == 0 && !k.section) out += row(k);
    }
    out += "\n";
  }

  for (std::size_t i = 0; i < keys.size(); ++i) {
    const KeyInfo& s = keys[i];
    if (!s.section) continue;
    out += (s.depth == 0 ? "## " : "### ") + s.path + "\n\n";
    if (!s.doc.empty()) out += cell(s.doc) + "\n\n";
    if (!s.struct_name.empty()) {
      out += "Struct " + code(s.struct_name) + " in [" + code(s.header) + "](../" + s.header +
             ").\n\n";
    }
    const std::size_t end = section_end(keys, i);
    bool any = false;
    for (std::size_t j = i + 1; j < end; ++j) {
      if (keys[j].depth != s.depth + 1) continue;
      if (!any) out += table_head;
      any = true;
      out += row(keys[j]);
    }
    if (!any) out += "No keys.\n";
    out += "\n";
  }
  while (out.size() >= 2 && out[out.size() - 1] == '\n' && out[out.size() - 2] == '\n') {
    out.pop_back();
  }
  return out;
}

}  // namespace hmc::config
