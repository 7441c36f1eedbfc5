#!/usr/bin/env python3
"""Optimiser benchmark (issue 12): which optimiser reaches the best log marginal likelihood, at what cost.

For each dataset, optimiser and restart count it runs `gp-fit --json` once and records the final
LML (the method's objective for VFE), the objective evaluations summed over all starts, the fit
time, and the stop reason of the best start. The summary table gives each run's gap to the best
LML any run reached on that dataset, in percent of |best|.

Datasets (made in --work on first use; the Baxter ones only when ../shared/data/baxter/ is there):
  pendulum       bundled datasets/pendulum.csv           500 rows,  3 inputs, exact
  pendulum_clean gp-sim generate pendulum --noise 0       500 rows,  3 inputs, exact (no noise)
  planar2        bundled datasets/planar2.csv            2000 rows,  6 inputs, exact, residual_1
  planar2_urdf   gp-sim generate planar2 --urdf ...       500 rows,  6 inputs, exact, residual_2
  chain3         gp-sim chain --links 3                  1000 rows,  9 inputs, exact, residual_2
  ur5e           gp-sim chain --urdf datasets/urdf/ur5e  1500 rows, 18 inputs, exact, residual_2
  chain7         gp-sim chain                            2000 rows, 21 inputs, exact, residual_1
  chain7_vfe     gp-sim chain --seed 3                   5000 rows, 21 inputs, VFE M=256, residual_3
  baxter         Baxter trajectories 1-8, every 8th row  2000 rows, 21 inputs, exact, tau_1
  baxter_vfe     Baxter trajectories 1-8, every 3rd row  5000 rows, 21 inputs, VFE M=256, tau_4
  chain7_1e5     gp-sim chain --seed 5                 100000 rows, 21 inputs, VFE M=512, residual_1
                 (only when --datasets names it: one fit takes minutes)
Baxter accelerations are (dq_next - dq) / 0.01 s (the log has none; see its README).

Usage:
  tools/bench/optimizer_benchmark.py [--build build] [--work /tmp/gpcomp-optbench]
      [--datasets a,b] [--optimizers a,b] [--restarts 0,3] [--threads 2] [--results FILE]
      [--summary-only] [--matrix]
--matrix prints one row per dataset with "gap to the best LML / evaluations / evaluations to
within 0.1 %" per optimiser and restart count (the table in docs/benchmarks.md); the default
prints one row per run with its stop reason. Evaluations to within 0.1 %: the evaluations of the
starts in the order they ran, up to and including the first whose LML is within 0.1 % of the
best any run reached on that dataset ("-" if none is), so whole starts, not single evaluations.
Runs already in --results (JSON lines) are not repeated, so an interrupted run resumes.
"""
import argparse
import csv
import json
import os
import subprocess
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
BAXTER = os.path.join(os.path.dirname(ROOT), "shared", "data", "baxter", "baxter_trajectories.csv")
OPTIMIZERS = ["auto", "nlopt:lbfgs", "nlopt:slsqp", "nlopt:mma", "nlopt:tnewton", "ceres:lbfgs", "ceres:bfgs"]


def joints(prefixes, n):
    return ",".join(f"{p}_{i}" for p in prefixes for i in range(1, n + 1))


