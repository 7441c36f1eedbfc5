#!/usr/bin/env bash
# Builds the documentation site, offline, into BUILD/docs/html (default BUILD: build; the
# environment's GPCOMP_DOCS_DIR, if set, replaces BUILD/docs):
#   1. copies docs/ to BUILD/docs/src and adds _generated/ there: every tool's --help (the CLI
#      reference includes them), the tutorial's pictures from a real run of its runnable blocks
#      (tools/docs/run_blocks.py, tools/docs/tutorial_figures.py);
#   2. runs Doxygen over include/gpcomp for the C++ API (XML for Breathe), and writes the page of
#      every public header's declarations (tools/docs/cpp_reference.py);
#   3. runs sphinx-build -W: a warning, a broken cross-reference or a missing file fails it.
# Needs the tools and the Python package built in BUILD (cmake --build BUILD) and the docs group
# of packages (bash tools/install-deps.sh docs).
#   tools/build-docs.sh [BUILD]
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build=$(cd "${1:-$root/build}" && pwd)
for tool in gp-fit gp-eval gp-cv gp-sim gp-residual; do
  [ -x "$build/tools/$tool/$tool" ] || { echo "build-docs.sh: $build/tools/$tool/$tool not built (cmake --build $build)" >&2; exit 2; }
done
for command in sphinx-build doxygen gnuplot; do
  # 77: what ctest's docs tests take as "skipped"
  command -v "$command" > /dev/null || { echo "build-docs.sh: $command not found (bash tools/install-deps.sh docs)" >&2; exit 77; }
done
out=${GPCOMP_DOCS_DIR:-$build/docs}  # another folder keeps builds of the same tree apart
src=$out/src
gen=$src/_generated
rm -rf "$src" "$out/html" "$out/doctrees" "$out/tutorial-run"
mkdir -p "$out"
cp -r "$root/docs" "$src"
mkdir -p "$gen/cli"

# Each tool's own --help, and gp-sim's subcommands'.
for tool in gp-fit gp-eval gp-cv gp-residual; do
  "$build/tools/$tool/$tool" --help | sed "s|$build/tools/$tool/||" > "$gen/cli/$tool.txt"
done
"$build/tools/gp-sim/gp-sim" --help | sed "s|$build/tools/gp-sim/||" > "$gen/cli/gp-sim.txt"
for sub in generate track chain; do
  "$build/tools/gp-sim/gp-sim" "$sub" --help | sed "s|$build/tools/gp-sim/||" > "$gen/cli/gp-sim-$sub.txt"
done

# The C++ API: Doxygen's XML of the public headers (the detail/ folders are not API).
mkdir -p "$out/doxygen"
cat > "$out/Doxyfile" <<DOXY
PROJECT_NAME = gpcomp
INPUT = $root/include/gpcomp
RECURSIVE = YES
FILE_PATTERNS = *.hpp *.h
EXCLUDE_PATTERNS = */detail/*
EXTRACT_ALL = YES
GENERATE_HTML = NO
GENERATE_LATEX = NO
GENERATE_XML = YES
OUTPUT_DIRECTORY = $out/doxygen
XML_OUTPUT = xml
QUIET = YES
WARNINGS = NO
WARN_IF_UNDOCUMENTED = NO
MACRO_EXPANSION = YES
MAX_INITIALIZER_LINES = 0
PREDEFINED = GPCOMP_NO_DEPRECATED_NAMES
DOXY
doxygen "$out/Doxyfile"
/usr/bin/python3 "$root/tools/docs/cpp_reference.py" --xml "$out/doxygen/xml" --page "$src/reference/cpp-api.md" \
  --out "$gen/cpp-headers.md"

# The tutorial, run for its pictures.
/usr/bin/python3 "$root/tools/docs/run_blocks.py" --build "$build" --work "$out/tutorial-run" "$root/docs/getting-started/tutorial.md"
/usr/bin/python3 "$root/tools/docs/tutorial_figures.py" --run "$out/tutorial-run/docs_getting-started_tutorial" --out "$gen/tutorial"

GPCOMP_BUILD=$build GPCOMP_SOURCE=$root GPCOMP_DOXYGEN_XML=$out/doxygen/xml \
  sphinx-build -W --keep-going -q -b html -d "$out/doctrees" "$src" "$out/html"
echo "build-docs.sh: $out/html/index.html"
