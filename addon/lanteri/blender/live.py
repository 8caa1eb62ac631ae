"""The live session: one object stylized into its result shape key while the sliders move.

The modal operator is a thin loop around ``LiveSession`` (start, tick, cancel, finish), so
everything it does can be tested headless. Also here: the cache of set-up Stylizers (one per
object, rebuilt when the base mesh was sculpted or its regions changed) and what the overlay draws.

Never lost: the base mesh is only read; a shape key named like the result key but serving as the
basis is left alone; a sculpt on the result key becomes its own layer ("Lanteri Sculpt") instead
of being overwritten; Esc restores the shape keys and the sliders as they were.
"""

import time

import bpy
import numpy as np

from . import compat, core, looks, meshio, preview
from .meshio import LanteriError, crc

SHAPE_KEY_NAME = "Lanteri"
SCULPT_LAYER_NAME = "Lanteri Sculpt"
BASIS_NAME = "Basis"
TOPOLOGY_CHANGED = ("The mesh's faces changed since it was segmented (a sculpt keeps them, an "
                    "edit of its topology does not): press Segment into Planes again.")
NOT_SEGMENTED = "No planes yet: press Segment into Planes first."
IDLE_CHECK_TICKS = 15  # while the sliders rest, every 15th tick checks the base mesh
# Where Blender evaluates shape keys slowly (compat.SLOW_SHAPE_KEYS), a drag on a mesh this big
# is drawn as a preview (preview.py) and the key written once the sliders rest.
PREVIEW_MIN_VERTICES = 100_000
# A drag ends when the sliders rest this long: the solve its interactive updates left short is
# finished (Stylizer.update(interactive=True)) and a preview's key written.
REST = 0.15  # seconds


# --------------------------------------------------------------------------------------------
# Set-up cache: one Stylizer per object


class SetupRequest:
    """What building a Stylizer needs, read on the main thread; ``build()`` may run in a worker."""

    def __init__(self, obj, data, tri_labels, landmarks, key):
        self.object_name = obj.name
        self.data = data
        self.tri_labels = tri_labels
        self.landmarks = landmarks
        self.key = key
        self.reason = ""

    def build(self, job=None):
        """Raises ``Cancelled`` soon after ``job`` is cancelled."""
        stylizer = core.api.Stylizer(self.data.V, self.data.F, self.tri_labels,
                                     self.landmarks or None,
                                     progress=job.report_progress if job is not None else None)
        # The first update solves the rest state from scratch (a quarter second at 375k): here,
        # so the main thread's first update, with the artist's look, starts warm.
        stylizer.update()
        return CacheEntry(self.key, stylizer, self.data)


class CacheEntry:
    def __init__(self, key, stylizer, data):
        self.key = key
        self.stylizer = stylizer
        self.data = data


_stylizers = {}  # object name -> CacheEntry
_overlays = {}  # object name -> OverlayData


def forget(name=None):
    """Drops cached Stylizers and overlay data (of one object, or all)."""
    if name is None:
        _stylizers.clear()
        _overlays.clear()
    else:
        _stylizers.pop(name, None)
        _overlays.pop(name, None)


def check_setup(obj, data):
    """#P labels of ``obj`` if its regions fit the mesh ``data``; raises LanteriError otherwise.
    Only the topology must match: a sculpted base mesh keeps its regions."""
    settings = obj.lanteri
    labels = meshio.polygon_labels(obj)
    if labels is None or settings.setup_faces < 0:
        raise LanteriError(NOT_SEGMENTED)
    if (settings.setup_vertices, settings.setup_faces) != data.topology[:2] or (
            settings.setup_topology and settings.setup_topology != data.topology[2]):
        raise LanteriError(TOPOLOGY_CHANGED)
    return labels