# name: (file maker, inputs, output, extra gp-fit flags)
def datasets(work, build):
    sim = os.path.join(build, "tools", "gp-sim", "gp-sim")

    def gp_sim(*args):
        def make(path):
            subprocess.run([sim, *args, "--out", path], check=True)
        return make

    def bundled(name):
        return os.path.join(ROOT, "datasets", name)

    def baxter(every, rows):
        def make(path):
            with open(BAXTER) as f:
                log = [r for r in csv.DictReader(f) if int(float(r["traj"])) <= 8][::every][:rows]
            with open(path, "w") as out:
                out.write(joints(["q", "dq", "ddq", "tau"], 7) + "\n")
                for r in log:
                    ddq = [(float(r[f"dq{i}_next"]) - float(r[f"dq{i}"])) / 0.01 for i in range(1, 8)]
                    cells = [r[f"q{i}"] for i in range(1, 8)] + [r[f"dq{i}"] for i in range(1, 8)]
                    cells += [repr(v) for v in ddq] + [r[f"tau{i}"] for i in range(1, 8)]
                    out.write(",".join(cells) + "\n")
        return make

    urdf = os.path.join(ROOT, "tests", "data", "planar2_nominal.urdf")
    ur5e = os.path.join(ROOT, "datasets", "urdf", "ur5e.urdf")
    vfe = ["--method", "vfe", "--inducing", "256"]
    table = {
        "pendulum": (bundled("pendulum.csv"), "q_1,dq_1,ddq_1", "residual_1", []),
        "pendulum_clean": (gp_sim("generate", "pendulum", "--noise", "0", "--seed", "1"), "q_1,dq_1,ddq_1", "residual_1", []),
        "planar2": (bundled("planar2.csv"), joints(["q", "dq", "ddq"], 2), "residual_1", []),
        "planar2_urdf": (gp_sim("generate", "planar2", "--urdf", urdf, "--duration", "10", "--noise", "0.01", "--seed", "1"),
                         joints(["q", "dq", "ddq"], 2), "residual_2", []),
        "chain3": (gp_sim("chain", "--links", "3", "--rows", "1000", "--seed", "1"), joints(["q", "dq", "ddq"], 3), "residual_2", []),
        "ur5e": (gp_sim("chain", "--urdf", ur5e, "--rows", "1500", "--seed", "1"), joints(["q", "dq", "ddq"], 6), "residual_2", []),
        "chain7": (gp_sim("chain", "--rows", "2000", "--seed", "1"), joints(["q", "dq", "ddq"], 7), "residual_1", []),
        "chain7_vfe": (gp_sim("chain", "--rows", "5000", "--seed", "3"), joints(["q", "dq", "ddq"], 7), "residual_3", vfe),
        "chain7_1e5": (gp_sim("chain", "--rows", "100000", "--seed", "5"), joints(["q", "dq", "ddq"], 7), "residual_1",
                       ["--method", "vfe", "--inducing", "512"]),
    }
    if os.path.exists(BAXTER):
        table["baxter"] = (baxter(8, 2000), joints(["q", "dq", "ddq"], 7), "tau_1", [])
        table["baxter_vfe"] = (baxter(3, 5000), joints(["q", "dq", "ddq"], 7), "tau_4", vfe)
    else:
        print(f"optimizer_benchmark: {BAXTER} is not there; the Baxter datasets are skipped", file=sys.stderr)
    return table


def dataset_file(work, name, maker):
    if isinstance(maker, str):
        return maker
    path = os.path.join(work, name + ".csv")
    if not os.path.exists(path):
        maker(path + ".tmp")
        os.replace(path + ".tmp", path)
    return path


def run_fit(build, data, inputs, output, extra, optimizer, restarts, threads, work):
    fit = os.path.join(build, "tools", "gp-fit", "gp-fit")
    command = [fit, "--data", data, "--inputs", inputs, "--outputs", output, "--optimizer", optimizer,
               "--restarts", str(restarts), "--threads", str(threads), "--seed", "0", "--json", "--quiet",
               "--out", os.path.join(work, "model.json"), *extra]
    done = subprocess.run(command, capture_output=True, text=True)
    if done.returncode != 0:
        return {"error": done.stderr.strip()[-300:], "command": " ".join(command)}
    out = json.loads(done.stdout)["outputs"][0]
    best = out["starts"][out["best_start"]]
    return {
        "lml": out["log_marginal_likelihood"],
        "evaluations": sum(s["evaluations"] for s in out["starts"]),
        "starts": [[s["log_marginal_likelihood"], s["evaluations"]] for s in out["starts"]],
        "seconds": out["fit_seconds"],
        "stop_reason": best["stop_reason"],
        "command": " ".join(command[1:]),
    }


def summary(results, order):
    lines = ["| dataset | optimiser | restarts | LML | gap to best | evaluations | seconds | stop reason of the best start |",
             "|---|---|---|---|---|---|---|---|"]
    for name in order:
        runs = [r for r in results if r["dataset"] == name and "lml" in r]
        if not runs:
            continue
        best = max(r["lml"] for r in runs)
        for r in sorted(runs, key=lambda r: (r["restarts"], OPTIMIZERS.index(r["optimizer"])
                                             if r["optimizer"] in OPTIMIZERS else 99)):
            gap = 100.0 * (best - r["lml"]) / max(abs(best), 1e-300)
            lines.append(f"| {name} | {r['optimizer']} | {r['restarts']} | {r['lml']:.2f} | {gap:.3f} % | "
                         f"{r['evaluations']} | {r['seconds']:.1f} | {r['stop_reason']} |")
    failed = [r for r in results if "error" in r]
    for r in failed:
        lines.append(f"| {r['dataset']} | {r['optimizer']} | {r['restarts']} | failed: {r['error']} | | | | |")
    return "\n".join(lines)


