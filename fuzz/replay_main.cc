// A main() for the fuzz targets without libFuzzer, so that a gcc build runs them in ctest: every
// file of the given corpus folders once, then a fixed number of mutants of them drawn from a
// seeded generator (bit and byte changes, inserted tokens that parsers find hard, cut, copied
// and spliced ranges). Deterministic: the same seed and corpus run the same inputs. It has no
// coverage feedback, so it is a regression and smoke run; tools/fuzz.sh does the real fuzzing.
// A finding ends the process (an uncaught exception, a sanitizer report under debug-asan, a
// crash); the input that was running is written first to the --artifact file.
//
//   fuzz_NAME_replay [--mutants N] [--seed S] [--max-len L] [--artifact FILE] CORPUS_DIR|FILE...
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <iterator>
#include <random>
#include <string>
#include <string_view>
#include <vector>

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size);

namespace {

using Bytes = std::vector<uint8_t>;

// Tokens that have broken parsers here before or commonly do: numbers at the limits, YAML and
// CSV structure, separators, a NUL, a BOM.
constexpr std::string_view kTokens[] = {
    "0",
    "-1",
    "nan",
    "inf",
    "-inf",
    "1e308",
    "1e-320",
    "1e31",
    "4294967296",
    "9223372036854775808",
    "-9223372036854775809",
    ":",
    ": ",
    "\n",
    "- ",
    "{",
    "}",
    "[",
    "]",
    "\"",
    "'",
    ",",
    "\t",
    std::string_view("\0", 1),
    "~",
    "&a ",
    "*a",
    "!!binary ",
    "\xef\xbb\xbf",
    "#",
    "\r\n",
    "  ",
    "null",
    "true",
    ".",
    "e",
    "-",
    "0x",
    "%",
};

struct Options {
  long mutants = 2000;
  uint64_t seed = 1;
  std::size_t max_len = 65536;
  std::string artifact;
  std::vector<std::filesystem::path> inputs;
};

Bytes read_bytes(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  return Bytes(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

std::size_t pick(std::mt19937_64& rng, std::size_t n) {
  return n == 0 ? 0 : std::uniform_int_distribution<std::size_t>(0, n - 1)(rng);
}

// One edit of `b`; `other` is another corpus input for splicing.
void mutate_once(std::mt19937_64& rng, const Bytes& other, Bytes& b) {
  switch (pick(rng, 8)) {
    case 0:  // flip a bit
      if (!b.empty()) b[pick(rng, b.size())] ^= static_cast<uint8_t>(1u << pick(rng, 8));
      break;
    case 1:  // set a byte
      if (!b.empty()) b[pick(rng, b.size())] = static_cast<uint8_t>(pick(rng, 256));
      break;
    case 2: {  // insert a token
      const std::string_view t = kTokens[pick(rng, std::size(kTokens))];
      b.insert(b.begin() + static_cast<std::ptrdiff_t>(pick(rng, b.size() + 1)), t.begin(),
               t.end());
      break;
    }
    case 3: {  // replace the digits run at a random place by a token
      if (b.empty()) break;
      std::size_t at = pick(rng, b.size());
      std::size_t end = at;
      while (end < b.size() && (std::isdigit(b[end]) || b[end] == '.' || b[end] == '-')) ++end;
      const std::string_view t = kTokens[pick(rng, 10)];
      b.erase(b.begin() + static_cast<std::ptrdiff_t>(at),
              b.begin() + static_cast<std::ptrdiff_t>(end));
      b.insert(b.begin() + static_cast<std::ptrdiff_t>(at), t.begin(), t.end());
      break;
    }
    case 4: {  // erase a range
      if (b.empty()) break;
      const std::size_t at = pick(rng, b.size());
      const std::size_t n = 1 + pick(rng, std::min<std::size_t>(b.size() - at, 64));
      b.erase(b.begin() + static_cast<std::ptrdiff_t>(at),
              b.begin() + static_cast<std::ptrdiff_t>(at + n));
      break;
    }
    case 5: {  // copy a range elsewhere
      if (b.empty()) break;
      const std::size_t at = pick(rng, b.size());
      const std::size_t n = 1 + pick(rng, std::min<std::size_t>(b.size() - at, 256));
      const Bytes chunk(b.begin() + static_cast<std::ptrdiff_t>(at),
                        b.begin() + static_cast<std::ptrdiff_t>(at + n));
      b.insert(b.begin() + static_cast<std::ptrdiff_t>(pick(rng, b.size() + 1)), chunk.begin(),
               chunk.end());
      break;
    }
    case 6: {  // splice: this input's head, the other's tail
      const std::size_t head = pick(rng, b.size() + 1);
      const std::size_t tail = pick(rng, other.size() + 1);
      b.resize(head);
      b.insert(b.end(), other.begin() + static_cast<std::ptrdiff_t>(tail), other.end());
      break;
    }
    default:  // cut
      b.resize(pick(rng, b.size() + 1));
      break;
  }
}

void run_one(const Options& options, const Bytes& input) {
  if (!options.artifact.empty()) {
    std::ofstream out(options.artifact, std::ios::binary | std::ios::trunc);
    out.write(reinterpret_cast<const char*>(input.data()),
              static_cast<std::streamsize>(input.size()));
  }
  LLVMFuzzerTestOneInput(input.data(), input.size());
}

int usage(const char* argv0, const std::string& why) {
  std::cerr << argv0 << ": " << why << "\nusage: " << argv0
            << " [--mutants N] [--seed S] [--max-len L] [--artifact FILE] CORPUS_DIR|FILE...\n";
  return 2;
}

}  // namespace

int main(int argc, char** argv) {
  Options options;
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    const bool has_value = i + 1 < argc;
    try {
      if (arg == "--mutants" && has_value) {
        options.mutants = std::stol(argv[++i]);
      } else if (arg == "--seed" && has_value) {
        options.seed = std::stoull(argv[++i]);
      } else if (arg == "--max-len" && has_value) {
        options.max_len = std::stoul(argv[++i]);
      } else if (arg == "--artifact" && has_value) {
        options.artifact = argv[++i];
      } else if (arg.starts_with("--")) {
        return usage(argv[0], "unknown option or missing value: " + arg);
      } else {
        options.inputs.emplace_back(arg);
      }
    } catch (const std::exception&) {
      return usage(argv[0], "not a number after " + arg);
    }
  }
  std::vector<std::filesystem::path> files;
  for (const auto& input : options.inputs) {
    std::error_code error;
    if (std::filesystem::is_directory(input, error)) {
      for (const auto& entry : std::filesystem::directory_iterator(input)) {
        if (entry.is_regular_file()) files.push_back(entry.path());
      }
    } else if (std::filesystem::is_regular_file(input, error)) {
      files.push_back(input);
    } else {
      return usage(argv[0], "no such corpus folder or file: " + input.string());
    }
  }
  if (files.empty()) return usage(argv[0], "the corpus is empty");
  std::sort(files.begin(), files.end());  // directory order is not deterministic

  std::vector<Bytes> corpus;
  for (const auto& file : files) {
    corpus.push_back(read_bytes(file));
    run_one(options, corpus.back());
  }
  std::mt19937_64 rng(options.seed);
  Bytes mutant;
  for (long m = 0; m < options.mutants; ++m) {
    // Half the mutants start again from a corpus input, half keep editing the last mutant.
    if (m == 0 || pick(rng, 2) == 0) mutant = corpus[pick(rng, corpus.size())];
    const Bytes& other = corpus[pick(rng, corpus.size())];
    const std::size_t edits = 1 + pick(rng, 4);
    for (std::size_t e = 0; e < edits; ++e) mutate_once(rng, other, mutant);
    if (mutant.size() > options.max_len) mutant.resize(options.max_len);
    run_one(options, mutant);
  }
  // The targets' temp files (fuzz_util.h write_temp) are this process's own.
  const std::string temp_prefix = "hmc-fuzz-" + std::to_string(::getpid()) + "-";
  std::error_code error;
  for (const auto& entry : std::filesystem::directory_iterator("/tmp", error)) {
    if (entry.path().filename().string().starts_with(temp_prefix)) {
      std::filesystem::remove(entry.path(), error);
    }
  }
  std::cout << argv[0] << ": " << corpus.size() << " corpus inputs and " << options.mutants
            << " mutants (seed " << options.seed << ") ran without a finding\n";
  return 0;
}
