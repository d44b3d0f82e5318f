// Runs a program of the build (a tool) as a user would, for tests of its exit codes and
// messages.
#pragma once

#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

namespace hmc::test_support {

struct ToolOutput {
  int exit_code = -1;  ///< -1 when the program did not exit (a signal)
  std::string out;
  std::string err;
};

inline std::string slurp(const std::filesystem::path& file) {
  std::ifstream in(file);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

/// Runs `program` with `args` (each quoted; none may hold a single quote), stdin from
/// /dev/null, stdout and stderr captured through files in `scratch` (named by this process).
inline ToolOutput run_tool(const std::string& program, const std::vector<std::string>& args,
                           const std::filesystem::path& scratch) {
  std::filesystem::create_directories(scratch);
  const std::string pid = std::to_string(::getpid());
  const std::filesystem::path out_file = scratch / ("stdout" + pid + ".txt");
  const std::filesystem::path err_file = scratch / ("stderr" + pid + ".txt");
  std::string cmd = program;
  for (const std::string& a : args) cmd += " '" + a + "'";
  cmd += " < /dev/null > " + out_file.string() + " 2> " + err_file.string();
  const int status = std::system(cmd.c_str());
  ToolOutput r;
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.out = slurp(out_file);
  r.err = slurp(err_file);
  return r;
}

}  // namespace hmc::test_support
