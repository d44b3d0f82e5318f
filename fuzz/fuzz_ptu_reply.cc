// The PTU-D46/E46 reply parser (drivers/ptu/ptu_protocol.h): pure functions that document no
// exceptions, so any exception is a finding. Each input line goes through parse_line and
// first_number; the whole input through strip_limit_tokens.
#include <string>
#include <string_view>

#include "drivers/ptu/ptu_protocol.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  namespace p = hmc::drivers::ptu_protocol;
  const std::string_view bytes(reinterpret_cast<const char*>(data), size);
  int pan = 0;
  int tilt = 0;
  (void)p::strip_limit_tokens(bytes, pan, tilt);
  std::size_t begin = 0;
  while (begin <= bytes.size()) {
    std::size_t end = bytes.find('\n', begin);
    if (end == std::string_view::npos) end = bytes.size();
    std::string_view line = bytes.substr(begin, end - begin);
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    const p::Reply reply = p::parse_line(line);
    (void)p::first_number(reply.text);
    (void)p::first_number(line);
    begin = end + 1;
  }
  return 0;
}
