"""Two builds of the core, one update at a time in turn: which is faster, in the same minutes.

    /usr/bin/python3 bench/bench_ab.py --b OTHER/addon [--a addon] [--mesh head-375k]
        [--change exaggeration|planarize|smoothing] [--drag] [--updates 24]

This machine has slow spells in which the same build runs twice as slow, so whole-process runs of
two builds one after the other cannot tell 10-20 % apart. Here each build runs in its own process
(both are imported as `lanteri`) with its own Stylizer on the same mesh; the driver asks them for
one update each in turn (alternating which goes first), so both see the same spells. Prints each
build's median update time and re-solves, and the median of the pairs' ratios (A over B), which
stays steady where the medians drift.

OTHER/addon is the add-on folder of another checkout with its extension built, for instance a
worktree of an older commit:
    git worktree add /tmp/old <commit> && cd /tmp/old &&
    cmake -S . -B build -DCMAKE_BUILD_TYPE=Release -DPython3_EXECUTABLE=/usr/bin/python3 &&
    cmake --build build -j2 --target _core

Meshes (bench/bench_pipeline.py's): head-30k and head-375k (ICT head scans from ../shared, VSA 24
regions, their exact landmarks); without ../shared, builtin-head and builtin-head-x4. Each
Stylizer warms up at lambda_d 1, 1.2, 0.9 first. The changes: exaggeration 1 + 0.2 sin(i),
planarize 0.1 + 0.02 (i mod 20), smoothing 1 + 0.03 (i mod 20); --drag makes them as a slider
drag does (update(interactive=True)).
"""

from __future__ import annotations

import argparse
import json
import math
import statistics
import subprocess
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
CHANGES = {
    "exaggeration": lambda i: {"exaggeration": 1.0 + 0.2 * math.sin(i)},
    "planarize": lambda i: {"planarize": 0.1 + 0.02 * (i % 20)},
    "smoothing": lambda i: {"smoothing": 1.0 + 0.03 * (i % 20)},
}


def worker(addon: str, mesh: str, change: str, drag: bool) -> None:
    """Sets up a Stylizer with the build in `addon`, then times one update per line of stdin."""
    import time

    sys.path.insert(0, str(HERE.parent / "tests" / "python"))
    sys.path.insert(0, str(HERE))
    sys.path.insert(0, addon)
    import lanteri
    from bench_pipeline import mesh_builders

    builders = mesh_builders()
    if mesh not in builders:
        sys.exit(f"no mesh {mesh!r} here (have: {', '.join(builders)})")
    V, F, landmarks = builders[mesh]()
    s = lanteri.Stylizer(V, F, lanteri.segment_vsa(V, F, regions=24), landmarks or {})
    for warm in (1.0, 1.2, 0.9):
        s.set_params(exaggeration=warm)
        s.update()
    print(json.dumps({"ready": len(V), "from": lanteri.__file__}), flush=True)
    for line in sys.stdin:
        s.set_params(**CHANGES[change](int(line)))
        t = time.perf_counter()
        s.update(interactive=drag)
        elapsed = time.perf_counter() - t
        print(json.dumps([elapsed, s.timings["resolves"]]), flush=True)


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--a", default=str(HERE.parent / "addon"), help="add-on folder of build A")
    p.add_argument("--b", help="add-on folder of build B (required)")
    p.add_argument("--mesh", default="head-375k")
    p.add_argument("--change", choices=sorted(CHANGES), default="exaggeration")
    p.add_argument("--drag", action="store_true", help="update(interactive=True)")
    p.add_argument("--updates", type=int, default=24)
    p.add_argument("--worker", help=argparse.SUPPRESS)
    args = p.parse_args()
    if args.worker:
        worker(args.worker, args.mesh, args.change, args.drag)
        return 0
    if not args.b:
        p.error("--b is required: the add-on folder of the build to compare with")
    builds = {}
    for name, addon in (("A", args.a), ("B", args.b)):
        command = [sys.executable, __file__, "--worker", addon, "--mesh", args.mesh,
                   "--change", args.change] + (["--drag"] if args.drag else [])
        builds[name] = subprocess.Popen(command, stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                                        text=True)
    for name, w in builds.items():
        line = w.stdout.readline()
        if not line:
            print(f"build {name} did not start", file=sys.stderr)
            for other in builds.values():
                other.kill()
            return 1
        ready = json.loads(line)
        print(f"{name}: {ready['from']} ({ready['ready']} vertices)")
    times = {"A": [], "B": []}
    for i in range(args.updates):
        for name in ("A", "B") if i % 2 == 0 else ("B", "A"):
            builds[name].stdin.write(f"{i}\n")
            builds[name].stdin.flush()
            times[name].append(json.loads(builds[name].stdout.readline()))
    for w in builds.values():
        w.stdin.close()
        w.wait()
    mode = "drag frames" if args.drag else "updates"
    print(f"{args.mesh}, {args.updates} {args.change} {mode} each, interleaved:")
    for name in ("A", "B"):
        print(f"  {name}: median {1e3 * statistics.median(t for t, _ in times[name]):7.1f} ms, "
              f"{sum(r for _, r in times[name])} re-solves")
    ratios = [a[0] / b[0] for a, b in zip(times["A"], times["B"])]
    print(f"  A / B: {statistics.median(ratios):.2f} at the median of the pairs")
    return 0


if __name__ == "__main__":
    sys.exit(main())
