#!/usr/bin/python3
"""The doc table of a config struct tree, from the structs' own `///` lines (build step).

    tools/gen-config-docs.py --src src --root hmc::pipeline::TrackerConfig \
        --include pipeline/tracker/tracker_config.h --function hmc::pipeline::tracker_config_docs \
        --out build/.../tracker_config_docs.cc

Reads every header under --src, finds the config structs (a struct with a `serialize` member)
and, for each key its `serialize` names (`a("key", field, ...)`), the `///` doc comment of that
field: the `///` lines right above it, or a trailing `///<`. A field right below a documented
field, with no blank line or comment between them, shares its doc (a group such as
`/// Distance range, m.` over `min_distance_m` and `max_distance_m`). A section (a field that is
itself a config struct) without a doc of its own takes its struct's doc.

Writes a C++ file defining `const hmc::config::DocTable& FUNCTION()` (core/config_doc.h) with
one entry per struct reachable from --root, keyed by typeid. A key without a doc is written
with an empty doc; the describe test (tests/pipeline/config_doc_test.cc) fails on it. Needs
only the Python standard library.
"""
import argparse
import os
import re
import sys

# ---------------------------------------------------------------------------------------------
# A small C++ lexer: identifiers, numbers, strings, punctuation, and comments with their lines.

TOKEN_RE = re.compile(
    r"""
    (?P<doc_trailing>///<[^\n]*)
  | (?P<doc>///[^\n]*)
  | (?P<line_comment>//[^\n]*)
  | (?P<block_comment>/\*.*?\*/)
  | (?P<raw_string>R"(?P<delim>[^(\s]*)\(.*?\)(?P=delim)")
  | (?P<string>"(?:\\.|[^"\\\n])*")
  | (?P<char>'(?:\\.|[^'\\\n])*')
  | (?P<preprocessor>^[ \t]*\#(?:\\\n|[^\n])*)
  | (?P<ident>[A-Za-z_]\w*)
  | (?P<number>\.?\d(?:[\w.']|[eEpP][+-])*)
  | (?P<scope>::)
  | (?P<punct>[{}()\[\];,<>=:&*~.+\-/%!?|^])
  | (?P<newline>\n)
  | (?P<space>[ \t\r\f\v]+)
  """,
    re.VERBOSE | re.DOTALL | re.MULTILINE,
)


class Token:
    __slots__ = ("kind", "text", "line")

    def __init__(self, kind, text, line):
        self.kind = kind
        self.text = text
        self.line = line

    def __repr__(self):
        return f"{self.kind}:{self.text!r}@{self.line}"


def lex(text, path):
    tokens = []
    line = 1
    pos = 0
    while pos < len(text):
        m = TOKEN_RE.match(text, pos)
        if not m:
            raise SystemExit(f"{path}:{line}: gen-config-docs cannot read {text[pos:pos + 20]!r}")
        kind = m.lastgroup
        if kind == "delim":
            kind = "raw_string"
        s = m.group(0)
        if kind not in ("newline", "space", "preprocessor"):
            if kind == "raw_string":
                kind = "string"
            tokens.append(Token(kind, s, line))
        line += s.count("\n")
        pos = m.end()
    return tokens


# ---------------------------------------------------------------------------------------------
# The parse: scopes (namespaces, structs, other blocks), fields, docs, serialize bodies.


class Field:
    def __init__(self, name, type_text, first_line, last_line):
        self.name = name
        self.type_text = type_text
        self.doc = ""
        self.own_doc = False  # False: none, or shared from the field above (a doc group)
        self.first_line = first_line
        self.last_line = last_line


class Struct:
    def __init__(self, qualified, header, doc):
        self.qualified = qualified
        self.header = header
        self.doc = doc
        self.fields = {}
        self.keys = []  # (key, field expression) in serialize order
        self.has_serialize = False

    @property
    def name(self):
        return self.qualified.rsplit("::", 1)[-1]

    @property
    def namespace(self):
        return self.qualified.rsplit("::", 1)[0] if "::" in self.qualified else ""


