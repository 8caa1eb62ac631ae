"""Blender meshes in and out of the core: the base mesh as arrays, its regions and landmarks.

The base mesh is ``mesh.vertices`` (no modifiers, no shape keys): it is only ever read here.
"""

import json
import zlib

import numpy as np

from . import compat, core
from .properties import LABEL_ATTRIBUTE

LANDMARK_GROUP_PREFIX = "Lanteri: "


class LanteriError(Exception):
    """A user-facing problem; its text is shown in the panel and the status bar as it is."""


def crc(array):
    """A short hash of an array's bytes (hex string)."""
    return "%08x" % zlib.crc32(np.ascontiguousarray(array).tobytes())


class MeshData:
    """The base mesh as the core wants it.

    V             #V by 3 float64 vertex positions (mesh.vertices: the base, never a shape key)
    F             #T by 3 int32 vertex indices of the loop triangles
    tri_polygon   #T int32 polygon of each loop triangle
    polygon_count #P polygons of the mesh
    topology      (#V, #P, hash of F): what a sculpt keeps and a topology edit changes
    shape         hash of the float32 positions: what a sculpt changes
    """

    def __init__(self, mesh):
        vertex_count = len(mesh.vertices)
        self.coords32 = base_coords(mesh)
        self.V = self.coords32.reshape(-1, 3).astype(np.float64)
        self.F, self.tri_polygon = triangles(mesh)
        self.polygon_count = len(mesh.polygons)
        self.topology = (vertex_count, self.polygon_count, crc(self.F))
        self.shape = crc(self.coords32)


def triangles(mesh):
    """#T by 3 vertex indices of the loop triangles and the polygon of each. A mesh of triangles
    only (a scan) is its own triangulation, in the same order: its corners are read at once
    (a tenth of the time of the loop triangles at 375k vertices, a hundredth on 4.x)."""
    if len(mesh.loops) == 3 * len(mesh.polygons):  # every polygon has at least three corners
        F = compat.corner_vertices(mesh).reshape(-1, 3)
        return F, np.arange(len(F), dtype=np.int32)
    if hasattr(mesh, "calc_loop_triangles"):  # cached automatically in 4.x
        mesh.calc_loop_triangles()
    tri_count = len(mesh.loop_triangles)
    F = np.empty(tri_count * 3, dtype=np.int32)
    mesh.loop_triangles.foreach_get("vertices", F)
    tri_polygon = np.empty(tri_count, dtype=np.int32)
    mesh.loop_triangles.foreach_get("polygon_index", tri_polygon)
    return F.reshape(-1, 3), tri_polygon


def base_coords(mesh):
    """#V*3 float32 positions of the base mesh."""
    co = np.empty(len(mesh.vertices) * 3, dtype=np.float32)
    mesh.vertices.foreach_get("co", co)
    return co


def mesh_object(obj):
    """``obj`` if it is a mesh object Lanteri can work on; raises LanteriError otherwise."""
    if obj is None:
        raise LanteriError("Select a mesh object first.")
    if obj.type != "MESH":
        raise LanteriError(f"'{obj.name}' is a {obj.type.lower()}, not a mesh.")
    if obj.mode != "OBJECT":
        raise LanteriError("Switch to Object Mode first: Edit Mode keeps its edits to itself.")
    return obj


def read_mesh(obj):
    mesh = mesh_object(obj).data
    if len(mesh.vertices) == 0 or len(mesh.polygons) == 0:
        raise LanteriError(f"The mesh '{mesh.name}' is empty: it has no faces.")
    data = MeshData(mesh)
    if len(data.F) == 0:
        raise LanteriError(f"The mesh '{mesh.name}' has no faces to triangulate.")
    return data


_landmark_cache = {}  # obj.as_pointer() -> the landmarks last read, checked before each use