def evaluations_to_within(run, best, gap_percent=0.1):
    """Evaluations of the starts up to the first within gap_percent of best; None if none is."""
    spent = 0
    for lml, evaluations in run.get("starts", []):
        spent += evaluations
        if lml is not None and 100.0 * (best - lml) / max(abs(best), 1e-300) <= gap_percent:
            return spent
    return None


def matrix(results, order):
    """One row per dataset: the best LML, then per (optimiser, restarts) "gap % / evaluations /
    evaluations to within 0.1 %"."""
    runs = [r for r in results if "lml" in r]
    columns = sorted({(r["restarts"], r["optimizer"]) for r in runs},
                     key=lambda c: (c[0], OPTIMIZERS.index(c[1]) if c[1] in OPTIMIZERS else 99))
    head = "| dataset | rows x inputs | best LML | " + " | ".join(f"{o} r{k}" for k, o in columns) + " |"
    lines = [head, "|" + "---|" * (3 + len(columns))]
    for name in order:
        mine = {(r["restarts"], r["optimizer"]): r for r in runs if r["dataset"] == name}
        if not mine:
            continue
        best = max(r["lml"] for r in mine.values())
        cells = []
        for c in columns:
            r = mine.get(c)
            if r is None:
                cells.append("")
                continue
            gap = 100.0 * (best - r["lml"]) / max(abs(best), 1e-300)
            reached = evaluations_to_within(r, best) if "starts" in r else "?"
            cells.append(f"{gap:.3f} % / {r['evaluations']} / {'-' if reached is None else reached}")
        lines.append(f"| {name} | {SHAPES.get(name, '')} | {best:.2f} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


SHAPES = {"pendulum": "500 x 3", "pendulum_clean": "500 x 3", "planar2": "2000 x 6", "planar2_urdf": "500 x 6",
          "chain3": "1000 x 9", "ur5e": "1500 x 18", "chain7": "2000 x 21", "chain7_vfe": "5000 x 21 (VFE)",
          "baxter": "2000 x 21", "baxter_vfe": "5000 x 21 (VFE)", "chain7_1e5": "100000 x 21 (VFE, M = 512)"}
OPT_IN = {"chain7_1e5"}  # run only when --datasets names them


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--build", default=os.path.join(ROOT, "build"))
    parser.add_argument("--work", default="/tmp/gpcomp-optbench")
    parser.add_argument("--datasets", default="")
    parser.add_argument("--optimizers", default=",".join(OPTIMIZERS))
    parser.add_argument("--restarts", default="0,3")
    parser.add_argument("--threads", type=int, default=2)
    parser.add_argument("--results", default="")
    parser.add_argument("--summary-only", action="store_true")
    parser.add_argument("--matrix", action="store_true", help="print the gap / evaluations matrix instead of the run table")
    args = parser.parse_args()
    os.makedirs(args.work, exist_ok=True)
    results_path = args.results or os.path.join(args.work, "results.jsonl")
    table = datasets(args.work, args.build)
    names = [n for n in args.datasets.split(",") if n] or [n for n in table if n not in OPT_IN]
    for n in names:
        if n not in table:
            parser.error(f"unknown dataset '{n}' (known: {', '.join(table)})")
    results = []
    if os.path.exists(results_path):
        with open(results_path) as f:
            results = [json.loads(line) for line in f if line.strip()]
    if not args.summary_only:
        for name in names:
            maker, inputs, output, extra = table[name]
            data = dataset_file(args.work, name, maker)
            for restarts in [int(r) for r in args.restarts.split(",")]:
                for optimizer in args.optimizers.split(","):
                    key = (name, optimizer, restarts)
                    if any((r["dataset"], r["optimizer"], r["restarts"]) == key for r in results):
                        continue
                    r = run_fit(args.build, data, inputs, output, extra, optimizer, restarts, args.threads, args.work)
                    r.update(dataset=name, optimizer=optimizer, restarts=restarts)
                    results.append(r)
                    with open(results_path, "a") as f:
                        f.write(json.dumps(r) + "\n")
                    print(f"{name} {optimizer} restarts={restarts}: "
                          f"{r.get('lml', r.get('error'))} ({r.get('evaluations', '-')} evaluations, "
                          f"{r.get('seconds', 0):.1f} s) {r.get('stop_reason', '')}", file=sys.stderr, flush=True)
    chosen = [r for r in results if r["dataset"] in names]
    print(matrix(chosen, names) if args.matrix else summary(chosen, names))


if __name__ == "__main__":
    main()
