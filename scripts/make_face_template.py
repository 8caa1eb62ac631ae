#!/usr/bin/env python3
"""Makes the planes-of-the-head face template: core/regions/data/face_template.json.

The template is the project's own work: an icosphere shaped into a head by a smooth radial
function through a few hundred caliper figures (the 68 Multi-PIE landmark positions and a coarse
set of head radii), then divided into the 32 named planes of the head by seed points placed
relative to the landmarks, the rest of the head and neck labelled outside (-1), and 15 named
landmarks. Frame: Blender's (x = the subject's left, the face looks along -y, z up), units cm.

  scripts/make_face_template.py                       # figures -> template
  scripts/make_face_template.py --measure ../shared/data/ict   # reference head -> figures

--measure reads the reference head once and writes core/regions/data/head_figures.json: numbers
only (landmark positions and radii along fixed directions), never its mesh.
"""
import argparse
import json
import os

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
DATA = os.path.join(HERE, "..", "core", "regions", "data")
FIGURES = os.path.join(DATA, "head_figures.json")
TEMPLATE = os.path.join(DATA, "face_template.json")

# Where radii are measured from (cm, Blender frame): inside the head, behind the eyes.
CENTRE = np.array([0.0, -1.5, 2.5])

PLANES = [
    # midline
    "forehead", "glabella", "nasal_bridge", "nose_tip", "philtrum", "upper_lip", "lower_lip",
    "chin",
    # pairs
    "forehead_side_l", "forehead_side_r", "temple_l", "temple_r", "brow_l", "brow_r",
    "upper_eye_socket_l", "upper_eye_socket_r", "lower_eye_socket_l", "lower_eye_socket_r",
    "nose_side_l", "nose_side_r", "nose_wing_l", "nose_wing_r", "cheekbone_l", "cheekbone_r",
    "front_cheek_l", "front_cheek_r", "side_cheek_l", "side_cheek_r", "mouth_corner_l",
    "mouth_corner_r", "jaw_l", "jaw_r",
]


# ---------------------------------------------------------------------------------------------
# Figures from the reference head (numbers only).


def _load_obj(path):
    V, F = [], []
    with open(path) as f:
        for line in f:
            if line.startswith("v "):
                V.append([float(x) for x in line.split()[1:4]])
            elif line.startswith("f "):
                idx = [int(t.split("/")[0]) - 1 for t in line.split()[1:]]
                F += [[idx[0], idx[k], idx[k + 1]] for k in range(1, len(idx) - 1)]
    return np.array(V), np.array(F)


def _ray_radius(V, F, origin, dirs):
    """Farthest hit of each ray with the triangles (nan where the ray misses: holes)."""
    a, b, c = V[F[:, 0]], V[F[:, 1]], V[F[:, 2]]
    e1, e2 = b - a, c - a
    out = np.full(len(dirs), np.nan)
    for i, d in enumerate(dirs):
        p = np.cross(d, e2)
        det = (e1 * p).sum(1)
        ok = np.abs(det) > 1e-12
        inv = np.where(ok, 1.0 / np.where(ok, det, 1.0), 0.0)
        s = origin - a
        u = (s * p).sum(1) * inv
        q = np.cross(s, e1)
        v = (q * d).sum(1) * inv
        t = (q * e2).sum(1) * inv
        hit = ok & (u >= 0) & (v >= 0) & (u + v <= 1) & (t > 0)
        if hit.any():
            out[i] = t[hit].max()
    return out


def _figure_directions():
    # A coarse Fibonacci sphere for the head's form, a finer midline profile and a frontal fan.
    n = 90
    k = np.arange(n) + 0.5
    z = 1 - 2 * k / n
    phi = np.pi * (1 + 5**0.5) * k
    r = np.sqrt(1 - z * z)
    dirs = [np.c_[r * np.cos(phi), r * np.sin(phi), z]]
    a = np.radians(np.arange(-80, 181, 10))  # sagittal angle from the front, up positive
    dirs.append(np.c_[np.zeros_like(a), -np.cos(a), np.sin(a)])
    az, el = np.meshgrid(np.radians(np.arange(-60, 61, 20)), np.radians(np.arange(-45, 46, 15)))
    az, el = az.ravel(), el.ravel()
    dirs.append(np.c_[np.cos(el) * np.sin(az), -np.cos(el) * np.cos(az), np.sin(el)])
    d = np.vstack(dirs)
    return d / np.linalg.norm(d, axis=1, keepdims=True)