def doc_text(lines):
    """One paragraph from `///` (or `///<`) comment lines."""
    parts = []
    for raw in lines:
        s = raw[3:]
        if s.startswith("<"):
            s = s[1:]
        parts.append(s.strip())
    return " ".join(p for p in parts if p).strip()


NOT_FIELDS = {"using", "typedef", "friend", "static_assert", "enum", "struct", "class", "template",
              "static", "operator", "union"}


def field_of(toks, end_line):
    """The data member a struct-level statement declares, or None (functions, aliases...)."""
    decl = []
    for t in toks:
        if t.text == "=":
            break
        decl.append(t)
    if not decl or decl[0].text in NOT_FIELDS or any(t.text in ("(", "~") for t in decl):
        return None
    if decl[-1].text == "]":  # an array declarator `name[N]`
        while decl and decl[-1].text != "[":
            decl.pop()
        decl = decl[:-1]
    if len(decl) < 2 or decl[-1].kind != "ident":
        return None
    return Field(decl[-1].text, type_of(decl[:-1]), toks[0].line, end_line)


def type_of(toks):
    """A type's tokens as written: `std::array<double, 3>`, `const char*`."""
    out = ""
    for k, t in enumerate(toks):
        word = t.kind in ("ident", "number")
        if k > 0 and word and (toks[k - 1].kind in ("ident", "number") or toks[k - 1].text == ","):
            out += " "
        out += t.text
    return out


