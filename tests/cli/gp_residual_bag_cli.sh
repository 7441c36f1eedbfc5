#!/usr/bin/env bash
# gp-residual --bag: ROS 2 bags written by independent writers (tests/data/bags) give the same
# residuals as the same data through the CSV path; the bag's table exports to CSV; topics merge;
# bad input exits with its code, names the bag, topic and message, and writes nothing.
# Usage: gp_residual_bag_cli.sh GP_RESIDUAL TEST_DATA_DIR WORK_DIR
set -u
gp_residual=$1
data=$2
work=$3
bags=$data/bags
urdf=$data/planar2_nominal.urdf
rm -rf "$work" && mkdir -p "$work"
failures=0
source "$(dirname "$0")/lib.sh"  # fail, expect_error, json_check
body() { tail -n +2 "$1"; }  # a data set without its first line (the command that made it)

# ---- the CSV path: the writer's own table of the same values
"$gp_residual" --log "$bags/planar2.csv" --urdf "$urdf" --q q_joint1,q_joint2 --dq dq_joint1,dq_joint2 \
  --tau tau_joint1,tau_joint2 --time t --differentiate savgol:11:3 --trim 5 --out "$work/csv.csv" 2> /dev/null || fail "CSV path"

# ---- every storage gives those residuals bit for bit; the joints found by the URDF's names
for bag in planar2_zstd.mcap planar2_lz4.mcap planar2_plain.mcap planar2_db3 planar2_db3/planar2_db3_0.db3; do
  "$gp_residual" --bag "$bags/$bag" --urdf "$urdf" --differentiate savgol:11:3 --trim 5 --out "$work/bag.csv" 2> "$work/err.txt" ||
    fail "$bag exited $?: $(cat "$work/err.txt")"
  cmp -s <(body "$work/csv.csv") <(body "$work/bag.csv") || fail "$bag: residuals differ from the CSV path's"
  grep -q "390 rows (trimmed), 1 run, 2 joints (base_link -> tool); ddq by savgol:11:3; time: header; not in the chain: gripper" \
    "$work/err.txt" || fail "$bag summary: $(cat "$work/err.txt")"
done
head -1 "$work/bag.csv" | grep -q '^# gp-residual --bag ' || fail "first line is not the command"

# ---- positions and efforts on two topics merge to the same residuals (the split bag has 200 rows)
"$gp_residual" --log <(head -201 "$bags/planar2.csv") --urdf "$urdf" --q q_joint1,q_joint2 --dq dq_joint1,dq_joint2 \
  --tau tau_joint1,tau_joint2 --time t --out "$work/csv200.csv" 2> /dev/null || fail "CSV path, 200 rows"
"$gp_residual" --bag "$bags/planar2_split.mcap" --topic /arm/positions,/arm/efforts --urdf "$urdf" --out "$work/split.csv" 2> /dev/null ||
  fail "split topics"
cmp -s <(body "$work/csv200.csv") <(body "$work/split.csv") || fail "split topics: residuals differ"
"$gp_residual" --bag "$bags/planar2_split.mcap" --topic /arm/positions --topic /arm/efforts --urdf "$urdf" --out "$work/split2.csv" 2> /dev/null ||
  fail "--topic twice"
cmp -s <(body "$work/split.csv") <(body "$work/split2.csv") || fail "--topic A --topic B differs from --topic A,B"

# ---- export: no URDF, every joint; the exported table through the CSV path gives the bag's residuals
"$gp_residual" --bag "$bags/planar2_zstd.mcap" --out "$work/log.csv" 2> "$work/err.txt" || fail "export exited $?"
sed -n 2p "$work/log.csv" | grep -qx 't,q_gripper,q_joint2,q_joint1,dq_gripper,dq_joint2,dq_joint1,tau_gripper,tau_joint2,tau_joint1' ||
  fail "export header: $(sed -n 2p "$work/log.csv")"
grep -q "400 rows, 3 joints from .*planar2_zstd.mcap; time: header, t = 0 at 1700000000900000000 ns" "$work/err.txt" ||
  fail "export summary: $(cat "$work/err.txt")"
