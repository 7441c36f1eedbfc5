#!/usr/bin/env bash
# gp-fit split over MPI processes (GPCOMP_MPI): the same model file bytes for K = 1, 2, 3 and for
# a plain run without mpirun; a CSV error in the last process's slice names its file line as a
# plain run does; an error in the fit, and a process that dies, end the whole job with a non-zero
# exit and no model file.
#   gp_fit_mpi.sh GP_FIT DATASETS WORKDIR
set -uo pipefail
gp_fit=$1 datasets=$2 work=$3
failures=0
source "$(dirname "$0")/lib.sh"
rm -rf "$work" && mkdir -p "$work" && cd "$work" || exit 1

export SOURCE_DATE_EPOCH=1800000000  # one fitted_at, so that files compare byte for byte
# 2000 rows in blocks of 32: 63 blocks, 8 row groups; three outputs' worth of evaluations. A split
# fit has no time (each process holds only its rows), so the plain fit is given none either: with
# one it would thin the rows. (--time none stays last: the cases below replace items by index.)
fit=(--data "$datasets/planar2.csv" --inputs q_1,q_2,dq_1,dq_2,ddq_1,ddq_2 --outputs residual_1,residual_2 --method vfe
     --inducing 24 --block-rows 32 --restarts 1 --quiet --out model.json --time none)

# Also FITC with a linear basis on 1997 rows (not a multiple of 4) in blocks of 29: the processes'
# arrays then start at other offsets than one process's, which must not move a bit.
head -n 1999 "$datasets/planar2.csv" >odd.csv
odd=(--data "$work/odd.csv" --inputs q_1,q_2,dq_1,dq_2,ddq_1,ddq_2 --outputs residual_1,residual_2 --method fitc
     --basis linear --inducing 16 --block-rows 29 --restarts 0 --max-iters 40 --quiet --out model.json --time none)
for case in fit odd; do
  declare -n flags=$case
  mkdir "$case" && (cd "$case" && "$gp_fit" "${flags[@]}" >log 2>&1) || fail "$case: plain fit failed: $(cat $case/log)"
  for k in 1 2 3; do
    mkdir "$case/np$k"
    (cd "$case/np$k" && "${mpirun_[@]}" -np "$k" "$gp_fit" "${flags[@]}" >log 2>&1) ||
      fail "$case: mpirun -np $k failed: $(head -5 $case/np$k/log)"
    if cmp -s "$case/model.json" "$case/np$k/model.json"; then
      echo "ok: $case: mpirun -np $k writes the plain run's model bytes"
    else
      fail "$case: mpirun -np $k: model.json differs from the plain run's"
    fi
  done
  unset -n flags
done
mkdir np2 np3
cp fit/np3/log np3/log
grep -q "3 processes; peak memory per process" np3/log || fail "np 3 does not report its processes' memory"
grep -q "gp-fit: 2000 rows" np3/log || fail "np 3 does not count all 2000 rows: $(head -1 np3/log)"
(cd np2 && "${mpirun_[@]}" -np 2 "$gp_fit" "${fit[@]}" --json >summary.json 2>/dev/null) || fail "np 2 --json failed"
json_check np2/summary.json 'd["processes"] == 2' 'len(d["peak_memory_mib"]) == 2' \
  '0 < d["bytes_per_evaluation"] < 1e6'