def read_landmarks(obj):
    """Landmarks {name: vertex} from vertex groups named "Lanteri: <landmark>" (one vertex each:
    the first in vertex order). Blender has no fast way to list a group's vertices, so the last
    answer is kept (in memory, and in the object's settings for the next session) and only
    checked (same groups, each vertex still in its group) unless it fails; a full read walks the
    vertices until every group has one (0.2 s at 375k when it must go to the end)."""
    wanted = {}
    for group in obj.vertex_groups:
        if group.name.startswith(LANDMARK_GROUP_PREFIX):
            name = group.name[len(LANDMARK_GROUP_PREFIX):]
            if name in core.api.LANDMARK_NAMES:
                wanted[group.index] = name
    if not wanted:
        return {}
    for cached in (_landmark_cache.get(obj.as_pointer()), _stored_landmarks(obj)):
        if cached and _still_landmarks(obj, wanted, cached):
            _landmark_cache[obj.as_pointer()] = dict(cached)
            return dict(cached)
    landmarks, count = {}, len(set(wanted.values()))
    for vertex in obj.data.vertices:
        for membership in vertex.groups:
            name = wanted.get(membership.group)
            if name is not None and membership.weight > 0 and name not in landmarks:
                landmarks[name] = vertex.index
        if len(landmarks) == count:
            break
    _remember_landmarks(obj, landmarks)
    return landmarks


def _stored_landmarks(obj):
    try:
        stored = json.loads(obj.lanteri.landmark_vertices or "{}")
        return {str(k): int(v) for k, v in stored.items()} if isinstance(stored, dict) else None
    except (ValueError, TypeError, AttributeError):
        return None  # not written by this version, or edited by hand: walk instead


def _remember_landmarks(obj, landmarks):
    _landmark_cache[obj.as_pointer()] = dict(landmarks)
    text = json.dumps(dict(sorted(landmarks.items())))
    if obj.lanteri.landmark_vertices != text:
        obj.lanteri.landmark_vertices = text


def _still_landmarks(obj, wanted, cached):
    if set(cached) != set(wanted.values()) or max(cached.values()) >= len(obj.data.vertices):
        return False
    for index, name in wanted.items():
        try:
            if obj.vertex_groups[index].weight(cached[name]) <= 0:
                return False
        except RuntimeError:  # the vertex is no longer in the group
            return False
    return True


def write_landmarks(obj, landmarks):
    _landmark_cache.pop(obj.as_pointer(), None)
    known = _stored_landmarks(obj) or {}
    for name, vertex in landmarks.items():
        group_name = LANDMARK_GROUP_PREFIX + name
        group = obj.vertex_groups.get(group_name)
        fresh = group is None
        if fresh:
            group = obj.vertex_groups.new(name=group_name)
        group.add([int(vertex)], 1.0, "REPLACE")
        if fresh or known.get(name, -1) > int(vertex):  # else an earlier vertex stays the first
            known[name] = int(vertex)
    _remember_landmarks(obj, known)


def polygon_labels(obj):
    """#P region per polygon from the ``lanteri_region`` face attribute, or None."""
    return compat.int_face_attribute(obj.data, LABEL_ATTRIBUTE)


def majority_per_polygon(tri_labels, tri_polygon, polygon_count):
    """A polygon's region is the one most of its triangles belong to (ties: the lower region)."""
    if len(tri_polygon) == polygon_count and np.array_equal(tri_polygon, np.arange(polygon_count)):
        return np.asarray(tri_labels, dtype=np.int32)  # all triangles: each is its own polygon
    region_count = int(tri_labels.max()) + 2 if len(tri_labels) else 1
    counts = np.zeros((polygon_count, region_count), dtype=np.int32)
    np.add.at(counts, (tri_polygon, tri_labels + 1), 1)  # +1: column 0 holds -1 (outside)
    return (counts.argmax(axis=1) - 1).astype(np.int32)


def store_labels(obj, labels):
    """Writes #P labels as the ``lanteri_region`` attribute and as face sets (label + 1)."""
    mesh = obj.data
    compat.new_int_face_attribute(mesh, LABEL_ATTRIBUTE).data.foreach_set("value", labels)
    face_sets = compat.new_int_face_attribute(mesh, compat.FACE_SET_ATTRIBUTE)
    face_sets.data.foreach_set("value", labels + 1)
    mesh.update()
