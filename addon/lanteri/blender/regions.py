"""Segmentation: the planes of the head, found by the core and stored on the mesh.

In three steps so the slow middle one can run in a worker thread (``jobs.Job``):
``prepare(obj)`` reads the base mesh (main thread), ``compute(request, job)`` runs the core (any
thread, no ``bpy``), ``store(obj, request, result)`` writes the labels and the per-border and
per-region entries (main thread).
"""

import numpy as np

from . import compat, core, live, meshio
from .meshio import LanteriError


def template_available():
    return core.has("fit_template")


def effective_method(settings):
    """The method Segment will use: the face template falls back to geometry until it exists."""
    if settings.method == "TEMPLATE" and not template_available():
        return "VSA"
    return settings.method


class Request:
    """What ``compute`` needs, read on the main thread."""

    def __init__(self, obj):
        settings = obj.lanteri
        self.data = meshio.read_mesh(obj)
        self.method = effective_method(settings)
        self.region_count = settings.region_count
        self.seed = settings.seed
        self.face_sets = None
        if self.method == "FACE_SETS":
            face_sets = compat.int_face_attribute(obj.data, compat.FACE_SET_ATTRIBUTE)
            if face_sets is None or len(np.unique(face_sets)) < 2:
                raise LanteriError("The mesh has no face sets to use: paint some in Sculpt Mode "
                                   "(or choose another method).")
            self.face_sets = face_sets
        self.landmarks = meshio.read_landmarks(obj)
        self.up, self.forward = view_axes(obj)


def view_axes(obj):
    """The mesh's up and forward directions as the artist sees the object: the top of the head
    towards the scene's +Z and the face towards -Y (it looks at you in Front view, Numpad 1),
    whatever the object's rotation, in the mesh's own coordinates."""
    M = np.array(obj.matrix_world.to_3x3(), dtype=float)
    if not np.isfinite(M).all() or abs(np.linalg.det(M)) < 1e-12:
        return "z", "-y"  # a flattened object: its own axes
    up, forward = np.linalg.solve(M, [0.0, 0.0, 1.0]), np.linalg.solve(M, [0.0, -1.0, 0.0])
    up /= np.linalg.norm(up)
    forward -= forward.dot(up) * up  # a sheared or unevenly scaled object: perpendicular again
    return up, forward / np.linalg.norm(forward)


def _field(item, name, default=None):
    """``item[name]`` or ``item.name``: the template fit's results as dicts or as objects."""
    if isinstance(item, dict):
        return item.get(name, default)
    return getattr(item, name, default)


def _found_landmarks(found):
    """(name, vertex) pairs from the fit's landmarks ({name: {...}} or a list of records)."""
    items = found.items() if isinstance(found, dict) else ((_field(f, "name"), f) for f in found)
    for name, record in items:
        vertex = _field(record, "vertex")
        if name and vertex is not None and int(vertex) >= 0:
            yield str(name), int(vertex)


# The core's advice for the command line and Python, in Blender's words: the axes are the
# view's, and an artist's labels are the planes the add-on stores.
_BLENDER_ADVICE = (
    ("(check --up/--forward, or give three landmarks)",
     "(turn the object so that the face looks at you in Front view, Numpad 1, with the top of the "
     "head up; or mark three landmarks as vertex groups named \"Lanteri: nose_tip\", "
     "\"Lanteri: chin_tip\"...)"),
    (", or label them -1", ""),
)


def in_blender_words(text):
    """A core warning or error with its command-line advice put as an artist in Blender can
    follow it."""
    for cli, blender in _BLENDER_ADVICE:
        text = text.replace(cli, blender)
    return text


def _fit_warnings(quality):
    warnings = _field(quality, "warnings") or []
    single = _field(quality, "warning")
    return [in_blender_words(str(w)) for w in ([single] if single else []) + list(warnings)]


def prepare(obj):
    return Request(obj)


