#!/usr/bin/env python3
"""The tutorial's pictures, from the files its runnable blocks wrote (tools/build-docs.sh runs
them first): each plot of gp-eval's report (report.html holds them as inline SVG, one per
<figure>), and a tracking plot of gp-sim track's trace, joint 1's tracking error q_des - q of
each controller against time, drawn with gnuplot.

Usage: tools/docs/tutorial_figures.py --run DIR --out DIR
  --run: the tutorial's work folder (pendulum-report/report.html and tracking.csv in it)
  --out: where fig-report-<k>.svg and fig-tracking.svg go
"""
import argparse
import csv
import html
import os
import re
import subprocess
import sys

FIGURE = re.compile(r"<figure[^>]*>\s*(<svg.*?</svg>)\s*<figcaption>(.*?)</figcaption>", re.S)


def report_figures(report, out):
    with open(report) as f:
        page = f.read()
    figures = FIGURE.findall(page)
    if not figures:
        raise SystemExit(f"tutorial_figures: no <figure> with an inline SVG in {report}")
    for k, (svg, caption) in enumerate(figures, start=1):
        if "xmlns=" not in svg[:200]:
            svg = svg.replace("<svg", '<svg xmlns="http://www.w3.org/2000/svg"', 1)
        with open(os.path.join(out, f"fig-report-{k}.svg"), "w") as f:
            f.write(svg)
        print(f"fig-report-{k}.svg: {html.unescape(re.sub('<[^>]+>', '', caption)).strip()[:80]}")
    return len(figures)


def tracking_figure(trace, out):
    with open(trace) as f:
        header = next(csv.reader(f))
    controllers = [name[: -len(".q_des_1")] for name in header if name.endswith(".q_des_1")]
    if not controllers:
        raise SystemExit(f"tutorial_figures: {trace} has no <controller>.q_des_1 column")
    curves = []
    for c in controllers:
        desired, actual = header.index(f"{c}.q_des_1") + 1, header.index(f"{c}.q_1") + 1
        curves.append(f"'{trace}' using 1:(${desired} - ${actual}) with lines lw 2 title '{c}'")
    script = "\n".join([
        "set terminal svg size 800,360 dynamic background rgb 'white' font 'sans,12'",
        f"set output '{os.path.join(out, 'fig-tracking.svg')}'",
        "set datafile separator ','",
        "set key top right",
        "set xlabel 'time [s]'",
        "set ylabel 'tracking error q_des - q [rad]'",
        "set grid",
        "plot " + ", \\\n     ".join(curves),
    ])
    subprocess.run(["gnuplot"], input=script + "\n", text=True, check=True)
    print(f"fig-tracking.svg: {', '.join(controllers)}")


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--run", required=True)
    parser.add_argument("--out", required=True)
    args = parser.parse_args()
    os.makedirs(args.out, exist_ok=True)
    report_figures(os.path.join(args.run, "pendulum-report", "report.html"), args.out)
    tracking_figure(os.path.join(args.run, "tracking.csv"), args.out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