def pogonion(V, L):
    """The most projecting point of the chin (Lanteri's chin point, the pogonion): going up the
    midline from the jaw line, the last point before the profile recedes into the mentolabial
    sulcus. V in the Blender frame, L its 68 Multi-PIE points; Multi-PIE has no pogonion (its
    point 8 is the bottom of the jaw line, under the chin)."""
    mid = np.abs(V[:, 0]) < 1e-3
    mid &= (V[:, 2] > L[8][2]) & (V[:, 2] < L[57][2]) & (V[:, 1] < L[8][1])
    profile = np.flatnonzero(mid)[np.argsort(V[mid][:, 2])]  # upward from the jaw line
    forward = -V[profile, 1]
    recedes = np.flatnonzero(forward[1:] < forward[:-1])
    return V[profile[recedes[0] if len(recedes) else -1]]


def measure(ict_dir):
    V, F = _load_obj(os.path.join(ict_dir, "neutral_head.obj"))
    with open(os.path.join(ict_dir, "model.json")) as f:
        model = json.load(f)
    V = np.c_[V[:, 0], -V[:, 2], V[:, 1]]  # ICT (+Y up, face +Z) -> Blender frame
    dirs = _figure_directions()
    radii = _ray_radius(V, F, CENTRE, dirs)
    keep = np.isfinite(radii) & (dirs[:, 2] > -0.75)  # not through the open neck
    figures = {
        "about": "caliper figures of the reference head, cm, Blender frame (x left, -y front, z up)",
        "centre": CENTRE.round(3).tolist(),
        "landmarks68": V[model["multi_pie_68"]].round(3).tolist(),
        "pogonion": pogonion(V, V[model["multi_pie_68"]]).round(3).tolist(),
        "radii": [[*d.round(4).tolist(), round(float(r), 3)] for d, r in zip(dirs[keep], radii[keep])],
    }
    os.makedirs(DATA, exist_ok=True)
    with open(FIGURES, "w") as f:
        json.dump(figures, f, indent=0)
    print(f"wrote {FIGURES}: {len(figures['radii'])} radii, 68 landmarks")


# ---------------------------------------------------------------------------------------------
# The template.


def icosphere(subdivisions):
    t = (1 + 5**0.5) / 2
    P = [[-1, t, 0], [1, t, 0], [-1, -t, 0], [1, -t, 0], [0, -1, t], [0, 1, t], [0, -1, -t],
         [0, 1, -t], [t, 0, -1], [t, 0, 1], [-t, 0, -1], [-t, 0, 1]]
    P = [np.array(p, float) / np.linalg.norm(p) for p in P]
    T = [[0, 11, 5], [0, 5, 1], [0, 1, 7], [0, 7, 10], [0, 10, 11], [1, 5, 9], [5, 11, 4],
         [11, 10, 2], [10, 7, 6], [7, 1, 8], [3, 9, 4], [3, 4, 2], [3, 2, 6], [3, 6, 8],
         [3, 8, 9], [4, 9, 5], [2, 4, 11], [6, 2, 10], [8, 6, 7], [9, 8, 1]]
    for _ in range(subdivisions):
        mid = {}

        def midpoint(a, b):
            key = (min(a, b), max(a, b))
            if key not in mid:
                p = P[a] + P[b]
                P.append(p / np.linalg.norm(p))
                mid[key] = len(P) - 1
            return mid[key]

        nxt = []
        for a, b, c in T:
            ab, bc, ca = midpoint(a, b), midpoint(b, c), midpoint(c, a)
            nxt += [[a, ab, ca], [b, bc, ab], [c, ca, bc], [ab, bc, ca]]
        T = nxt
    return np.array(P), np.array(T)


