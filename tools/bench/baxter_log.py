"""What the Baxter evidence scripts share: where the log is (beside the repository, not part of
it: ../shared/data/baxter/baxter_trajectories.csv), the URDF, and their common arguments."""
import argparse
import os
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
BAXTER = os.path.join(os.path.dirname(ROOT), "shared", "data", "baxter", "baxter_trajectories.csv")
URDF = os.path.join(ROOT, "datasets", "urdf", "baxter_left_arm.urdf")


def arguments(doc, work):
    """A parser with --build, --work (default `work`) and --every (16: the training rows' step)."""
    parser = argparse.ArgumentParser(description=doc, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--build", default=os.path.join(ROOT, "build"))
    parser.add_argument("--work", default=work)
    parser.add_argument("--every", type=int, default=16)
    return parser


def log_is_here(script):
    """True when the log is there; otherwise says so (the scripts then exit 0)."""
    if os.path.exists(BAXTER):
        return True
    print(f"{script}: {BAXTER} is not here; nothing to measure", file=sys.stderr)
    return False
