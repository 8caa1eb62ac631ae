"""Face-template test scans from the ICT-FaceKit head in ../shared (see meshgen.py).

A scan is an ICT sample (random identity, optionally an expression), re-triangulated, turned into
Blender's frame (face along -Y, Z up), tilted by up to +-15 degrees about a random axis, given
0.3 mm of noise along the normals and scaled to mm, cm or m. The original ICT vertices keep their
indices (unless the back is cut), so the ground truth is exact.

Landmark ground truth, from model.json's multi_pie_68 (see meshgen.LANDMARKS): inner eye corners
39 (right) / 42 (left), outer eye corners 36 / 45, brow middles 19 / 24, nose bridge 27 (the top
of the nose line), nose tip 30, nose wings 31 / 35 (the outer nostril points, at the alar base),
mouth corners 48 / 54. The chin tip is the pogonion, which Multi-PIE lacks (its point 8 is the
bottom of the jaw line, under the chin): the most forward vertex of the sample's chin profile
(meshgen.pogonion). Multi-PIE has no ear base either (0 and 16 are the top of the jaw line, in
front of the ear), so ear_base_l/_r have no exact ground truth and are left out of the errors.
"""

from __future__ import annotations

import numpy as np

import meshgen

ICT_TO_BLENDER = np.array([[1.0, 0, 0], [0, 0, -1], [0, 1, 0]])  # (x, y, z) -> (x, -z, y)
UNITS = {"mm": 10.0, "cm": 1.0, "m": 0.01}  # per ICT cm
EXACT = tuple(name for name in meshgen.LANDMARKS if not name.startswith("ear_base"))
ICT_FACE_VERTICES = 9409  # ICT's face part: vertices 0..9408, at the same index in every scan


def _tilt(rng, degrees):
    axis = rng.normal(size=3)
    axis /= np.linalg.norm(axis)
    a = np.radians(degrees) * rng.uniform(0.5, 1.0)
    K = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    return np.eye(3) + np.sin(a) * K + (1 - np.cos(a)) * K @ K


def vertex_normals(V, F):
    n = np.cross(V[F[:, 1]] - V[F[:, 0]], V[F[:, 2]] - V[F[:, 0]])
    N = np.zeros_like(V)
    for k in range(3):
        np.add.at(N, F[:, k], n)
    return N / np.maximum(np.linalg.norm(N, axis=1, keepdims=True), 1e-300)


def face_scan(seed, n_vertices=30000, unit="cm", tilt=15.0, cut=False, noise_mm=0.3,
              identity_scale=1.0, expressions=None):
    """V, F, landmarks (name -> ground-truth vertex index) of one test scan."""
    V, F, landmarks = meshgen.ict_head(seed, identity_scale, expressions)
    rng = np.random.default_rng([seed, 17])
    if cut:
        V, F, old_to_new = meshgen.cut_back(V, F, axis=2)
        landmarks = {name: int(old_to_new[i]) for name, i in landmarks.items()}
    V, F = meshgen.retriangulate_to(V, F, n_vertices, rng)
    V = V @ (_tilt(rng, tilt) @ ICT_TO_BLENDER).T
    V = V + vertex_normals(V, F) * rng.normal(scale=noise_mm / 10, size=(len(V), 1))
    return np.ascontiguousarray(V * UNITS[unit]), np.ascontiguousarray(F, np.int32), landmarks


def landmark_errors_mm(result, V, landmarks, unit):
    """Distance of each found landmark with exact ground truth to it, in mm."""
    found = {l.name: np.asarray(l.position) for l in result.landmarks}
    return {name: float(np.linalg.norm(found[name] - V[landmarks[name]]) / UNITS[unit] * 10)
            for name in EXACT}


def vertex_labels(F, labels, n_vertices):
    """The label of each vertex: the most common label of its faces (-1 = outside)."""
    out = np.full(n_vertices, -1)
    best = np.zeros(n_vertices)
    for lab in np.unique(labels[labels >= 0]):
        count = np.bincount(F[labels == lab].ravel(), minlength=n_vertices)[:n_vertices]
        take = count > best
        out[take], best[take] = lab, count[take]
    return out


def face_area(V, F):
    return 0.5 * np.linalg.norm(np.cross(V[F[:, 1]] - V[F[:, 0]], V[F[:, 2]] - V[F[:, 0]]), axis=1)


def label_agreement(a, b, V_model, F_model):
    """How two scans' per-vertex labels (vertex_labels) agree at the model's corresponding face
    vertices, weighted by the model's vertex areas: (over the face either scan finds, over the
    face both find). The first counts a vertex one scan labels and the other leaves outside as a
    disagreement (the face's outline); the second leaves the outline out."""
    n = ICT_FACE_VERTICES
    a, b = np.asarray(a)[:n], np.asarray(b)[:n]
    area = np.zeros(n)
    inside = F_model[(F_model < n).all(1)]
    np.add.at(area, inside.ravel(), np.repeat(face_area(V_model, inside), 3) / 3)
    same = a == b
    either, both = (a >= 0) | (b >= 0), (a >= 0) & (b >= 0)
    return area[either & same].sum() / area[either].sum(), area[both & same].sum() / area[both].sum()
