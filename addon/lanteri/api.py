"""Lanteri's Python API: numpy in, numpy out. No ``bpy`` here.

Shapes follow libigl's notation: ``V`` #V by 3 float64 positions, ``F`` #F by 3 int32 vertex
indices, ``labels`` #F region per face (-1 = outside, never stylized).
"""

from __future__ import annotations

from typing import Mapping, Sequence, Union

import numpy as np

from . import _core
from .looks import LookSource, _native

InputError = _core.InputError
LANDMARK_NAMES: tuple = tuple(_core.LANDMARK_NAMES)
Abstraction = _core.Abstraction


def _vertices(V) -> np.ndarray:
    V = np.asarray(V)
    if V.ndim != 2 or V.shape[1] != 3:
        raise ValueError(f"V must be #V by 3 vertex positions, got shape {V.shape}")
    if not np.issubdtype(V.dtype, np.number):
        raise ValueError(f"V must hold numbers, got dtype {V.dtype}")
    return np.ascontiguousarray(V, dtype=np.float64)


def _faces(F) -> np.ndarray:
    F = np.asarray(F)
    if F.ndim != 2 or F.shape[1] != 3:
        raise ValueError(
            f"F must be #F by 3 vertex indices (triangles), got shape {F.shape}; "
            "triangulate polygons first"
        )
    if not np.issubdtype(F.dtype, np.integer):
        raise ValueError(f"F must hold integer vertex indices, got dtype {F.dtype}")
    if F.size and (F.min() < np.iinfo(np.int32).min or F.max() > np.iinfo(np.int32).max):
        raise ValueError("F holds indices beyond the int32 range")
    return np.ascontiguousarray(F, dtype=np.int32)


def _labels(labels, F: np.ndarray) -> np.ndarray:
    labels = np.asarray(labels)
    if labels.ndim != 1 or labels.shape[0] != F.shape[0]:
        raise ValueError(
            f"labels must hold one region per face ({F.shape[0]}), got shape {labels.shape}"
        )
    if not np.issubdtype(labels.dtype, np.integer):
        raise ValueError(f"labels must be integers, got dtype {labels.dtype}")
    if labels.size and (labels.min() < np.iinfo(np.int32).min
                        or labels.max() > np.iinfo(np.int32).max):
        raise ValueError("labels must fit int32 (region ids are -1 to 64999), got "
                         f"{labels.min()}..{labels.max()}")
    return np.ascontiguousarray(labels, dtype=np.int32)


def load_mesh(path: str):
    """Reads an OBJ, PLY, STL or OFF file: ``(V, F)``; polygons fan-triangulated in file order."""
    V, F, _ = _core.load_mesh(str(path))
    return V, F


def save_mesh(path: str, V, F, regions=None) -> None:
    """Writes binary PLY (with an optional per-face int ``region``) or OBJ, by extension."""
    F = _faces(F)
    regions = None if regions is None else _labels(regions, F).tolist()
    _core.save_mesh(str(path), _vertices(V), F, regions)


def check_mesh(V, F) -> dict:
    """Counts what is wrong with a mesh (degenerate faces, non-manifold edges and vertices, parts,
    loose vertices, flipped orientation): its "warnings" say what to act on, its "notes" what needs
    no action. Raises InputError for what cannot be used at all."""
    return _core.check_mesh(_vertices(V), _faces(F))


def _progress(progress):
    if progress is not None and not callable(progress):
        raise ValueError("progress must be a function (fraction, stage) -> bool")
    return progress


def segment_vsa(V, F, regions: int = 24, seed: int = 0, max_iterations: int = 40,
                progress=None) -> np.ndarray:
    """Variational Shape Approximation (L2,1): #F labels in 0..regions-1, each region connected.

    Deterministic for a given ``seed``; independent of units. ``progress(fraction, stage)`` is
    called once per seed and per iteration, and cancels (raising ``Cancelled``) by returning
    False."""
    if int(regions) != regions or regions < 1:
        raise ValueError(f"regions must be a positive whole number, got {regions!r}")
    return _core.segment_vsa(_vertices(V), _faces(F), int(regions), int(seed), int(max_iterations),
                             _progress(progress))


FitResult = _core.TemplateFitResult
Cancelled = _core.Cancelled
AXES = ("x", "y", "z", "-x", "-y", "-z")


def _axis(name, axis):
    """An axis name ("z", "-y", "+x") as given, or a direction as three finite numbers."""
    if isinstance(axis, str):
        if axis.lower().lstrip("+") not in AXES:
            raise ValueError(f"{name} must be one of {', '.join(AXES)} or three numbers, "
                             f"got {axis!r}")
        return axis
    d = np.asarray(axis, dtype=float)
    if d.shape != (3,) or not np.isfinite(d).all() or not np.linalg.norm(d) > 0:
        raise ValueError(f"{name} must be one of {', '.join(AXES)} or three numbers (not all "
                         f"zero), got {axis!r}")
    return d