def radial_function(dirs, radii):
    """Polyharmonic spline (r^3 + linear) in direction space through the measured radii."""
    n = len(dirs)
    D = np.linalg.norm(dirs[:, None] - dirs[None], axis=2)
    A = np.zeros((n + 4, n + 4))
    A[:n, :n] = D**3 + 1e-4 * np.eye(n)  # a touch of smoothing between close figures
    A[:n, n] = 1
    A[:n, n + 1:] = dirs
    A[n, :n] = 1
    A[n + 1:, :n] = dirs.T
    coef = np.linalg.solve(A, np.r_[radii, np.zeros(4)])

    def evaluate(u):
        d = np.linalg.norm(u[:, None] - dirs[None], axis=2)
        return d**3 @ coef[:n] + coef[n] + u @ coef[n + 1:]

    return evaluate


def landmark_points(L, pogonion):
    """The 15 named landmarks from the 68 Multi-PIE points and the pogonion (see tests for the same
    mapping)."""
    return {
        "inner_eye_corner_l": L[42], "inner_eye_corner_r": L[39],
        "outer_eye_corner_l": L[45], "outer_eye_corner_r": L[36],
        "brow_mid_l": L[24], "brow_mid_r": L[19],
        "nose_bridge": L[27], "nose_tip": L[30],
        "nose_wing_l": L[35], "nose_wing_r": L[31],
        "mouth_corner_l": L[54], "mouth_corner_r": L[48],
        "chin_tip": pogonion,
        # The ear base: just behind the top of the jaw line, at the tragus.
        "ear_base_l": L[16] + np.array([0.6, 1.6, -1.4]),
        "ear_base_r": L[0] + np.array([-0.6, 1.6, -1.4]),
    }


def plane_seeds(L):
    """Seed points of the planes (left side; the right mirrors it), relative to the landmarks."""
    up, back, out = np.array([0, 0, 1.0]), np.array([0, 1.0, 0]), np.array([1.0, 0, 0])
    D = np.linalg.norm(L[27] - L[8])  # nasion to chin, ~12 cm
    mid = lambda p: p * np.array([0, 1, 1])  # noqa: E731  on the midline
    eye_top = (L[43] + L[44]) / 2
    eye_bottom = (L[46] + L[47]) / 2
    s = {
        "forehead": [mid(L[27]) + up * 0.42 * D, mid(L[27]) + up * 0.6 * D],
        "glabella": [mid(L[27]) + up * 0.13 * D],
        "nasal_bridge": [mid(L[28]), (mid(L[28]) + mid(L[29])) / 2],
        "nose_tip": [mid(L[30]), mid(L[30]) + up * 0.04 * D],
        "philtrum": [(mid(L[33]) + mid(L[51])) / 2],
        "upper_lip": [mid(L[51]) * 0.5 + mid(L[62]) * 0.5, (L[50] + L[52]) / 2],
        "lower_lip": [(mid(L[57]) + mid(L[66])) / 2],
        "chin": [mid(L[8]) * 0.65 + mid(L[57]) * 0.35, mid(L[8])],
        "forehead_side_l": [L[24] + up * 0.38 * D + out * 0.05 * D,
                            L[25] + up * 0.55 * D],
        "temple_l": [L[26] + back * 0.25 * D + up * 0.12 * D + out * 0.1 * D],
        "brow_l": [L[23] + up * 0.05 * D, L[25] + up * 0.04 * D],
        "upper_eye_socket_l": [eye_top * 0.55 + L[24] * 0.45, (L[42] * 0.5 + L[22] * 0.5)],
        "lower_eye_socket_l": [eye_bottom - up * 0.07 * D, (L[46] + L[45]) / 2 - up * 0.08 * D],
        "nose_side_l": [(L[29] + L[42]) / 2 * 0.6 + L[29] * 0.4 + out * 0.03 * D,
                        (L[28] + L[42]) / 2],
        "nose_wing_l": [L[35] + out * 0.02 * D + up * 0.03 * D],
        "cheekbone_l": [L[45] - up * 0.22 * D + out * 0.05 * D + back * 0.02 * D,
                        L[45] - up * 0.15 * D + out * 0.12 * D + back * 0.1 * D],
        "front_cheek_l": [(L[35] + L[54]) / 2 + out * 0.12 * D,
                          L[47] * 0.35 + L[54] * 0.65 + out * 0.08 * D],
        "side_cheek_l": [(L[13] + L[45]) / 2 + back * 0.1 * D, (L[14] + L[15]) / 2 + up * 0.1 * D],
        "mouth_corner_l": [L[54] + out * 0.07 * D, L[55] + out * 0.06 * D - up * 0.05 * D],
        "jaw_l": [(L[10] + L[11]) / 2 + up * 0.05 * D, (L[11] + L[12]) / 2 + up * 0.04 * D],
    }
    seeds = {}
    for name, pts in s.items():
        seeds[name] = [np.asarray(p, float) for p in pts]
        if name.endswith("_l"):
            seeds[name[:-2] + "_r"] = [p * np.array([-1, 1, 1]) for p in pts]
    assert sorted(seeds) == sorted(PLANES), set(PLANES) ^ set(seeds)
    return seeds, D


