"""Speed figures for the pipeline, medians over repeated runs on this machine.

    scripts/bench.sh                 # all meshes
    scripts/bench.sh --quick         # fewer repetitions
    scripts/bench.sh --json out.json # also write the figures as JSON

Meshes: the Stanford bunny (36k vertices) and a 375k-vertex remesh of it, and ICT head scans
re-triangulated to 30k and 375k vertices (all from ../shared); without ../shared, the built-in
bust at ~40k vertices and a 4x subdivision of it stand in.
"""

from __future__ import annotations

import argparse
import ctypes
import gc
import json
import statistics
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent / "tests" / "python"))
sys.path.insert(0, str(HERE.parent / "addon"))

import lanteri  # noqa: E402
import meshgen  # noqa: E402


def median_time(fn, runs: int) -> float:
    times = []
    for _ in range(runs):
        t = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t)
    return statistics.median(times)


def resident_bytes() -> int:
    with open("/proc/self/statm") as f:
        return int(f.read().split()[1]) * 4096


def mesh_builders() -> dict:
    """Name -> function building (V, F, landmarks), so one mesh can be built alone."""
    rng = np.random.default_rng(0)
    try:
        bunny = meshgen.model_mesh("stanford-bunny")
        meshgen.shared_path("data", "ict", "identity_modes.npy")  # fails now when absent
        return {
            "bunny": lambda: (*bunny, None),
            "bunny-375k": lambda: (*meshgen.retriangulate_to(*bunny, 375000, rng), None),
            "head-30k": lambda: meshgen.head_scan(30000, seed=0),
            "head-375k": lambda: meshgen.head_scan(375000, seed=0),
        }
    except meshgen.SharedDataMissing as error:
        print(f"(../shared absent: {error}; using the built-in bust)", file=sys.stderr)
        head = lanteri.builtin_head(6)
        return {
            "builtin-head": lambda: head,
            "builtin-head-x4": lambda: (*meshgen.subdivide_midpoint(*head[:2]), head[2]),
        }


def meshes():
    for name, build in mesh_builders().items():
        yield (name, *build())


def bench_mesh(name, V, F, landmarks, quick: bool) -> dict:
    big = len(V) > 200000
    runs = 1 if quick else (3 if big else 7)
    r = {"mesh": name, "vertices": len(V), "faces": len(F)}
    labels = lanteri.segment_vsa(V, F, regions=24)
    r["vsa_s"] = median_time(lambda: lanteri.segment_vsa(V, F, regions=24), runs)
    r["abstraction_s"] = median_time(lambda: lanteri.abstract(V, F, labels), runs)
    holder = {}

    def setup():
        holder["s"] = lanteri.Stylizer(V, F, labels, landmarks)

    r["setup_s"] = median_time(setup, 1 if quick else (2 if big else 3))
    s = holder["s"]
    r["setup_split_s"] = dict(s.setup_seconds)
    r["anchors"] = int(len(s.abstraction.anchors))
    r["memory_bytes_per_vertex"] = s.memory_bytes / len(V)
    # Interactive updates: each changes lambda_d, so the coarse solve runs.
    for warm in (1.0, 1.2, 0.9):
        s.set_params(exaggeration=warm)
        s.update()
    rows = []
    for i in range(10 if quick else 30):
        s.set_params(exaggeration=1.0 + 0.2 * np.sin(i))
        t = time.perf_counter()
        s.update()
        total = time.perf_counter() - t
        rows.append((total, s.timings["solve"], s.timings["blend"], s.last_solve["iterations"]))
    a = np.array(rows)
    r["update_s"] = float(np.median(a[:, 0]))
    r["update_solve_s"] = float(np.median(a[:, 1]))
    r["update_blend_s"] = float(np.median(a[:, 2]))
    r["solver_iterations"] = float(np.median(a[:, 3]))
    # The same changes as a drag makes them (update(interactive=True): each solve capped at a few
    # steps), and a planarization drag; the first plain update after each finishes the solve.
    def dragged(change):
        out = []
        for i in range(10 if quick else 30):
            change(i)
            t = time.perf_counter()
            s.update(interactive=True)
            out.append(time.perf_counter() - t)
        s.update()
        return float(np.median(out))

    r["drag_update_s"] = dragged(lambda i: s.set_params(exaggeration=1.0 + 0.2 * np.sin(i)))
    r["drag_planarize_s"] = dragged(lambda i: s.set_params(planarize=0.1 + 0.02 * i))
    s.set_params(planarize=0.0)
    s.update()
    # Transfer-only changes: planarization (blend), global smoothing (weights + blend), and one
    # border's smoothing (two regions' fields + their vertices' weights + blend).
    def timed(change):
        out = []
        for i in range(5 if quick else 15):
            change(i)
            t = time.perf_counter()
            s.update()
            out.append((time.perf_counter() - t, s.timings["weights"], s.timings["blend"]))
        return np.median(np.array(out), axis=0)

    r["planarize_update_s"] = float(timed(lambda i: s.set_params(planarize=0.1 + 0.02 * i))[0])
    t, w, b = timed(lambda i: s.set_params(smoothing=1.0 + 0.05 * i))
    r["smoothing_update_s"], r["smoothing_weights_s"] = float(t), float(w)
    i, j = s.abstraction.adjacency[0]
    t, w, b = timed(lambda k: s.set_border(int(i), int(j), smoothing=1.5 + 0.05 * k))
    r["border_smoothing_update_s"], r["border_smoothing_weights_s"] = float(t), float(w)
    return r


