#!/usr/bin/env python3
"""Real-data evidence for thinning and the selection by held-out time blocks on the Baxter log:
do more rows from the same trajectories make the default fit worse?

Trajectories 1-8 train, 9-10 test (every 4th row), as in baxter_basis.py, whose joint mapping,
URDF and acceleration recipe this script shares. The training rows are every 16th, 8th and 4th
row of trajectories 1-8 (160, 80 and 40 ms apart: 1x, 2x and 4x the rows), written with the time
t = t_index x 0.01 s and the run column traj. For each: the rbd basis alone (--kernel none), the
defaults with the rbd basis (--basis rbd: --thin auto --select blocked:5) and, where --old lists
the spacing, the fit before thinning and selection (--thin none --select none), and where --ou lists
it, the rbd basis + SE-ARD with noise correlated in time on every row (--noise ou --thin none
--select none), and the defaults with --noise ou (the correlated-noise candidate in the selection).
--models picks which of the basis alone and the two defaults run. gp-fit --restarts 1 --threads 2, then
gp-eval on the test rows. Prints per model and joint the test SMSE and 2-sigma
coverage, the rows kept and each joint's choice, and the fit's seconds.

Reads ../shared/data/baxter/baxter_trajectories.csv (beside the repository, not part of it) and
says so and exits 0 when it is absent.

Usage: /usr/bin/python3 tools/bench/baxter_time.py [--build build] [--work /tmp/gpcomp-baxter-time]
       [--every 16,8,4] [--old 16] [--ou 16] [--models "basis alone,defaults"]
"""
import argparse
import csv
import json
import os
import subprocess
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import baxter_basis as bx  # noqa: E402  (the joint mapping, URDF and file location)


def write_split(path, rows):
    cols = [bx.LOG_COLUMN[j] for j in bx.JOINTS]
    with open(path, "w") as out:
        out.write(",".join(["t", "traj"] + bx.names("q") + bx.names("dq") + bx.names("ddq") + bx.names("tau")) + "\n")
        for r in rows:
            ddq = [(float(r[f"dq{i}_next"]) - float(r[f"dq{i}"])) / 0.01 for i in cols]
            cells = [repr(0.01 * int(float(r["t_index"]))), str(int(float(r["traj"])))]
            cells += [r[f"q{i}"] for i in cols] + [r[f"dq{i}"] for i in cols]
            cells += [repr(v) for v in ddq] + [r[f"tau{i}"] for i in cols]
            out.write(",".join(cells) + "\n")


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--build", default=os.path.join(bx.ROOT, "build"))
    parser.add_argument("--work", default="/tmp/gpcomp-baxter-time")
    parser.add_argument("--every", default="16,8,4")
    parser.add_argument("--old", default="16", help="spacings (every) at which to fit --thin none --select none too")
    parser.add_argument("--ou", default="", help="spacings (every) at which to fit --noise ou --thin none --select none")
    parser.add_argument("--models", default="basis alone,defaults",
                        help="which of 'basis alone', 'defaults' and 'defaults with --noise ou' to fit")
    args = parser.parse_args()
    if not os.path.exists(bx.BAXTER):
        print(f"baxter_time: {bx.BAXTER} is not here; nothing to measure", file=sys.stderr)
        return 0
    os.makedirs(args.work, exist_ok=True)
    with open(bx.BAXTER) as f:
        log = list(csv.DictReader(f))
    test = [r for r in log if int(float(r["traj"])) >= 9][::4]
    test_csv = os.path.join(args.work, "test.csv")
    write_split(test_csv, test)
    inputs = ",".join(bx.names("q") + bx.names("dq") + bx.names("ddq"))
    outputs = ",".join(bx.names("tau"))
    rbd = ["--basis", "rbd", "--urdf", bx.URDF, "--run", "traj"]
    models = {"basis alone": ["--kernel", "none", "--thin", "none", "--select", "none"],
              "defaults": [],
              "no thinning, no selection": ["--thin", "none", "--select", "none"],
              "noise ou, every row": ["--noise", "ou", "--thin", "none", "--select", "none"],
              "defaults with --noise ou": ["--noise", "ou"]}
    old = [int(e) for e in args.old.split(",") if e]
    ou = [int(e) for e in args.ou.split(",") if e]
    chosen_models = [m.strip() for m in args.models.split(",") if m.strip()]
    print(f"test: {len(test)} rows of trajectories 9-10 (every 4th); gp-fit --basis rbd --restarts 1 --threads 2")
    print("| training rows (spacing) | model | rows kept | SMSE " + " | ".join(bx.JOINTS) + " | 2-sigma coverage | "
          "chosen | fit s |")
    print("|---|---|---|" + "---|" * len(bx.JOINTS) + "---|---|---|")
    for every in [int(e) for e in args.every.split(",")]:
        train = [r for r in log if int(float(r["traj"])) <= 8][::every]
        train_csv = os.path.join(args.work, f"train_{every}.csv")
        write_split(train_csv, train)
        for name, flags in models.items():
            if name.startswith("no thinning") and every not in old:
                continue
            if name.startswith("noise ou") and every not in ou:
                continue
            if name in ("basis alone", "defaults", "defaults with --noise ou") and name not in chosen_models:
                continue
            model = os.path.join(args.work, f"model_{every}_{name.replace(' ', '_').replace(',', '')}.json")
            begin = time.time()
            fit = json.loads(subprocess.run(
                [os.path.join(args.build, "tools", "gp-fit", "gp-fit"), "--data", train_csv, "--inputs", inputs,
                 "--outputs", outputs, "--optimizer", "ceres:bfgs", "--restarts", "1", "--threads", "2", "--quiet", "--json",
                 "--out", model]
                + rbd + flags, check=True, capture_output=True, text=True).stdout)
            seconds = time.time() - begin
            report = json.loads(subprocess.run(
                [os.path.join(args.build, "tools", "gp-eval", "gp-eval"), "--model", model, "--data", test_csv,
                 "--no-report", "--json"], check=True, capture_output=True, text=True).stdout)
            smse = " | ".join(f"{m['smse']:.3g}" for m in report["metrics"])
            cover = [100 * m["coverage_2sigma"] for m in report["metrics"]]
            chosen = [o["chosen"] for o in fit["selection"]["outputs"]]
            picks = "-" if not chosen else ", ".join(
                f"{sum(c == n for c in chosen)} {n}" for n in ("basis alone", "basis + kernel", "basis + kernel + correlated noise")
                if any(c == n for c in chosen))
            print(f"| {len(train)} ({10 * every} ms) | {name} | {fit['thinning']['rows_kept']} | {smse} | "
                  f"{min(cover):.0f}-{max(cover):.0f} % | {picks} | {seconds:.0f} |", flush=True)
            if name.startswith("noise ou"):
                with open(model) as f:
                    outs = json.load(f)["provenance"]["outputs"]
                print("  correlated noise time scale [s]: " + ", ".join(
                    f"{o['correlated_noise']['time_scale']:.3g}" for o in outs), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