def face_margin(X, L, D):
    """How far (cm) a template point is inside the face's outline (the hairline, the ears and the
    jaw line); negative outside."""
    hairline = L[27][2] + 0.72 * D
    ear_y = L[16][1] - 0.05 * D
    jaw = L[0:17]
    jaw_x, jaw_z = jaw[:, 0], jaw[:, 2]
    order = np.argsort(jaw_x)
    above_jaw = X[:, 2] - (np.interp(X[:, 0], jaw_x[order], jaw_z[order]) + 0.02 * D)
    within_jaw = np.abs(jaw_x).max() - np.abs(X[:, 0])
    return np.minimum.reduce([hairline - X[:, 2], ear_y - X[:, 1], above_jaw, within_jaw])


def face_mask(X, L, D):
    """True where a template point is on the face (inside the hairline, ears and jaw line)."""
    return face_margin(X, L, D) > 0


def seed_points(seeds):
    """The midline and left planes' seeds: (plane index per seed, seed points)."""
    names, pts = [], []
    for name, ps in seeds.items():
        if name.endswith("_r"):
            continue
        for p in ps:
            names.append(PLANES.index(name))
            pts.append(p)
    return np.array(names), np.array(pts)


def vertex_plane_distances(X, seeds, k=6):
    """Per vertex, its k nearest midline or left planes (by their nearest seed, on the left half,
    |x|) and the distances to them: with the face margin, what lets a fit cut its borders across
    the template's triangles, where these fields cross, rather than along their edges."""
    names, pts = seed_points(seeds)
    half = np.c_[np.abs(X[:, 0]), X[:, 1:]]
    d = np.linalg.norm(half[:, None] - pts[None], axis=2)
    planes = np.unique(names)
    per_plane = np.stack([d[:, names == q].min(1) for q in planes], axis=1)
    order = np.argsort(per_plane, axis=1)[:, :k]
    return planes[order], np.take_along_axis(per_plane, order, axis=1)


def label_faces(X, T, seeds, mask):
    """Each triangle takes the plane of its nearest seed (Voronoi on the surface points).

    Distances are taken on the left half (|x|) against the midline and left seeds, and a left
    plane becomes its right twin for x < 0: the labels are exactly symmetric and do not hang on
    rounding where a midline triangle is as near to a left seed as to its mirror image.
    """
    C = X[T].mean(1)
    names, pts = seed_points(seeds)
    half = np.c_[np.abs(C[:, 0]), C[:, 1:]]
    nearest = np.argmin(np.linalg.norm(half[:, None] - pts[None], axis=2), axis=1)
    labels = names[nearest]
    right = (C[:, 0] < -1e-9) & np.array([PLANES[k].endswith("_l") for k in labels])
    labels[right] = [PLANES.index(PLANES[k][:-2] + "_r") for k in labels[right]]
    labels[~mask[T].all(1)] = -1
    return labels


def closest_on_mesh(X, T, p):
    a, b, c = X[T[:, 0]], X[T[:, 1]], X[T[:, 2]]
    best = (np.inf, 0, None)
    near = np.argsort(np.linalg.norm(X[T].mean(1) - p, axis=1))[:40]
    for f in near:
        # Project to the triangle's plane, then clamp through a fine barycentric search.
        n = np.cross(b[f] - a[f], c[f] - a[f])
        n /= np.linalg.norm(n)
        q = p - n * np.dot(p - a[f], n)
        M = np.c_[b[f] - a[f], c[f] - a[f]]
        uv, *_ = np.linalg.lstsq(M, q - a[f], rcond=None)
        u, v = np.clip(uv, 0, 1)
        if u + v > 1:
            u, v = u / (u + v), v / (u + v)
        bc = np.array([1 - u - v, u, v])
        d = np.linalg.norm(bc @ np.array([a[f], b[f], c[f]]) - p)
        if d < best[0]:
            best = (d, int(f), bc)
    return best[1], best[2]


