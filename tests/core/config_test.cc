#include "core/config.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>

namespace hmc::config {
namespace {

enum class Mode { kFast, kSlow };
constexpr std::array<EnumName<Mode>, 2> kModeNames{{{"fast", Mode::kFast}, {"slow", Mode::kSlow}}};

struct Inner {
  /// Gain, unitless.
  double gain = 1.5;
  std::vector<double> weights{1.0, 2.0};
  template <typename A>
  void serialize(A& a) {
    a("gain", gain, Range{0.0, 10.0});
    a("weights", weights, Range{0.0, 100.0});
  }
};

struct Outer {
  int particles = 400;
  bool enabled = true;
  std::string name = "default";
  Mode mode = Mode::kFast;
  std::array<double, 3> offset{0.0, 0.0, 0.0};
  Inner inner;
  template <typename A>
  void serialize(A& a) {
    a("particles", particles, Range{1, 100000});
    a("enabled", enabled);
    a("name", name);
    a("mode", mode, kModeNames);
    a("offset", offset);
    a("inner", inner);
  }
  void validate() const {
    if (name.empty()) throw ConfigError("name must not be empty");
  }
};

std::string error_of(const std::string& yaml) {
  try {
    load_string<Outer>(yaml, "test.yaml");
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}

TEST(Config, DefaultsWhenEmpty) {
  const Outer o = load_string<Outer>("{}");
  EXPECT_EQ(o.particles, 400);
  EXPECT_DOUBLE_EQ(o.inner.gain, 1.5);
}

TEST(Config, ReadsEveryType) {
  const Outer o = load_string<Outer>(
      "particles: 1000\nenabled: false\nname: x\nmode: slow\noffset: [1, 2, 3]\n"
      "inner: {gain: 2.5, weights: [3]}\n");
  EXPECT_EQ(o.particles, 1000);
  EXPECT_FALSE(o.enabled);
  EXPECT_EQ(o.name, "x");
  EXPECT_EQ(o.mode, Mode::kSlow);
  EXPECT_DOUBLE_EQ(o.offset[2], 3.0);
  EXPECT_DOUBLE_EQ(o.inner.gain, 2.5);
  ASSERT_EQ(o.inner.weights.size(), 1u);
}

TEST(Config, UnknownKeyNamesPathFileAndAllowed) {
  const std::string e = error_of("inner:\n  gian: 2\n");
  EXPECT_NE(e.find("test.yaml"), std::string::npos) << e;
  EXPECT_NE(e.find("'inner.gian'"), std::string::npos) << e;
  EXPECT_NE(e.find("line 2"), std::string::npos) << e;
  EXPECT_NE(e.find("gain"), std::string::npos) << e;
}

TEST(Config, WrongTypeIsAnError) {
  EXPECT_NE(error_of("particles: many").find("must be an integer"), std::string::npos);
  EXPECT_NE(error_of("particles: 2.5").find("must be an integer"), std::string::npos);
  EXPECT_NE(error_of("enabled: maybe").find("true or false"), std::string::npos);
  EXPECT_NE(error_of("offset: [1, 2]").find("exactly 3"), std::string::npos);
  EXPECT_NE(error_of("inner: 3").find("must be a map"), std::string::npos);
}

TEST(Config, OutOfRangeNamesRange) {
  const std::string e = error_of("particles: 0");
  EXPECT_NE(e.find("'particles'"), std::string::npos) << e;
  EXPECT_NE(e.find("[1, 100000]"), std::string::npos) << e;
  EXPECT_NE(error_of("inner: {weights: [1, -1]}").find("out of range"), std::string::npos);
}

TEST(Config, EnumListsAllowedNames) {
  const std::string e = error_of("mode: medium");
  EXPECT_NE(e.find("fast, slow"), std::string::npos) << e;
}

TEST(Config, ValidateMessageNamesFile) {
  const std::string e = error_of("name: ''");
  EXPECT_NE(e.find("test.yaml"), std::string::npos) << e;
  EXPECT_NE(e.find("name must not be empty"), std::string::npos) << e;
}

TEST(Config, OverridesApplyAndUnknownOverrideIsNamed) {
  const auto dir = std::filesystem::temp_directory_path() / "hmc_config_test";
  std::filesystem::create_directories(dir);
  const auto file = dir / "c.yaml";
  std::ofstream(file) << "particles: 10\ninner: {gain: 3}\n";
  const Outer o = load<Outer>(file, {"particles=20", "inner.weights=[5, 6, 7]", "mode=slow"});
  EXPECT_EQ(o.particles, 20);
  EXPECT_DOUBLE_EQ(o.inner.gain, 3.0);
  EXPECT_EQ(o.inner.weights.size(), 3u);
  EXPECT_EQ(o.mode, Mode::kSlow);
  try {
    load<Outer>(file, {"inner.gainz=1"});
    FAIL() << "expected an error";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("--set"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("inner.gainz"), std::string::npos) << e.what();
  }
  EXPECT_THROW(load<Outer>(file, {"novalue"}), ConfigError);
  EXPECT_THROW(load<Outer>(dir / "missing.yaml"), ConfigError);
}

// Found by fuzz/fuzz_config.cc: a key that is a map or a list threw YAML::TypedBadConversion.
TEST(Config, KeyThatIsAMapOrListIsNamed) {
  const std::string nested = error_of("inner:\n  gain: 2\n  ? level: info\n");
  EXPECT_NE(nested.find("key 'inner' (line 3) holds a key that is a list or map"),
            std::string::npos)
      << nested;
  const std::string top = error_of("particles: 5\n[a, b]: 1\n");
  EXPECT_NE(top.find("key '<top level>' (line 2) holds a key that is a list or map"),
            std::string::npos)
      << top;
}

// Found by fuzz/fuzz_config.cc: --set on a config whose top level is a scalar or a list threw
// YAML::BadSubscript (not a ConfigError), which ended the tools with abort().
TEST(Config, OverrideOnAConfigThatIsNotAMapIsNamed) {
  const auto dir = std::filesystem::temp_directory_path() / "hmc_config_test";
  std::filesystem::create_directories(dir);
  for (const char* text : {"just words\n", "[1, 2]\n", "- a\n- b\n"}) {
    const auto file = dir / "notmap.yaml";
    std::ofstream(file) << text;
    for (const char* set : {"particles=20", "inner.gain=2"}) {
      try {
        load<Outer>(file, {set});
        ADD_FAILURE() << "loaded " << text;
      } catch (const ConfigError& e) {
        EXPECT_NE(std::string(e.what()).find("the config's top level is not a map of keys"),
                  std::string::npos)
            << e.what();
      }
    }
    YAML::Node root = YAML::Load(text);
    EXPECT_THROW(apply_overrides(root, {"particles=20"}), ConfigError) << text;
  }
}

// yaml-cpp keeps the first of two equal keys: a second `inner:` block was dropped silently.
TEST(Config, KeyGivenTwiceInOneMapIsNamedWithItsLine) {
  const std::string e = error_of("particles: 5\ninner:\n  gain: 2\nname: x\ninner:\n  gain: 3\n");
  EXPECT_NE(e.find("test.yaml: line 5: key 'inner' appears twice"), std::string::npos) << e;
  EXPECT_NE(error_of("inner: {gain: 2, gain: 3}").find("key 'gain' appears twice"),
            std::string::npos);
  EXPECT_EQ(error_of("inner: {gain: 2}\nname: x\n"), "");
}

// Deeper than yaml-cpp's recursion limit: its own message was "bad file".
TEST(Config, NestingDeeperThanTheParserTakesSaysSo) {
  const std::string e = error_of(std::string(5000, '['));
  EXPECT_NE(e.find("test.yaml"), std::string::npos) << e;
  EXPECT_NE(e.find("nested more than"), std::string::npos) << e;
  EXPECT_EQ(e.find("bad file"), std::string::npos) << e;
}

// A directory given as the config file: std::ifstream opened it and yaml-cpp's first read threw
// std::ios_base::failure ("basic_filebuf::underflow error"), which ended tools with abort().
TEST(Config, ConfigThatIsADirectoryIsNamed) {
  const std::filesystem::path dir =
      std::filesystem::temp_directory_path() / ("hmc_config_dir_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  try {
    load<Outer>(dir);
    ADD_FAILURE() << "loaded a directory";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find(dir.string() + ": YAML file is a directory"),
              std::string::npos)
        << e.what();
  }
  std::filesystem::remove_all(dir);
  try {
    load<Outer>(dir / "missing.yaml");
    ADD_FAILURE() << "loaded a missing file";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("missing.yaml: YAML file cannot be opened: No such file"),
              std::string::npos)
        << e.what();
  }
}

TEST(Config, DumpRoundTrips) {
  Outer o;
  o.particles = 77;
  o.mode = Mode::kSlow;
  o.inner.weights = {9.0, 8.0, 7.0};
  const Outer back = load_string<Outer>(dump(o));
  EXPECT_EQ(back.particles, 77);
  EXPECT_EQ(back.mode, Mode::kSlow);
  EXPECT_EQ(back.inner.weights, o.inner.weights);
}

}  // namespace
}  // namespace hmc::config
