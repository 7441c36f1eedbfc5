# Shared by the CLI test scripts (sourced after they set failures=0).
#   fail MESSAGE                   count a failure
#   expect CODE PATTERN -- CMD...  CMD exits with CODE and prints PATTERN (grep -E) on stdout+stderr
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