class Parser:
    """Walks one header's tokens, recording the structs, their fields and serialize keys."""

    def __init__(self, rel, tokens, structs):
        self.rel = rel
        self.tokens = tokens
        self.structs = structs
        self.stack = []  # ("namespace", name) | ("struct", Struct) | ("block", statement)
        self.statement = []  # tokens of the statement being read at the current scope
        self.pending_doc = []  # `///` lines waiting for the declaration right below them
        self.pending_doc_line = 0
        self.last_field = None  # the previous field of the current struct (doc groups)

    def struct(self):
        return self.stack[-1][1] if self.stack and self.stack[-1][0] == "struct" else None

    def qualified(self, name):
        names = []
        for kind, value in self.stack:
            if kind == "namespace" and value:
                names.append(value)
            elif kind == "struct":
                names.append(value.name)
        return "::".join(names + [name])

    def doc_for(self, line):
        """The pending doc if it ends on the line above `line`."""
        if self.pending_doc and self.pending_doc_line == line - 1:
            return doc_text(self.pending_doc)
        return ""

    def reset(self):
        self.statement = []
        self.pending_doc = []
        self.last_field = None

    def run(self):
        tokens = self.tokens
        i = 0
        while i < len(tokens):
            t = tokens[i]
            top = self.stack[-1][0] if self.stack else None

            if top == "block":  # function bodies, initializers, enums: only nesting matters
                if t.text == "{":
                    self.stack.append(("block", []))
                elif t.text == "}":
                    self.close_block()
                i += 1
                continue

            if t.kind == "doc":
                if self.pending_doc and self.pending_doc_line != t.line - 1:
                    self.pending_doc = []
                self.pending_doc.append(t.text)
                self.pending_doc_line = t.line
            elif t.kind == "doc_trailing":
                f = self.last_field
                if self.struct() is not None and f is not None and f.last_line == t.line \
                        and not f.own_doc:
                    f.doc = doc_text([t.text])
                    f.own_doc = True
            elif t.kind in ("line_comment", "block_comment"):
                self.pending_doc = []
                self.last_field = None
            elif t.text == "namespace" and not self.statement:
                j = i + 1
                name = ""
                while j < len(tokens) and tokens[j].text not in ("{", ";", "="):
                    name += tokens[j].text
                    j += 1
                if j < len(tokens) and tokens[j].text == "{":
                    self.stack.append(("namespace", name))
                    self.reset()
                    i = j
                else:
                    self.statement.append(t)
            elif t.text in ("struct", "class") and not self.statement and \
                    i + 1 < len(tokens) and tokens[i + 1].kind == "ident" and \
                    self.opens_body(i + 2):
                j = self.opens_body(i + 2)
                s = Struct(self.qualified(tokens[i + 1].text), self.rel, self.doc_for(t.line))
                self.structs.append(s)
                self.stack.append(("struct", s))
                self.reset()
                i = j
            elif t.text == "{":
                self.index = i
                self.skip_to = None
                self.open_block()
                if self.skip_to is not None:  # serialize's body was read whole
                    i = self.skip_to
                    continue
            elif t.text == "}":
                if not self.stack:
                    raise SystemExit(f"{self.rel}:{t.line}: gen-config-docs: unbalanced braces")
                self.stack.pop()
                self.reset()
            elif t.text == ";":
                self.end_statement(t.line)
            elif t.text == ":" and len(self.statement) == 1 and \
                    self.statement[0].text in ("public", "private", "protected"):
                self.statement = []
            else:
                self.statement.append(t)
            i += 1

    def opens_body(self, j):
        """Index of the `{` of a struct definition starting its head at j, or 0."""
        while j < len(self.tokens) and self.tokens[j].text not in ("{", ";", "(", "=", ")"):
            j += 1
        return j if j < len(self.tokens) and self.tokens[j].text == "{" else 0

    def open_block(self):
        struct = self.struct()
        statement = self.statement
        names = [x.text for x in statement]
        if struct is not None and "serialize" in names:
            k = names.index("serialize")
            if k + 1 < len(names) and names[k + 1] == "(":
                params = [x for x in statement[k + 2:] if x.kind == "ident"]
                self.capture_serialize(struct, params[-1].text if params else "a")
                self.reset()
                return
        self.stack.append(("block", list(statement)))

    def close_block(self):
        _, opened_by = self.stack.pop()
        if self.stack and self.stack[-1][0] == "block":
            return
        # A block at struct, namespace or file level closed. A function body ends its
        # statement; an initializer `name{...}` or `name = {...}` does not (its `;` follows).
        is_function = any(x.text == "(" for x in opened_by) and not any(
            x.text == "=" for x in opened_by)
        if is_function:
            self.reset()

    def capture_serialize(self, struct, archive):
        """Reads serialize's body (the `{` is the current token) for its keys."""
        body = []
        depth = 1
        idx = self.index + 1
        while idx < len(self.tokens) and depth:
            x = self.tokens[idx]
            if x.text == "{":
                depth += 1
            elif x.text == "}":
                depth -= 1
            if depth:
                body.append(x)
            idx += 1
        struct.has_serialize = True
        struct.keys.extend(parse_keys(body, archive))
        self.skip_to = idx

    def end_statement(self, line):
        struct = self.struct()
        field = field_of(self.statement, line) if struct is not None and self.statement else None
        if field is not None:
            doc = self.doc_for(field.first_line)
            prev = self.last_field
            if doc:
                field.doc = doc
                field.own_doc = True
            elif prev is not None and prev.last_line == field.first_line - 1 and prev.doc and \
                    prev.type_text == field.type_text:
                field.doc = prev.doc  # a doc group: same type, right below, no comment between
            struct.fields[field.name] = field
            self.last_field = field
        else:
            self.last_field = None
        self.statement = []
        self.pending_doc = []


def parse_header(path, rel, structs):
    text = open(path, encoding="utf-8").read()
    if "serialize" not in text:
        return
    Parser(rel, lex(text, rel), structs).run()


def parse_keys(tokens, archive):
    """(key, field expression) for every `archive("key", expr, ...)` call."""
    keys = []
    i = 0
    while i + 3 < len(tokens):
        if tokens[i].text == archive and tokens[i + 1].text == "(" and \
                tokens[i + 2].kind == "string" and tokens[i + 3].text == ",":
            key = tokens[i + 2].text[1:-1]
            j = i + 4
            depth = 0
            expr = []
            while j < len(tokens):
                x = tokens[j]
                if x.text in ("(", "[", "{"):
                    depth += 1
                elif x.text in (")", "]", "}"):
                    if depth == 0:
                        break
                    depth -= 1
                elif x.text == "," and depth == 0:
                    break
                expr.append(x.text)
                j += 1
            keys.append((key, "".join(expr)))
            i = j
        else:
            i += 1
    return keys


