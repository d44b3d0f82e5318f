// What every hmc tool's command line shares: CLI11 errors end with exit 2 (README), --help ends
// with the tool's exit codes, and numeric options are checked as numbers. CLI11 2.1's own
// checks let NaN through every CLI::Range (each comparison with NaN is false), and its integer
// conversion clamps 99999999999999999999 to INT64_MAX and reads "010" as octal, without a word.
#pragma once

#include <CLI/CLI.hpp>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <initializer_list>
#include <limits>
#include <optional>
#include <sstream>
#include <string>
#include <string_view>
#include <system_error>
#include <utility>

namespace hmc::cli {

/// The exit codes the tools share; each tool's --help says which it uses.
inline constexpr int kExitOk = 0;
inline constexpr int kExitRuntime = 1;
inline constexpr int kExitUsage = 2;
inline constexpr int kExitInput = 3;

/// Parses the command line. --help prints and gives 0; any parse or validation error prints
/// CLI11's message and gives kExitUsage (CLI11's own codes, 101-113, mean nothing to a
/// script). std::nullopt: go on. Use: `if (auto rc = hmc::cli::parse(app, argc, argv)) return *rc;`
inline std::optional<int> parse(CLI::App& app, int argc, char** argv) {
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? kExitOk : kExitUsage;
  }
  return std::nullopt;
}

/// Ends --help with "Exit codes:" and one line per code, e.g. {{0, "done"}, {2, "bad options"}}.
inline void exit_codes(CLI::App& app,
                       std::initializer_list<std::pair<int, std::string_view>> codes) {
  std::string footer = "Exit codes:";
  for (const auto& [code, meaning] : codes) {
    footer += "\n  " + std::to_string(code) + "  " + std::string(meaning);
  }
  app.footer(footer);
}

namespace detail {

inline std::string format_bound(double v) {
  std::ostringstream out;
  out << v;
  return out.str();
}

inline std::string range_text(double min, double max) {
  return "in [" + format_bound(min) + ", " + format_bound(max) + "]";
}

/// Parses all of `text` (a leading '+' allowed) as a T: std::from_chars's error, or
/// invalid_argument for an empty text or one with something left over.
template <typename T>
std::errc parse_whole(const std::string& text, T& value) {
  const char* first = text.data();
  const char* last = text.data() + text.size();
  if (first != last && *first == '+') ++first;
  const auto [ptr, ec] = std::from_chars(first, last, value);
  if (ec != std::errc()) return ec;
  return text.empty() || ptr != last ? std::errc::invalid_argument : std::errc();
}

}  // namespace detail

/// A decimal number, finite, in [min, max]. For floating-point options.
inline CLI::Validator number(double min = -std::numeric_limits<double>::max(),
                             double max = std::numeric_limits<double>::max()) {
  const std::string want =
      min == -std::numeric_limits<double>::max() ? "a finite number" : detail::range_text(min, max);
  return CLI::Validator(
      [=](const std::string& text) -> std::string {
        double v = 0.0;
        if (detail::parse_whole(text, v) != std::errc() || !std::isfinite(v)) {
          return "'" + text + "' is not a finite number; give " + want;
        }
        if (v < min || v > max) return "'" + text + "' is out of range; give " + want;
        return {};
      },
      want);
}

/// A decimal integer (no octal, no hex), within int64_t, in [min, max]. For integer options.
inline CLI::Validator integer(int64_t min = std::numeric_limits<int64_t>::min(),
                              int64_t max = std::numeric_limits<int64_t>::max()) {
  const std::string want =
      max == std::numeric_limits<int64_t>::max()
          ? "an integer >= " + std::to_string(min)
          : "an integer in [" + std::to_string(min) + ", " + std::to_string(max) + "]";
  return CLI::Validator(
      [=](const std::string& text) -> std::string {
        int64_t v = 0;
        const std::errc ec = detail::parse_whole(text, v);
        if (ec == std::errc::result_out_of_range) {
          return "'" + text + "' is too large; give " + want;
        }
        if (ec != std::errc()) {
          return "'" + text + "' is not a decimal integer; give " + want;
        }
        if (v < min || v > max) return "'" + text + "' is out of range; give " + want;
        return {};
      },
      want);
}

/// A value that is not empty, e.g. `--cues ''`, which the tools would otherwise take for "not
/// given" and so keep the config's value without a word. `example`: what to give instead.
inline CLI::Validator non_empty(const std::string& example) {
  return CLI::Validator(
      [=](const std::string& text) -> std::string {
        return text.empty() ? "an empty value is not allowed; give e.g. " + example : std::string();
      },
      "not empty");
}

}  // namespace hmc::cli
