// The PTU-D46 / E46 ASCII protocol, as pure functions (no I/O), so framing and parsing are
// tested on their own. Commands are ASCII tokens ended by a space; replies are lines
// `*`, `* <value...>` or `! <message>` ended by CR LF; the unit may insert `!P` / `!T`
// (a limit was hit) before any reply, and prints a banner after power-up or reset.
// Thread-safety: stateless functions, reentrant.
#pragma once

#include <cstddef>
#include <optional>
#include <string>
#include <string_view>

namespace hmc::drivers::ptu_protocol {

/// arc-seconds -> radians.
inline constexpr double kArcsecToRad = 3.14159265358979323846 / (180.0 * 3600.0);

/// A reply line taken apart.
struct Reply {
  enum class Kind {
    kAck,    ///< `*` with nothing after it
    kValue,  ///< `* <text>`; text holds what follows the `*`
    kError,  ///< `! <message>`; text holds the message
    kNoise,  ///< no reply in the line (a banner line, echo, garbage)
  };
  Kind kind = Kind::kNoise;
  std::string text;
  std::string prefix;             ///< what preceded the reply (echo or noise), trimmed
  std::size_t garbage_bytes = 0;  ///< bytes before the reply that were not part of it
  int pan_limit_hits = 0;         ///< `!P` tokens stripped from the line
  int tilt_limit_hits = 0;        ///< `!T` tokens stripped from the line
};

/// Parses one line (without its CR LF). Leading `!P` / `!T` tokens are counted and removed;
/// anything before the first `*` or `! ` is counted as garbage (echo, line noise).
Reply parse_line(std::string_view line);

/// The first number in a reply text ("185.1428", "Minimum Pan position is -3090" -> -3090),
/// so terse and verbose feedback both parse.
std::optional<double> first_number(std::string_view text);

/// Removes `!P` / `!T` tokens anywhere in `bytes` (used on partial data that never ends in a
/// line), returning how many of each were removed.
std::string strip_limit_tokens(std::string_view bytes, int& pan_hits, int& tilt_hits);

}  // namespace hmc::drivers::ptu_protocol