def setup_request(obj):
    """(cached entry, None) if the cached set-up fits ``obj``, else (None, SetupRequest)."""
    data = meshio.read_mesh(obj)
    labels = check_setup(obj, data)
    tri_labels = labels[data.tri_polygon]
    landmarks = meshio.read_landmarks(obj)
    key = (data.topology, data.shape, crc(tri_labels), tuple(sorted(landmarks.items())))
    entry = _stylizers.get(obj.name)
    if entry is not None and entry.key == key:
        return entry, None
    request = SetupRequest(obj, data, tri_labels, landmarks, key)
    if entry is None:
        request.reason = "set up"
    elif entry.key[1] != key[1]:
        request.reason = "set up again for the sculpted shape"
    else:
        request.reason = "set up again: the regions or landmarks changed"
    return None, request


def adopt(obj, entry):
    _stylizers[obj.name] = entry
    remember_overlay(obj, entry.data, entry.stylizer.abstraction)


def stylizer_for(obj):
    """The cached set-up of ``obj`` (built now if missing or stale) and what was done."""
    entry, request = setup_request(obj)
    if entry is not None:
        return entry, "reusing the set-up"
    entry = request.build()
    adopt(obj, entry)
    return entry, request.reason


# --------------------------------------------------------------------------------------------
# What the overlay draws (numpy only; the gpu calls are in overlay.py)


class OverlayData:
    """Border polylines, anchors and per-face regions of one object, in object space."""

    def __init__(self, data, abstraction, labels=None, landmarks=None):
        self.topology = data.topology
        self.landmarks = np.asarray(sorted((landmarks or {}).values()), dtype=np.int64)
        self.rest = data.V.astype(np.float32)
        self.borders = [(int(b.region), int(b.other), np.asarray(b.vertices, dtype=np.int64),
                         bool(b.closed)) for b in abstraction.borders]
        self.anchors = np.asarray(abstraction.anchors, dtype=np.int64)
        self.triangles = data.F
        self.tri_labels = labels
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


def remember_overlay(obj, data, abstraction):
    labels = meshio.polygon_labels(obj)
    tri_labels = labels[data.tri_polygon] if labels is not None else None
    _overlays[obj.name] = OverlayData(data, abstraction, tri_labels, meshio.read_landmarks(obj))


def overlay_data(obj):
    """Cached overlay data of ``obj``, or None (not segmented, or the mesh changed since)."""
    entry = _overlays.get(obj.name)
    if entry is not None:
        mesh = obj.data
        if entry.topology[:2] == (len(mesh.vertices), len(mesh.polygons)):
            return entry
    return None


def ensure_overlay_data(obj):
    """Builds the overlay data from the stored regions (after reloading a .blend); never raises."""
    if obj is None or obj.type != "MESH" or obj.mode != "OBJECT" or core.api is None:
        return None
    entry = overlay_data(obj)
    if entry is not None or meshio.polygon_labels(obj) is None:
        return entry
    try:
        data = meshio.read_mesh(obj)
        labels = check_setup(obj, data)
        abstraction = core.api.abstract(data.V, data.F, labels[data.tri_polygon])
    except (LanteriError, ValueError):
        return None
    remember_overlay(obj, data, abstraction)
    return _overlays[obj.name]


# --------------------------------------------------------------------------------------------
# Shape keys


def result_key(obj):
    """The result shape key of ``obj`` (never its basis), or None."""
    keys = obj.data.shape_keys
    if keys is None:
        return None
    block = keys.key_blocks.get(obj.lanteri.shape_key or SHAPE_KEY_NAME)
    if block is None or block == keys.reference_key:
        return None
    return block


def key_coords(block):
    co = np.empty(len(block.data) * 3, dtype=np.float32)
    compat.shape_key_points(block).foreach_get("co", co)
    return co


def set_key_coords(block, co):
    compat.shape_key_points(block).foreach_set("co", co)


_KEY_SETTINGS = ("value", "mute", "slider_min", "slider_max", "vertex_group", "interpolation")