def compute(request, job=None):
    """Labels per loop triangle and the abstraction; runs without ``bpy``."""
    api = core.api
    data = request.data
    report = api.check_mesh(data.V, data.F)  # raises InputError for NaN, bad indices, ...
    progress = job.report_progress if job is not None else None
    landmarks = {}
    fit_warning = None
    label_names = []
    if request.method == "TEMPLATE":
        known = {name: data.V[vertex].tolist() for name, vertex in request.landmarks.items()}
        fit = core.package().fit_template(data.V, data.F, up=request.up, forward=request.forward,
                                          landmarks=known or None, progress=progress)
        tri_labels = np.asarray(fit.labels, dtype=np.int32)
        landmarks = {name: vertex for name, vertex in _found_landmarks(fit.landmarks)
                     if name not in request.landmarks}  # the artist's own groups stay
        fit_warning = " ".join(_fit_warnings(fit.fit))
        label_names = list(fit.region_names)
    elif request.method == "FACE_SETS":
        values, per_polygon = np.unique(request.face_sets, return_inverse=True)
        tri_labels = per_polygon.astype(np.int32)[data.tri_polygon]
    else:
        if job is not None:
            progress = job.part(0.1, 0.7)
        tri_labels = api.segment_vsa(data.V, data.F, regions=request.region_count,
                                     seed=request.seed, progress=progress)
    if job is not None:
        if job.cancelled:
            return None
        job.report_progress(0.7, "finding the borders")
    labels = meshio.majority_per_polygon(tri_labels, data.tri_polygon, data.polygon_count)
    abstraction = api.abstract(data.V, data.F, labels[data.tri_polygon])
    warnings = list(report.get("warnings", [])) + list(abstraction.warnings)
    if fit_warning:
        warnings.append(fit_warning)
    return {"labels": labels, "abstraction": abstraction, "warnings": warnings,
            "notes": list(report["notes"]), "landmarks": landmarks, "report": report,
            "planes": _region_planes(abstraction, labels[data.tri_polygon], label_names)}


def _region_planes(abstraction, tri_labels, label_names):
    """The template plane name of each of the abstraction's regions (the name of the label it
    came from), or [] when the labels have no names."""
    if not label_names:
        return []
    regions = np.asarray(abstraction.labels)
    planes = [""] * abstraction.region_count
    inside = regions >= 0
    for r, label in zip(regions[inside], np.asarray(tri_labels)[inside]):
        if not planes[r] and 0 <= label < len(label_names):
            planes[r] = label_names[label]
    return planes


def store(obj, request, result):
    """Writes the result of ``compute`` onto ``obj``; returns a summary dict."""
    data, labels, abstraction = request.data, result["labels"], result["abstraction"]
    if meshio.MeshData(obj.data).topology != data.topology:
        raise LanteriError("The mesh changed while it was being segmented: segment it again.")
    meshio.store_labels(obj, labels)
    if result["landmarks"]:
        meshio.write_landmarks(obj, result["landmarks"])

    settings = obj.lanteri
    settings.borders.clear()
    for i, j in sorted({tuple(sorted(map(int, pair))) for pair in abstraction.adjacency}):
        border = settings.borders.add()
        border.region, border.other = i, j
    if (labels < 0).any():  # borders with outside faces: smoothing only
        for r in sorted({b.region for b in abstraction.borders if b.other == -1}):
            border = settings.borders.add()
            border.region, border.other = int(r), -1
    settings.regions.clear()
    planes = result.get("planes") or []
    for r in range(abstraction.region_count):
        region = settings.regions.add()
        region.region = r
        region.plane = planes[r] if r < len(planes) else ""
    settings.active_border_index = 0
    settings.active_region_index = 0
    settings.setup_vertices, settings.setup_faces, settings.setup_topology = data.topology
    settings.setup_hash = data.shape

    live.forget(obj.name)
    live.remember_overlay(obj, data, abstraction)
    return {"regions": abstraction.region_count, "borders": len(settings.borders),
            "warnings": result["warnings"], "notes": result["notes"], "report": result["report"]}


def segment(obj):
    """All three steps on the main thread (scripts, tests, ``bpy.ops.lanteri.segment()``)."""
    request = prepare(obj)
    return store(obj, request, compute(request))