# ---------------------------------------------------------------------------------------------
# Reachability from the root and the generated file.


def resolve(name, context_ns, by_name, by_qualified):
    """The struct a type name means from namespace `context_ns`, or None."""
    name = name.lstrip(":")
    if name in by_qualified:
        return by_qualified[name]
    parts = context_ns.split("::") if context_ns else []
    while True:
        candidate = "::".join(parts + [name])
        if candidate in by_qualified:
            return by_qualified[candidate]
        if not parts:
            break
        parts.pop()
    last = name.rsplit("::", 1)[-1]
    matches = by_name.get(last, [])
    return matches[0] if len(matches) == 1 else None


def type_names(type_text):
    """Candidate (possibly qualified) type names in a declaration's type."""
    return re.findall(r"(?:::)?[A-Za-z_]\w*(?:::[A-Za-z_]\w*)*", type_text)


def c_string(s):
    out = s.replace("\\", "\\\\").replace('"', '\\"')
    return '"' + out + '"'


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--src", required=True, help="the source tree (src/)")
    p.add_argument("--root", required=True, help="qualified name of the root config struct")
    p.add_argument("--include", required=True, help="header the generated file includes")
    p.add_argument("--function", required=True, help="qualified name of the table function")
    p.add_argument("--out", required=True, help="the C++ file written")
    args = p.parse_args()

    structs = []
    for dirpath, dirnames, filenames in os.walk(args.src):
        dirnames.sort()
        for f in sorted(filenames):
            if f.endswith(".h"):
                path = os.path.join(dirpath, f)
                parse_header(path, "src/" + os.path.relpath(path, args.src), structs)

    by_qualified = {s.qualified: s for s in structs}
    by_name = {}
    for s in structs:
        by_name.setdefault(s.name, []).append(s)

    root = by_qualified.get(args.root)
    if root is None or not root.has_serialize:
        raise SystemExit(f"gen-config-docs: no config struct {args.root} under {args.src}")

    order = []
    seen = set()

    def visit(s):
        if s.qualified in seen:
            return
        seen.add(s.qualified)
        order.append(s)
        for key, expr in s.keys:
            field = s.fields.get(expr)
            if field is None:
                continue
            for tn in type_names(field.type_text):
                child = resolve(tn, s.namespace, by_name, by_qualified)
                if child is not None and child.has_serialize:
                    visit(child)

    visit(root)

    ns, func = args.function.rsplit("::", 1)
    lines = [
        "// Generated by tools/gen-config-docs.py from the `///` lines of the config structs; do",
        "// not edit. The build writes it again whenever a header under src/ changes.",
        '#include "core/config_doc.h"',
        f'#include "{args.include}"',
        "",
        f"namespace {ns} {{",
        "",
        f"const ::hmc::config::DocTable& {func}() {{",
        "  static const ::hmc::config::DocTable table{",
    ]
    for s in order:
        lines.append(f"      {{typeid(::{s.qualified}), {c_string(s.qualified)}, "
                     f"{c_string(s.header)}, {c_string(s.doc)},")
        entries = []
        for key, expr in s.keys:
            field = s.fields.get(expr)
            doc = field.doc if field is not None and field.doc else ""
            if not doc and field is not None:
                # A section without its own doc takes its struct's.
                for tn in type_names(field.type_text):
                    child = resolve(tn, s.namespace, by_name, by_qualified)
                    if child is not None and child.has_serialize and child.doc:
                        doc = child.doc
                        break
            entries.append(f"        {{{c_string(key)}, {c_string(doc)}}},")
        lines.append("       {")
        lines.extend(entries)
        lines.append("       }},")
    lines += ["  };", "  return table;", "}", "", f"}}  // namespace {ns}", ""]
    text = "\n".join(lines)

    os.makedirs(os.path.dirname(os.path.abspath(args.out)), exist_ok=True)
    with open(args.out, "w", encoding="utf-8") as f:
        f.write(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
