"""Blender meshes in and out of the core: reading, segmenting, and the live stylization session.

The modal operator is a thin loop around ``LiveSession`` (start, tick, cancel, finish), so
everything it does can be tested headless without an event loop. No geometry is computed here:
that is the core's job (``..api``).
"""

import zlib

import bpy
import numpy as np

try:
    from .. import api
except ImportError:  # the native core is missing: the panel shows lanteri.CORE_ERROR instead
    api = None
from . import compat
from .properties import LABEL_ATTRIBUTE, find_border

SHAPE_KEY_NAME = "Lanteri"
BASIS_NAME = "Basis"
LANDMARK_GROUP_PREFIX = "Lanteri: "
MESH_CHANGED = "the mesh changed since set-up: press Segment again"


class LanteriError(Exception):
    """A user-facing problem; its text is shown in the panel and the status bar as it is."""


# --------------------------------------------------------------------------------------------
# Reading the base mesh


class MeshData:
    """The base mesh (no modifiers, no shape keys) as the core wants it.

    V             #V by 3 float64 vertex positions (mesh.vertices: the base, never a shape key)
    F             #T by 3 int32 vertex indices of the loop triangles
    tri_polygon   #T int32 polygon of each loop triangle
    polygon_count #P polygons of the mesh
    """

    def __init__(self, mesh):
        vertex_count = len(mesh.vertices)
        co = np.empty(vertex_count * 3, dtype=np.float32)
        mesh.vertices.foreach_get("co", co)
        self.coords32 = co
        self.V = co.reshape(-1, 3).astype(np.float64)
        if hasattr(mesh, "calc_loop_triangles"):  # cached automatically in 4.x
            mesh.calc_loop_triangles()
        tri_count = len(mesh.loop_triangles)
        F = np.empty(tri_count * 3, dtype=np.int32)
        mesh.loop_triangles.foreach_get("vertices", F)
        self.F = F.reshape(-1, 3)
        self.tri_polygon = np.empty(tri_count, dtype=np.int32)
        mesh.loop_triangles.foreach_get("polygon_index", self.tri_polygon)
        self.polygon_count = len(mesh.polygons)
        self.fingerprint = (vertex_count, self.polygon_count, "%08x" % zlib.crc32(co.tobytes()))


def mesh_object(obj):
    """``obj`` if it is a mesh object Lanteri can work on; raises LanteriError otherwise."""
    if obj is None:
        raise LanteriError("select a mesh object first")
    if obj.type != "MESH":
        raise LanteriError(f"'{obj.name}' is a {obj.type.lower()}, not a mesh")
    if obj.mode != "OBJECT":
        raise LanteriError("switch to Object Mode first: Edit Mode keeps its edits to itself")
    return obj


def read_mesh(obj):
    mesh = mesh_object(obj).data
    if len(mesh.vertices) == 0 or len(mesh.polygons) == 0:
        raise LanteriError(f"the mesh '{mesh.name}' is empty: it has no faces")
    data = MeshData(mesh)
    if len(data.F) == 0:
        raise LanteriError(f"the mesh '{mesh.name}' has no faces to triangulate")
    return data


def fingerprint(obj):
    return MeshData(obj.data).fingerprint if obj.data.polygons else None


def read_landmarks(obj):
    """Landmarks {name: vertex} from vertex groups named "Lanteri: <landmark>" (one vertex each)."""
    wanted = {}
    for group in obj.vertex_groups:
        if group.name.startswith(LANDMARK_GROUP_PREFIX):
            name = group.name[len(LANDMARK_GROUP_PREFIX):]
            if name in api.LANDMARK_NAMES:
                wanted[group.index] = name
    landmarks = {}
    if not wanted:
        return landmarks
    for vertex in obj.data.vertices:
        for membership in vertex.groups:
            name = wanted.get(membership.group)
            if name is not None and membership.weight > 0 and name not in landmarks:
                landmarks[name] = vertex.index
    return landmarks


