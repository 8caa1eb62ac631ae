"""The `sculpted` preset on human heads: how much deeper the eye sockets get (paper Table 1).

    /usr/bin/python3 bench/bench_sculpted.py [--preset sculpted] [--seeds 3 11 20] [--vsa]

Each head is an ICT-FaceKit sample from ../shared (30k vertices, re-triangulated, 0.3 mm of
noise, tilted, Blender axes, cm). It is segmented by the face template (or VSA, 24 regions, with
--vsa), stylized with the preset, the landmarks the template found and its plane names (for the
preset's named borders), and measured with its exact landmarks (ear bases: ICT vertices 6840 /
7567, at the tragus): the change of the eye-socket depth measures A-D (Section 3.1; Table 1 has
sculptures +17 ... +63 % deeper than people), the worst change of the nine Lanteri measurements
(at the exact landmarks, and at the found ones the constraints hold), the largest motion and the
folded triangles.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent / "tests" / "python"))
sys.path.insert(0, str(HERE.parent / "addon"))

import lanteri  # noqa: E402
import meshgen  # noqa: E402

EAR_BASES = {"ear_base_r": 7567, "ear_base_l": 6840}


def run(seed, preset, vsa, overrides):
    import face_scans

    V, F, truth = face_scans.face_scan(seed, tilt=10.0)
    truth = {**truth, **EAR_BASES}
    if vsa:
        labels, found = lanteri.segment_vsa(V, F, regions=24), {n: int(i) for n, i in truth.items()}
    else:
        fit = lanteri.fit_template(V, F)
        labels = fit.labels
        found = {l.name: np.asarray(l.position) for l in fit.landmarks}
    s = lanteri.Stylizer(V, F, labels, found, region_names=None if vsa else fit.region_names)
    look = lanteri.preset(preset)
    look.update(overrides)
    s.apply_look(look)
    P = np.array(s.update(), dtype=np.float64)
    m = lanteri.measure(P, F, truth, reference=V, labels=labels)
    change = m["change"]
    eye = {k: 100 * v for k, v in change["eye_socket"].items()}
    lanteri_worst = 100 * max(change["lanteri"].values())
    constrained = 100 * max(s.measure_changes(P)) if len(s.measures) else float("nan")
    return eye, lanteri_worst, change, constrained, s.exaggeration_scale


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--preset", default="sculpted")
    parser.add_argument("--seeds", type=int, nargs="+", default=[3, 11, 20])
    parser.add_argument("--vsa", action="store_true", help="segment by VSA (24) instead")
    parser.add_argument("--set", nargs=2, action="append", default=[], metavar=("CONTROL", "VALUE"),
                        help="override one of the preset's controls")
    args = parser.parse_args()
    try:
        meshgen.shared_path("data", "ict", "identity_modes.npy")
    except meshgen.SharedDataMissing as error:
        print(f"skipped: {error}")
        return 0
    overrides = {k: float(v) for k, v in args.set}
    print(f"preset {args.preset} {overrides or ''} on {'VSA 24' if args.vsa else 'the face template'}")
    means = []
    for seed in args.seeds:
        eye, worst, change, constrained, scale = run(seed, args.preset, args.vsa, overrides)
        mean = float(np.mean(list(eye.values())))
        means.append(mean)
        print(f"seed {seed:3d}: A {eye['A']:+6.1f} %  B {eye['B']:+6.1f} %  C {eye['C']:+6.1f} %  "
              f"D {eye['D']:+6.1f} %  (mean {mean:+5.1f} %)  Lanteri worst {worst:.2f} % "
              f"(at the found landmarks {constrained:.2f} %)  "
              f"max displacement {100 * change['displacement']['max']:.2f} %  "
              f"well-shaped flips {change['flipped']['well_shaped']}  slider scale {scale:.2f}")
    print(f"mean over the heads: {np.mean(means):+.1f} % (Table 1: +17 ... +63 %)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