"$gp_residual" --log "$work/log.csv" --urdf "$urdf" --q q_joint1,q_joint2 --dq dq_joint1,dq_joint2 \
  --tau tau_joint1,tau_joint2 --time t --differentiate savgol:11:3 --trim 5 --out "$work/reread.csv" 2> /dev/null || fail "re-read"
cmp -s <(body "$work/csv.csv") <(body "$work/reread.csv") || fail "exported table: residuals differ"
"$gp_residual" --bag "$bags/planar2_zstd.mcap" --time-source receive --quiet > "$work/receive.csv" || fail "receive time to stdout"
sed -n 5p "$work/receive.csv" | grep -q '^0.00202,' || fail "receive time: $(sed -n 5p "$work/receive.csv" | cut -c1-40)"

# ---- --json: the bag's part of the summary
"$gp_residual" --bag "$bags/planar2_db3" --urdf "$urdf" --json --out "$work/res.csv" > "$work/summary.json" || fail "--json"
json_check "$work/summary.json" 'd["log"] is None' 'd["bag"]["topics"] == ["/joint_states"]' 'd["bag"]["time_source"] == "header"' \
  'd["bag"]["start_time_ns"] == 1700000000900000000' 'd["bag"]["other_joints"] == ["gripper"]' 'd["bag"]["velocity"]' 'd["rows"] == 400'

# ---- bad input: exit code, the bag, topic and message at fault, no output file
expect_error 6 "no topic /nope (the bag has /chatter (std_msgs/msg/String, 5 messages)" \
  "$gp_residual" --bag "$bags/planar2_zstd.mcap" --topic /nope --urdf "$urdf"
expect_error 17 "topic /chatter carries std_msgs/msg/String, not sensor_msgs/msg/JointState" \
  "$gp_residual" --bag "$bags/planar2_lz4.mcap" --topic /chatter --urdf "$urdf"
expect_error 9 "planar2_zstd.mcap:/joint_states_nan:21: joint joint1's effort is NaN" \
  "$gp_residual" --bag "$bags/planar2_zstd.mcap" --topic /joint_states_nan --urdf "$urdf"
expect_error 16 "planar2_zstd.mcap:/joint_states_backwards:31: the header stamp goes back 5000000 ns from message 30" \
  "$gp_residual" --bag "$bags/planar2_zstd.mcap" --topic /joint_states_backwards --urdf "$urdf"
expect_error 6 "joint hinge has no positions in the JointState messages (joints there: gripper, joint2, joint1)" \
  "$gp_residual" --bag "$bags/planar2_zstd.mcap" --urdf "$data/pendulum_nominal.urdf"
head -c 30000 "$bags/planar2_zstd.mcap" > "$work/cut.mcap"
expect_error 17 "cut.mcap: byte 27984: a record (opcode 6) of 4775 bytes runs past the end of the file" \
  "$gp_residual" --bag "$work/cut.mcap" --urdf "$urdf"
expect_error 17 "neither an MCAP nor a sqlite3 file" "$gp_residual" --bag "$bags/planar2.csv"
expect_error 3 "absent.mcap: cannot open the bag file" "$gp_residual" --bag "$work/absent.mcap"
expect_error 2 "time source 'arrival'" "$gp_residual" --bag "$bags/planar2_zstd.mcap" --time-source arrival
expect_error 2 "--bag excludes --q" "$gp_residual" --bag "$bags/planar2_zstd.mcap" --urdf "$urdf" --q q_joint1
expect_error 2 "excludes" "$gp_residual" --bag "$bags/planar2_zstd.mcap" --log "$bags/planar2.csv" --urdf "$urdf"
expect_error 2 "--strict, --report-dir and --tau-scale need the nominal model: give --urdf" \
  "$gp_residual" --bag "$bags/planar2_zstd.mcap" --tau-scale 1,1,1
expect_error 2 "give the log: --log LOG.csv or --bag BAG" "$gp_residual" --urdf "$urdf"
expect_error 2 "--urdf is required" "$gp_residual" --log "$bags/planar2.csv" --q q_joint1 --tau tau_joint1 --time t
expect_error 2 "--q and --tau are required with --log" "$gp_residual" --log "$bags/planar2.csv" --urdf "$urdf" --time t

[ "$failures" -eq 0 ] && echo "gp_residual_bag_cli: all passed" || echo "gp_residual_bag_cli: $failures failures"
exit $((failures > 0))
