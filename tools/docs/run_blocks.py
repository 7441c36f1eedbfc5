#!/usr/bin/env python3
"""Runs the code blocks of documentation pages that are marked as runnable, so that the pages
cannot drift from what the tools do.

A block is runnable when the line just before its opening fence is `<!-- runnable -->`; its
language is sh, bash or python. The blocks of one page run in page order, in one work folder of
their own, with each tool of the build on PATH (gp-fit, gp-eval, ...), the built Python package
on PYTHONPATH, and `datasets` in the work folder pointing at the bundled data: a page's commands
read as a user types them from the repository root. A shell block runs under `bash -euo pipefail`;
a Python block under /usr/bin/python3. A block that fails stops the page: the page, the block's
line and its output are printed, and the exit code is 1. With --python-checked DOCS, every Python
block of every page under DOCS must be runnable or say why not, on the line before its fence:
`<!-- not runnable: REASON -->`.

Usage: tools/docs/run_blocks.py --build BUILD --work DIR PAGE.md|FOLDER [...]  (a folder: its .md files)
       (--list: print each page's runnable blocks instead of running them)
"""
import argparse
import os
import re
import subprocess
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
MARKER = "<!-- runnable -->"
NOT_RUNNABLE = re.compile(r"^<!-- not runnable: .+ -->$")  # with the reason, for --python-checked
FENCE = re.compile(r"^(```+|~~~+)\s*\{?([A-Za-z0-9_-]*)\}?\s*(.*)$")
TOOLS = ["gp-fit", "gp-eval", "gp-cv", "gp-sim", "gp-residual"]


def runnable_blocks(path, unmarked_python=None):
    """[(line of the fence, language, code)] of the page's runnable blocks; the lines of Python
    blocks marked neither runnable nor not runnable go to `unmarked_python` when given."""
    with open(path) as f:
        lines = f.read().splitlines()
    blocks, i = [], 0
    while i < len(lines):
        opening = FENCE.match(lines[i])
        if not opening:
            i += 1
            continue
        fence, language = opening.group(1), opening.group(2)
        start, i = i, i + 1
        body = []
        while i < len(lines) and not lines[i].startswith(fence):
            body.append(lines[i])
            i += 1
        if i == len(lines):
            raise SystemExit(f"{path}:{start + 1}: a code block that is never closed")
        i += 1
        marker = lines[start - 1].strip() if start > 0 else ""
        if marker == MARKER:
            if language not in ("sh", "bash", "python"):
                raise SystemExit(f"{path}:{start + 1}: a runnable block must be sh, bash or python, not '{language}'")
            blocks.append((start + 1, language, "\n".join(body) + "\n"))
        elif language == "python" and unmarked_python is not None and not NOT_RUNNABLE.match(marker):
            unmarked_python.append(start + 1)
    return blocks


def environment(build):
    env = dict(os.environ)
    tool_dirs = [os.path.join(build, "tools", t) for t in TOOLS]
    env["PATH"] = os.pathsep.join(tool_dirs + [env.get("PATH", "")])
    env["PYTHONPATH"] = os.pathsep.join([os.path.join(build, "python")] + ([env["PYTHONPATH"]] if env.get("PYTHONPATH") else []))
    env["GPCOMP_SOURCE"] = ROOT
    # The runtime's shared library, for the C API through ctypes.
    env["LD_LIBRARY_PATH"] = os.pathsep.join([build] + ([env["LD_LIBRARY_PATH"]] if env.get("LD_LIBRARY_PATH") else []))
    return env


def run_page(page, build, work):
    os.makedirs(work, exist_ok=True)
    link = os.path.join(work, "datasets")
    if not os.path.lexists(link):
        os.symlink(os.path.join(ROOT, "datasets"), link)
    env = environment(build)
    for line, language, code in runnable_blocks(page):
        command = ["bash", "-euo", "pipefail", "-c", code] if language in ("sh", "bash") else ["/usr/bin/python3", "-c", code]
        try:
            done = subprocess.run(command, cwd=work, env=env, capture_output=True, text=True, timeout=600)
        except subprocess.TimeoutExpired:
            print(f"FAIL {page}:{line}: the {language} block ran over 600 s")
            return False
        if done.returncode != 0:
            print(f"FAIL {page}:{line}: the {language} block exited {done.returncode}\n--- block\n{code}--- output")
            print(done.stdout[-4000:] + done.stderr[-4000:])
            return False
        print(f"ok {os.path.relpath(page, ROOT)}:{line} ({language})")
    return True


def pages_of(paths):
    """The pages named, a folder standing for its .md files."""
    pages = []
    for path in paths:
        if os.path.isdir(path):
            pages += sorted(os.path.join(path, n) for n in os.listdir(path) if n.endswith(".md"))
        else:
            pages.append(path)
    return pages


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--build", default=os.path.join(ROOT, "build"))
    parser.add_argument("--work", required=False)
    parser.add_argument("--list", action="store_true")
    parser.add_argument("--python-checked", metavar="DOCS",
                        help="also fail on any Python block of DOCS' pages that is neither runnable nor marked "
                             "'<!-- not runnable: REASON -->'")
    parser.add_argument("pages", nargs="+")
    args = parser.parse_args()
    if args.list:
        for page in pages_of(args.pages):
            for line, language, _ in runnable_blocks(page):
                print(f"{page}:{line} {language}")
        return 0
    if not args.work:
        parser.error("--work is needed to run the blocks")
    failed = 0
    if args.python_checked:
        for page in sorted(p for p in pages_of([os.path.join(folder, "") for folder, _, _ in os.walk(args.python_checked)])):
            unmarked = []
            runnable_blocks(page, unmarked)
            for line in unmarked:
                print(f"FAIL {page}:{line}: a Python block neither runnable nor marked '<!-- not runnable: REASON -->'")
                failed += 1
    for page in pages_of(args.pages):
        stem = os.path.splitext(os.path.relpath(os.path.abspath(page), ROOT))[0].replace(os.sep, "_")
        if not run_page(os.path.abspath(page), os.path.abspath(args.build), os.path.join(os.path.abspath(args.work), stem)):
            failed += 1
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
