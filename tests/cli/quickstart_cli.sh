#!/usr/bin/env bash
# The commands tools/quickstart.sh runs and prints as next steps work as printed: each
# "build/tools/<tool>/<tool> ..." line of the script runs here with this build's tools, in order.
# Usage: quickstart_cli.sh QUICKSTART_SH GP_FIT GP_EVAL GP_SIM WORK_DIR
set -u
script=$1 gp_fit=$2 gp_eval=$3 gp_sim=$4 work=$5
rm -rf "$work" && mkdir -p "$work/build"
failures=0
source "$(dirname "$0")/lib.sh"  # fail

mapfile -t commands < <(grep -E '^ *build/tools/gp-(fit|eval|sim)/' "$script" | sed 's/^ *//')
[ "${#commands[@]}" -eq 4 ] || fail "expected the fit and three next-step commands in $script, found ${#commands[@]}"
for command in "${commands[@]}"; do
  line=${command//build\/tools\/gp-fit\/gp-fit/$gp_fit}
  line=${line//build\/tools\/gp-eval\/gp-eval/$gp_eval}
  line=${line//build\/tools\/gp-sim\/gp-sim/$gp_sim}
  (cd "$work" && eval "$line") > "$work/out.txt" 2>&1 || { fail "'$command' exited $?"; head -5 "$work/out.txt"; }
done
[ -s "$work/build/pendulum-report/report.html" ] || fail "the evaluation wrote no report"
grep -q 'steady-state gap closed' "$work/out.txt" || fail "track printed no gap closed"
exit $((failures > 0))