def make_result_key(obj):
    """The result key, created if missing, set to show fully: value 1 relative to the basis, no
    vertex group, sliders 0..1 at least (an old key's settings could hide part of the result)."""
    if obj.data.shape_keys is None:
        obj.shape_key_add(name=BASIS_NAME, from_mix=False)
    block = result_key(obj)
    if block is None:
        name = obj.lanteri.shape_key or SHAPE_KEY_NAME
        block = obj.shape_key_add(name=name, from_mix=False)  # "Lanteri.001" if the basis is
        obj.lanteri.shape_key = block.name                    # named "Lanteri"
    block.slider_min = min(block.slider_min, 0.0)
    block.slider_max = max(block.slider_max, 1.0)
    block.value = 1.0
    block.mute = False
    block.vertex_group = ""
    block.relative_key = obj.data.shape_keys.reference_key
    block.interpolation = "KEY_LINEAR"
    return block


def add_sculpt_layer(obj, delta):
    """Adds ``delta`` (#V*3 float32, the artist's sculpt on the result key) to the sculpt layer
    key, created relative to the basis; returns its name."""
    keys = obj.data.shape_keys
    layer = keys.key_blocks.get(SCULPT_LAYER_NAME)
    if layer is None:
        layer = obj.shape_key_add(name=SCULPT_LAYER_NAME, from_mix=False)
        layer.relative_key = keys.reference_key
        layer.value = 1.0
    co = key_coords(layer) + delta
    set_key_coords(layer, co)
    return layer.name


# --------------------------------------------------------------------------------------------
# The live session


