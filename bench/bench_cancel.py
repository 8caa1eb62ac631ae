"""How soon a long core call stops once cancelled (what Esc in Blender waits for).

    /usr/bin/python3 bench/bench_cancel.py            # the 375k-vertex ICT head (../shared)
    /usr/bin/python3 bench/bench_cancel.py --quick    # fewer cancel points

Cancels VSA and the Stylizer set-up at points spread over their length, from the progress
callback (as the add-on's worker does), and prints the time from the "stop" answer to the
Cancelled exception: median and max per stage. Without ../shared, a 4x subdivision of the
built-in bust stands in.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from collections import defaultdict
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent / "tests" / "python"))
sys.path.insert(0, str(HERE.parent / "addon"))

import lanteri  # noqa: E402
import meshgen  # noqa: E402


def mesh():
    try:
        return "ICT head, 375k", *meshgen.head_scan(375000, seed=0)
    except meshgen.SharedDataMissing as error:
        print(f"(../shared absent: {error}; using the built-in bust x4)", file=sys.stderr)
        V, F, landmarks = lanteri.builtin_head(7)
        return "built-in bust x4", *meshgen.subdivide_midpoint(V, F), landmarks


def latency(call, at: float):
    """Runs call(progress) and stops it at the first report past ``at``: (stage, seconds)."""
    asked = {}

    def progress(fraction, stage):
        if fraction >= at and not asked:
            asked.update(stage=stage, t=time.perf_counter())
        return not asked

    try:
        call(progress)
    except lanteri.Cancelled:
        return asked["stage"], time.perf_counter() - asked["t"]
    return None, 0.0  # ended before reaching ``at``


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true")
    args = parser.parse_args()
    name, V, F, landmarks = mesh()
    t = time.perf_counter()
    labels = lanteri.segment_vsa(V, F, 24)
    vsa_seconds = time.perf_counter() - t
    t = time.perf_counter()
    lanteri.Stylizer(V, F, labels, landmarks)
    setup_seconds = time.perf_counter() - t
    print(f"{name}: {len(V)} vertices; VSA {vsa_seconds:.2f} s, set-up {setup_seconds:.2f} s")
    points = np.linspace(0.02, 0.98, 9 if args.quick else 25)
    calls = {
        "VSA": lambda progress: lanteri.segment_vsa(V, F, 24, progress=progress),
        "set-up": lambda progress: lanteri.Stylizer(V, F, labels, landmarks, progress=progress),
    }
    print(f"{'call':8} {'stage':34} {'cancels':>7} {'median ms':>10} {'max ms':>8}")
    for call_name, call in calls.items():
        by_stage = defaultdict(list)
        for at in points:
            stage, seconds = latency(call, float(at))
            if stage is not None:
                by_stage[stage].append(seconds * 1000)
        for stage, ms in by_stage.items():
            print(f"{call_name:8} {stage:34} {len(ms):7d} {statistics.median(ms):10.0f} "
                  f"{max(ms):8.0f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