# A bad cell on line 1801 lies in the third process's byte range.
python3 - "$datasets/planar2.csv" bad.csv <<'EOF'
import sys
lines = open(sys.argv[1]).read().split("\n")
header = lines[1].split(",")
fields = lines[1800].split(",")
fields[header.index("q_1")] = "oops"
lines[1800] = ",".join(fields)
open(sys.argv[2], "w").write("\n".join(lines))
EOF
bad=("${fit[@]}")
bad[1]=bad.csv
plain_message=$("$gp_fit" "${bad[@]}" 2>&1)
plain_status=$?
[ "$plain_status" -eq 8 ] || fail "plain run of bad.csv exited $plain_status, expected 8"
split_message=$("${mpirun_[@]}" -np 3 "$gp_fit" "${bad[@]}" 2>&1)
split_status=$?
[ "$split_status" -eq 8 ] || fail "mpirun -np 3 on bad.csv exited $split_status, expected 8"
first=$(grep -m1 'gp-fit: error' <<<"$split_message")
[ "$first" = "$plain_message" ] || fail "np 3 says '$first', a plain run '$plain_message'"
[ "$(grep -c 'gp-fit: error' <<<"$split_message")" -eq 1 ] || fail "np 3 printed the CSV error more than once"
grep -q 'bad.csv:1801: ' <<<"$first" && echo "ok: the third process's CSV error names line 1801"
[ -e model.json ] && fail "a failed run left model.json"

# A fit that fails on every process (more inducing inputs than rows): usage error, no file.
many=("${fit[@]}")
many[9]=3000 many[16]=none.json  # --inducing 3000 --out none.json
expect 2 'more than the 2000 rows' -- "${mpirun_[@]}" -np 2 "$gp_fit" "${many[@]}"
[ -e none.json ] && fail "a failed fit left none.json"

# What a split fit does not take is refused once, before any file is read (agreed, exit 2).
exact=("${fit[@]}")
exact[7]=exact exact[16]=exact.json
expect 2 'is sparse: give --method vfe or fitc' -- "${mpirun_[@]}" -np 2 "$gp_fit" "${exact[@]}"
[ -e exact.json ] && fail "a refused split fit left exact.json"
expect 2 "--thin SECONDS needs the rows' times, which one process holds only" -- \
  "${mpirun_[@]}" -np 2 "$gp_fit" "${fit[@]:0:16}" thin.json --thin 0.1
[ -e thin.json ] && fail "a refused --thin left thin.json"
few=("${fit[@]}")
few[11]=1000 few[16]=few.json  # 2000 rows in blocks of 1000: 2 row groups for 3 processes
message=$("${mpirun_[@]}" -np 3 "$gp_fit" "${few[@]}" 2>&1)
status=$?
[ "$status" -eq 2 ] || fail "3 processes on 2 row groups exited $status, expected 2"
[ "$(grep -c 'make 2 row groups, fewer than the 3 processes' <<<"$message")" -eq 1 ] ||
  fail "3 processes on 2 row groups: $(head -3 <<<"$message")"
[ -e few.json ] && fail "a refused split fit left few.json"

# A process killed mid-fit ends the job: mpirun exits non-zero, in bounded time, with no file.
long=("${fit[@]}")
long[9]=96 long[13]=5 long[16]=killed.json  # --inducing 96 --restarts 5: long enough to be caught running
"${mpirun_[@]}" -np 3 "$gp_fit" "${long[@]}" >killed.log 2>&1 &
job=$!
victim=""
for _ in $(seq 100); do
  for pid in $(pgrep -f -- "killed.json" || true); do
    if tr '\0' '\n' <"/proc/$pid/environ" 2>/dev/null | grep -qx 'OMPI_COMM_WORLD_RANK=2'; then victim=$pid; fi
  done
  [ -n "$victim" ] && break
  sleep 0.1
done
if [ -z "$victim" ]; then
  fail "found no process of rank 2 to stop"
else
  sleep 0.5
  kill -9 "$victim"
  status=0
  timeout 60 tail --pid="$job" -f /dev/null || fail "mpirun did not end within 60 s of a killed process"
  wait "$job" || status=$?
  [ "$status" -ne 0 ] && echo "ok: a killed process ends the job (mpirun exit $status)" || fail "mpirun exited 0 after a process was killed"
  [ -e killed.json ] && fail "a killed job left killed.json"
fi

echo "$failures failures"
[ "$failures" -eq 0 ]