def write_landmarks(obj, landmarks):
    for name, vertex in landmarks.items():
        group_name = LANDMARK_GROUP_PREFIX + name
        group = obj.vertex_groups.get(group_name) or obj.vertex_groups.new(name=group_name)
        group.add([int(vertex)], 1.0, "REPLACE")


def polygon_labels(obj):
    """#P region per polygon from the ``lanteri_region`` face attribute, or None."""
    return compat.int_face_attribute(obj.data, LABEL_ATTRIBUTE)


def majority_per_polygon(tri_labels, tri_polygon, polygon_count):
    """A polygon's region is the one most of its triangles belong to (ties: the lower region)."""
    region_count = int(tri_labels.max()) + 2 if len(tri_labels) else 1
    counts = np.zeros((polygon_count, region_count), dtype=np.int32)
    np.add.at(counts, (tri_polygon, tri_labels + 1), 1)  # +1: column 0 holds -1 (outside)
    return (counts.argmax(axis=1) - 1).astype(np.int32)


# --------------------------------------------------------------------------------------------
# Segmentation


def segment(obj, region_count, seed):
    """Runs VSA on the base mesh and stores the regions on it; returns the core's mesh report.

    Writes the ``lanteri_region`` face attribute (a polygon's label = majority of its loop
    triangles), face sets (label + 1), and one border / region entry per border and region."""
    data = read_mesh(obj)
    report = api.check_mesh(data.V, data.F)  # raises InputError for NaN, bad indices, ...
    tri_labels = api.segment_vsa(data.V, data.F, regions=region_count, seed=seed)
    labels = majority_per_polygon(tri_labels, data.tri_polygon, data.polygon_count)
    abstraction = api.abstract(data.V, data.F, labels[data.tri_polygon])

    mesh = obj.data
    compat.new_int_face_attribute(mesh, LABEL_ATTRIBUTE).data.foreach_set("value", labels)
    face_sets = compat.new_int_face_attribute(mesh, compat.FACE_SET_ATTRIBUTE)
    face_sets.data.foreach_set("value", labels + 1)
    mesh.update()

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
    for r in range(abstraction.region_count):
        settings.regions.add().region = r
    settings.active_border_index = 0
    settings.active_region_index = 0
    settings.setup_vertices, settings.setup_faces, settings.setup_hash = data.fingerprint

    forget(obj.name)
    _overlay_cache[obj.name] = OverlayData(data, abstraction)
    warnings = list(report.get("warnings", [])) + list(abstraction.warnings)
    return {"regions": abstraction.region_count, "borders": len(settings.borders),
            "warnings": warnings, "report": report}


# --------------------------------------------------------------------------------------------
# Caches: one Stylizer per object, rebuilt when the mesh or its regions change


class _CacheEntry:
    def __init__(self, key, stylizer, data):
        self.key = key
        self.stylizer = stylizer
        self.data = data


_stylizers = {}  # object name -> _CacheEntry
_overlay_cache = {}  # object name -> OverlayData


def forget(name=None):
    """Drops cached Stylizers and overlay data (of one object, or all)."""
    if name is None:
        _stylizers.clear()
        _overlay_cache.clear()
    else:
        _stylizers.pop(name, None)
        _overlay_cache.pop(name, None)


def check_setup(obj, data):
    settings = obj.lanteri
    labels = polygon_labels(obj)
    if labels is None or settings.setup_faces < 0:
        raise LanteriError("no regions yet: press Segment first")
    if data.fingerprint != (settings.setup_vertices, settings.setup_faces, settings.setup_hash):
        raise LanteriError(MESH_CHANGED)
    return labels


def stylizer_for(obj):
    """The cached Stylizer of ``obj`` (built if missing or stale) and a status message."""
    data = read_mesh(obj)
    labels = check_setup(obj, data)
    tri_labels = labels[data.tri_polygon]
    landmarks = read_landmarks(obj)
    key = (data.fingerprint, zlib.crc32(tri_labels.tobytes()), tuple(sorted(landmarks.items())))
    entry = _stylizers.get(obj.name)
    if entry is not None and entry.key == key:
        return entry, "reusing the set-up"
    message = "set up" if entry is None else "set up again: the mesh or its regions changed"
    stylizer = api.Stylizer(data.V, data.F, tri_labels, landmarks or None)
    entry = _stylizers[obj.name] = _CacheEntry(key, stylizer, data)
    _overlay_cache[obj.name] = OverlayData(data, stylizer.abstraction)
    return entry, message


