#include "drivers/recording/csv.h"

#include <charconv>

#include "core/files.h"

namespace hmc::drivers::csv {

void split(std::string_view line, std::vector<std::string_view>& out) {
  out.clear();
  if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
  std::size_t start = 0;
  while (true) {
    const std::size_t comma = line.find(',', start);
    if (comma == std::string_view::npos) {
      out.push_back(line.substr(start));
      return;
    }
    out.push_back(line.substr(start, comma - start));
    start = comma + 1;
  }
}

namespace {
template <typename T>
bool parse_number(std::string_view field, T& value) {
  if (field.empty()) return false;
  const char* first = field.data();
  const char* last = field.data() + field.size();
  if (*first == '+') ++first;  // from_chars rejects a leading '+', writers may emit one
  const auto [ptr, ec] = std::from_chars(first, last, value);
  return ec == std::errc() && ptr == last;
}
}  // namespace

bool parse(std::string_view field, uint64_t& value) {
  if (!field.empty() && field.front() == '-') return false;
  return parse_number(field, value);
}
bool parse(std::string_view field, int64_t& value) { return parse_number(field, value); }
bool parse(std::string_view field, double& value) { return parse_number(field, value); }

std::string read_text(const std::filesystem::path& file, std::string_view what) {
  std::string text = read_file(file, what);
  constexpr std::string_view kBom = "\xEF\xBB\xBF";
  if (std::string_view(text).starts_with(kBom)) text.erase(0, kBom.size());
  return text;
}

std::string where(const std::filesystem::path& file, std::size_t line) {
  return file.string() + ":" + std::to_string(line);
}

}  // namespace hmc::drivers::csv
