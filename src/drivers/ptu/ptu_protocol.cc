#include "drivers/ptu/ptu_protocol.h"

#include <cctype>
#include <charconv>
#include <cmath>
#include <cstdlib>

namespace hmc::drivers::ptu_protocol {
namespace {

std::string_view trim(std::string_view s) {
  while (!s.empty() && std::isspace(static_cast<unsigned char>(s.front()))) s.remove_prefix(1);
  while (!s.empty() && std::isspace(static_cast<unsigned char>(s.back()))) s.remove_suffix(1);
  return s;
}

bool is_limit_token(std::string_view s, std::size_t i) {
  return i + 1 < s.size() && s[i] == '!' && (s[i + 1] == 'P' || s[i + 1] == 'T');
}

}  // namespace

std::string strip_limit_tokens(std::string_view bytes, int& pan_hits, int& tilt_hits) {
  std::string out;
  out.reserve(bytes.size());
  for (std::size_t i = 0; i < bytes.size(); ++i) {
    if (is_limit_token(bytes, i)) {
      (bytes[i + 1] == 'P' ? pan_hits : tilt_hits)++;
      ++i;
      continue;
    }
    out.push_back(bytes[i]);
  }
  return out;
}

Reply parse_line(std::string_view line) {
  Reply r;
  const std::string clean = strip_limit_tokens(line, r.pan_limit_hits, r.tilt_limit_hits);
  const std::string_view s = clean;
  // The reply starts at the first '*' or at a "! " error marker; the unit never puts either
  // inside a banner, so what precedes it is echo or noise.
  std::size_t start = std::string_view::npos;
  for (std::size_t i = 0; i < s.size(); ++i) {
    if (s[i] == '*' || (s[i] == '!' && (i + 1 == s.size() || s[i + 1] == ' '))) {
      start = i;
      break;
    }
  }
  if (start == std::string_view::npos) {
    r.kind = Reply::Kind::kNoise;
    r.garbage_bytes = trim(s).size();
    r.text = std::string(trim(s));
    return r;
  }
  r.prefix = std::string(trim(s.substr(0, start)));
  r.garbage_bytes = r.prefix.size();
  const std::string_view rest = trim(s.substr(start + 1));
  r.text = std::string(rest);
  if (s[start] == '!') {
    r.kind = Reply::Kind::kError;
  } else {
    r.kind = rest.empty() ? Reply::Kind::kAck : Reply::Kind::kValue;
  }
  return r;
}

std::optional<double> first_number(std::string_view text) {
  std::size_t i = 0;
  while (i < text.size()) {
    while (i < text.size() && std::isspace(static_cast<unsigned char>(text[i]))) ++i;
    std::size_t j = i;
    while (j < text.size() && !std::isspace(static_cast<unsigned char>(text[j]))) ++j;
    if (j > i) {
      const std::string token(text.substr(i, j - i));
      char* end = nullptr;
      const double v = std::strtod(token.c_str(), &end);
      // Only a whole word is a value: "v2.14.1" or "D46" are not.
      bool whole = end != token.c_str();
      if (whole) {
        for (const char* q = end; *q != '\0'; ++q) {
          if (std::isalnum(static_cast<unsigned char>(*q)) || *q == '.' || *q == '-') whole = false;
        }
      }
      if (whole && std::isfinite(v)) return v;
    }
    i = j;
  }
  return std::nullopt;
}

}  // namespace hmc::drivers::ptu_protocol
