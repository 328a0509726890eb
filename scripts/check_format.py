#!/usr/bin/env python3
"""Checks that every C++ source of the project is as clang-format writes it.

The style is .clang-format's (Google, 100 columns). Sources are the .h and .cc
files under the module folders, apps/, tests/ and bench/; web/node_modules and
build folders are not ours and are skipped.

  scripts/check_format.py [--root DIR]   exit 0 clean, 1 naming each file that differs
  scripts/check_format.py --fix          rewrite the files in place
  scripts/check_format.py --self-test    the check finds a planted misformatted file
"""
import argparse
import os
import shutil
import subprocess
import sys
import tempfile

FOLDERS = ("base", "scenes", "stereo", "planner", "drone_io", "reconstruction", "apps", "tests", "bench")
SUFFIXES = (".h", ".cc")


def clang_format():
    for name in ("clang-format", "clang-format-14"):
        path = shutil.which(name)
        if path:
            return path
    sys.exit("check_format.py: clang-format not found; install it with: apt-get install clang-format")


def sources(root):
    found = []
    for folder in FOLDERS:
        for directory, subdirs, files in os.walk(os.path.join(root, folder)):
            subdirs[:] = sorted(d for d in subdirs if d not in ("node_modules", "build"))
            found.extend(os.path.join(directory, f) for f in sorted(files) if f.endswith(SUFFIXES))
    return found


def misformatted(root, files, tool):
    """Files whose clang-format output differs from what is on disk."""
    bad = []
    for path in files:
        result = subprocess.run([tool, "--style=file", path], cwd=root, capture_output=True)
        if result.returncode != 0:
            sys.exit(f"{path}: clang-format failed: {result.stderr.decode(errors='replace').strip()}")
        with open(path, "rb") as f:
            if f.read() != result.stdout:
                bad.append(os.path.relpath(path, root))
    return bad


def self_test(tool, style_file):
    with tempfile.TemporaryDirectory() as root:
        shutil.copy(style_file, os.path.join(root, ".clang-format"))
        os.makedirs(os.path.join(root, "base"))
        good = os.path.join(root, "base", "good.cc")
        bad = os.path.join(root, "base", "bad.cc")
        with open(bad, "w") as f:
            f.write("int  f( int x ){return x;}\n")
        formatted = subprocess.run([tool, "--style=file", bad], cwd=root, capture_output=True, check=True).stdout
        with open(good, "wb") as f:
            f.write(formatted)
        found = misformatted(root, sources(root), tool)
    if found != ["base/bad.cc"]:
        print(f"self-test failed: expected ['base/bad.cc'], got {found}")
        return 1
    print("self-test: the planted misformatted file was found, its formatted twin passed")
    return 0


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--root", default=os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))
    parser.add_argument("--fix", action="store_true")
    parser.add_argument("--self-test", action="store_true")
    args = parser.parse_args()
    root = os.path.abspath(args.root)
    tool = clang_format()
    if args.self_test:
        return self_test(tool, os.path.join(root, ".clang-format"))
    files = sources(root)
    if not files:
        print(f"{root}: no sources under {', '.join(FOLDERS)}: wrong --root?")
        return 1
    if args.fix:
        subprocess.run([tool, "--style=file", "-i", *files], cwd=root, check=True)
        return 0
    bad = misformatted(root, files, tool)
    for path in bad:
        print(f"{path}: not as clang-format writes it (run scripts/check_format.py --fix)")
    if bad:
        print(f"{len(bad)} of {len(files)} sources differ from .clang-format's style")
        return 1
    print(f"{len(files)} sources as clang-format writes them")
    return 0


if __name__ == "__main__":
    sys.exit(main())
