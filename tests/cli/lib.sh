# Shared by the CLI test scripts (sourced after they set failures=0).
#   fail MESSAGE                   count a failure
#   expect CODE PATTERN -- CMD...  CMD exits with CODE and prints PATTERN (grep -E) on stdout+stderr
#   expect_error CODE PATTERN CMD...  CMD --out $work/out.csv exits with CODE, prints PATTERN (grep, a basic
#                                  regex) on stderr, and leaves no $work/out.csv (a failed run writes nothing)
#   json_check FILE EXPR...        each Python expression, with `d` the parsed JSON file, is true
#   check_self_contained_html F    F loads nothing from outside and has no duplicate element ids
#   "${mpirun_[@]}" -np K CMD...   mpirun for the MPI tests: more processes than cores, and as root
#                                  (CI) --allow-run-as-root
mpirun_=(mpirun --oversubscribe)
if [ "$(id -u)" -eq 0 ]; then mpirun_+=(--allow-run-as-root); fi

fail() { echo "FAIL: $*"; failures=$((failures + 1)); }

expect() {
  local code=$1 pattern=$2
  shift 3
  local output status
  output=$("$@" 2>&1)
  status=$?
  if [ "$status" -ne "$code" ]; then
    fail "'$*' exited $status, expected $code"; echo "$output" | head -5
  elif ! grep -Eq -- "$pattern" <<<"$output"; then
    fail "'$*' output lacks /$pattern/"; echo "$output" | head -5
  else
    echo "ok: $* -> $code"
  fi
}

expect_error() {
  local code=$1 pattern=$2
  shift 2
  rm -f "$work/out.csv"
  "$@" --out "$work/out.csv" > /dev/null 2> "$work/err.txt"
  local rc=$?
  [ "$rc" -eq "$code" ] || fail "expected exit $code, got $rc: $* ($(cat "$work/err.txt"))"
  grep -q -- "$pattern" "$work/err.txt" || fail "stderr lacks '$pattern': $(cat "$work/err.txt")"
  [ ! -e "$work/out.csv" ] || fail "a failed run wrote $work/out.csv: $*"
}

json_check() {
  local file=$1
  shift
  python3 - "$file" "$@" <<'EOF' || failures=$((failures + 1))
import json, math, sys
d = json.load(open(sys.argv[1]))
bad = [e for e in sys.argv[2:] if not eval(e)]
for e in bad:
    print("FAIL: %s: %s" % (sys.argv[1], e))
sys.exit(1 if bad else 0)
EOF
}

check_self_contained_html() {
  local html=$1
  grep -Eiq '(src|href)="?(https?:)?//|<link |<img ' "$html" && fail "$html refers to external resources"
  python3 - "$html" <<'EOF' || fail "$html has duplicate element ids"
import collections, re, sys
ids = re.findall(r"""\bid=['"]([^'"]+)['"]""", open(sys.argv[1]).read())
dup = [i for i, n in collections.Counter(ids).items() if n > 1]
print("duplicate ids:", dup[:5]) if dup else None
sys.exit(1 if dup else 0)
EOF
}