def fit_template(V, F, up="z", forward="-y", landmarks=None, progress=None,
                 iterations: int | None = None) -> FitResult:
    """Segments a head scan into the 32 planes of the head by fitting the face template.

    ``up``/``forward``: the scan's axes, as names ("z", "-y": Blender's default, the face looks
    along -Y with Z up) or directions (three numbers each, perpendicular), any unit.
    ``landmarks``: {name: [x, y, z]} in scan coordinates; three or more (besides the ear bases)
    align the template from them, and each of those holds the fit. ``progress(fraction, stage)``
    is called as it goes and cancels it (raising ``Cancelled``) by returning False.
    ``iterations``: non-rigid steps (the core's default when None).

    Returns ``labels`` (#F plane per face, -1 outside), ``region_names``, ``landmarks`` (name,
    position, face, barycentric, vertex), ``fit`` (rms, p95, head_height, *_relative, coverage,
    warnings), ``fitted_template`` and ``template_faces``.
    """
    up, forward = _axis("up", up), _axis("forward", forward)
    points = {}
    for name, p in (landmarks or {}).items():
        if name not in LANDMARK_NAMES:
            raise ValueError(f"unknown landmark {name!r}; known: {', '.join(LANDMARK_NAMES)}")
        p = np.asarray(p, dtype=float)
        if p.shape != (3,) or not np.isfinite(p).all():
            raise ValueError(f"landmark {name!r} must be three finite numbers [x, y, z]")
        points[name] = p
    if iterations is None:
        iterations = _core.TEMPLATE_FIT_ITERATIONS
    if int(iterations) != iterations or iterations < 1:
        raise ValueError(f"iterations must be a positive whole number, got {iterations!r}")
    return _core.fit_template(_vertices(V), _faces(F), up, forward, points,
                              int(iterations), _progress(progress))


def face_template():
    """The template itself: ``(V, F, labels, plane_names, landmarks)`` (cm, face along -Y, Z up)."""
    return _core.face_template()


def _region_names(names) -> list:
    names = list(names)
    if not all(isinstance(n, str) for n in names):
        raise TypeError("region names must be strings")
    return names


def abstract(V, F, labels, chord_tolerance: float = 0.2, names=()) -> Abstraction:
    """Builds the abstracted mesh: anchors on region borders, region planes, coarse triangles.

    ``names``: the labels' plane names (``FitResult.region_names``), for the warnings: a plane
    that folds over in its own plane (``folded_regions``; its coarse triangles may overlap,
    ``fold_warning``) is named, and no advice asks for more regions."""
    F = _faces(F)
    return _core.abstract(_vertices(V), F, _labels(labels, F), float(chord_tolerance),
                          [str(n) for n in names])


def builtin_head(subdivisions: int = 6):
    """A procedural bust the project makes itself: ``(V, F, landmarks)`` (face along -Y, Z up, cm).

    ``subdivisions`` (3..8) of an icosahedron set the resolution: 5 -> ~9k vertices, 6 -> ~36k."""
    low, high = _core.builtin_head_subdivisions
    if int(subdivisions) != subdivisions or not low <= subdivisions <= high:
        raise ValueError(
            f"the built-in head takes subdivisions from {low} to {high} (got {subdivisions!r})"
        )
    return _core.builtin_head(int(subdivisions))


LandmarkSpec = Union[int, Sequence[float], tuple]


def _landmarks(V: np.ndarray, F: np.ndarray, landmarks: Mapping[str, LandmarkSpec] | None):
    out = {}
    for name, spec in (landmarks or {}).items():
        if name not in LANDMARK_NAMES:
            raise ValueError(f"unknown landmark {name!r}; known: {', '.join(LANDMARK_NAMES)}")
        if isinstance(spec, (int, np.integer)):
            if not 0 <= int(spec) < len(V):
                raise ValueError(f"landmark {name!r}: vertex {spec} is not in the mesh")
            out[name] = _core.Landmark(name, vertex=int(spec))
        elif isinstance(spec, tuple) and len(spec) == 2 and np.ndim(spec[1]) == 1:
            face, bary = spec
            bary = np.asarray(bary, dtype=float)
            if not 0 <= int(face) < len(F):
                raise ValueError(f"landmark {name!r}: face {face} is not in the mesh")
            if bary.shape != (3,) or not np.isfinite(bary).all() or (bary < -1e-9).any() \
                    or abs(bary.sum() - 1) > 1e-6:
                raise ValueError(f"landmark {name!r}: barycentric coordinates must be three "
                                 "non-negative numbers that sum to 1")
            out[name] = _core.Landmark(name, face=int(face), barycentric=bary)
        else:
            p = np.asarray(spec, dtype=float)
            if p.shape != (3,):
                raise ValueError(
                    f"landmark {name!r} must be a vertex index, (face, barycentric) or [x, y, z]"
                )
            out[name] = _core.landmark_from_point(V, F, name, p)
    return out