class LiveSession:
    """Interactive stylization of one object into its result shape key.

    ``start()`` sets up (or reuses) the Stylizer and the shape keys, remembering what they and
    the sliders were; ``tick()`` pushes changed properties to the core and writes the result;
    ``cancel()`` puts shape keys and sliders back; ``finish()`` keeps the result.
    The object is found by identity (a rename does not lose it); the base mesh is only read.
    """

    def __init__(self, obj):
        self.object_name = obj.name
        self.mesh_name = obj.data.name
        self._object_pointer = obj.as_pointer()
        self._mesh_pointer = obj.data.as_pointer()
        self.entry = None
        self.stylizer = None
        self.positions = None  # #V by 3 float32, the last result written (a copy)
        self.message = ""
        self.notes = []  # what the session did that the artist should know (sculpt layers ...)
        self.ticks = 0
        self.last_tick_seconds = 0.0
        self.request = None  # "finish" / "cancel", set by the panel's buttons
        self._applied = {}
        self._backup = None
        self._sliders = None
        self._overlay = None
        self._written = False  # the key holds self.positions
        self._mode = "OBJECT"
        self.timer = None  # the modal operator's event timer
        self._idle_ticks = 0
        self._previewed = False  # a preview is drawn and the key not written yet
        self._changed = 0.0  # when the last interactive update ran

    # -- finding the object again
    def _find_object(self):
        for obj in bpy.data.objects:
            if obj.as_pointer() == self._object_pointer:
                return obj
        return bpy.data.objects.get(self.object_name)

    @property
    def object(self):
        obj = self._find_object()
        if obj is None or obj.type != "MESH":
            raise LanteriError(f"The object '{self.object_name}' is gone.")
        if obj.data.as_pointer() != self._mesh_pointer:
            if obj.data.name != self.mesh_name:
                raise LanteriError(f"The object '{obj.name}' has another mesh now.")
            self._mesh_pointer = obj.data.as_pointer()
        self.object_name = obj.name
        return obj

    def _original_mesh(self):
        for mesh in bpy.data.meshes:
            if mesh.as_pointer() == self._mesh_pointer:
                return mesh
        return bpy.data.meshes.get(self.mesh_name)

    # -- life cycle
    def setup_request(self):
        """None if the cached set-up can be used, else a SetupRequest to build (maybe in a
        worker thread) and hand to ``start(entry)``."""
        obj = meshio.mesh_object(self.object)
        entry, request = setup_request(obj)
        if entry is not None:
            self.entry, self.message = entry, "reusing the set-up"
        return request

    def start(self, entry=None, reason=None):
        obj = meshio.mesh_object(self.object)
        if entry is not None:
            adopt(obj, entry)
            self.entry, self.message = entry, reason or "set up"
        elif self.entry is None:
            self.entry, self.message = stylizer_for(obj)
        self.stylizer = self.entry.stylizer
        self._overlay = _overlays.get(obj.name)
        self._remember(obj)
        self._keep_sculpt_on_key(obj)
        make_result_key(obj)
        self._applied = {}
        self.apply_properties()
        self.update()
        self.write_shape_key()
        return self.message

    def _remember(self, obj):
        """What cancel() puts back: the shape keys and the sliders."""
        keys = obj.data.shape_keys
        block = result_key(obj)
        backup = {"had_keys": keys is not None, "had_block": block is not None,
                  "had_layer": keys is not None and SCULPT_LAYER_NAME in keys.key_blocks,
                  "shape_key": obj.lanteri.shape_key, "written_hash": obj.lanteri.written_hash,
                  "written_look": obj.lanteri.written_look}
        if block is not None:
            backup["co"] = key_coords(block)
            backup["name"] = block.name
            backup["settings"] = {k: getattr(block, k) for k in _KEY_SETTINGS}
            backup["relative_key"] = block.relative_key.name
        if backup["had_layer"]:
            backup["layer_co"] = key_coords(keys.key_blocks[SCULPT_LAYER_NAME])
        self._backup = backup
        self._sliders = snapshot_sliders(obj.lanteri)

    def _keep_sculpt_on_key(self, obj):
        """A result key sculpted since Lanteri wrote it: the sculpt becomes the sculpt layer
        (what Lanteri wrote is recomputed from the look that made it)."""
        settings = obj.lanteri
        block = result_key(obj)
        if block is None or not settings.written_hash or not settings.written_look:
            return
        co = key_coords(block)
        if crc(co) == settings.written_hash or len(co) != 3 * len(obj.data.vertices):
            return
        import json

        try:
            written = json.loads(settings.written_look)
        except ValueError:
            return
        everything = looks.from_settings(settings, everything=True)
        everything.update({k: v for k, v in written.items() if k in looks.GLOBAL_KEYS
                           or k == "lanteri"})
        everything["borders"] = _merge_borders(everything["borders"], written.get("borders", []))
        everything["regions"] = written.get("regions", [])
        applied = {}
        looks.push(self.stylizer, looks.stylizer_state(everything), applied,
                   len(settings.regions))
        before = np.asarray(self.stylizer.update(), dtype=np.float32).ravel()
        layer = add_sculpt_layer(obj, co - before)
        self.notes.append(f"your sculpt on '{block.name}' is kept in the shape key '{layer}'")

    def properties_state(self, settings):
        """Everything the core needs from the panel, as comparable values."""
        return looks.stylizer_state(looks.from_settings(settings, everything=True))

    def apply_properties(self):
        """Pushes the properties that changed since the last call to the core; True if any did."""
        settings = self.object.lanteri
        return looks.push(self.stylizer, self.properties_state(settings), self._applied,
                          len(settings.regions))

    def update(self, interactive=False):
        """The core's update (``interactive`` while a slider is dragged: settle() finishes it)."""
        result = self.stylizer.update(interactive)
        if interactive:
            self._changed = time.perf_counter()
        if self.positions is None or self.positions.shape != result.shape:
            self.positions = np.empty(result.shape, dtype=np.float32)
        np.copyto(self.positions, result)
        if self._overlay is not None:
            self._overlay.version += 1
        return self.positions

    def write_shape_key(self):
        obj = self.object
        block = result_key(obj)
        if block is None:  # removed by the artist while live
            block = make_result_key(obj)
        if len(block.data) != len(self.positions):
            raise LanteriError(TOPOLOGY_CHANGED)
        flat = self.positions.ravel()
        set_key_coords(block, flat)
        self._written = True
        compat.tag_shape_changed(obj)

    def previews(self):
        """True when a tick draws a preview instead of writing the key (preview.py)."""
        return (preview.available() and self.positions is not None
                and len(self.positions) >= PREVIEW_MIN_VERTICES)

    def show_preview(self):
        """Draws the last update as a preview; the key waits for settle()."""
        preview.show(self.object, self.positions, self.entry.data.F)
        self._previewed = True

    def unsettled(self):
        """True when a drag left something to finish: a solve stopped short, or a preview."""
        return self._previewed or not self.stylizer.settled

    def settle(self):
        """Ends a drag: finishes the solve its interactive updates left short and writes the
        key (a preview's too, showing the object again)."""
        try:
            if not self.stylizer.settled:
                self.update()
                if not self._previewed:
                    self.write_shape_key()
        finally:
            self.settle_preview()

    def settle_preview(self):
        """Writes the key a preview stands for, and shows the object again."""
        if not self._previewed:
            return
        self._previewed = False
        try:
            if self.positions is not None:
                self.write_shape_key()
        finally:
            preview.stop()

    def drop_preview(self):
        """Ends a preview without writing the key it stands for."""
        self._previewed = False
        preview.stop()

    def check_after_mode_change(self, obj):
        """Back in Object Mode after Edit or Sculpt Mode: what changed? Returns a SetupRequest
        when the base mesh was sculpted (the set-up must be rebuilt), else None. A sculpt on the
        result key becomes the sculpt layer; a topology edit ends the session."""
        data = meshio.read_mesh(obj)
        check_setup(obj, data)  # raises TOPOLOGY_CHANGED
        block = result_key(obj)
        if block is not None and self._written:
            co = key_coords(block)
            if len(co) == self.positions.size and not np.array_equal(co, self.positions.ravel()):
                layer = add_sculpt_layer(obj, co - self.positions.ravel())
                self.notes.append(f"your sculpt on '{block.name}' is kept in '{layer}'")
                if self._backup is not None:  # the artist's work: Esc keeps it too
                    self._backup["had_layer"] = True
                    self._backup["layer_co"] = key_coords(obj.data.shape_keys.key_blocks[layer])
                self._written = False
                self._applied = {}  # write again below
        if data.shape != self.entry.data.shape:
            _, request = setup_request(obj)
            return request
        return None

    def tick(self, rebuild=None):
        """One timer tick: if a property changed, re-solve and write. True if it wrote.
        Pauses outside Object Mode; back in it, a sculpted base mesh needs a new set-up:
        ``rebuild(request)`` starts it (the modal operator builds in a worker thread and calls
        ``adopt``), without it the set-up is rebuilt here and now."""
        obj = self.object
        if obj.mode != "OBJECT":
            self.settle()
            self._mode = obj.mode
            return False
        settings = obj.lanteri
        if (len(obj.data.vertices), len(obj.data.polygons)) != (settings.setup_vertices,
                                                                 settings.setup_faces):
            raise LanteriError(TOPOLOGY_CHANGED)
        self._idle_ticks += 1
        if self._idle_ticks >= IDLE_CHECK_TICKS:  # now and then: a script may move vertices
            self._idle_ticks = 0
            if crc(meshio.base_coords(obj.data)) != self.entry.data.shape:
                self._mode = "MOVED"
        if self._mode != "OBJECT":  # back from Edit or Sculpt Mode, or the base moved
            self._mode = "OBJECT"
            request = self.check_after_mode_change(obj)
            if request is not None:
                if rebuild is not None:
                    rebuild(request)
                    return False
                self.adopt(request.build(), request.reason)
        start = time.perf_counter()
        if not self.apply_properties():
            if self.unsettled() and start - self._changed >= REST:
                self.settle()
                return True
            return False
        self._idle_ticks = 0
        self.update(interactive=True)
        if self.previews():
            self.show_preview()
        else:
            self.write_shape_key()
        self.ticks += 1
        self.last_tick_seconds = time.perf_counter() - start
        return True

    def adopt(self, entry, reason):
        """Switches to a rebuilt set-up (same regions, the sculpted shape)."""
        obj = self.object
        adopt(obj, entry)
        self.entry, self.stylizer, self.message = entry, entry.stylizer, reason
        self._overlay = _overlays.get(obj.name)
        self._applied = {}

    def cancel(self):
        """Puts the shape keys and the sliders back as they were before ``start()``."""
        self.drop_preview()
        backup, self._backup = self._backup, None
        sliders, self._sliders = self._sliders, None
        self.positions = None
        if backup is None:
            return
        try:
            obj = self.object
        except LanteriError:
            _restore_keys_of_mesh(self._original_mesh(), backup)
            return
        if sliders is not None:
            restore_sliders(obj.lanteri, sliders)
        settings = obj.lanteri
        settings.shape_key = backup["shape_key"]
        settings.written_hash, settings.written_look = (backup["written_hash"],
                                                        backup["written_look"])
        _restore_keys(obj, obj.data, backup)

    def finish(self):
        """Keeps the result in the shape key, and notes what made it (to notice a later sculpt
        on the key)."""
        import json

        try:
            self.settle()
        except LanteriError:  # the object is gone (settle() ended the preview)
            pass
        self._backup = None
        self._sliders = None
        try:
            obj = self.object
        except LanteriError:
            return
        if self._written and self.positions is not None:
            obj.lanteri.written_hash = crc(self.positions.ravel())
            obj.lanteri.written_look = json.dumps(looks.from_settings(obj.lanteri))

    def remove_timer(self):
        """Removes the modal operator's timer (when the add-on is disabled under it)."""
        timer, self.timer = self.timer, None
        if timer is not None:
            try:
                bpy.context.window_manager.event_timer_remove(timer)
            except (ReferenceError, ValueError, AttributeError):
                pass

    def abandon(self):
        """Ends without touching anything (an undo is about to replace the data)."""
        self.drop_preview()
        self._backup = None
        self._sliders = None


