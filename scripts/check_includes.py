#!/usr/bin/env python3
"""Checks every project include against the module table of docs/ARCHITECTURE.md.

A source under MODULE/ may include MODULE/ and the modules that table lists
for it; tests/ and bench/ may include any module. A header under
MODULE/internal/ may be included only from MODULE/ and tests/MODULE/.

  scripts/check_includes.py [--root DIR]   exit 0 clean, 1 with one line per violation
  scripts/check_includes.py --self-test    the checker finds planted violations
"""
import argparse
import os
import re
import sys
import tempfile

RULES_BEGIN = "<!-- include-rules"
RULES_END = "<!-- /include-rules -->"
INCLUDE = re.compile(r'^\s*#\s*include\s+"([A-Za-z0-9_]+)/([^"]+)"')
SOURCE_SUFFIXES = (".h", ".hpp", ".cc", ".cpp")
FREE_FOLDERS = ("tests", "bench")


def read_rules(architecture_path):
    """{module: set of modules it may include}, from the table between the markers."""
    try:
        with open(architecture_path, encoding="utf-8") as f:
            text = f.read()
    except OSError as e:
        sys.exit(f"{architecture_path}: cannot read the module table ({e.strerror})")
    begin, end = text.find(RULES_BEGIN), text.find(RULES_END)
    if begin < 0 or end < begin:
        sys.exit(f"{architecture_path}: no table between '{RULES_BEGIN} ...' and '{RULES_END}'")
    rules = {}
    for line in text[begin:end].splitlines():
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if len(cells) < 3:
            continue
        module = re.fullmatch(r"`([a-z_]+)/`", cells[0])
        if not module:
            continue
        rules[module.group(1)] = set(re.findall(r"`([a-z_]+)/`", cells[-1]))
    if not rules:
        sys.exit(f"{architecture_path}: the module table lists no module")
    for module, allowed in rules.items():
        unknown = allowed - rules.keys()
        if unknown:
            sys.exit(f"{architecture_path}: {module}/ may include {sorted(unknown)}, which the table does not list")
    return rules


def violations(root, rules):
    """(list of 'file:line: message', number of project includes checked)."""
    found, checked = [], 0
    for top in sorted(os.listdir(root)):
        if top not in rules and top not in FREE_FOLDERS:
            continue
        for folder, dirs, files in os.walk(os.path.join(root, top)):
            dirs.sort()
            for name in sorted(files):
                if not name.endswith(SOURCE_SUFFIXES):
                    continue
                path = os.path.join(folder, name)
                rel = os.path.relpath(path, root)
                parts = rel.split(os.sep)
                # tests/MODULE/... counts as MODULE's own for internal headers.
                owner = parts[1] if top in FREE_FOLDERS and len(parts) > 2 else top
                with open(path, encoding="utf-8", errors="replace") as f:
                    for number, line in enumerate(f, 1):
                        m = INCLUDE.match(line)
                        if not m or m.group(1) not in rules:
                            continue
                        target, rest = m.group(1), m.group(2)
                        checked += 1
                        where = f"{rel}:{number}"
                        if rest.startswith("internal/") and target != owner:
                            found.append(f"{where}: includes {target}/{rest}, internal to {target}/")
                        elif top in rules and target != top and target not in rules[top]:
                            allowed = ", ".join(f"{a}/" for a in sorted(rules[top])) or "nothing of ours"
                            found.append(f"{where}: includes {target}/{rest}, but {top}/ may include only {allowed}"
                                         " (docs/ARCHITECTURE.md)")
    return found, checked


def self_test():
    """Plants one violation of each kind in a small tree and expects exactly those."""
    table = ("<!-- include-rules -->\n| module | owns | may include |\n|---|---|---|\n"
             "| `base/` | x | (nothing) |\n| `top/` | y | `base/` |\n" + RULES_END + "\n")
    files = {
        "docs/ARCHITECTURE.md": table,
        "base/a.h": '#include "base/internal/k.h"\n',
        "base/internal/k.h": "",
        "base/bad.cc": '#include "top/t.h"\n',           # upward
        "top/t.h": '#include "base/a.h"\n',
        "top/bad.cc": '#include "base/internal/k.h"\n',   # another module's internals
        "tests/base/ok.cc": '#include "base/internal/k.h"\n#include "top/t.h"\n',
        "tests/top/bad.cc": '#include "base/internal/k.h"\n',
    }
    with tempfile.TemporaryDirectory() as root:
        for rel, text in files.items():
            os.makedirs(os.path.dirname(os.path.join(root, rel)), exist_ok=True)
            with open(os.path.join(root, rel), "w", encoding="utf-8") as f:
                f.write(text)
        found, checked = violations(root, read_rules(os.path.join(root, "docs/ARCHITECTURE.md")))
    expected = ["base/bad.cc:1", "tests/top/bad.cc:1", "top/bad.cc:1"]
    got = sorted(v.split(": ")[0] for v in found)
    if got != expected or checked != 7:
        print(f"self-test failed: expected violations at {expected} over 7 includes, got {got} over {checked}")
        return 1
    print("self-test: the planted upward include and both internal-header includes were found")
    return 0


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--root", default=os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))
    parser.add_argument("--self-test", action="store_true")
    args = parser.parse_args()
    if args.self_test:
        return self_test()
    root = os.path.abspath(args.root)
    rules = read_rules(os.path.join(root, "docs", "ARCHITECTURE.md"))
    found, checked = violations(root, rules)
    if checked == 0:
        print(f"{root}: no project include found under {sorted(rules)}: wrong --root?")
        return 1
    for v in found:
        print(v)
    if found:
        print(f"{len(found)} include(s) cross the module order of docs/ARCHITECTURE.md")
        return 1
    print(f"{checked} project includes follow docs/ARCHITECTURE.md")
    return 0


if __name__ == "__main__":
    sys.exit(main())