class Stylizer:
    """Set up once, update many times (paper Sections 4.2-4.4).

    ``update()`` returns the full-resolution positions (#V by 3 float32, input vertex order) as a
    read-only view of the Stylizer's own buffer, rewritten by the next ``update()``: copy it to
    keep it.

    One thread at a time: a call made while another thread is inside ``update()`` raises
    ``RuntimeError`` (give each thread its own Stylizer, or hold a lock around it).
    """

    # Levenberg-Marquardt steps per solve in update(interactive=True)
    INTERACTIVE_ITERATIONS = _core.Stylizer.INTERACTIVE_ITERATIONS

    def __init__(self, V, F, labels, landmarks: Mapping[str, LandmarkSpec] | None = None, *,
                 chord_tolerance: float = 0.2, default_width: float = 0.03, levels: int = 9,
                 progress=None, region_names: Sequence[str] | None = None):
        """``progress(fraction, stage)`` is called through the set-up (several times within its
        long stages) and cancels it, raising ``Cancelled``, by returning False.
        ``region_names``: the plane name of each label (``fit_template(...).region_names``), so
        that looks naming face-template planes apply (``set_region_names``), and no warning
        asks for more or fewer regions than the template's."""
        V = _vertices(V)
        F = _faces(F)
        labels = _labels(labels, F)
        names = _region_names(region_names or [])
        self._impl = _core.Stylizer(V, F, labels, _landmarks(V, F, landmarks),
                                    float(chord_tolerance), float(default_width), int(levels),
                                    _progress(progress), names)
        if region_names is not None:
            self.set_region_names(names)

    def set_region_names(self, names: Sequence[str]) -> None:
        """The plane name of each input label (names[l] for label l; "" unnamed): looks may then
        name borders and regions by plane ("regions": ["brow_l", "upper_eye_socket_l"]). Each
        region takes the name of the label it came from (``region_names``)."""
        self._impl.set_region_names(_region_names(names))

    def set_params(self, **params) -> None:
        """Global controls by name (``lanteri.CONTROLS``: exaggeration, planarity, area, edge,
        vertex, normal, lanteri_weight, planarize, smoothing, lanteri); ranges checked there."""
        self._impl.set_params(**params)

    def apply_look(self, look: LookSource, skip_missing: bool = False) -> int:
        """Sets every control from a look (a dict as ``load_look`` returns, or a file path):
        globals, per-border and per-region; borders and regions it does not list follow the
        globals again. Everything is checked first, so a bad look raises and changes nothing.
        With ``skip_missing``, entries naming a border or region id this mesh lacks (a look from
        another scan) are skipped; entries naming face-template planes it lacks (no
        ``region_names``, or not those planes) are skipped either way. Returns how many."""
        return self._impl.apply_look(_native(look), bool(skip_missing))

    @property
    def params(self) -> dict:
        return self._impl.params

    def set_border(self, i: int, j: int, exaggeration: float | None = None,
                   smoothing: float | None = None) -> None:
        """Per-border controls: exaggeration scale s_ij and smoothing (None keeps / follows global).
        ``j`` may be -1 for a border with outside faces (smoothing only)."""
        self._impl.set_border(int(i), int(j), exaggeration, smoothing)

    def set_region(self, r: int, planarize: float | None = None) -> None:
        """Per-region planarization mu_r (None follows the global value)."""
        self._impl.set_region(int(r), planarize)

    def update(self, interactive: bool = False) -> np.ndarray:
        """The full-resolution positions (a read-only view, rewritten by the next update).
        ``interactive`` while a slider is being dragged: each solve stops after a few steps, so
        the result may stop short of the minimum (``settled`` is then False) and the next
        update that is not interactive finishes it."""
        return self._impl.update(bool(interactive))

    def __getattr__(self, name):  # read-only views: last_solve, timings, anchors_*, ...
        return getattr(self._impl, name)


def measure(V, F, landmarks: Mapping[str, LandmarkSpec], reference=None, labels=None) -> dict:
    """Measures a head mesh, and with ``reference`` how it changed from it.

    Inputs
      V, F       the mesh (e.g. a stylized scan)
      landmarks  name -> vertex index, (face, barycentric) or [x, y, z]; positions are snapped
                 onto the reference when one is given (landmarks are picked on the original),
                 else onto V, as the Stylizer does
      reference  #V by 3 positions of the mesh before (same vertex order, the same F)
      labels     #F region per face (-1 = outside): the planes are refitted per label
    Returns the dict ``lanteri measure --json`` prints: "eye_socket" {"A".."D"} (Section 3.1),
    "lanteri" (Appendix A), "planes", and with a reference "reference" (the same on it) and
    "change" (eye_socket and lanteri changes, plane angles and flatness, displacement, flips).
    """
    V, F = _vertices(V), _faces(F)
    R = None if reference is None else _vertices(reference)
    if R is not None and R.shape != V.shape:
        raise ValueError(f"reference must have V's shape {V.shape}, got {R.shape}")
    L = None if labels is None else _labels(labels, F)
    snapped = _landmarks(V if R is None else R, F, landmarks)
    return _core.measure(V, F, snapped, R, None if L is None else L.tolist())
