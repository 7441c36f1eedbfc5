#!/usr/bin/env python3
"""Real-data evidence for explicit basis functions (issue 13): GP-only against GP + linear basis
on the Baxter log, trained on trajectories 1-8 and tested on 9-10.

Reads ../shared/data/baxter/baxter_trajectories.csv (beside the repository; not part of it, see
that folder's README) and says so and exits 0 when it is absent. There is no Baxter URDF in the
project yet, so the targets are the measured torques tau1..tau7 themselves, not residuals of a
nominal model: the basis then has to carry what a rigid-body model would. ddq = (dq_next - dq) / 0.01
(the log is about 100 Hz). Every --every-th row of trajectories 1-8 trains, every 4th row of
9-10 tests. For each basis: gp-fit (SE-ARD, --restarts 1), then gp-eval on the test rows; prints
per joint SMSE, MSLL, 2-sigma coverage, and the share of test rows outside the training region
with the 2-sigma coverage there.

Usage: /usr/bin/python3 tools/bench/baxter_basis.py [--build build] [--work /tmp/gpcomp-baxter]
       [--every 16] [--kernel se_ard] [--bases none,linear]
"""
import argparse
import csv
import json
import os
import subprocess
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
BAXTER = os.path.join(os.path.dirname(ROOT), "shared", "data", "baxter", "baxter_trajectories.csv")


def names(prefix):
    return [f"{prefix}{i}" for i in range(1, 8)]


def write_split(path, rows):
    with open(path, "w") as out:
        out.write(",".join(names("q") + names("dq") + names("ddq") + names("tau")) + "\n")
        for r in rows:
            ddq = [(float(r[f"dq{i}_next"]) - float(r[f"dq{i}"])) / 0.01 for i in range(1, 8)]
            cells = [r[f"q{i}"] for i in range(1, 8)] + [r[f"dq{i}"] for i in range(1, 8)]
            cells += [repr(v) for v in ddq] + [r[f"tau{i}"] for i in range(1, 8)]
            out.write(",".join(cells) + "\n")


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--build", default=os.path.join(ROOT, "build"))
    parser.add_argument("--work", default="/tmp/gpcomp-baxter")
    parser.add_argument("--every", type=int, default=16)
    parser.add_argument("--kernel", default="se_ard")
    parser.add_argument("--bases", default="none,linear")
    args = parser.parse_args()
    if not os.path.exists(BAXTER):
        print(f"baxter_basis: {BAXTER} is not here; nothing to measure", file=sys.stderr)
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
                        "--outputs", outputs, "--kernel", args.kernel, "--basis", basis, "--restarts", "1",
                        "--threads", "2", "--quiet", "--out", model], check=True, capture_output=True)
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
