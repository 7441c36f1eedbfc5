#!/usr/bin/env bash
# gp-cv's fits spread over MPI processes (GPCOMP_MPI): for K = 1, 2, 3 the plain run's report.json
# (but for the "processes" it records) and exported model bytes, exact fits with leave-one-out
# and sparse ones; fits that fail on some folds fail the job once, with the plain run's message
# and exit code, and write nothing; processes that read different files are refused.
#   gp_cv_mpi.sh GP_CV DATASETS WORKDIR
set -uo pipefail
gp_cv=$1 datasets=$2 work=$3
failures=0
source "$(dirname "$0")/lib.sh"
rm -rf "$work" && mkdir -p "$work" && cd "$work" || exit 1

export SOURCE_DATE_EPOCH=1800000000  # one fitted_at, so that files compare byte for byte

# Exact: 2 kernels x (3 folds + the all-data fit) = 8 tasks; the leave-one-out pass runs on the
# all-data models, which reach process 0 as bytes from the others.
exact=(--data "$datasets/pendulum.csv" --kernel "se_ard;matern52_ard + linear" --folds 3 --loo --max-iters 30 --threads 1
       --quiet --report-dir rep --no-html --out best.json)
# Sparse, with random folds and two outputs: 1 kernel x (4 folds + 1) = 5 tasks.
sparse=(--data "$datasets/planar2.csv" --inputs q_1,q_2,dq_1,dq_2,ddq_1,ddq_2 --outputs residual_1,residual_2
        --kernel se_ard --folds 4 --scheme random --seed 3 --method vfe --inducing 16 --max-iters 40 --threads 1
        --quiet --report-dir rep --no-html --out best.json)
for case in exact sparse; do
  declare -n flags=$case
  mkdir "$case" && (cd "$case" && "$gp_cv" "${flags[@]}" >log 2>&1) || fail "$case: plain run failed: $(cat $case/log)"
  for k in 1 2 3; do
    mkdir "$case/np$k"
    (cd "$case/np$k" && "${mpirun_[@]}" -np "$k" "$gp_cv" "${flags[@]}" >log 2>&1) ||
      fail "$case: mpirun -np $k failed: $(head -5 $case/np$k/log)"
    json_check "$case/np$k/rep/report.json" "d['processes'] == $k"
    if cmp -s <(grep -v '"processes":' "$case/rep/report.json") <(grep -v '"processes":' "$case/np$k/rep/report.json"); then
      echo "ok: $case: mpirun -np $k writes the plain run's report.json"
    else
      fail "$case: mpirun -np $k: report.json differs from the plain run's"
      diff "$case/rep/report.json" "$case/np$k/rep/report.json" | head -10
    fi
    if cmp -s "$case/best.json" "$case/np$k/best.json"; then
      echo "ok: $case: mpirun -np $k exports the plain run's model bytes"
    else
      fail "$case: mpirun -np $k: best.json differs from the plain run's"
    fi
    cmp -s "$case/log" "$case/np$k/log" || fail "$case: mpirun -np $k printed other than the plain run"
  done
  unset -n flags
done
json_check exact/rep/report.json "d['processes'] == 1" "len(d['kernels']) == 2" "'loo' in d['kernels'][0]"

# 400 inducing inputs: too many for the folds' 333 or 334 training rows, not for the all-data
# fit's 500. The first fold's fit fails on process 0; the others learn it from the shared results.
failing=(--data "$datasets/pendulum.csv" --kernel se_ard --folds 3 --method vfe --inducing 400 --max-iters 3 --threads 1 --quiet
         --report-dir failed --no-html --out failed.json)
plain_message=$("$gp_cv" "${failing[@]}" 2>&1)
plain_status=$?
[ "$plain_status" -ne 0 ] || fail "the plain run of the failing folds exited 0"
for k in 2 3; do
  message=$("${mpirun_[@]}" -np "$k" "$gp_cv" "${failing[@]}" 2>&1)
  status=$?
  [ "$status" -eq "$plain_status" ] || fail "np $k on failing folds exited $status, a plain run $plain_status"
  first=$(grep -m1 'gp-cv: error' <<<"$message")
  [ "$first" = "$plain_message" ] || fail "np $k says '$first', a plain run '$plain_message'"
  [ "$(grep -c 'gp-cv: error' <<<"$message")" -eq 1 ] && echo "ok: np $k fails once, as a plain run: $first" ||
    fail "np $k printed the error other than once: $message"
done
[ -e failed ] || [ -e failed.json ] && fail "a failed run left its report or model"

# Processes that read different files (one path, machines without a shared file system) are
# refused once, before any fit.
head -n 301 "$datasets/pendulum.csv" >d0.csv
cp "$datasets/pendulum.csv" d1.csv
message=$("${mpirun_[@]}" -np 2 bash -c 'exec "$0" --data "d$OMPI_COMM_WORLD_RANK.csv" --kernel se_ard --folds 2 --quiet' \
  "$gp_cv" 2>&1)
status=$?
[ "$status" -eq 2 ] || fail "processes reading different files exited $status, expected 2"
[ "$(grep -c 'process 1 read other data than process 0' <<<"$message")" -eq 1 ] &&
  echo "ok: processes reading different files are refused once" || fail "different files: $(head -3 <<<"$message")"

echo "$failures failures"
[ "$failures" -eq 0 ]