# --------------------------------------------------------------------------------------------
# Overlay data: what the draw handler draws (numpy only; the gpu calls are in overlay.py)


class OverlayData:
    """Border polylines and anchors of one object, in object space."""

    def __init__(self, data, abstraction):
        self.fingerprint = data.fingerprint
        self.rest = data.V.astype(np.float32)
        self.borders = [(int(b.region), int(b.other), np.asarray(b.vertices, dtype=np.int64),
                         bool(b.closed)) for b in abstraction.borders]
        self.anchors = np.asarray(abstraction.anchors, dtype=np.int64)
        self.anchor_rest = np.asarray(abstraction.anchor_positions, dtype=np.float32)
        self.version = 0

    def segments(self, positions, selected=None):
        """(all_lines, selected_lines): #2k by 3 float32 line-list coordinates of the borders
        (those of the selected pair {i, j} apart), at ``positions`` (#V by 3)."""
        normal, chosen = [], []
        for region, other, vertices, closed in self.borders:
            if len(vertices) < 2:
                continue
            if closed and vertices[0] != vertices[-1]:
                vertices = np.append(vertices, vertices[0])
            points = positions[vertices]
            lines = np.empty((2 * (len(points) - 1), 3), dtype=np.float32)
            lines[0::2] = points[:-1]
            lines[1::2] = points[1:]
            is_chosen = selected is not None and {region, other} == set(selected)
            (chosen if is_chosen else normal).append(lines)
        empty = np.zeros((0, 3), dtype=np.float32)
        return (np.concatenate(normal) if normal else empty,
                np.concatenate(chosen) if chosen else empty)


def overlay_data(obj):
    """Cached overlay data of ``obj``, or None (not segmented, or the mesh changed since)."""
    entry = _overlay_cache.get(obj.name)
    if entry is not None:
        mesh = obj.data
        if entry.fingerprint[:2] == (len(mesh.vertices), len(mesh.polygons)):
            return entry
    return None


def ensure_overlay_data(obj):
    """Builds the overlay data from the stored regions (after reloading a .blend); never raises."""
    if obj is None or obj.type != "MESH" or obj.mode != "OBJECT":
        return None
    entry = overlay_data(obj)
    if entry is not None or polygon_labels(obj) is None:
        return entry
    try:
        data = read_mesh(obj)
        labels = check_setup(obj, data)
        entry = OverlayData(data, api.abstract(data.V, data.F, labels[data.tri_polygon]))
    except (LanteriError, ValueError):
        return None
    _overlay_cache[obj.name] = entry
    return entry


# --------------------------------------------------------------------------------------------
# The live session


