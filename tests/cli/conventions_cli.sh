#!/usr/bin/env bash
# The command-line convention of docs/reference/conventions.md, read from every tool's --help: the shared flags with
# their one meaning, --out and --report-dir where a tool writes a main file or a report, one
# version, and the older spellings still working with a one-line note.
# Usage: conventions_cli.sh GP_FIT GP_CV GP_EVAL GP_SIM GP_RESIDUAL DATASET_DIR WORK_DIR
set -u
gp_fit=$1
gp_cv=$2
gp_eval=$3
gp_sim=$4
gp_residual=$5
datasets=$6
work=$7
rm -rf "$work" && mkdir -p "$work"
failures=0
source "$(dirname "$0")/lib.sh"  # fail, expect

# help_has NAME PATTERN HELP_TEXT: the help lists the flag, and (PATTERN) says what it means.
help_has() {
  grep -Eq -- "$2" <<<"$3" || fail "$1 --help lacks /$2/"
}

# The shared flags of one help text (a tool, or a gp-sim subcommand).
check_shared() {
  local name=$1 help=$2
  help_has "$name" '--quiet +No progress or summary on stderr' "$help"
  help_has "$name" '--json +Print one JSON object on stdout' "$help"
  help_has "$name" '--threads N[:A-Z]*=0 +N worker threads, 0 = all cores' "$help"
  help_has "$name" '--seed S=0 +Seed of the random draws' "$help"
}

declare -A help
help[gp-fit]=$("$gp_fit" --help) || fail "gp-fit --help"
help[gp-cv]=$("$gp_cv" --help) || fail "gp-cv --help"
help[gp-eval]=$("$gp_eval" --help) || fail "gp-eval --help"
help[gp-residual]=$("$gp_residual" --help) || fail "gp-residual --help"
help[gp-sim generate]=$("$gp_sim" generate --help) || fail "gp-sim generate --help"
help[gp-sim chain]=$("$gp_sim" chain --help) || fail "gp-sim chain --help"
help[gp-sim track]=$("$gp_sim" track --help) || fail "gp-sim track --help"
for name in "${!help[@]}"; do check_shared "$name" "${help[$name]}"; done

# --out FILE: the main file each tool writes; --report-dir DIR: the report.
for name in gp-fit gp-cv gp-eval gp-residual "gp-sim generate" "gp-sim chain"; do
  help_has "$name" '--out FILE' "${help[$name]}"
done
for name in gp-cv gp-eval; do help_has "$name" '--report-dir DIR' "${help[$name]}"; done
# One convention in the help: the older spellings are not listed.
for name in "${!help[@]}"; do
  grep -Eq -- '--(export-best|model-out|kernels)\b' <<<"${help[$name]}" && fail "$name --help lists an old spelling"
done

# --version: in every tool, one version.
versions=""
for tool in "$gp_fit" "$gp_cv" "$gp_eval" "$gp_sim" "$gp_residual"; do
  grep -q -- '--version' <<<"$("$tool" --help)" || fail "$(basename "$tool") --help lacks --version"
  v=$("$tool" --version) || fail "$(basename "$tool") --version exited $?"
  [ -n "$v" ] || fail "$(basename "$tool") --version printed nothing"
  versions+="$v"$'\n'
done
[ "$(sort -u <<<"$versions" | grep -c .)" -eq 1 ] || fail "the tools print different versions: $versions"

# The older spellings still work, with one note on stderr each.
data=$datasets/pendulum.csv
head -n 152 "$data" > "$work/small.csv"
note() { grep -c "note: $1 is deprecated; use $2" "$3"; }
"$gp_cv" --data "$work/small.csv" --kernels "se_ard;linear" --folds 3 --restarts 0 --quiet \
  --export-best "$work/best_old.json" > "$work/cv_old.out" 2> "$work/cv_old.err" || fail "gp-cv with the old spellings exited $?"
[ -s "$work/best_old.json" ] || fail "gp-cv --export-best wrote nothing"
[ "$(note --export-best --out "$work/cv_old.err")" -eq 1 ] || fail "gp-cv --export-best: no one-line note"
[ "$(note --kernels --kernel "$work/cv_old.err")" -eq 1 ] || fail "gp-cv --kernels: no one-line note"
# The new spellings: --kernel several times is the ';' list, and writes the same model.
"$gp_cv" --data "$work/small.csv" --kernel se_ard --kernel linear --folds 3 --restarts 0 --quiet \
  --out "$work/best_new.json" > "$work/cv_new.out" 2> "$work/cv_new.err" || fail "gp-cv --kernel --kernel --out exited $?"
grep -q 'deprecated' "$work/cv_new.err" && fail "gp-cv's new spellings print a deprecation note"
# The tables differ only in the file the best model went to.
cmp -s <(grep -v '^best:' "$work/cv_old.out") <(grep -v '^best:' "$work/cv_new.out") ||
  fail "gp-cv: --kernel twice ranks otherwise than --kernels 'a;b'"
"$gp_cv" --data "$work/small.csv" --kernel "se_ard;linear" --folds 3 --restarts 0 --quiet > "$work/cv_list.out" ||
  fail "gp-cv --kernel 'a;b' exited $?"
cmp -s <(grep -v '^best:' "$work/cv_old.out") <(grep -v '^best:' "$work/cv_list.out") || fail "gp-cv: --kernel 'a;b' ranks otherwise than --kernels 'a;b'"

"$gp_fit" --data "$data" --restarts 0 --quiet --out "$work/pend.json" > /dev/null 2>&1 || fail "gp-fit --out"
"$gp_eval" --model "$work/pend.json" --data "$data" --no-report --error-bound calibrated:0.9 \
  --model-out "$work/bounded_old.json" > /dev/null 2> "$work/eval_old.err" || fail "gp-eval --model-out exited $?"
[ -s "$work/bounded_old.json" ] || fail "gp-eval --model-out wrote nothing"
[ "$(note --model-out --out "$work/eval_old.err")" -eq 1 ] || fail "gp-eval --model-out: no one-line note"
"$gp_eval" --model "$work/pend.json" --data "$data" --no-report --error-bound calibrated:0.9 \
  --out "$work/bounded_new.json" > /dev/null 2> "$work/eval_new.err" || fail "gp-eval --out exited $?"
cmp -s "$work/bounded_old.json" "$work/bounded_new.json" || fail "gp-eval: --out writes otherwise than --model-out"

# --json where the data would share stdout needs --out; with it, a summary.
expect 2 'give --out' -- "$gp_sim" generate pendulum --json
expect 0 '"rows": 500' -- "$gp_sim" generate pendulum --seed 1 --json --out "$work/p.csv"
cmp -s "$work/p.csv" "$datasets/pendulum_clean.csv" || fail "gp-sim generate pendulum --seed 1 is not the bundled file"
expect 0 '"subcommand": "chain"' -- "$gp_sim" chain --rows 20 --json --out "$work/c.csv"
expect 2 'give --out' -- "$gp_sim" chain --rows 20 --json

if [ "$failures" -ne 0 ]; then echo "$failures failure(s)"; exit 1; fi
echo "all command-line convention checks passed"
