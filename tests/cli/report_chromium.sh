#!/usr/bin/env bash
# Opens a tool's HTML report (gp-eval, gp-cv) in headless Chromium: the page loads from disk with no
# script errors, the browser lays out every plot, the given plot titles are in the DOM, and a
# screenshot can be taken.
# Usage: report_chromium.sh REPORT_DIR WORK_DIR TITLE...
#   REPORT_DIR holds report.html (from gp_eval_cli.sh or gp_cv_cli.sh); each TITLE must appear in
#   the DOM (plot titles, kernel names).
# Exits 77 (ctest SKIP_RETURN_CODE) when Chromium is not installed: bash tools/install-deps.sh report.
set -u
report_dir=$1
work=$2
shift 2
chromium=${GPCOMP_CHROMIUM:-/usr/bin/chromium}
if [ ! -x "$chromium" ]; then
  echo "SKIP: $chromium not found (install it with: bash tools/install-deps.sh report)"
  exit 77
fi
rm -rf "$work" && mkdir -p "$work"
html="$(cd "$report_dir" 2>/dev/null && pwd)/report.html"
[ -f "$html" ] || { echo "FAIL: $report_dir/report.html missing (run the test that writes it first)"; exit 1; }
[ "$#" -gt 0 ] || { echo "FAIL: no titles to look for"; exit 1; }
failures=0
fail() { echo "FAIL: $*"; failures=$((failures + 1)); }

flags=(--headless --no-sandbox --disable-gpu --disable-dev-shm-usage --no-first-run --disable-extensions
       --user-data-dir="$work/profile" --enable-logging=stderr --v=0)
timeout 120 "$chromium" "${flags[@]}" --dump-dom "file://$html" > "$work/dom.html" 2> "$work/chromium.log" ||
  fail "chromium --dump-dom exited $?"
expected=$(grep -o 'data-expected-plots="[0-9]*"' "$html" | grep -o '[0-9]\+')
[ -n "$expected" ] && [ "$expected" -gt 0 ] || fail "report.html has no data-expected-plots"
grep -q "data-rendered-plots=\"$expected\"" "$work/dom.html" ||
  fail "the browser laid out $(grep -o 'data-rendered-plots="[0-9]*"' "$work/dom.html" || echo 'no') plots, expected $expected"
[ "$(grep -o '<svg' "$work/dom.html" | wc -l)" -eq "$expected" ] || fail "DOM: expected $expected <svg> elements"
for title in "$@"; do
  grep -qF "$title" "$work/dom.html" || fail "DOM lacks '$title'"
done
if grep -Ei 'CONSOLE.*(Uncaught|Error)|Uncaught ' "$work/chromium.log"; then fail "script errors in the page"; fi

shot="$report_dir/screenshot.png"
rm -f "$shot"
timeout 120 "$chromium" "${flags[@]}" --hide-scrollbars --window-size=1200,1600 --screenshot="$shot" "file://$html" \
  >> "$work/chromium.log" 2>&1 || fail "chromium --screenshot exited $?"
if [ -s "$shot" ] && [ "$(head -c 8 "$shot" | od -An -tx1 | tr -d ' \n')" = "89504e470d0a1a0a" ]; then
  echo "ok: screenshot $shot ($(wc -c < "$shot") bytes)"
else
  fail "no PNG screenshot at $shot"
fi

echo "$failures failure(s)"
[ "$failures" -eq 0 ]
