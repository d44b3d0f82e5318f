// Files the user names, with messages that name them and say why they cannot be used. A
// std::ifstream opened on a directory succeeds and then throws std::ios_base::failure
// ("basic_filebuf::underflow error") from the first read, naming nothing; every reader of a
// user-named file goes through read_file() instead. An output written only at the end of a run
// (a trace, a video opened at the first frame) is checked with check_writable() at its start.
#pragma once

#include <filesystem>
#include <string>
#include <string_view>

namespace hmc {

/// The bytes of `file`. Throws std::runtime_error "<file>: <what> <why>; <what to do>" when it
/// does not exist, is a directory or a device, or cannot be read (permissions, I/O error).
/// A pipe is read to its end. `what` names the file's role, e.g. "config file"; a `hint` is
/// added in parentheses to every message (where such files come from).
std::string read_file(const std::filesystem::path& file, std::string_view what,
                      std::string_view hint = {});

/// Creates `file` (truncating it) and closes it again. Throws std::runtime_error "<file>: cannot
/// write the <what>: <why>; <what to do>" when it cannot be created (no such directory, not
/// writable, a directory of that name).
void check_writable(const std::filesystem::path& file, std::string_view what);

}  // namespace hmc