def _merge_borders(every, written):
    """Every border at its default, with the written look's entries on top."""
    by_pair = {tuple(sorted(e["regions"])): dict(e, exaggeration=1.0) for e in every}
    for entry in by_pair.values():
        entry.pop("smoothing", None)
    for entry in written:
        pair = tuple(sorted(entry.get("regions", ())))
        if pair in by_pair:
            by_pair[pair].update(entry)
    return list(by_pair.values())


def _restore_keys(obj, mesh, backup):
    keys = mesh.shape_keys
    block = None
    if keys is not None:
        block = keys.key_blocks.get(backup.get("name", backup["shape_key"] or SHAPE_KEY_NAME))
        if block is not None and block == keys.reference_key:
            block = None
    if backup["had_block"]:
        if block is None and obj is not None:
            block = obj.shape_key_add(name=backup["name"], from_mix=False)
        if block is not None:
            if len(block.data) * 3 == len(backup["co"]):
                set_key_coords(block, backup["co"])
            for name, value in backup["settings"].items():
                setattr(block, name, value)
            relative = mesh.shape_keys.key_blocks.get(backup["relative_key"])
            if relative is not None:
                block.relative_key = relative
    elif block is not None:
        _remove_key(obj, block)
    keys = mesh.shape_keys
    if keys is not None:
        layer = keys.key_blocks.get(SCULPT_LAYER_NAME)
        if layer is not None and not backup["had_layer"]:
            _remove_key(obj, layer)
        elif layer is not None and len(layer.data) * 3 == len(backup["layer_co"]):
            set_key_coords(layer, backup["layer_co"])
    keys = mesh.shape_keys
    if not backup["had_keys"] and keys is not None and len(keys.key_blocks) == 1:
        _remove_key(obj, keys.key_blocks[0])  # the Basis start() added
    mesh.update_tag()
    if obj is not None:
        compat.tag_shape_changed(obj)


