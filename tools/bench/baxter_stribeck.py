#!/usr/bin/env python3
"""Is there a Stribeck effect left on the Baxter log? After baxter_friction.py's default fit (the
rbd basis with each joint's v_c learned and the offset column, plus the GP), each held-out row's
error e = residual - predicted mean is regressed on a constant and one Stribeck-shaped column,
    s(dq) = tanh(dq / 0.01) exp(-(dq / v_s)^2),
for several v_s. The share of e's variance the column adds (over the constant alone) is what a
Stribeck term in the basis could at most win on these rows; the coefficient is in N m.

Reads the work folder of baxter_friction.py (its model_2.json, the defaults', and test.csv): run
that first with the same --work. Says so and exits 0 when the Baxter log is absent.

Usage: /usr/bin/python3 tools/bench/baxter_stribeck.py [--build build] [--work /tmp/gpcomp-baxter-friction]
"""
import csv
import os
import subprocess
import sys

import numpy as np

from baxter_log import arguments, log_is_here

JOINTS = ["s0", "s1", "e0", "e1", "w0", "w1", "w2"]
STRIBECK_VELOCITIES = [0.02, 0.05, 0.1, 0.2]  # v_s [rad/s]


def held_out_errors(build, work):
    """Per joint: the held-out rows' dq and error (measured residual - predicted mean)."""
    model, test = os.path.join(work, "model_2.json"), os.path.join(work, "test.csv")
    if not (os.path.exists(model) and os.path.exists(test)):
        raise SystemExit(f"baxter_stribeck: {model} or {test} is missing: run tools/bench/baxter_friction.py --work {work}")
    report = os.path.join(work, "stribeck_eval")
    subprocess.run([os.path.join(build, "tools", "gp-eval", "gp-eval"), "--model", model, "--data", test, "--report-dir", report,
                    "--no-html", "--quiet"], check=True, capture_output=True)
    with open(os.path.join(report, "predictions.csv")) as f:
        rows = list(csv.reader(f))
    header, values = rows[0], np.array([[float(x) for x in r] for r in rows[1:]])
    column = lambda name: values[:, header.index(name)]
    return {j: (column(f"dq_left_{j}"), column(f"residual_left_{j}") - column(f"residual_left_{j}_mean")) for j in JOINTS}


def added_share(dq, error, v_s):
    """The coefficient of s(dq) and the share of error's variance it adds to a constant."""
    s = np.tanh(dq / 0.01) * np.exp(-(dq / v_s) ** 2)
    a = np.column_stack([np.ones_like(s), s])
    coefficients, *_ = np.linalg.lstsq(a, error, rcond=None)
    centred = error - error.mean()
    return coefficients[1], 1.0 - np.sum((error - a @ coefficients) ** 2) / np.sum(centred ** 2)


def main():
    args = arguments(__doc__, "/tmp/gpcomp-baxter-friction").parse_args()
    if not log_is_here("baxter_stribeck"):
        return 0
    errors = held_out_errors(args.build, args.work)
    print("| joint | rows with abs(dq) < 0.05 rad/s | " + " | ".join(f"v_s {v}: coefficient [N m], share added" for v in
                                                               STRIBECK_VELOCITIES) + " |")
    print("|---" * (len(STRIBECK_VELOCITIES) + 2) + "|")
    for j in JOINTS:
        dq, error = errors[j]
        cells = []
        for v in STRIBECK_VELOCITIES:
            coefficient, share = added_share(dq, error, v)
            cells.append(f"{coefficient:+.3f}, {100 * share:.1f} %")
        print(f"| {j} | {100 * np.mean(np.abs(dq) < 0.05):.0f} % | " + " | ".join(cells) + " |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