def rss_in_child(name: str) -> float:
    """Resident memory a Stylizer adds, per vertex, measured in a fresh process (in this one,
    freed memory of the meshes before would be reused and hide it)."""
    out = subprocess.run([sys.executable, __file__, "--rss-of", name], capture_output=True,
                         text=True, check=True)
    return float(out.stdout.strip().splitlines()[-1])


def rss_of(name: str) -> float:
    V, F, lm = mesh_builders()[name]()
    labels = lanteri.segment_vsa(V, F, regions=24)
    gc.collect()
    ctypes.CDLL("libc.so.6").malloc_trim(0)  # hand back what building the mesh freed
    before = resident_bytes()
    s = lanteri.Stylizer(V, F, labels, lm)
    s.set_params(exaggeration=1.2)
    s.update()
    gc.collect()
    return (resident_bytes() - before) / len(V)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    parser.add_argument("--quick", action="store_true")
    parser.add_argument("--json", type=Path)
    parser.add_argument("--rss-of", help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.rss_of:
        print(rss_of(args.rss_of))
        return 0
    results = []
    print(f"{'mesh':12s} {'#V':>7s} {'VSA':>7s} {'abstr':>7s} {'setup':>7s} {'update':>8s} "
          f"{'solve':>8s} {'blend':>8s} {'it':>3s} {'planar':>8s} {'smooth':>8s} {'border':>8s} "
          f"{'drag':>8s} {'dragpl':>8s} {'B/V':>5s} {'RSS/V':>5s}")
    for name, V, F, lm in meshes():
        r = bench_mesh(name, V, F, lm, args.quick)
        r["rss_added_bytes_per_vertex"] = rss_in_child(name)
        results.append(r)
        ms = lambda k: f"{1e3 * r[k]:7.2f}ms"  # noqa: E731
        print(f"{name:12s} {r['vertices']:7d} {r['vsa_s']:6.2f}s {r['abstraction_s']:6.3f}s "
              f"{r['setup_s']:6.2f}s {ms('update_s')} {ms('update_solve_s')} {ms('update_blend_s')} "
              f"{r['solver_iterations']:3.0f} {ms('planarize_update_s')} {ms('smoothing_update_s')} "
              f"{ms('border_smoothing_update_s')} {ms('drag_update_s')} {ms('drag_planarize_s')} "
              f"{r['memory_bytes_per_vertex']:5.0f} "
              f"{r['rss_added_bytes_per_vertex']:5.0f}", flush=True)
    if args.json:
        args.json.write_text(json.dumps(results, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
