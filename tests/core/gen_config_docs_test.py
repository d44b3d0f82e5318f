#!/usr/bin/python3
"""tools/gen-config-docs.py on small headers: which doc line each serialized key gets.

    /usr/bin/python3 tests/core/gen_config_docs_test.py tools/gen-config-docs.py
"""
import os
import re
import subprocess
import sys
import tempfile
import textwrap
import unittest

GENERATOR = None

HEADER = textwrap.dedent("""\
    // A file comment.
    #pragma once
    #include <array>

    namespace demo::part {

    enum class Kind { kA, kB };

    /// Settings of the inner part.
    struct InnerConfig {
      /// Gain of the loop, 1/s.
      double gain = 2.0;
      /// Distance range, m.
      double min_m = 0.5;
      double max_m = 5.0;
      int count = 3;  ///< How many, count.
      /// A doc over a blank line is no doc.

      int orphan = 1;
      /// Helper, not a field.
      double twice() const { return 2 * gain; }
      int after_function = 0;
      // A plain comment.
      int plain = 0;
      std::array<double, 3> xyz{1.0, 2.0, 3.0};

      template <typename Archive>
      void serialize(Archive& a) {
        a("gain", gain, config::Range{0.0, 1.0});
        a("min_m", min_m);
        a("max_m", max_m);
        a("count", count);
        a("orphan", orphan);
        a("after_function", after_function);
        a("plain", plain);
        a("xyz", xyz);
      }
    };

    struct Unused {
      /// Never reached from the root.
      int x = 0;
      template <typename Archive>
      void serialize(Archive& a) { a("x", x); }
    };

    }  // namespace demo::part

    namespace demo {

    struct RootConfig {
      /// Kind of thing: a or b.
      part::Kind kind = part::Kind::kA;
      /// The inner part's own doc.
      part::InnerConfig inner;

      part::InnerConfig other;
      std::vector<std::string> names{"a", "b"};

      template <typename A>
      void serialize(A& ar) {
        ar("kind", kind, kKindNames);
        ar("3d", inner);
        ar("other", other);
        ar("names", names);
      }
    };

    }  // namespace demo
    """)


def generate(header_text):
    with tempfile.TemporaryDirectory() as tmp:
        src = os.path.join(tmp, "src")
        os.makedirs(os.path.join(src, "demo"))
        with open(os.path.join(src, "demo", "demo.h"), "w") as f:
            f.write(header_text)
        out = os.path.join(tmp, "out", "docs.cc")
        subprocess.run([sys.executable, GENERATOR, "--src", src, "--root", "demo::RootConfig",
                        "--include", "demo/demo.h", "--function", "demo::docs", "--out", out],
                       check=True)
        with open(out) as f:
            return f.read()


def entries(generated):
    """{struct: {key: doc}} from the generated C++."""
    table = {}
    current = None
    for line in generated.splitlines():
        m = re.match(r'\s*\{typeid\(::([\w:]+)\), "([^"]*)", "([^"]*)", "((?:\\.|[^"\\])*)",',
                     line)
        if m:
            current = table.setdefault(m.group(1), {"__header__": m.group(3),
                                                    "__doc__": m.group(4)})
            continue
        m = re.match(r'\s*\{"([^"]*)", "((?:\\.|[^"\\])*)"\},', line)
        if m and current is not None:
            current[m.group(1)] = m.group(2)
    return table


class Generator(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.generated = generate(HEADER)
        cls.table = entries(cls.generated)

    def test_only_the_structs_reachable_from_the_root(self):
        self.assertEqual(sorted(self.table), ["demo::RootConfig", "demo::part::InnerConfig"])
        self.assertEqual(self.table["demo::part::InnerConfig"]["__header__"], "src/demo/demo.h")
        self.assertIn('#include "demo/demo.h"', self.generated)
        self.assertIn("const ::hmc::config::DocTable& docs()", self.generated)

    def test_a_key_takes_the_doc_of_the_field_it_names(self):
        inner = self.table["demo::part::InnerConfig"]
        self.assertEqual(inner["gain"], "Gain of the loop, 1/s.")
        self.assertEqual(inner["count"], "How many, count.")  # a trailing ///<
        root = self.table["demo::RootConfig"]
        self.assertEqual(root["kind"], "Kind of thing: a or b.")
        self.assertEqual(root["3d"], "The inner part's own doc.")  # key 3d, field inner

    def test_a_group_of_the_same_type_shares_a_doc(self):
        inner = self.table["demo::part::InnerConfig"]
        self.assertEqual(inner["min_m"], "Distance range, m.")
        self.assertEqual(inner["max_m"], "Distance range, m.")

    def test_no_doc_across_a_blank_line_a_function_or_a_plain_comment(self):
        inner = self.table["demo::part::InnerConfig"]
        self.assertEqual(inner["orphan"], "")
        self.assertEqual(inner["after_function"], "")
        self.assertEqual(inner["plain"], "")
        self.assertEqual(inner["xyz"], "")  # the field above is `int plain`, of another type

    def test_a_section_without_its_own_doc_takes_its_structs(self):
        self.assertEqual(self.table["demo::RootConfig"]["other"], "Settings of the inner part.")
        self.assertEqual(self.table["demo::part::InnerConfig"]["__doc__"],
                         "Settings of the inner part.")
        self.assertEqual(self.table["demo::RootConfig"]["names"], "")

    def test_quotes_and_backslashes_are_escaped(self):
        text = HEADER.replace("Gain of the loop, 1/s.", 'Gain "g" \\ ratio, 1/s.')
        inner = entries(generate(text))["demo::part::InnerConfig"]
        self.assertEqual(inner["gain"], 'Gain \\"g\\" \\\\ ratio, 1/s.')

    def test_a_missing_root_is_an_error(self):
        with self.assertRaises(subprocess.CalledProcessError):
            generate(HEADER.replace("struct RootConfig", "struct OtherRoot"))


if __name__ == "__main__":
    GENERATOR = sys.argv.pop(1)
    unittest.main()