class LiveSession:
    """Interactive stylization of one object into its "Lanteri" shape key.

    ``start()`` sets up (or reuses) the Stylizer and the shape keys, remembering what they were;
    ``tick()`` pushes changed panel properties to the core and writes the result;
    ``cancel()`` puts the shape keys back as they were; ``finish()`` keeps the result.
    The base mesh (``mesh.vertices``) is only read, never written.
    """

    def __init__(self, obj):
        self.object_name = obj.name
        self.mesh_name = obj.data.name
        self.stylizer = None
        self.positions = None  # #V by 3 float32, last result (a copy)
        self.message = ""
        self.ticks = 0
        self.last_tick_seconds = 0.0
        self.request = None  # "finish" / "cancel", set by the panel's buttons
        self._applied = {}
        self._backup = None
        self._overlay = None

    # -- helpers
    @property
    def object(self):
        obj = bpy.data.objects.get(self.object_name)
        if obj is None or obj.type != "MESH" or obj.data.name != self.mesh_name:
            raise LanteriError(f"the object '{self.object_name}' is gone")
        return obj

    def _key_block(self, obj):
        keys = obj.data.shape_keys
        return None if keys is None else keys.key_blocks.get(SHAPE_KEY_NAME)

    # -- life cycle
    def start(self):
        obj = self.object
        entry, self.message = stylizer_for(obj)
        self.stylizer = entry.stylizer
        self._overlay = _overlay_cache.get(obj.name)
        self._remember_shape_keys(obj)
        self._ensure_shape_key(obj)
        self._applied = {}
        self.apply_properties()
        self.update()
        self.write_shape_key()
        return self.message

    def _remember_shape_keys(self, obj):
        keys = obj.data.shape_keys
        block = self._key_block(obj)
        backup = {"had_keys": keys is not None, "had_block": block is not None}
        if block is not None:
            co = np.empty(len(block.data) * 3, dtype=np.float32)
            block.data.foreach_get("co", co)
            backup.update(co=co, value=block.value, mute=block.mute)
        self._backup = backup

    def _ensure_shape_key(self, obj):
        if obj.data.shape_keys is None:
            obj.shape_key_add(name=BASIS_NAME, from_mix=False)
        block = self._key_block(obj)
        if block is None:
            block = obj.shape_key_add(name=SHAPE_KEY_NAME, from_mix=False)
        block.value = 1.0
        block.mute = False
        return block

    def properties_state(self, settings):
        """Everything the core needs from the panel, as comparable values."""
        state = {
            "params": (settings.exaggeration, settings.planarize, settings.smoothing,
                       settings.lanteri, settings.lanteri_weight, settings.vertex),
        }
        for border in settings.borders:
            state[("border", border.region, border.other)] = (
                border.exaggeration if border.other >= 0 else None,
                border.smoothing if border.use_smoothing else None,
            )
        for region in settings.regions:
            state[("region", region.region)] = region.planarize if region.use_planarize else None
        return state

    def apply_properties(self):
        """Pushes the properties that changed since the last call to the core; True if any did."""
        settings = self.object.lanteri
        state = self.properties_state(settings)
        changed = [k for k, v in state.items() if self._applied.get(k, ()) != v]
        if not changed:
            return False
        for key in changed:
            value = state[key]
            if key == "params":
                exaggeration, planarize, smoothing, lanteri, weight, vertex = value
                self.stylizer.set_params(exaggeration=exaggeration, planarize=planarize,
                                         smoothing=smoothing, lanteri=lanteri,
                                         lanteri_weight=weight, vertex=vertex)
            elif key[0] == "border":
                exaggeration, smoothing = value
                self.stylizer.set_border(key[1], key[2], exaggeration=exaggeration,
                                         smoothing=smoothing)
            else:
                self.stylizer.set_region(key[1], planarize=value)
            self._applied[key] = value
        return True

    def update(self):
        self.positions = np.array(self.stylizer.update(), dtype=np.float32, copy=True)
        if self._overlay is not None:
            self._overlay.version += 1
        return self.positions

    def write_shape_key(self):
        obj = self.object
        block = self._key_block(obj)
        if block is None:  # removed by the user while live
            block = self._ensure_shape_key(obj)
        if len(block.data) != len(self.positions):
            raise LanteriError(MESH_CHANGED)
        block.data.foreach_set("co", self.positions.ravel())
        compat.tag_shape_changed(obj)

    def tick(self):
        """One timer tick: if a property changed, re-solve and write. True if it did."""
        import time

        obj = self.object
        if (len(obj.data.vertices), len(obj.data.polygons)) != self._backup_counts(obj):
            raise LanteriError(MESH_CHANGED)
        start = time.perf_counter()
        if not self.apply_properties():
            return False
        self.update()
        self.write_shape_key()
        self.ticks += 1
        self.last_tick_seconds = time.perf_counter() - start
        return True

    def _backup_counts(self, obj):
        settings = obj.lanteri
        return settings.setup_vertices, settings.setup_faces

    def cancel(self):
        """Puts the shape keys back as they were before ``start()``."""
        backup, self._backup = self._backup, None
        if backup is None:
            return
        try:
            obj = self.object
        except LanteriError:
            return
        block = self._key_block(obj)
        if backup["had_block"]:
            if block is None:
                block = obj.shape_key_add(name=SHAPE_KEY_NAME, from_mix=False)
            if len(block.data) * 3 == len(backup["co"]):
                block.data.foreach_set("co", backup["co"])
            block.value, block.mute = backup["value"], backup["mute"]
        else:
            if block is not None:
                obj.shape_key_remove(block)
            keys = obj.data.shape_keys
            if not backup["had_keys"] and keys is not None and len(keys.key_blocks) == 1:
                obj.shape_key_remove(keys.key_blocks[0])  # the Basis start() added
        compat.tag_shape_changed(obj)
        self.positions = None

    def finish(self):
        """Keeps the result in the shape key."""
        self._backup = None


