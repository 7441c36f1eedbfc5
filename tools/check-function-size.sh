#!/usr/bin/env bash
# No function in src/, tools/ or python/ over 120 lines: a long function is a pipeline that only
# its author can change, so each stage gets a name instead. Lines are counted as clang-tidy's
# readability-function-size counts them (signature to closing brace, blank and comment lines
# included), over every file of those folders in the build's compile_commands.json.
#   tools/check-function-size.sh BUILD_DIR [LIMIT]
set -euo pipefail
build=${1:?usage: check-function-size.sh BUILD_DIR [LIMIT]}
limit=${2:-120}
root=$(cd "$(dirname "$0")/.." && pwd)
[[ -f $build/compile_commands.json ]] || { echo "check-function-size.sh: $build/compile_commands.json not found" >&2; exit 2; }
command -v run-clang-tidy > /dev/null || { echo "check-function-size.sh: run-clang-tidy not found (tools/install-deps.sh)" >&2; exit 2; }
out=$(mktemp)
trap 'rm -f "$out"' EXIT
run-clang-tidy -p "$build" -j "$(nproc)" -quiet -checks='-*,readability-function-size' \
  -config="{CheckOptions: [{key: readability-function-size.LineThreshold, value: $limit}]}" \
  -header-filter="^$root/(src|tools|python|include)/" "^$root/(src|tools|python)/" 2>&1 |
  sed 's/\x1b\[[0-9;]*m//g' > "$out" || true  # run-clang-tidy 14 colours its output
# A file clang-tidy could not read is a failure too: its functions went unchecked.
if grep -q "error:" "$out"; then
  grep "error:" "$out" | sort -u >&2
  echo "check-function-size.sh: clang-tidy could not check every file" >&2
  exit 1
fi
long=$(grep -A3 "warning: function" "$out" | grep -E "warning: function|note: [0-9]+ lines" | paste - - |
       sed -E "s|^$root/([^:]*):([0-9]+):[0-9]+: warning: function '([^']*)'.*note: ([0-9]+) lines.*|\4 lines: \1:\2 \3|" | sort -rn | uniq || true)
if [[ -n $long ]]; then
  echo "functions over $limit lines (split them into named stages):" >&2
  echo "$long" >&2
  exit 1
fi
echo "check-function-size.sh: no function over $limit lines in src/, tools/, python/"