def _remove_key(obj, block):
    obj.shape_key_remove(block)


def _restore_keys_of_mesh(mesh, backup):
    """Cancel when the object is gone or has another mesh: restore the original mesh's keys,
    through any object that uses it, or a temporary one (shape keys are removed through an
    object)."""
    if mesh is None:
        return
    owner = next((o for o in bpy.data.objects if o.type == "MESH" and o.data == mesh), None)
    temporary = None
    if owner is None:
        owner = temporary = bpy.data.objects.new("Lanteri restore", mesh)
    try:
        _restore_keys(owner, mesh, backup)
    finally:
        if temporary is not None:
            bpy.data.objects.remove(temporary)


def snapshot_sliders(settings):
    """Every stylization control of ``settings``, exactly (to restore on cancel)."""
    return {
        "globals": {name: getattr(settings, name) for name in looks.GLOBAL_KEYS + ("lanteri",)},
        "borders": [(b.region, b.other, b.exaggeration, b.use_smoothing, b.smoothing)
                    for b in settings.borders],
        "regions": [(r.region, r.use_planarize, r.planarize) for r in settings.regions],
    }


def restore_sliders(settings, snapshot):
    for name, value in snapshot["globals"].items():
        if getattr(settings, name) != value:
            setattr(settings, name, value)
    if len(settings.borders) == len(snapshot["borders"]):
        for border, (_, _, exaggeration, use_smoothing, smoothing) in zip(settings.borders,
                                                                            snapshot["borders"]):
            border.exaggeration, border.use_smoothing = exaggeration, use_smoothing
            border.smoothing = smoothing
    if len(settings.regions) == len(snapshot["regions"]):
        for region, (_, use_planarize, planarize) in zip(settings.regions, snapshot["regions"]):
            region.use_planarize, region.planarize = use_planarize, planarize


