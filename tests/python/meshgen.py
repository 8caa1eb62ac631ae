"""Synthetic head scans for tests and benchmarks, built from the ICT-FaceKit data in ../shared.

A scan is an ICT morphable-model sample (a random identity, optionally an expression) that is
re-triangulated so its topology is not the neutral mesh's, brought to a chosen vertex count,
perturbed with noise, optionally cut open at the back and moved to a random pose, scale and unit.
Because every step keeps the neutral mesh's vertices at their indices (new vertices are only
appended) the scan carries exact ground truth: the Multi-PIE landmarks stay valid vertex indices.

The shared data is read from ``../shared`` beside the project checkout (or ``$LANTERI_SHARED``)
and never copied into the project. When it is absent every loader raises ``SharedDataMissing``
with a one-line reason, so a test can ``pytest.skip(str(e))``.

Only numpy and the standard library are used. Array conventions (libigl notation):
    V  #V by 3 float64 vertex positions, C-contiguous
    F  #F by 3 int32 vertex indices of counter-clockwise triangles, C-contiguous

Run ``python3 meshgen.py`` to build a 30k and a 375k scan and check their topology.
"""

from __future__ import annotations

import functools
import json
import os
import re
import time
import warnings
from pathlib import Path

import numpy as np

# Landmark name -> position in model.json's "multi_pie_68" list (subject's right = -X).
MULTI_PIE_68 = {
    "inner_eye_corner_r": 39,
    "inner_eye_corner_l": 42,
    "outer_eye_corner_r": 36,
    "outer_eye_corner_l": 45,
    "brow_mid_r": 19,
    "brow_mid_l": 24,
    "nose_bridge": 27,
    "nose_tip": 30,
    "nose_wing_r": 31,
    "nose_wing_l": 35,
    "mouth_corner_r": 48,
    "mouth_corner_l": 54,
    "ear_base_r": 0,
    "ear_base_l": 16,
}
# The chin_tip is the pogonion, the most projecting point of the chin (Lanteri's chin point),
# which Multi-PIE lacks (its point 8 is the bottom of the jaw line, under the chin): the vertex of
# CHIN_PROFILE furthest forward in each sample. CHIN_PROFILE is ICT's midline from point 8's
# vertex 966 up to the mentolabial sulcus, one vertex a few mm apart, the same in every identity.
CHIN_PROFILE = (962, 963, 964, 968, 8, 7)
LANDMARKS = (*MULTI_PIE_68, "chin_tip")


def pogonion(V: np.ndarray) -> int:
    """The chin_tip of an ICT sample V (model frame: the face looks along +Z)."""
    return CHIN_PROFILE[int(np.argmax(V[list(CHIN_PROFILE), 2]))]


MODEL_NAMES = (
    "stanford-bunny",
    "nefertiti",
    "ogre",
    "spot",
    "suzanne",
    "cheburashka",
    "fandisk",
    "homer",
)


class SharedDataMissing(Exception):
    """The shared test data (../shared or $LANTERI_SHARED) or one of its files is absent."""


# --------------------------------------------------------------------------------------------
# Shared data


def shared_dir() -> Path:
    """Root of the shared data: $LANTERI_SHARED, else ``shared`` beside the project checkout."""
    env = os.environ.get("LANTERI_SHARED")
    if env:
        return Path(env).expanduser().resolve()
    return Path(__file__).resolve().parents[3] / "shared"


def shared_path(*parts: str) -> Path:
    """Path of a file inside the shared data; raises SharedDataMissing if it does not exist."""
    root = shared_dir()
    if not root.is_dir():
        raise SharedDataMissing(f"shared test data not found: {root} (set LANTERI_SHARED)")
    path = root.joinpath(*parts)
    if not path.exists():
        raise SharedDataMissing(f"shared test data file not found: {path}")
    return path


