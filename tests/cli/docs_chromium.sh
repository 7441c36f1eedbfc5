#!/usr/bin/env bash
# Opens the documentation site (tools/build-docs.sh) in headless Chromium from disk: the front
# page and the tutorial load with no script errors and show their pictures, and the search page
# finds the pages that hold a word.
# Usage: docs_chromium.sh HTML_DIR WORK_DIR
# Exits 77 (ctest SKIP_RETURN_CODE) when Chromium is not installed: bash tools/install-deps.sh report.
set -u
html_dir=$1
work=$2
chromium=${GPCOMP_CHROMIUM:-/usr/bin/chromium}
if [ ! -x "$chromium" ]; then
  echo "SKIP: $chromium not found (install it with: bash tools/install-deps.sh report)"
  exit 77
fi
[ -f "$html_dir/index.html" ] || { echo "FAIL: $html_dir/index.html missing (docs.build writes it)"; exit 1; }
html_dir=$(cd "$html_dir" && pwd)
rm -rf "$work" && mkdir -p "$work"
failures=0
source "$(dirname "$0")/lib.sh"  # fail
flags=(--headless --no-sandbox --disable-gpu --disable-dev-shm-usage --no-first-run --disable-extensions
       --user-data-dir="$work/profile" --enable-logging=stderr --v=0 --virtual-time-budget=10000)

# dump NAME URL: the DOM after the page's scripts ran, and the console in NAME.log.
dump() {
  timeout 120 "$chromium" "${flags[@]}" --dump-dom "$2" > "$work/$1.html" 2> "$work/$1.log" || fail "chromium on $2 exited $?"
  if grep -Ei 'CONSOLE.*(Uncaught|Error)|Uncaught ' "$work/$1.log"; then fail "script errors on $2"; fi
}

dump index "file://$html_dir/index.html"
grep -q "Getting started" "$work/index.html" || fail "the front page does not link the getting-started pages"
dump tutorial "file://$html_dir/getting-started/tutorial.html"
for figure in fig-report-1 fig-tracking; do
  grep -q "$figure" "$work/tutorial.html" || fail "the tutorial does not show $figure"
  ls "$html_dir"/_images/"$figure"*.svg > /dev/null 2>&1 || fail "$figure is not among the site's images"
done
# The search runs in the page's script, from searchindex.js: its result list must name the tutorial.
dump search "file://$html_dir/search.html?q=calibrated"
grep -q 'class="search"' "$work/search.html" || fail "the search page has no result list"
grep -q 'tutorial.html' "$work/search.html" || fail "a search for 'calibrated' does not find the tutorial"

echo "$failures failure(s)"
[ "$failures" -eq 0 ]
