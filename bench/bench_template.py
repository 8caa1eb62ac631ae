"""Face template fit: landmark error per landmark, label consistency and speed, on ICT scans.

    PYTHONPATH=addon /usr/bin/python3 bench/bench_template.py            # 8 scans, agreement, speed
    PYTHONPATH=addon /usr/bin/python3 bench/bench_template.py --quick    # 4 scans, 100k only
    PYTHONPATH=addon /usr/bin/python3 bench/bench_template.py --scans 24 # more identities

Scans (tests/python/face_scans.py): random ICT identities, every third with a light expression,
re-triangulated, 0.3 mm of normal noise, tilted by up to 15 degrees, in mm, cm or m, every other
without the back of the head. Errors are in mm on heads about 23 cm tall; the chin_tip's ground
truth is each sample's pogonion (meshgen.pogonion), which Multi-PIE lacks.
Times are wall-clock and process CPU (the machine may be shared: CPU is the steadier figure),
medians of 3 runs.
"""

from __future__ import annotations

import argparse
import itertools
import statistics
import sys
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent / "tests" / "python"))
sys.path.insert(0, str(HERE.parent / "addon"))

import face_scans  # noqa: E402
import lanteri  # noqa: E402
import meshgen  # noqa: E402

UNITS = ("mm", "cm", "m")
EXPRESSIONS = ({"mouthSmile_L": 0.4, "mouthSmile_R": 0.4}, {"browInnerUp_L": 0.5,
               "browInnerUp_R": 0.5}, {"jawOpen": 0.2})


def expression(i: int):
    return EXPRESSIONS[(i // 3) % 3] if i % 3 == 2 else None


def scan(i: int, n_vertices: int):
    unit = UNITS[i % 3]
    V, F, lm = face_scans.face_scan(100 + i, n_vertices, unit=unit, cut=i % 2 == 1,
                                    expressions=expression(i))
    return V, F, lm, unit


def landmark_figures(count: int, n_vertices: int) -> None:
    per = {name: [] for name in face_scans.EXACT}
    print(f"landmark error, mm ({count} scans of {n_vertices} vertices)")
    for i in range(count):
        V, F, lm, unit = scan(i, n_vertices)
        r = lanteri.fit_template(V, F)
        errors = face_scans.landmark_errors_mm(r, V, lm, unit)
        for name, e in errors.items():
            per[name].append(e)
        e = list(errors.values())
        print(f"  scan {i}: {unit:2s} {'cut' if i % 2 else 'whole'}  mean {np.mean(e):.2f}  "
              f"max {max(e):.2f}  fit rms {100 * r.fit.rms_relative:.2f}% p95 "
              f"{100 * r.fit.p95_relative:.2f}% of head height  warnings {len(r.fit.warnings)}")
    print(f"  {'landmark':20s} {'mean':>6s} {'max':>6s}")
    for name, e in per.items():
        print(f"  {name:20s} {np.mean(e):6.2f} {max(e):6.2f}")
    everything = [x for e in per.values() for x in e]
    print(f"  {'all':20s} {np.mean(everything):6.2f} {max(everything):6.2f}")


def agreement_figures(identities, n_vertices: int) -> None:
    """The issue's region consistency: each pair of identities' labels compared at the model's
    corresponding vertices (face_scans.label_agreement), fitted with no landmarks as the add-on
    does, and with each scan's exact landmarks given, which bounds what better-found landmarks
    could bring."""
    print(f"label agreement between identities {identities[0]}-{identities[-1]} "
          f"({len(identities)} scans of {n_vertices} vertices, cm; all pairs, mean / worst)")
    scans = {seed: face_scans.face_scan(seed, n_vertices, unit="cm") for seed in identities}
    models = {seed: meshgen.ict_head(seed)[:2] for seed in identities}
    for steered in (False, True):
        labels = {}
        for seed, (V, F, lm) in scans.items():
            given = {name: V[lm[name]].tolist() for name in face_scans.EXACT} if steered else None
            fit = lanteri.fit_template(V, F, landmarks=given)
            labels[seed] = face_scans.vertex_labels(F, np.asarray(fit.labels), len(V))
        pairs = [face_scans.label_agreement(labels[a], labels[b], *models[a])
                 for a, b in itertools.combinations(identities, 2)]
        either, both = np.array(pairs).T
        print(f"  {'exact landmarks given' if steered else 'no landmarks':22s} "
              f"face either scan finds {either.mean():.4f} / {either.min():.4f}   "
              f"face both find {both.mean():.4f} / {both.min():.4f}")


def speed_figures(sizes, runs: int) -> None:
    print("speed (median of %d)" % runs)
    for n in sizes:
        V, F, _, _ = scan(0, n)
        walls, cpus = [], []
        for _ in range(runs):
            t, c = time.perf_counter(), time.process_time()
            lanteri.fit_template(V, F)
            walls.append(time.perf_counter() - t)
            cpus.append(time.process_time() - c)
        print(f"  {len(V):7d} vertices: {statistics.median(walls):6.2f} s wall, "
              f"{statistics.median(cpus):6.2f} s CPU")


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--scans", type=int, default=8, help="scans in the landmark figures")
    args = ap.parse_args()
    try:
        meshgen.shared_dir()
    except meshgen.SharedDataMissing as error:
        print(f"skipped: {error}")
        return 0
    landmark_figures(4 if args.quick else args.scans, 30000)
    agreement_figures(range(21, 24) if args.quick else range(21, 27), 30000)
    speed_figures((100000,) if args.quick else (100000, 400000), 1 if args.quick else 3)
    return 0


if __name__ == "__main__":
    sys.exit(main())