def model_mesh(name: str) -> tuple[np.ndarray, np.ndarray]:
    """V, F of a public test mesh in shared/data/models, e.g. "stanford-bunny" (see MODEL_NAMES)."""
    return load_obj(shared_path("data", "models", f"{name}.obj"))


# --------------------------------------------------------------------------------------------
# OBJ reading


# One statement per line; "[ \t]" after the keyword keeps "vt"/"vn" out; "#" starts a comment.
_OBJ_POSITION = re.compile(r"^[ \t]*v[ \t]+([^#\r\n]*)", re.MULTILINE)
_OBJ_FACE = re.compile(r"^[ \t]*f[ \t]+([^#\r\n]*)", re.MULTILINE)
_OBJ_KEYWORD = re.compile(r"^[ \t]*([vf])[ \t]", re.MULTILINE)
_OBJ_CORNER_SUFFIX = re.compile(r"/\S*")  # the /vt, //vn or /vt/vn of a face corner


def _numbers_per_line(
    lines: list[str], dtype, path, what: str, drop: re.Pattern | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """The whitespace-separated numbers of lines (once drop's matches are removed), flat, and
    #lines int64 how many each line holds.
    """
    text = "\n".join(lines)
    if drop is not None:
        text = drop.sub("", text)
    counts = np.zeros(len(lines), dtype=np.int64)
    chars = np.frombuffer(text.encode(), dtype=np.uint8)
    if len(chars):
        blank = chars <= ord(" ")
        token_start = ~blank
        token_start[1:] &= blank[:-1]
        tokens_so_far = np.cumsum(token_start)
        line_ends = np.append(np.flatnonzero(chars == ord("\n")), len(chars) - 1)
        counts[:] = np.diff(tokens_so_far[line_ends], prepend=0)
    try:
        with warnings.catch_warnings():  # a bad token ends the parse early: caught just below
            warnings.simplefilter("ignore", DeprecationWarning)
            values = np.fromstring(text, dtype=dtype, sep=" ")
    except ValueError:
        values = np.zeros(0, dtype=dtype)
    if len(values) != counts.sum():
        raise ValueError(f"{path}: a {what} is not a number")
    return values, counts


def _read_obj_polygons(path) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Parse an OBJ's positions and polygons (regular expressions and numpy, no per-line Python).

    Returns
      V       #V by 3 float64 positions (``v`` lines; extra w or colour values are ignored)
      corners #C int64 zero-based vertex index of every polygon corner, polygons in file order
      counts  #P int64 number of corners of each polygon
    """
    text = Path(path).read_text(encoding="utf-8", errors="replace")
    text = text.replace("\\\r\n", " ").replace("\\\n", " ")  # OBJ line continuations

    values, per_vertex = _numbers_per_line(
        _OBJ_POSITION.findall(text), np.float64, path, "vertex coordinate"
    )
    if np.any(per_vertex < 3):
        bad = int(np.argmax(per_vertex < 3))
        raise ValueError(f"{path}: vertex {bad + 1} has {per_vertex[bad]} coordinates, not 3")
    first = np.cumsum(per_vertex) - per_vertex
    V = values[first[:, None] + np.arange(3)].reshape(-1, 3)

    corners, counts = _numbers_per_line(
        _OBJ_FACE.findall(text), np.int64, path, "face index", drop=_OBJ_CORNER_SUFFIX
    )
    if np.any(counts < 3):
        bad = int(np.argmax(counts < 3))
        raise ValueError(f"{path}: face {bad + 1} has {counts[bad]} corners, at least 3 needed")

    # OBJ indices are 1-based; negative ones count back from the last vertex defined so far.
    negative = corners < 0
    if negative.any():
        keywords = np.array(_OBJ_KEYWORD.findall(text))
        vertices_before = np.cumsum(keywords == "v")[keywords == "f"]
        corners = np.where(negative, np.repeat(vertices_before, counts) + corners, corners - 1)
    else:
        corners = corners - 1
    if np.any((corners < 0) | (corners >= len(V))):  # also catches the invalid index 0
        raise ValueError(f"{path}: a face refers to a vertex outside 1..{len(V)}")
    return V, corners, counts


def _triangulate_polygons(
    corners: np.ndarray, counts: np.ndarray, rng: np.random.Generator | None = None
) -> np.ndarray:
    """F #F by 3 triangles of polygons (see _read_obj_polygons), each fanned from its first corner.

    With rng, every quad instead takes one of its two diagonals at random. Each polygon's
    triangles are consecutive, polygons in order; the polygons' winding is kept.
    """
    n_triangles = counts - 2
    first_corner = np.cumsum(counts) - counts
    first_triangle = np.cumsum(n_triangles) - n_triangles
    polygon = np.repeat(np.arange(len(counts)), n_triangles)
    fan_step = np.arange(len(polygon)) - first_triangle[polygon]
    base = first_corner[polygon]
    F = corners[np.stack([base, base + fan_step + 1, base + fan_step + 2], axis=1)]

    if rng is not None:
        quads = np.flatnonzero(counts == 4)
        flip = quads[rng.integers(0, 2, size=len(quads)) == 1]
        a, b, c, d = (corners[first_corner[flip] + k] for k in range(4))
        F[first_triangle[flip]] = np.stack([a, b, d], axis=1)  # fan gave (a, b, c), (a, c, d)
        F[first_triangle[flip] + 1] = np.stack([b, c, d], axis=1)
    return F


def load_obj(path) -> tuple[np.ndarray, np.ndarray]:
    """V #V by 3 positions and F #F by 3 triangles of an OBJ file; polygons are fan-triangulated.

    Reads ``v`` and ``f`` lines only (``f`` corners as v, v/vt, v//vn or v/vt/vn, negative indices
    allowed); texture coordinates, normals, groups and materials are ignored.
    """
    V, corners, counts = _read_obj_polygons(path)
    return _as_mesh(V, _triangulate_polygons(corners, counts))


def _as_mesh(V, F) -> tuple[np.ndarray, np.ndarray]:
    """V, F in the module's dtypes: C-contiguous float64 and int32."""
    return (
        np.ascontiguousarray(V, dtype=np.float64),
        np.ascontiguousarray(F, dtype=np.int32),
    )


# --------------------------------------------------------------------------------------------
# ICT-FaceKit head model


@functools.lru_cache(maxsize=2)
def _ict_model(root: str) -> dict:
    """The ICT neutral head, its polygons, mode arrays (memory-mapped) and model.json, cached."""
    del root  # the cache key: a change of $LANTERI_SHARED reloads
    obj = shared_path("data", "ict", "neutral_head.obj")
    model = json.loads(shared_path("data", "ict", "model.json").read_text())
    V, corners, counts = _read_obj_polygons(obj)
    if np.any((counts != 3) & (counts != 4)):
        raise ValueError(f"{obj}: expected quads and triangles only")
    for array in (V, corners, counts):
        array.setflags(write=False)  # shared by every call
    return {
        "V": V,
        "corners": corners,
        "counts": counts,
        "identity_modes": shared_path("data", "ict", "identity_modes.npy"),
        "expression_modes": shared_path("data", "ict", "expression_modes.npy"),
        "expression_names": list(model["expression_modes"]["names"]),
        "multi_pie_68": np.asarray(model["multi_pie_68"], dtype=np.int64),
    }


def ict_head(
    seed: int = 0, identity_scale: float = 1.0, expressions: dict[str, float] | None = None
) -> tuple[np.ndarray, np.ndarray, dict[str, int]]:
    """A random ICT-FaceKit head in its own frame (cm, +Y up, face along +Z).

    Inputs
      seed            identity weights w_i = identity_scale * N(0, 1), i < 100, drawn first from
                      np.random.default_rng(seed), then the quads' diagonals
      identity_scale  0 gives the neutral head
      expressions     expression name (model.json, e.g. "jawOpen") -> weight, nominally in [0, 1]
    Returns
      V  #V by 3 positions, #V = 11248, in the neutral mesh's vertex order
      F  #F by 3 triangles: each quad split along a random diagonal, so F is not the source's
      landmarks  name (see LANDMARKS) -> vertex index
    """
    ict = _ict_model(str(shared_dir()))
    rng = np.random.default_rng(seed)
    modes = np.load(ict["identity_modes"], mmap_mode="r")
    weights = rng.standard_normal(len(modes)) * identity_scale
    V = ict["V"] + (weights @ modes.reshape(len(modes), -1)).reshape(-1, 3)

    if expressions:
        names = ict["expression_names"]
        unknown = sorted(set(expressions) - set(names))
        if unknown:
            raise ValueError(f"unknown ICT expression(s) {unknown}; known: {', '.join(names)}")
        expression_modes = np.load(ict["expression_modes"], mmap_mode="r")
        for name, weight in expressions.items():
            V = V + weight * np.asarray(expression_modes[names.index(name)], dtype=np.float64)

    F = _triangulate_polygons(ict["corners"], ict["counts"], rng)
    landmarks = {name: int(ict["multi_pie_68"][k]) for name, k in MULTI_PIE_68.items()}
    return (*_as_mesh(V, F), {**landmarks, "chin_tip": pogonion(V)})


# --------------------------------------------------------------------------------------------
# Re-triangulation (original vertices keep their indices, new ones are appended)


def _edge_keys(F: np.ndarray, n_vertices: int) -> np.ndarray:
    """#F by 3 int64 key min*n+max of the edge from corner i to corner i+1 of each face."""
    F = np.asarray(F, dtype=np.int64)
    a, b = F, np.roll(F, -1, axis=1)
    return np.minimum(a, b) * n_vertices + np.maximum(a, b)


def insert_centroids(
    V: np.ndarray, F: np.ndarray, n_faces: int, rng: np.random.Generator
) -> tuple[np.ndarray, np.ndarray]:
    """Split n_faces random distinct faces 1-to-3 at their centroid.

    V  #V by 3, F #F by 3 -> V #V+n_faces by 3 (centroids appended in the order of the split
    faces), F #F+2*n_faces by 3 (each split face is replaced in place by one of its three parts,
    the other two are appended). Orientation is kept.
    """
    V, F = _as_mesh(V, F)
    if not 0 <= n_faces <= len(F):
        raise ValueError(f"cannot split {n_faces} of {len(F)} faces")
    chosen = np.sort(rng.choice(len(F), size=n_faces, replace=False))
    a, b, c = F[chosen].T
    m = np.arange(len(V), len(V) + n_faces, dtype=np.int32)
    V_new = np.concatenate([V, V[F[chosen]].mean(axis=1)])
    F_new = np.concatenate([F, np.stack([b, c, m], 1), np.stack([c, a, m], 1)])
    F_new[chosen] = np.stack([a, b, m], axis=1)
    return _as_mesh(V_new, F_new)


def subdivide_midpoint(V: np.ndarray, F: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """1-to-4 midpoint subdivision.

    V  #V by 3, F #F by 3 -> V #V+#E by 3 (edge midpoints appended in sorted edge order),
    F 4*#F by 3 (blocks of #F: the triangles at every face's corner 0, 1 and 2, then the centre
    triangles). Original vertices keep their indices; orientation is kept.
    """
    V, F = _as_mesh(V, F)
    keys = _edge_keys(F, len(V))
    edges, inverse = np.unique(keys.ravel(), return_inverse=True)
    mid = (len(V) + inverse.reshape(-1, 3)).astype(np.int32)  # mid[:, i] on edge (i, i+1)
    V_new = np.concatenate([V, 0.5 * (V[edges // len(V)] + V[edges % len(V)])])
    m01, m12, m20 = mid.T
    v0, v1, v2 = F.T
    F_new = np.concatenate(
        [
            np.stack([v0, m01, m20], axis=1),
            np.stack([v1, m12, m01], axis=1),
            np.stack([v2, m20, m12], axis=1),
            mid,
        ]
    )
    return _as_mesh(V_new, F_new)


def retriangulate_to(
    V: np.ndarray, F: np.ndarray, n_vertices: int, rng: np.random.Generator
) -> tuple[np.ndarray, np.ndarray]:
    """V n_vertices by 3, F: midpoint subdivision while it stays within n_vertices, then centroid
    insertion for the exact remainder. Original vertices keep their indices.
    """
    V, F = _as_mesh(V, F)
    if n_vertices < len(V):
        raise ValueError(f"cannot retriangulate {len(V)} vertices down to {n_vertices}")
    if n_vertices > len(V) and not len(F):
        raise ValueError("cannot add vertices to a mesh without faces")
    while len(F) and len(V) + len(np.unique(_edge_keys(F, len(V)))) <= n_vertices:
        V, F = subdivide_midpoint(V, F)
    while len(V) < n_vertices:  # one pass splits at most every face once
        V, F = insert_centroids(V, F, min(n_vertices - len(V), len(F)), rng)
    return V, F


# --------------------------------------------------------------------------------------------
# Scan artefacts


def bounding_box_diagonal(V: np.ndarray) -> float:
    """Length of the diagonal of V's axis-aligned bounding box."""
    V = np.asarray(V, dtype=np.float64)
    return float(np.linalg.norm(V.max(axis=0) - V.min(axis=0))) if len(V) else 0.0


def add_noise(V: np.ndarray, sigma_rel: float, rng: np.random.Generator) -> np.ndarray:
    """V #V by 3 plus isotropic Gaussian noise of sigma = sigma_rel * bounding-box diagonal."""
    V = np.asarray(V, dtype=np.float64)
    sigma = sigma_rel * bounding_box_diagonal(V)
    return np.ascontiguousarray(V + rng.normal(scale=sigma, size=V.shape))


def random_rotation(rng: np.random.Generator) -> np.ndarray:
    """R 3 by 3 rotation drawn uniformly (Haar) from SO(3)."""
    Q, R = np.linalg.qr(rng.standard_normal((3, 3)))
    Q = Q * np.sign(np.diag(R))  # makes the QR factor unique, hence Q uniform on O(3)
    if np.linalg.det(Q) < 0:
        Q[:, 0] = -Q[:, 0]  # a measure-preserving map of the other coset of O(3) onto SO(3)
    return Q


def random_pose(V: np.ndarray, rng: np.random.Generator, scale: float = 1.0) -> np.ndarray:
    """V #V by 3 -> scale * V R^T + t: uniform random rotation R about the origin, then a random
    translation t of about one (scaled) bounding-box diagonal.
    """
    V = np.asarray(V, dtype=np.float64)
    R = random_rotation(rng)
    t = rng.standard_normal(3) * scale * bounding_box_diagonal(V)
    return np.ascontiguousarray(scale * (V @ R.T) + t)


def cut_back(
    V: np.ndarray, F: np.ndarray, axis: int = 2, keep_above: float | None = None
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Keep the faces whose centroid lies in front of a plane normal to an axis (the ICT head looks
    along +Z), then drop the vertices no face uses.

    Inputs
      V  #V by 3, F #F by 3
      axis        0, 1 or 2
      keep_above  keep faces with centroid[axis] > keep_above; default: the bounding-box centre
    Returns
      V  #V' by 3, F #F' by 3 (kept vertices and faces in their original order)
      old_to_new  #V int32 new index of each old vertex, -1 where removed
    """
    V, F = _as_mesh(V, F)
    if keep_above is None:
        keep_above = 0.5 * (V[:, axis].min() + V[:, axis].max())
    kept = F[V[F, axis].mean(axis=1) > keep_above]
    used = np.zeros(len(V), dtype=bool)
    used[kept.ravel()] = True
    old_to_new = np.full(len(V), -1, dtype=np.int32)
    old_to_new[used] = np.arange(np.count_nonzero(used), dtype=np.int32)
    return (*_as_mesh(V[used], old_to_new[kept]), old_to_new)


def head_scan(
    n_vertices: int = 30000,
    seed: int = 0,
    noise: float = 2e-4,
    pose: bool = False,
    scale: float = 1.0,
    cut: bool = False,
    *,
    identity_scale: float = 1.0,
    expressions: dict[str, float] | None = None,
) -> tuple[np.ndarray, np.ndarray, dict[str, int]]:
    """A realistic synthetic head scan with exact landmarks.

    ict_head(seed, identity_scale, expressions), then (if cut) cut_back at the bounding-box centre
    of Z (before re-meshing, so the count is still exact), retriangulate_to n_vertices, add_noise
    with sigma_rel = noise, and random_pose with the given scale if pose (else only the scale).
    Returns V n_vertices by 3, F #F by 3 and landmarks name -> vertex index into V (a
    ValueError if the cut removes a landmark, which no seed in 0..59 does).
    """
    V, F, landmarks = ict_head(seed, identity_scale, expressions)
    rng = np.random.default_rng([seed, 1])  # a stream independent of ict_head's
    if cut:
        V, F, old_to_new = cut_back(V, F, axis=2)
        landmarks = {name: int(old_to_new[i]) for name, i in landmarks.items()}
        lost = sorted(name for name, i in landmarks.items() if i < 0)
        if lost:
            raise ValueError(f"the cut removed landmark(s) {lost} for seed {seed}")
    V, F = retriangulate_to(V, F, n_vertices, rng)
    if noise:
        V = add_noise(V, noise, rng)
    V = random_pose(V, rng, scale) if pose else V * scale
    return (*_as_mesh(V, F), landmarks)


# --------------------------------------------------------------------------------------------
# Topology checks


def _connected_components(n_nodes: int, edges: np.ndarray) -> np.ndarray:
    """#n_nodes label (a root node) of the component of each node of a graph of #E by 2 edges."""
    label = np.arange(n_nodes)
    a, b = edges[:, 0], edges[:, 1]
    while True:
        root_a, root_b = label[a], label[b]
        differ = root_a != root_b
        if not differ.any():
            return label
        a, b, root_a, root_b = a[differ], b[differ], root_a[differ], root_b[differ]
        # Hook roots onto smaller roots (one arbitrary winner per root and pass: no cycles).
        label[np.maximum(root_a, root_b)] = np.minimum(root_a, root_b)
        while True:  # pointer jumping until every node points straight at its root
            jumped = label[label]
            if np.array_equal(jumped, label):
                break
            label = jumped


def nearest_rows(P: np.ndarray, Q: np.ndarray) -> np.ndarray:
    """#Q index of the row of P nearest each row of Q: a uniform grid of cells twice as wide as
    the median spacing of P (measured on a sample), searched in the 27 cells around each query
    (nearer rows further out are missed, which for label transfer between samplings of one
    surface does not matter)."""
    P, Q = np.asarray(P, dtype=np.float64), np.asarray(Q, dtype=np.float64)
    lo = P.min(axis=0)
    extent = np.maximum(P.max(axis=0) - lo, 1e-300)
    sample = P[np.random.default_rng(0).choice(len(P), min(len(P), 200), replace=False)]
    gaps = np.sum((sample[:, None, :] - P[None, :, :]) ** 2, axis=2)
    gaps[gaps == 0] = np.inf
    h = max(2.0 * float(np.sqrt(np.median(gaps.min(axis=1)))), 1e-9 * float(extent.max()))
    dims = np.floor(extent / h).astype(np.int64) + 3

    def key(cells):
        return (cells[:, 0] * dims[1] + cells[:, 1]) * dims[2] + cells[:, 2]

    p_cells = np.floor((P - lo) / h).astype(np.int64) + 1
    order = np.argsort(key(p_cells), kind="stable")
    sorted_keys = key(p_cells)[order]
    q_cells = np.clip(np.floor((Q - lo) / h).astype(np.int64) + 1, 1, dims - 2)
    best = np.full(len(Q), -1, dtype=np.int64)
    best_d = np.full(len(Q), np.inf)
    for offset in np.ndindex(3, 3, 3):
        k = key(q_cells + np.array(offset) - 1)
        start, stop = np.searchsorted(sorted_keys, k), np.searchsorted(sorted_keys, k, "right")
        queries = np.nonzero(stop > start)[0]
        i = 0
        while len(queries):  # the i-th row of each query's cell, over the cells that have one
            rows = order[start[queries] + i]
            d = np.sum((P[rows] - Q[queries]) ** 2, axis=1)
            closer = d < best_d[queries]
            best[queries[closer]], best_d[queries[closer]] = rows[closer], d[closer]
            i += 1
            queries = queries[stop[queries] > start[queries] + i]
    return best


def transfer_labels(V_from, F_from, labels, V_to, F_to) -> np.ndarray:
    """Per-face labels of (V_to, F_to) from those of another sampling of the same surface: each
    face takes the label of the nearest face centroid, then each label keeps its largest
    edge-connected patch and the faces of its other patches take their neighbours' labels."""
    V_from, F_from = _as_mesh(V_from, F_from)
    V_to, F_to = _as_mesh(V_to, F_to)
    labels = np.asarray(labels, dtype=np.int64)
    out = labels[nearest_rows(V_from[F_from].mean(axis=1), V_to[F_to].mean(axis=1))]
    keys = _edge_keys(F_to, len(V_to)).ravel()
    face = np.repeat(np.arange(len(F_to)), 3)
    order = np.argsort(keys, kind="stable")
    shared = keys[order][1:] == keys[order][:-1]
    a, b = face[order][:-1][shared], face[order][1:][shared]
    same = out[a] == out[b]
    patch = _connected_components(len(F_to), np.stack([a[same], b[same]], 1))
    size = np.bincount(patch, minlength=len(F_to))
    largest = {}
    for root in np.unique(patch):
        label = out[root]
        if label not in largest or size[root] > size[largest[label]]:
            largest[label] = root
    keep = np.isin(patch, list(largest.values()))
    out[~keep] = -(2**40)  # unset
    while (out == -(2**40)).any():
        for x, y in ((a, b), (b, a)):
            fill = (out[x] == -(2**40)) & (out[y] != -(2**40))
            out[x[fill]] = out[y[fill]]
    return out


def mesh_report(V: np.ndarray, F: np.ndarray) -> dict:
    """Topology of a triangle mesh V #V by 3, F #F by 3.

    Returns counts (vertices, faces, edges, boundary_edges, boundary_loops, components, euler,
    genus) and the number of violations of each invariant a clean scan satisfies (0 = holds):
    degenerate_faces (repeated index), duplicate_faces, nonmanifold_edges (> 2 faces),
    inconsistent_edges (a directed edge used twice: neighbours disagree on orientation),
    nonmanifold_boundary_vertices (several boundary loops touch), unreferenced_vertices.
    """
    V, F = _as_mesh(V, F)
    n = len(V)
    F64 = F.astype(np.int64)
    sorted_faces = np.sort(F64, axis=1)
    degenerate = np.count_nonzero(
        (sorted_faces[:, 0] == sorted_faces[:, 1]) | (sorted_faces[:, 1] == sorted_faces[:, 2])
    )
    order = np.lexsort(sorted_faces.T)
    duplicate = np.count_nonzero(np.all(np.diff(sorted_faces[order], axis=0) == 0, axis=1))

    tail, head = F64.ravel(), np.roll(F64, -1, axis=1).ravel()
    directed = tail * n + head
    inconsistent = len(directed) - len(np.unique(directed))
    edges, edge_of_half, uses = np.unique(
        np.minimum(tail, head) * n + np.maximum(tail, head), return_inverse=True, return_counts=True
    )
    boundary = uses[edge_of_half] == 1
    boundary_tail, boundary_head = tail[boundary], head[boundary]
    nonmanifold_boundary = np.count_nonzero(np.bincount(boundary_tail, minlength=n) > 1)

    referenced = np.zeros(n, dtype=bool)
    referenced[F64.ravel()] = True
    components = len(np.unique(_connected_components(n, np.stack([tail, head], 1))[referenced]))
    if len(boundary_tail):
        loop_label = _connected_components(n, np.stack([boundary_tail, boundary_head], 1))
        boundary_loops = len(np.unique(loop_label[boundary_tail]))
    else:
        boundary_loops = 0
    euler = int(np.count_nonzero(referenced)) - len(edges) + len(F)
    return {
        "vertices": n,
        "faces": len(F),
        "edges": len(edges),
        "boundary_edges": int(np.count_nonzero(uses == 1)),
        "boundary_loops": boundary_loops,
        "components": components,
        "euler": euler,
        "genus": (2 * components - boundary_loops - euler) / 2,
        "degenerate_faces": int(degenerate),
        "duplicate_faces": int(duplicate),
        "nonmanifold_edges": int(np.count_nonzero(uses > 2)),
        "inconsistent_edges": int(inconsistent),
        "nonmanifold_boundary_vertices": int(nonmanifold_boundary),
        "unreferenced_vertices": int(n - np.count_nonzero(referenced)),
    }


_INVARIANTS = (
    "degenerate_faces",
    "duplicate_faces",
    "nonmanifold_edges",
    "inconsistent_edges",
    "nonmanifold_boundary_vertices",
    "unreferenced_vertices",
)


def _pairwise_distances(P: np.ndarray) -> np.ndarray:
    """#P by #P Euclidean distances between the rows of P."""
    return np.linalg.norm(P[:, None, :] - P[None, :, :], axis=-1)


def _main() -> int:
    failures = 0
    cases = [
        dict(n_vertices=30000),
        dict(n_vertices=375000),
        dict(n_vertices=30000, seed=1, pose=True, scale=10.0, cut=True),
    ]
    for kwargs in cases:
        start = time.perf_counter()
        V, F, landmarks = head_scan(**kwargs)
        elapsed = time.perf_counter() - start
        report = mesh_report(V, F)
        problems = [name for name in _INVARIANTS if report[name]]
        if len(V) != kwargs["n_vertices"]:
            problems.append(f"{len(V)} vertices instead of {kwargs['n_vertices']}")
        if report["genus"] != 0 or report["components"] != 1:
            problems.append("not a single genus-0 surface")
        if sorted(landmarks) != sorted(LANDMARKS) or not all(
            0 <= i < len(V) for i in landmarks.values()
        ):
            problems.append("landmark indices missing or out of range")
        else:  # landmark distances must be the model's, up to the scale and the noise
            truth, _, truth_landmarks = ict_head(kwargs.get("seed", 0))
            scale = kwargs.get("scale", 1.0)
            error = np.abs(
                _pairwise_distances(V[list(landmarks.values())])
                - scale * _pairwise_distances(truth[list(truth_landmarks.values())])
            ).max() / (scale * bounding_box_diagonal(truth))
            if error > 20 * kwargs.get("noise", 2e-4):
                problems.append(f"landmarks moved by {error:.1e} of the head's size")
        failures += bool(problems)
        args = ", ".join(f"{key}={value}" for key, value in kwargs.items())
        print(
            f"head_scan({args}): {report['vertices']} vertices, {report['faces']} faces, "
            f"{elapsed:.2f} s; euler {report['euler']}, {report['boundary_loops']} boundary "
            f"loops, genus {report['genus']:g}: {'; '.join(problems) or 'ok'}"
        )
    return 1 if failures else 0


if __name__ == "__main__":
    try:
        raise SystemExit(_main())
    except SharedDataMissing as error:
        print(f"skipped: {error}")
