#!/usr/bin/env python3
"""The Baxter log through the whole pipeline, joint by joint: gp-residual (the convention check,
Savitzky-Golay accelerations) then gp-fit with the rbd basis of
datasets/urdf/baxter_left_arm.urdf, trained on trajectories 1-8 and tested on 9-10. Compares the
basis as it was (a fixed Coulomb velocity of 0.01 rad/s, no torque offset), with the offset
column, with the defaults (each joint's v_c learned, the offset column) and with an offset per
run (--torque-offset run over the eight training runs), and prints each joint's learned v_c, its
offset and the offset's sd between runs.

Reads ../shared/data/baxter/baxter_trajectories.csv (beside the repository; not part of it) and
says so and exits 0 when it is absent. The log's columns are in the joint order e0, e1, s0, s1,
w0, w1, w2 (the convention check finds it: tools/bench/baxter_check.sh). Every --every-th row of
trajectories 1-8 trains, every 4th row of 9-10 tests; the runs are told apart by the time, which
starts again at 0 in each.

Usage: /usr/bin/python3 tools/bench/baxter_friction.py [--build build] [--work /tmp/gpcomp-baxter-friction]
       [--every 16] [--differentiate savgol:11:3]
"""
import csv
import json
import os
import subprocess
import sys

from baxter_log import BAXTER, URDF, arguments, log_is_here

ORDER = [3, 4, 1, 2, 5, 6, 7]  # the log's column of each chain joint, s0 .. w2
VARIANTS = {
    "fixed 0.01, no offset": ["--coulomb-velocity", "0.01", "--torque-offset", "none"],
    "fixed 0.01, offset": ["--coulomb-velocity", "0.01"],
    "learned, offset (default)": [],
    "learned, offset per run": ["--torque-offset", "run", "--run", "run"],
}


def tool(build, name):
    return os.path.join(build, "tools", name, name)


def split_runs(path):
    """The residual table's header and its rows, one list per run (time starts again at 0)."""
    with open(path) as f:
        lines = [line for line in f if not line.startswith("#")]
    header = lines[0].rstrip("\n").split(",")
    runs, previous = [], None
    for row in csv.reader(lines[1:]):
        t = float(row[0])
        if previous is None or t < previous:
            runs.append([])
        runs[-1].append(row)
        previous = t
    return header, runs


def write(path, header, rows):
    with open(path, "w") as out:
        out.write(",".join(header) + "\n")
        for r in rows:
            out.write(",".join(r) + "\n")


def main():
    parser = arguments(__doc__, "/tmp/gpcomp-baxter-friction")
    parser.add_argument("--differentiate", default="savgol:11:3")
    args = parser.parse_args()
    if not log_is_here("baxter_friction"):
        return 0
    os.makedirs(args.work, exist_ok=True)
    residuals = os.path.join(args.work, "residuals.csv")
    columns = {kind: ",".join(f"{kind}{k}" for k in ORDER) for kind in ("q", "dq", "tau")}
    check = subprocess.run([tool(args.build, "gp-residual"), "--log", BAXTER, "--urdf", URDF, "--run", "traj", "--dt", "0.01",
                            "--q", columns["q"], "--dq", columns["dq"], "--tau", columns["tau"],
                            "--differentiate", args.differentiate, "--out", residuals],
                           check=True, capture_output=True, text=True)
    print("gp-residual's check:")
    for line in check.stderr.splitlines():
        if "check:" in line:
            print("  " + line.split("check: ", 1)[1])
    header, runs = split_runs(residuals)
    if len(runs) != 10:
        raise SystemExit(f"baxter_friction: expected 10 runs in {residuals}, found {len(runs)}")
    header = header + ["run"]  # numbered from 1, for --torque-offset run
    runs = [[row + [str(k + 1)] for row in run] for k, run in enumerate(runs)]
    train = [r for run in runs[:8] for r in run][::args.every]
    test = [r for run in runs[8:] for r in run][::4]
    train_csv, test_csv = os.path.join(args.work, "train.csv"), os.path.join(args.work, "test.csv")
    write(train_csv, header, train)
    write(test_csv, header, test)
    inputs = ",".join(c for c in header if c.split("_", 1)[0] in ("q", "dq", "ddq"))
    outputs = ",".join(c for c in header if c.startswith("residual_"))
    print(f"train: {len(train)} rows of trajectories 1-8 (every {args.every}th), test: {len(test)} rows of 9-10 "
          f"(every 4th); ddq by {args.differentiate}; se_ard, --restarts 1, --threads 2, --time none")
    results = {}
    for k, (name, flags) in enumerate(VARIANTS.items()):
        model = os.path.join(args.work, f"model_{k}.json")
        fit = json.loads(subprocess.run([tool(args.build, "gp-fit"), "--data", train_csv, "--inputs", inputs, "--outputs", outputs,
                                         "--time", "none", "--optimizer", "ceres:bfgs", "--restarts", "1", "--threads", "2",
                                         "--quiet", "--json",
                                         "--basis", "rbd", "--urdf", URDF, "--out", model] + flags,
                                        check=True, capture_output=True, text=True).stdout)
        report = json.loads(subprocess.run([tool(args.build, "gp-eval"), "--model", model, "--data", test_csv, "--no-report",
                                            "--json"], check=True, capture_output=True, text=True).stdout)
        results[name] = (fit, report)
    print("| joint | " + " | ".join(f"{n}: SMSE (MSLL), coverage 2 sigma" for n in VARIANTS) +
          " | learned v_c [rad/s] | offset [N m] | sd between runs [N m] |")
    print("|---" * (len(VARIANTS) + 4) + "|")
    for j, output in enumerate(outputs.split(",")):
        cells = []
        for name in VARIANTS:
            m = results[name][1]["metrics"][j]
            cells.append(f"{m['smse']:.3f} ({m['msll']:.2f}), {100 * m['coverage_2sigma']:.1f} %")
        learned = results["learned, offset (default)"][0]["outputs"][j]
        offset = [b for b in learned["basis"] if b["column"].startswith("tau0_")]
        offset_text = f"{offset[0]['mean']:+.3f} +- {offset[0]['sd']:.3f}" if offset else "(not identifiable)"
        spread = results["learned, offset per run"][0]["outputs"][j]["run_offset_sd"]
        print(f"| {output.removeprefix('residual_')} | " + " | ".join(cells) +
              f" | {learned['coulomb_velocity']:.4f} | {offset_text} | {spread:.3f} |", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
