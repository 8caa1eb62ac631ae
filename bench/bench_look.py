"""How strongly the look reads: the calibration table of the exaggeration and the transfer figures.

    /usr/bin/python3 bench/bench_look.py             # every head below
    /usr/bin/python3 bench/bench_look.py --quick     # the 30k heads only
    /usr/bin/python3 bench/bench_look.py --json out.json

For each test head (ICT-FaceKit samples from ../shared, re-triangulated, with noise; 30k and 375k
vertices, cm and mm, chord tolerance 0.1 / 0.2 / 0.4) and each exaggeration lambda_d in 0, 1, 2.3,
2.9, with the Lanteri constraints on and the scan's exact landmarks. Each head is cut into 24
VSA regions, except that the 375k head's main row carries the 30k head's regions over, so that it
compares resolutions alone; "375k own VSA" is the same head segmented afresh, which VSA cuts
differently (as it cuts the 30k head differently with another seed: at lambda_d 1 its seeds 0-3
open 1.9-2.8 degrees). The last rows are other heads at 30k: two more identities (VSA), and the
first head on the face template's 32 planes, the planes a face gets by default.

- planes open: mean |change| (degrees) of the angle between adjacent region planes refitted on
  the dense output (area-weighted normals, paper Eq. 1), against the same on the input;
- max displacement: largest vertex motion relative to the bounding-box diagonal;
- Lanteri: the largest relative change of the nine Appendix A measurements;
- flips: well-shaped triangles (smallest corner >= 5 degrees) whose normal turns by over 90 degrees;
  "facing": those of them that face the surface's way (within 90 degrees of the mean normal at
  their corners, as the faces the core's unfolding watches), the rest being scan noise that faces
  against the surface, which a flip turns the surface's way.

Transfer (at lambda_d = 2.3): for regions over 2 % of the area, the rotation of the refitted dense
plane over the coarse plane's rotation (area-weighted mean and minimum), and at the anchors the
error of the output's displacement against the coarse anchors' displacement (median and 90th
percentile, relative to the coarse displacement, over anchors that move at least a tenth of the
largest anchor motion; and how many of those miss it by over 20 %).
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent / "tests" / "python"))
sys.path.insert(0, str(HERE.parent / "addon"))

import lanteri  # noqa: E402
import meshgen  # noqa: E402
from look_figures import EXAGGERATIONS, TARGETS, look_figures, transfer_figures  # noqa: E402


def run_head(V, F, landmarks, labels, chord_tolerance):
    s = lanteri.Stylizer(V, F, labels, landmarks, chord_tolerance=chord_tolerance)
    labels = np.asarray(s.abstraction.labels)
    K = s.abstraction.region_count
    rows = {}
    for lam in EXAGGERATIONS:
        s.set_params(exaggeration=lam)
        P = np.array(s.update(), dtype=np.float64)
        rows[lam] = look_figures(s, V, F, labels, K, P)
        if lam == 2.3:
            rows["transfer"] = transfer_figures(s, V, F, labels, K, P)
    rows["anchors"] = len(s.abstraction.anchors)
    return rows


def heads(quick):
    """(name, vertices, scale, chord tolerance, planes, identity, other): planes "own" segments
    the head with VSA (24 regions), "30k" carries the 30k head's segmentation over
    (meshgen.transfer_labels), "template" takes the face template's planes (lanteri.fit_template);
    identity is added to --seed; other: another segmentation or another head, outside the spread
    of one segmentation."""
    yield "30k cm tol0.2", 30000, 1.0, 0.2, "own", 0, False
    yield "30k cm tol0.1", 30000, 1.0, 0.1, "own", 0, False
    yield "30k cm tol0.4", 30000, 1.0, 0.4, "own", 0, False
    yield "30k mm tol0.2", 30000, 10.0, 0.2, "own", 0, False
    yield "30k m tol0.2", 30000, 0.01, 0.2, "own", 0, False
    if not quick:
        yield "375k cm tol0.2", 375000, 1.0, 0.2, "30k", 0, False
        yield "375k own VSA", 375000, 1.0, 0.2, "own", 0, True
        # Other heads: two more identities, and the planes a face gets by default.
        yield "30k identity +3", 30000, 1.0, 0.2, "own", 3, True
        yield "30k identity +5", 30000, 1.0, 0.2, "own", 5, True
        yield "30k template", 30000, 1.0, 0.2, "template", 0, True


def in_range(value, lo_hi):
    lo, hi = lo_hi
    return lo <= value <= hi + 1e-9


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="the 30k heads only")
    parser.add_argument("--seed", type=int, default=0, help="ICT identity")
    parser.add_argument("--json", help="also write the figures to this file")
    args = parser.parse_args()
    try:
        meshgen.shared_path("data", "ict", "identity_modes.npy")
    except meshgen.SharedDataMissing as error:
        print(f"skipped: {error}")
        return 0
    results = {}
    print(f"{'head':16} {'anchors':>7} {'lambda_d':>8} {'open deg':>9} {'max disp %':>10} "
          f"{'Lanteri %':>9} {'flips':>5} {'facing':>6}")
    planes_30k = None
    others = []
    for name, n, scale, tol, planes, identity, other in heads(args.quick):
        if other:
            others.append(name)
        V, F, landmarks = meshgen.head_scan(n, seed=args.seed + identity, scale=scale)
        if planes == "own":
            labels = lanteri.segment_vsa(V, F, regions=24, seed=0)
        elif planes == "template":  # meshgen's heads look along +z with y up
            labels = np.asarray(lanteri.fit_template(V, F, up="y", forward="z").labels)
        else:
            if planes_30k is None:
                V30, F30, _ = meshgen.head_scan(30000, seed=args.seed, scale=scale)
                planes_30k = V30, F30, lanteri.segment_vsa(V30, F30, regions=24, seed=0)
            labels = meshgen.transfer_labels(*planes_30k, V, F)
        rows = run_head(V, F, landmarks, labels, tol)
        results[name] = {str(k): v for k, v in rows.items()}
        for lam in EXAGGERATIONS:
            r = rows[lam]
            target = TARGETS[lam]
            ok = (in_range(r["planes_open_deg"], target[0])
                  and in_range(r["max_displacement_pct"], target[1])
                  and r["lanteri_pct"] <= target[2] + 1e-9 and r["flips"] == 0)
            print(f"{name:16} {rows['anchors']:7d} {lam:8.1f} {r['planes_open_deg']:9.2f} "
                  f"{r['max_displacement_pct']:10.2f} {r['lanteri_pct']:9.2f} {r['flips']:5d}"
                  f" {r['flips_facing']:6d}"
                  f"  {'ok' if ok or lam == 0 and r['max_displacement_pct'] < 1e-4 else 'OUT'}")
        t = rows["transfer"]
        print(f"{'':16} transfer at 2.3: rotation ratio {t['rotation_ratio_mean']:.2f} "
              f"(min {t['rotation_ratio_min']:.2f}), anchor error median "
              f"{t['anchor_error_median']:.2f} p90 {t['anchor_error_p90']:.2f}, over 0.2 at "
              f"{t['anchors_over_20pct']} of {t['anchors_counted']}")
    base = results.get("30k cm tol0.2")
    if base:
        for lam in ("1.0", "2.3"):
            spread = [results[h][lam]["planes_open_deg"] / base[lam]["planes_open_deg"]
                      for h in results if h not in others]
            print(f"spread of 'planes open' at lambda_d {lam} against 30k cm tol0.2 (one "
                  f"segmentation): {min(spread):.2f} .. {max(spread):.2f} (target 0.75 .. 1.25)")
        for other in others:
            if other in results:
                print(f"{other} against 30k cm tol0.2 (another segmentation or head): " + ", ".join(
                    f"{results[other][lam]['planes_open_deg'] / base[lam]['planes_open_deg']:.2f}"
                    f" at lambda_d {lam}" for lam in ("1.0", "2.3")))
    if args.json:
        Path(args.json).write_text(json.dumps(results, indent=2))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