_live = None  # the running LiveSession (one at a time)


def live_session():
    return _live


def set_live_session(session):
    global _live
    _live = session


def settings_problem(obj):
    """A sentence saying why ``obj`` cannot be stylized now, or '' (cheap: for the panel)."""
    if obj is None or obj.type != "MESH":
        return "Select a mesh object."
    settings = obj.lanteri
    if settings.setup_faces < 0:
        return NOT_SEGMENTED
    if (len(obj.data.vertices), len(obj.data.polygons)) != (settings.setup_vertices,
                                                             settings.setup_faces):
        return TOPOLOGY_CHANGED
    return ""


def update_once(obj):
    """One stylization into the result key from ``obj.lanteri`` (``bpy.ops.lanteri.update``):
    a live session started and finished at once."""
    session = LiveSession(obj)
    try:
        session.start()
    except BaseException:
        session.cancel()
        raise
    session.finish()
    return session


def pick(obj, origin, direction):
    """What is under a ray in object space: ("border", index) if the hit is near a border of
    the hit plane (within 3% of the object's size), ("region", r) for the plane, or None. The
    ray hits the evaluated mesh (the stylized shape, modifiers); its polygon maps to the base
    mesh's when the topology is the same."""
    hit, location, _normal, polygon = obj.ray_cast(origin, direction)
    if not hit or polygon < 0:
        return None
    labels = meshio.polygon_labels(obj)
    if labels is None or polygon >= len(labels) or labels[polygon] < 0:
        return None
    region = int(labels[polygon])
    data = ensure_overlay_data(obj)
    if data is not None:
        session = live_session()
        positions = (session.positions if session is not None and session.object_name == obj.name
                     and session.positions is not None else None)
        if positions is None:
            from . import overlay

            positions = overlay.evaluated_positions(obj, len(data.rest))
        if positions is None:
            positions = data.rest
        point = np.asarray(location, dtype=np.float32)
        size = float(np.linalg.norm(np.ptp(data.rest, axis=0)))
        best, best_distance = None, 0.03 * size
        for i, j, vertices, _closed in data.borders:
            if region not in (i, j) or len(vertices) == 0:
                continue
            distance = float(np.linalg.norm(positions[vertices] - point, axis=1).min())
            if distance < best_distance:
                best, best_distance = (i, j), distance
        if best is not None:
            settings = obj.lanteri
            for index, border in enumerate(settings.borders):
                if {border.region, border.other} == set(best):
                    return ("border", index)
    return ("region", region)
