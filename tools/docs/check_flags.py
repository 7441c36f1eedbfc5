#!/usr/bin/env python3
"""Checks the documentation's flags against the tools' own --help, both ways:
  1. every flag a tool accepts is named (as `--flag`) in the text of its reference page,
     docs/reference/tools/<tool>.md (gp-sim's page also covers its subcommands' flags);
  2. every flag the user pages write after a gpcomp tool's name, in a code block or an inline
     code span (or alone in a span, like `--basis rbd`), is one some tool accepts (in --help, or
     an older spelling the tools' source still registers).
The benchmarks page, the changelog and the development pages quote history and scripts, and are
not checked by 2. Prints each problem as file:line: what, and exits 1 if there is any.

Usage: tools/docs/check_flags.py [--build BUILD] [--docs DOCS]
"""
import argparse
import os
import re
import subprocess
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
TOOLS = ["gp-fit", "gp-eval", "gp-cv", "gp-sim", "gp-residual"]
SUBCOMMANDS = {"gp-sim": ["generate", "track", "chain"]}
HELP_FLAG = re.compile(r"^\s+(?:-[A-Za-z],)?(--[a-z0-9][a-z0-9-]*)")
FLAG = re.compile(r"(?<![A-Za-z0-9_-])(--[a-z][a-z0-9-]*)")
SPAN = re.compile(r"`([^`\n]+)`")
UNCHECKED = ("benchmarks.md", "changelog.md", "development" + os.sep)
# Older spellings the tools still take but leave out of --help (add_deprecated_alias in their source).
DEPRECATED = re.compile(r'add_deprecated_alias\(app, "[a-z-]+", "(--[a-z0-9-]+)"')


def accepted_flags(build, tool):
    """The flags of `tool`'s --help, with its subcommands'."""
    program = os.path.join(build, "tools", tool, tool)
    flags = set()
    for args in [[]] + [[s] for s in SUBCOMMANDS.get(tool, [])]:
        text = subprocess.run([program, *args, "--help"], capture_output=True, text=True, check=True).stdout
        flags |= {m.group(1) for line in text.splitlines() if (m := HELP_FLAG.match(line))}
    return flags


def is_tool(word):
    return os.path.basename(word) in TOOLS


def flags_after_tool(text):
    """The --flags written after a gpcomp tool's name in `text`, or all of them if it starts with one."""
    words = text.split()
    if words and words[0].startswith("--"):
        return FLAG.findall(text)
    for k, word in enumerate(words):
        if is_tool(word):
            return FLAG.findall(" ".join(words[k + 1:]))
    return []


def written_flags(path):
    """[(line, flag)] of the flags the page writes after a tool's name."""
    found, in_block, block_tool = [], False, False
    with open(path) as f:
        for number, line in enumerate(f, start=1):
            stripped = line.strip()
            if stripped.startswith("```") or stripped.startswith("~~~"):
                in_block, block_tool = not in_block, False
                continue
            if in_block:
                # A continued command keeps its tool: `gp-fit --data a \` then `  --out b`.
                flags = flags_after_tool(stripped)
                if not flags and block_tool and stripped.startswith("--"):
                    flags = FLAG.findall(stripped)
                block_tool = (bool(flags) or any(is_tool(w) for w in stripped.split()) or block_tool) and stripped.endswith("\\")
                found += [(number, f) for f in flags]
                continue
            for span in SPAN.findall(line):
                found += [(number, f) for f in flags_after_tool(span)]
    return found


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--build", default=os.path.join(ROOT, "build"))
    parser.add_argument("--docs", default=os.path.join(ROOT, "docs"))
    args = parser.parse_args()
    per_tool = {tool: accepted_flags(args.build, tool) for tool in TOOLS}
    every = set().union(*per_tool.values())
    for tool in TOOLS:
        with open(os.path.join(ROOT, "tools", tool, "main.cpp")) as f:
            every |= set(DEPRECATED.findall(f.read()))
    problems = []
    for tool, flags in per_tool.items():
        page = os.path.join(args.docs, "reference", "tools", f"{tool}.md")
        with open(page) as f:
            named = set(FLAG.findall(f.read()))
        for flag in sorted(flags - named):
            problems.append(f"{os.path.relpath(page, ROOT)}:1: {tool} accepts {flag}, which its page does not name")
    for folder, _, files in os.walk(args.docs):
        for name in sorted(files):
            path = os.path.join(folder, name)
            relative = os.path.relpath(path, args.docs)
            if not name.endswith(".md") or relative.startswith(UNCHECKED):
                continue
            for number, flag in written_flags(path):
                if flag not in every:
                    problems.append(f"{os.path.relpath(path, ROOT)}:{number}: {flag} is not a flag of any gpcomp tool")
    for p in problems:
        print(p)
    print(f"check_flags: {sum(len(f) for f in per_tool.values())} flags of {len(TOOLS)} tools, {len(problems)} problem(s)")
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