def on_mesh(X, T, p):
    f, bc = closest_on_mesh(X, T, p)
    return bc @ X[T[f]]


def make(subdivisions=5):
    with open(FIGURES) as f:
        fig = json.load(f)
    centre = np.array(fig["centre"])
    L = np.array(fig["landmarks68"])
    R = np.array(fig["radii"])
    # Landmark radii join the measured radii (both are points on the reference surface).
    # The reference head is symmetric, so the figures are mirrored (x -> -x) to keep the template
    # symmetric too.
    ld = L - centre
    dirs = np.vstack([R[:, :3], ld / np.linalg.norm(ld, axis=1, keepdims=True)])
    radii = np.r_[R[:, 3], np.linalg.norm(ld, axis=1)]
    keep, side = dirs[:, 0] >= -1e-6, dirs[:, 0] > 1e-6
    dirs = np.vstack([dirs[keep], dirs[side] * [-1, 1, 1]])
    radii = np.r_[radii[keep], radii[side]]
    radius = radial_function(dirs, radii)

    U, T = icosphere(subdivisions)
    X = centre + U * radius(U)[:, None]
    # Cut open at the neck, below the chin.
    chin_z = L[8][2]
    keep = X[T].mean(1)[:, 2] > chin_z - 0.8
    T = T[keep]
    used = np.unique(T)
    remap = -np.ones(len(X), int)
    remap[used] = np.arange(len(used))
    X, T = X[used], remap[T]

    seeds, D = plane_seeds(L)
    labels = label_faces(X, T, seeds, face_mask(X, L, D))
    near_planes, near_distances = vertex_plane_distances(X, seeds)
    landmarks = {}
    for name, p in landmark_points(L, np.array(fig["pogonion"])).items():
        if name.startswith("ear_base"):  # on the surface, wherever the radial function put it
            u = (p - centre) / np.linalg.norm(p - centre)
            p = centre + u * radius(u[None])[0]
        f, bc = closest_on_mesh(X, T, p)
        landmarks[name] = {"face": f, "barycentric": bc.round(6).tolist()}
    out = {
        "about": "Lanteri planes-of-the-head face template (scripts/make_face_template.py)",
        "units": "cm", "up": "+Z", "forward": "-Y",
        "planes": PLANES,
        "vertices": X.round(4).tolist(),
        "faces": T.tolist(),
        "labels": labels.tolist(),
        # Per vertex: its nearest midline or left planes, the distances (cm) to their seeds, and
        # how far it is inside the face's outline (negative outside).
        "vertex_planes": near_planes.tolist(),
        "vertex_plane_distances": near_distances.round(2).tolist(),
        "vertex_face_margin": face_margin(X, L, D).round(2).tolist(),
        "landmarks": landmarks,
        # Chin (the jaw line's lowest point, Multi-PIE's 8) to crown: the fit's length scale.
        "head_height": round(float(X[:, 2].max() - on_mesh(X, T, L[8])[2]), 4),
    }
    with open(TEMPLATE, "w") as f:
        json.dump(out, f, separators=(",", ":"))
    counts = np.bincount(labels[labels >= 0], minlength=len(PLANES))
    print(f"wrote {TEMPLATE}: {len(X)} vertices, {len(T)} triangles, "
          f"{(counts > 0).sum()} planes (smallest {counts.min()} triangles), "
          f"{os.path.getsize(TEMPLATE) / 1e6:.2f} MB")


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("--measure", metavar="ICT_DIR", help="measure the figures from this head")
    ap.add_argument("--subdivisions", type=int, default=5)
    args = ap.parse_args()
    if args.measure:
        measure(args.measure)
    make(args.subdivisions)


if __name__ == "__main__":
    main()
