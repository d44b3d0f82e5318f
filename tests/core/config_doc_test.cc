#include "core/config_doc.h"

#include <gtest/gtest.h>

#include <cstdint>
#include <limits>
#include <optional>
#include <string>
#include <vector>

namespace hmc::config {
namespace {

enum class Mode { kFast, kSlow };
constexpr std::array<EnumName<Mode>, 2> kModeNames{{{"fast", Mode::kFast}, {"slow", Mode::kSlow}}};

struct Empty {
  template <typename A>
  void serialize(A&) {}
};

struct Inner {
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
  std::array<double, 3> offset{0.1, 0.2, 0.3};
  std::optional<double> limit;
  std::uint64_t seed = 1;
  Inner inner;
  Empty nothing;
  template <typename A>
  void serialize(A& a) {
    a("particles", particles, Range{1, 1e6});
    a("enabled", enabled);
    a("name", name);
    a("mode", mode, kModeNames);
    a("offset", offset);
    a("limit", limit);
    a("seed", seed);
    a("inner", inner);
    a("nothing", nothing);
  }
};

// What tools/gen-config-docs.py writes for these structs (by hand here: the test is of the
// describer and the formats, not of the generator). "name" and Inner's "weights" have no doc.
const DocTable& docs() {
  static const DocTable table{
      {typeid(Outer),
       "Outer",
       "tests/core/config_doc_test.cc",
       "The outer struct.",
       {{"particles", "Particles per layer, count."},
        {"enabled", "Whether it runs."},
        {"mode", "How fast."},
        {"offset", "Offset, m."},
        {"limit", "Optional limit, m."},
        {"seed", "Seed, unitless."},
        {"inner", "The inner part."},
        {"nothing", "A section without keys."}}},
      {typeid(Inner), "Inner", "tests/core/config_doc_test.cc", "", {{"gain", "Gain | ratio."}}},
  };
  return table;
}

TEST(ConfigDoc, DescribesEveryKeyInSerializeOrder) {
  const std::vector<KeyInfo> keys = describe(Outer{}, docs());
  std::vector<std::string> paths;
  for (const KeyInfo& k : keys) paths.push_back(k.path);
  EXPECT_EQ(paths,
            (std::vector<std::string>{"particles", "enabled", "name", "mode", "offset", "limit",
                                      "seed", "inner", "inner.gain", "inner.weights", "nothing"}));
  EXPECT_EQ(find_key(keys, "particles").type, "int");
  EXPECT_EQ(find_key(keys, "particles").value, "400");
  EXPECT_EQ(find_key(keys, "particles").range, "[1, 1000000]");
  EXPECT_EQ(find_key(keys, "particles").doc, "Particles per layer, count.");
  EXPECT_EQ(find_key(keys, "enabled").value, "true");
  EXPECT_EQ(find_key(keys, "mode").type, "enum");
  EXPECT_EQ(find_key(keys, "mode").value, "fast");
  EXPECT_EQ(find_key(keys, "mode").names, (std::vector<std::string>{"fast", "slow"}));
  EXPECT_EQ(find_key(keys, "offset").type, "float[3]");
  EXPECT_EQ(find_key(keys, "offset").value, "[0.1, 0.2, 0.3]");
  EXPECT_EQ(find_key(keys, "limit").type, "float or null");
  EXPECT_EQ(find_key(keys, "limit").value, "null");
  EXPECT_TRUE(find_key(keys, "inner").section);
  EXPECT_EQ(find_key(keys, "inner").struct_name, "Inner");
  EXPECT_EQ(find_key(keys, "inner.gain").depth, 1);
  EXPECT_EQ(find_key(keys, "inner.gain").range, "[0.0, 10.0]");
  EXPECT_EQ(find_key(keys, "inner.weights").type, "list of float");
}

TEST(ConfigDoc, ListsTheKeysWithoutADocLine) {
  EXPECT_EQ(undocumented(describe(Outer{}, docs())),
            (std::vector<std::string>{"name", "inner.weights"}));
}

TEST(ConfigDoc, NumbersReadBackExactly) {
  for (const double d : {0.1, 0.1 + 0.2, 1.0 / 3.0, 1e-7, 12345678.9, -0.0, 3.0, 1e300,
                         std::numeric_limits<double>::denorm_min()}) {
    const std::string text = yaml_value(d);
    EXPECT_NE(text.find_first_of(".e"), std::string::npos) << text;  // reads as a float
    EXPECT_EQ(YAML::Load(text).as<double>(), d) << text;
  }
  EXPECT_EQ(yaml_value(0.05), "0.05");
  EXPECT_EQ(yaml_value(2.0), "2.0");
  EXPECT_EQ(yaml_value(0.0008), "0.0008");
  EXPECT_EQ(yaml_value(1e6), "1000000.0");
  EXPECT_EQ(yaml_value(-1e9), "-1e+09");
  EXPECT_EQ(yaml_value(std::string()), "\"\"");
}

TEST(ConfigDoc, YamlLoadsBackToTheSameValues) {
  Outer o;
  o.particles = 123;
  o.enabled = false;
  o.name = "a: b # not a comment";
  o.mode = Mode::kSlow;
  o.offset = {0.1 + 0.2, -1e-9, 7.0};
  o.limit = 2.5;
  o.seed = 18446744073709551615ull;
  o.inner.gain = 1.0 / 3.0;
  o.inner.weights.clear();
  const std::string yaml = format_yaml(describe(o, docs()), {"title"});
  const Outer back = load_string<Outer>(yaml, "printed");
  EXPECT_EQ(dump(back), dump(o)) << yaml;
  EXPECT_EQ(back.name, o.name);
  EXPECT_EQ(back.offset[0], o.offset[0]);
  EXPECT_EQ(back.inner.gain, o.inner.gain);
  EXPECT_TRUE(back.inner.weights.empty());
  // And the printed text of what was read back is the same text.
  EXPECT_EQ(format_yaml(describe(back, docs()), {"title"}), yaml);
}

TEST(ConfigDoc, YamlCommentsCarryTheDocAndWhatIsAllowed) {
  const std::string yaml = format_yaml(describe(Outer{}, docs()), {"a title"});
  EXPECT_EQ(yaml.rfind("# a title\n", 0), 0u) << yaml;
  EXPECT_NE(yaml.find("# Particles per layer, count.\nparticles: 400  # range [1, 1000000]\n"),
            std::string::npos)
      << yaml;
  EXPECT_NE(yaml.find("mode: fast  # one of: fast, slow\n"), std::string::npos) << yaml;
  EXPECT_NE(yaml.find("# The inner part.\ninner:\n  # Gain | ratio.\n  gain: 1.5  # range"),
            std::string::npos)
      << yaml;
  // A section without keys is an empty map, which the loader accepts (null it does not).
  EXPECT_NE(yaml.find("nothing: {}\n"), std::string::npos) << yaml;
}

TEST(ConfigDoc, LongDocLinesWrapInsideTheWidth) {
  Outer o;
  DocTable table = docs();
  const std::string long_doc(30, 'x');
  std::string doc;
  for (int i = 0; i < 10; ++i) doc += long_doc + " ";
  table[1].keys[0].doc = doc;
  const std::string yaml = format_yaml(describe(o, table), {});
  std::size_t start = 0;
  int comment_lines = 0;
  while (start < yaml.size()) {
    const std::size_t end = yaml.find('\n', start);
    const std::string line = yaml.substr(start, end - start);
    EXPECT_LE(line.size(), 100u) << line;
    if (line.find("# xxx") != std::string::npos) ++comment_lines;
    start = end + 1;
  }
  EXPECT_GE(comment_lines, 3);
}

TEST(ConfigDoc, MarkdownHasATableRowPerKey) {
  const std::string md =
      format_markdown(describe(Outer{}, docs()), "Reference", "Intro text.", "default");
  EXPECT_EQ(md.rfind("# Reference\n\nIntro text.\n", 0), 0u) << md;
  EXPECT_NE(md.find("| `particles` | int | `400` | [1, 1000000] | Particles per layer, count. |"),
            std::string::npos)
      << md;
  EXPECT_NE(md.find("| `mode` | enum | `fast` | `fast`, `slow` | How fast. |"), std::string::npos)
      << md;
  EXPECT_NE(md.find("## Top-level keys\n"), std::string::npos) << md;
  EXPECT_NE(md.find("## inner\n\nThe inner part.\n"), std::string::npos) << md;
  EXPECT_NE(md.find("| [`inner`](#inner) | The inner part. | `Inner` |"), std::string::npos) << md;
  // A pipe in a doc line does not split the cell.
  EXPECT_NE(md.find("| `inner.gain` | float | `1.5` | [0.0, 10.0] | Gain \\| ratio. |"),
            std::string::npos)
      << md;
  EXPECT_EQ(md.back(), '\n');
  EXPECT_NE(md.substr(md.size() - 2), "\n\n");
}

}  // namespace
}  // namespace hmc::config
