// Small strict CSV helpers shared by the recording files (frames.csv, truth.csv). Fields are
// plain (no quoting); a field never contains a comma. Thread-safety: reentrant, no state.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

namespace hmc::drivers::csv {

/// Splits `line` at commas into `out` (cleared first; views into `line`). A trailing '\r' is
/// dropped so files written on Windows read the same.
void split(std::string_view line, std::vector<std::string_view>& out);

/// Strict number parsing of a whole field; return false on any junk, overflow or empty field.
bool parse(std::string_view field, uint64_t& value);
bool parse(std::string_view field, int64_t& value);
bool parse(std::string_view field, double& value);

/// The text of `file` (core/files.h: a directory or an unreadable file is named), without
/// a leading UTF-8 byte-order mark, which spreadsheet programs add and which would otherwise
/// make the header look right in a message and still not match.
std::string read_text(const std::filesystem::path& file, std::string_view what);

/// "FILE:LINE" for messages.
std::string where(const std::filesystem::path& file, std::size_t line);

}  // namespace hmc::drivers::csv
