#!/usr/bin/env python3
"""Compares the residuals gp-residual derived from a raw log with the simulator's true ones.

    compare_residuals.py DERIVED.csv TRUTH.csv [--skip N] [--pairs derived=truth,...]

DERIVED is gp-residual's output, TRUTH the `gp-sim generate` data set of the same run (same
duration, dt and record-every, so row k of both is the same sample). Rows are matched by position
and their times must agree. Default pairs: the planar2 names, residual_joint{1,2}=residual_{1,2},
dq_joint{1,2}=dq_{1,2}, ddq_joint{1,2}=ddq_{1,2} (those present in DERIVED). --skip N leaves out N
rows at each end (the one-sided stencils). Prints, per pair, the RMS and largest error and the
RMS of the true signal. Standard library only.
"""
import argparse
import csv
import math
import sys


def read(path):
    with open(path, newline="") as f:
        rows = [r for r in csv.reader(f) if r and not r[0].lstrip().startswith("#")]
    header = [h.strip() for h in rows[0]]
    return header, [[float(x) for x in r] for r in rows[1:]]


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("derived")
    p.add_argument("truth")
    p.add_argument("--skip", type=int, default=0)
    p.add_argument("--pairs", default="")
    a = p.parse_args()
    dh, d = read(a.derived)
    th, t = read(a.truth)
    if len(d) != len(t):
        sys.exit(f"compare_residuals: {len(d)} rows in {a.derived}, {len(t)} in {a.truth}")
    if a.pairs:
        pairs = [x.split("=") for x in a.pairs.split(",")]
    else:
        pairs = [(f"{f}_joint{j}", f"{g}_{j}") for f, g in (("residual", "residual"), ("dq", "dq"), ("ddq", "ddq"))
                 for j in (1, 2)]
        pairs = [x for x in pairs if x[0] in dh and x[1] in th]
    rows = range(a.skip, len(d) - a.skip)
    for k in rows:
        if abs(d[k][dh.index("t")] - t[k][th.index("t")]) > 1e-9:
            sys.exit(f"compare_residuals: row {k}: times differ")
    print(f"{'derived':<18}{'truth':<12}{'rms error':>12}{'max error':>12}{'rms truth':>12}")
    for dn, tn in pairs:
        i, j = dh.index(dn), th.index(tn)
        err = [d[k][i] - t[k][j] for k in rows]
        rms = math.sqrt(sum(e * e for e in err) / len(err))
        big = max(abs(e) for e in err)
        ref = math.sqrt(sum(t[k][j] ** 2 for k in rows) / len(err))
        print(f"{dn:<18}{tn:<12}{rms:>12.4g}{big:>12.4g}{ref:>12.4g}")


if __name__ == "__main__":
    main()
