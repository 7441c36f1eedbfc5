#!/usr/bin/env python3
"""Real-data evidence for explicit basis functions (issue 13) on the Baxter log, trained on
trajectories 1-8 and tested on 9-10: GP only, a linear basis, the rigid-body regressor of
datasets/urdf/baxter_left_arm.urdf alone (--kernel none: Bayesian linear regression on the
regressor, classical identification) and beside the GP.

Reads ../shared/data/baxter/baxter_trajectories.csv (beside the repository; not part of it, see
that folder's README) and says so and exits 0 when it is absent. The targets are the measured
torques: the rbd basis then carries the whole rigid-body model (its beta is the inertial
parameters themselves, not corrections), the GP what the URDF's physics does not explain (the
shoulder's counterbalance spring, friction beyond viscous and Coulomb). The log's columns are in
the joint order e0, e1, s0, s1, w0, w1, w2 (checked with gravity torques at the slowest rows:
datasets/urdf/README.md), not the one the log's README states; the CSVs written here name them
by the URDF's joints (q_left_s0, ...), in the chain's order. ddq = (dq_next - dq) / 0.01 (the log
is about 100 Hz). Every --every-th row of trajectories 1-8 trains, every 4th row of 9-10 tests.
For each basis: gp-fit (--restarts 1), then gp-eval on the test rows; prints per joint SMSE,
MSLL, 2-sigma coverage, and the share of test rows outside the training region with the 2-sigma
coverage there.

Usage: /usr/bin/python3 tools/bench/baxter_basis.py [--build build] [--work /tmp/gpcomp-baxter]
       [--every 16] [--kernel se_ard] [--bases none,linear,rbd_alone,rbd,rbd_none]
"""
import csv
import json
import os
import subprocess
import sys

from baxter_log import BAXTER, URDF, arguments, log_is_here

# The chain's joints, base to tip, and the log column (1-based) that holds each.
JOINTS = ["left_s0", "left_s1", "left_e0", "left_e1", "left_w0", "left_w1", "left_w2"]
LOG_COLUMN = {"left_e0": 1, "left_e1": 2, "left_s0": 3, "left_s1": 4, "left_w0": 5, "left_w1": 6, "left_w2": 7}


def names(prefix):
    return [f"{prefix}_{j}" for j in JOINTS]


def write_split(path, rows):
    with open(path, "w") as out:
        out.write(",".join(names("q") + names("dq") + names("ddq") + names("tau")) + "\n")
        for r in rows:
            cols = [LOG_COLUMN[j] for j in JOINTS]
            ddq = [(float(r[f"dq{i}_next"]) - float(r[f"dq{i}"])) / 0.01 for i in cols]
            cells = [r[f"q{i}"] for i in cols] + [r[f"dq{i}"] for i in cols]
            cells += [repr(v) for v in ddq] + [r[f"tau{i}"] for i in cols]
            out.write(",".join(cells) + "\n")


def basis_flags(basis):
    rbd = ["--basis", "rbd", "--urdf", URDF]
    return {"none": [], "linear": ["--basis", "linear"],
            "rbd_alone": rbd,  # with --kernel none
            "rbd": rbd, "rbd_none": rbd + ["--basis-share", "none"]}[basis]


def main():
    parser = arguments(__doc__, "/tmp/gpcomp-baxter")
    parser.add_argument("--kernel", default="se_ard")
    parser.add_argument("--bases", default="none,linear,rbd_alone,rbd,rbd_none")
    args = parser.parse_args()
    if not log_is_here("baxter_basis"):
        return 0
    os.makedirs(args.work, exist_ok=True)
    with open(BAXTER) as f:
        log = list(csv.DictReader(f))
    train = [r for r in log if int(float(r["traj"])) <= 8][::args.every]
    test = [r for r in log if int(float(r["traj"])) >= 9][::4]
    train_csv, test_csv = os.path.join(args.work, "train.csv"), os.path.join(args.work, "test.csv")
    write_split(train_csv, train)
    write_split(test_csv, test)
    inputs = ",".join(names("q") + names("dq") + names("ddq"))
    outputs = ",".join(names("tau"))
    print(f"train: {len(train)} rows of trajectories 1-8 (every {args.every}th), test: {len(test)} rows of 9-10 (every 4th); "
          f"kernel {args.kernel}, --restarts 1, --threads 2")
    print("| basis | joint | SMSE | MSLL | coverage 2 sigma | test rows outside region | coverage 2 sigma outside |")
    print("|---|---|---|---|---|---|---|")
    for basis in args.bases.split(","):
        model = os.path.join(args.work, f"model_{basis}.json")
        subprocess.run([os.path.join(args.build, "tools", "gp-fit", "gp-fit"), "--data", train_csv, "--inputs", inputs,
                        "--outputs", outputs, "--kernel", "none" if basis == "rbd_alone" else args.kernel,
                        "--optimizer", "ceres:bfgs", "--restarts", "1", "--threads", "2", "--quiet", "--out", model]
                       + basis_flags(basis),
                       check=True, capture_output=True)
        report = json.loads(subprocess.run([os.path.join(args.build, "tools", "gp-eval", "gp-eval"), "--model", model,
                                            "--data", test_csv, "--no-report", "--json"],
                                           check=True, capture_output=True, text=True).stdout)
        region = report["training_region"]
        for m in report["metrics"]:
            outside = m["outside_training_region"]
            out_cov = "n/a" if outside["count"] == 0 else f"{100 * outside['coverage_2sigma']:.1f} %"
            print(f"| {basis} | {m['name']} | {m['smse']:.4f} | {m['msll']:.3f} | {100 * m['coverage_2sigma']:.1f} % | "
                  f"{100 * region['share_outside']:.1f} % | {out_cov} |", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
