"""The figures issue 8's table reads on a stylized head (bench/bench_look.py prints them; the
tests assert the table's ranges with them): how far adjacent region planes open, the largest
motion, the Lanteri measurements, flipped triangles, and how faithfully the dense output follows
the coarse solution."""

from __future__ import annotations

import numpy as np

import meshgen

EXAGGERATIONS = (0.0, 1.0, 2.3, 2.9)
TARGETS = {  # lambda_d: (planes open degrees, max displacement %, Lanteri %)
    0.0: ((0, 0), (0, 0), 0),
    1.0: ((1.5, 2.5), (1.0, 1.5), 0.5),
    2.3: ((5.0, 8.0), (3.0, 5.0), 1.0),
    2.9: ((0, 90), (0, 8.0), 1.5),
}


def face_normals_areas(V, F):
    n = np.cross(V[F[:, 1]] - V[F[:, 0]], V[F[:, 2]] - V[F[:, 0]])
    area = 0.5 * np.linalg.norm(n, axis=1)
    return n, area


def region_planes(V, F, labels, K):
    """#K unit normals of the area-weighted face normals of each label (Eq. 1)."""
    n, _ = face_normals_areas(V, F)
    acc = np.zeros((K, 3))
    inside = labels >= 0
    np.add.at(acc, labels[inside], n[inside])
    return acc / np.maximum(np.linalg.norm(acc, axis=1, keepdims=True), 1e-300)


def angle(a, b):
    return np.degrees(np.arccos(np.clip(np.sum(a * b, axis=-1), -1.0, 1.0)))


def well_shaped(V, F, min_degrees=5.0):
    corners = []
    for k in range(3):
        a = V[F[:, (k + 1) % 3]] - V[F[:, k]]
        b = V[F[:, (k + 2) % 3]] - V[F[:, k]]
        corners.append(angle(a / np.linalg.norm(a, axis=1, keepdims=True),
                             b / np.linalg.norm(b, axis=1, keepdims=True)))
    return np.min(corners, axis=0) >= min_degrees


def facing_the_surface(V, F, max_degrees=90.0):
    """Faces within max_degrees of the mean of their corners' (area-weighted) vertex normals."""
    n, _ = face_normals_areas(V, F)
    vertex = np.zeros_like(V)
    for k in range(3):
        np.add.at(vertex, F[:, k], n)
    vertex /= np.maximum(np.linalg.norm(vertex, axis=1, keepdims=True), 1e-300)
    surface = vertex[F].sum(axis=1)
    cos = np.sum(n * surface, axis=1) / np.maximum(
        np.linalg.norm(n, axis=1) * np.linalg.norm(surface, axis=1), 1e-300)
    return cos >= np.cos(np.radians(max_degrees))


def look_figures(s, V, F, labels, K, P):
    """The calibration figures of one output P."""
    pairs = np.asarray(s.abstraction.adjacency)[:, :2]
    n0 = region_planes(V, F, labels, K)
    n1 = region_planes(P, F, labels, K)
    opened = np.abs(angle(n1[pairs[:, 0]], n1[pairs[:, 1]]) - angle(n0[pairs[:, 0]], n0[pairs[:, 1]]))
    diagonal = meshgen.bounding_box_diagonal(V)
    fn0, _ = face_normals_areas(V, F)
    fn1, _ = face_normals_areas(P, F)
    flipped = (np.sum(fn0 * fn1, axis=1) < 0) & well_shaped(V, F)
    changes = s.measure_changes(P)
    return {
        "planes_open_deg": float(opened.mean()),
        "max_displacement_pct": float(100 * np.linalg.norm(P - V, axis=1).max() / diagonal),
        "lanteri_pct": float(100 * max(changes)) if len(changes) else 0.0,
        "flips": int(np.count_nonzero(flipped)),
        "flips_facing": int(np.count_nonzero(flipped & facing_the_surface(V, F))),
    }


def transfer_figures(s, V, F, labels, K, P):
    """How faithfully the dense output follows the coarse solution (bench/bench_look.py's doc
    says how each figure is taken)."""
    _, area = face_normals_areas(V, F)
    region_area = np.bincount(labels[labels >= 0], weights=area[labels >= 0], minlength=K)
    big = region_area > 0.02 * area.sum()
    coarse = angle(np.asarray(s.region_normals_rest), np.asarray(s.region_normals_current))
    dense = angle(region_planes(V, F, labels, K), region_planes(P, F, labels, K))
    moving = big & (coarse > 0.05)
    ratio = dense[moving] / coarse[moving]
    anchors = np.asarray(s.abstraction.anchors)
    coarse_motion = np.asarray(s.anchors_current) - np.asarray(s.anchors_rest)
    dense_motion = P[anchors] - V[anchors]
    size = np.linalg.norm(coarse_motion, axis=1)
    counted = size >= 0.1 * size.max() if size.max() > 0 else np.zeros(len(size), bool)
    error = np.linalg.norm(dense_motion - coarse_motion, axis=1)[counted] / size[counted]
    return {
        "rotation_ratio_mean": float(np.sum(ratio * region_area[moving]) / region_area[moving].sum())
        if moving.any() else float("nan"),
        "rotation_ratio_min": float(ratio.min()) if moving.any() else float("nan"),
        "anchor_error_median": float(np.median(error)) if counted.any() else float("nan"),
        "anchor_error_p90": float(np.percentile(error, 90)) if counted.any() else float("nan"),
        "anchors_over_20pct": int(np.count_nonzero(error > 0.2)),
        "anchors_counted": int(np.count_nonzero(counted)),
    }