_live = None  # the running LiveSession (one at a time)


def live_session():
    return _live


def set_live_session(session):
    global _live
    _live = session


def settings_problem(obj):
    """A sentence saying why ``obj`` cannot be stylized now, or '' (cheap: for the panel)."""
    if obj is None or obj.type != "MESH":
        return "select a mesh object"
    settings = obj.lanteri
    if settings.setup_faces < 0:
        return "press Segment to find the regions"
    if (len(obj.data.vertices), len(obj.data.polygons)) != (settings.setup_vertices,
                                                             settings.setup_faces):
        return MESH_CHANGED
    return ""


def find_border_entry(obj, i, j):
    return find_border(obj.lanteri, i, j)


GLOBAL_LOOK_KEYS = ("exaggeration", "planarize", "smoothing", "lanteri_weight", "vertex")


def params_to_dict(settings):
    """All global + per-border + per-region controls as JSON-ready data (a "look"), in the same
    format as ``lanteri stylize --save-params`` / ``--params``, so looks move between the two."""
    look = {name: getattr(settings, name) for name in GLOBAL_LOOK_KEYS}
    look["lanteri"] = settings.lanteri
    look["borders"] = [
        {"regions": [b.region, b.other], "exaggeration": b.exaggeration,
         **({"smoothing": b.smoothing} if b.use_smoothing else {})}
        for b in settings.borders
        if b.exaggeration != 1.0 or b.use_smoothing
    ]
    look["regions"] = [
        {"region": r.region, "planarize": r.planarize} for r in settings.regions if r.use_planarize
    ]
    return look


def apply_look(settings, look):
    """Sets the controls from a look (see ``params_to_dict``); returns the entries it skipped."""
    if not isinstance(look, dict) or not any(k in look for k in GLOBAL_LOOK_KEYS + ("borders",)):
        raise LanteriError("this file is not a Lanteri look (as written by Save Look or "
                           "`lanteri stylize --save-params`)")
    skipped = 0
    for name in GLOBAL_LOOK_KEYS:
        if name in look:
            setattr(settings, name, float(look[name]))
    if "lanteri" in look:
        settings.lanteri = bool(look["lanteri"])
    for border in settings.borders:
        border.exaggeration, border.use_smoothing = 1.0, False
    for entry in look.get("borders", []):
        i, j = (int(x) for x in entry["regions"])
        border = find_border(settings, i, j)
        if border is None:
            skipped += 1
            continue
        border.exaggeration = float(entry.get("exaggeration", 1.0))
        smoothing = entry.get("smoothing")
        border.use_smoothing = smoothing is not None
        if smoothing is not None:
            border.smoothing = float(smoothing)
    for region in settings.regions:
        region.use_planarize = False
    for entry in look.get("regions", []):
        r = int(entry["region"])
        if not 0 <= r < len(settings.regions) or entry.get("planarize") is None:
            skipped += 1
            continue
        settings.regions[r].use_planarize = True
        settings.regions[r].planarize = float(entry["planarize"])
    return skipped
