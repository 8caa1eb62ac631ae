"""Operators: add the built-in head, segment, stylize (live or once), borders, looks, before/after.

Operator properties are an explicit ``__annotations__`` dict (see properties.py for why).

Every operator turns a problem into one sentence in the panel (``obj.lanteri.error``) and in the
status bar (``self.report``); none lets a traceback reach the user. Warnings are reported as
warnings (``obj.lanteri.warning``), not as errors. Scripts drive everything without a modal:
``bpy.ops.lanteri.segment()`` then ``bpy.ops.lanteri.update()``.
"""

import re
import time
import traceback

import bpy
from bpy.props import EnumProperty, IntProperty, StringProperty
from bpy_extras.io_utils import ExportHelper, ImportHelper

from . import compat, core, jobs, live, looks, meshio, regions, undo
from .meshio import LanteriError

TICK_SECONDS = 1.0 / 60.0
LIVE_HINT = ("Lanteri Live:  Enter / Left-click keep  ·  Esc / Right-click / Ctrl+Z restore"
             "  ·  move the sliders in the sidebar")


def _fail(operator, obj, error):
    """Reports ``error`` without a traceback; returns the operator's CANCELLED result."""
    if isinstance(error, (LanteriError, ValueError)):  # InputError is a ValueError
        message = sentence(regions.in_blender_words(str(error)))
    else:
        traceback.print_exc()
        message = f"Internal error ({type(error).__name__}: {error}); see the system console."
    if obj is not None and hasattr(obj, "lanteri"):
        obj.lanteri.error = message
    operator.report({"ERROR"}, message)
    return {"CANCELLED"}


def _ok(obj, status, warning=""):
    obj.lanteri.error = ""
    obj.lanteri.warning = warning
    obj.lanteri.status = status


def sentence(text):
    """``text`` as a sentence: capital first letter, full stop."""
    text = text.strip()
    if not text:
        return text
    text = text[0].upper() + text[1:]
    return text if text[-1] in ".!?:" else text + "."


_SINGULAR = {"edges": "edge", "vertices": "vertex", "regions": "region", "faces": "face",
             "borders": "border", "patches": "patch", "triangles": "triangle"}


def readable(warning):
    """A core warning in correct grammar ("1 regions have" -> "1 region has", "became regions
    24" -> "became region 24")."""
    match = re.match(r"^1 ((?:[\w-]+ )?)(%s)\b( have\b)?" % "|".join(_SINGULAR), warning)
    if match:
        warning = ("1 " + match.group(1) + _SINGULAR[match.group(2)]
                   + (" has" if match.group(3) else "") + warning[match.end():])
    warning = re.sub(r"became regions (\d+)$", r"became region \1", warning)
    return sentence(warning)


def _active_mesh(context):
    obj = context.active_object
    return obj if obj is not None and obj.type == "MESH" else None


def _mesh_poll(cls, context, allow_live=False):
    if not core.available():
        compat.poll_message(cls, core.MISSING)
        return False
    obj = context.active_object
    if obj is None or obj.type != "MESH":
        compat.poll_message(cls, "Select a mesh object")
        return False
    if obj.mode != "OBJECT":
        compat.poll_message(cls, "Switch to Object Mode")
        return False
    if not allow_live and live.live_session() is not None:
        compat.poll_message(cls, "Lanteri Live is running: press Enter or Esc first")
        return False
    return True


def _status_text(context, text):
    try:
        if context.workspace is not None:
            context.workspace.status_text_set(text)
    except (AttributeError, TypeError, ReferenceError):
        pass


# --------------------------------------------------------------------------------------------
# Add


class LANTERI_OT_add_head(bpy.types.Operator):
    """Add Lanteri's built-in sculpted bust to try the add-on on (landmarks as vertex groups)"""

    bl_idname = "lanteri.add_head"
    bl_label = "Lanteri Head"
    bl_options = {"REGISTER", "UNDO"}

    __annotations__ = {
        "subdivisions": IntProperty(
            name="Detail", description="Subdivision level of the bust: each level about four "
            "times the vertices", default=5, min=3, max=7),
    }

    @classmethod
    def poll(cls, context):
        if not core.available():
            compat.poll_message(cls, core.MISSING)
            return False
        return True

    def execute(self, context):
        try:
            obj = add_head(context, self.subdivisions)
        except Exception as error:
            return _fail(self, None, error)
        _ok(obj, f"Added a head with {len(obj.data.vertices)} vertices.")
        return {"FINISHED"}


def add_head(context, subdivisions=5, name="LanteriHead"):
    """Links a new object made from ``api.builtin_head`` (cm) at 1 cm = 0.01 m."""
    if context.mode != "OBJECT":
        bpy.ops.object.mode_set(mode="OBJECT")
    V, F, landmarks = core.api.builtin_head(subdivisions)
    mesh = bpy.data.meshes.new(name)
    mesh.from_pydata(V.tolist(), [], F.tolist())
    compat.shade_smooth(mesh)
    mesh.update()
    obj = bpy.data.objects.new(name, mesh)
    obj.scale = (0.01, 0.01, 0.01)
    context.collection.objects.link(obj)
    meshio.write_landmarks(obj, landmarks)
    for other in context.selected_objects:
        other.select_set(False)
    obj.select_set(True)
    context.view_layer.objects.active = obj
    return obj


# --------------------------------------------------------------------------------------------
# Segment


def _segment_summary(result, seconds):
    regions_word = "plane" if result["regions"] == 1 else "planes"
    borders_word = "border" if result["borders"] == 1 else "borders"
    status = (f"{result['regions']} {regions_word}, {result['borders']} {borders_word} "
              f"({seconds:.1f} s).")
    # Facts that need no action (a scan's loose fragments) go with the status, not the warning.
    status = " ".join([status] + [readable(n) for n in result["notes"]])
    warning = " ".join(readable(w) for w in result["warnings"])
    return status, warning


class LANTERI_OT_segment(bpy.types.Operator):
    """Split the mesh into the planes a sculptor would carve (saved on the mesh as face sets).
    Runs in the background with a progress bar; Esc cancels"""

    bl_idname = "lanteri.segment"
    bl_label = "Segment into Planes"
    bl_options = {"REGISTER", "UNDO"}

    _job = None
    _timer = None
    _request = None

    @classmethod
    def poll(cls, context):
        return _mesh_poll(cls, context)

    def execute(self, context):  # scripts: at once, on this thread
        obj = context.active_object
        try:
            start = time.perf_counter()
            result = regions.segment(obj)
        except Exception as error:
            return _fail(self, obj, error)
        return self._done(context, obj, result, time.perf_counter() - start)

    def _done(self, context, obj, result, seconds):
        status, warning = _segment_summary(result, seconds)
        _ok(obj, status, warning)
        if warning:
            self.report({"WARNING"}, warning)
        else:
            self.report({"INFO"}, status)
        compat.redraw_3d_views(context)
        return {"FINISHED"}

    def invoke(self, context, event):
        obj = context.active_object
        try:
            self._request = regions.prepare(obj)
        except Exception as error:
            return _fail(self, obj, error)
        self._object_name = obj.name
        request = self._request
        self._job = jobs.Job(lambda job: regions.compute(request, job), "finding the planes")
        wm = context.window_manager
        self._timer = wm.event_timer_add(0.05, window=context.window)
        wm.progress_begin(0, 100)
        wm.modal_handler_add(self)
        obj.lanteri.status = "Segmenting … (Esc cancels)"
        _status_text(context, "Lanteri: segmenting into planes …  Esc cancels")
        return {"RUNNING_MODAL"}

    def modal(self, context, event):
        job = self._job
        if event.type == "ESC" and event.value == "PRESS":
            job.cancel()
            self._stop(context)
            obj = bpy.data.objects.get(self._object_name)
            if obj is not None:
                _ok(obj, "Segmenting was cancelled; the mesh is as it was.")
            self.report({"INFO"}, "Segmenting cancelled")
            return {"CANCELLED"}
        if event.type != "TIMER":
            return {"PASS_THROUGH"}
        context.window_manager.progress_update(int(100 * job.progress))
        if not job.done:
            _status_text(context, f"Lanteri: {job.stage} … {job.seconds:.0f} s  ·  Esc cancels")
            return {"PASS_THROUGH"}
        self._stop(context)
        obj = bpy.data.objects.get(self._object_name)
        if obj is None:
            return {"CANCELLED"}
        try:
            result = regions.store(obj, self._request, job.wait())
        except Exception as error:
            return _fail(self, obj, error)
        return self._done(context, obj, result, job.seconds)

    def _stop(self, context):
        wm = context.window_manager
        if self._timer is not None:
            wm.event_timer_remove(self._timer)
            self._timer = None
        wm.progress_end()
        _status_text(context, None)

    def cancel(self, context):
        if self._job is not None:
            self._job.cancel()
        self._stop(context)


# --------------------------------------------------------------------------------------------
# Stylize


class LANTERI_OT_update(bpy.types.Operator):
    """Stylize once into the result shape key with the current settings (for scripts)"""

    bl_idname = "lanteri.update"
    bl_label = "Update Stylization"
    bl_options = {"REGISTER", "UNDO"}

    @classmethod
    def poll(cls, context):
        return _mesh_poll(cls, context)

    def execute(self, context):
        obj = context.active_object
        try:
            session = live.update_once(obj)
        except Exception as error:
            return _fail(self, obj, error)
        note = "; ".join(session.notes)
        _ok(obj, f"Stylized into the shape key '{obj.lanteri.shape_key}' ({session.message}).",
            sentence(note) if note else "")
        if note:
            self.report({"WARNING"}, sentence(note))
        compat.redraw_3d_views(context)
        return {"FINISHED"}


class LANTERI_OT_stylize_live(bpy.types.Operator):
    """Stylize while you move the sliders: Enter or left-click in the viewport keeps the
    result, Esc or right-click restores what was there"""

    bl_idname = "lanteri.stylize_live"
    bl_label = "Stylize Live"
    bl_options = {"REGISTER", "UNDO"}

    _timer = None
    _session = None
    _area = None
    _job = None
    _request = None

    @classmethod
    def poll(cls, context):
        return _mesh_poll(cls, context)

    def invoke(self, context, event):
        obj = context.active_object
        session = live.LiveSession(obj)
        try:
            request = session.setup_request()
            if request is None:
                session.start()
        except Exception as error:
            session.cancel()
            return _fail(self, obj, error)
        self._session = session
        live.set_live_session(session)
        undo.hold()  # one undo step per session: the sliders push none while Live runs
        self._area = context.area if context.area and context.area.type == "VIEW_3D" else None
        wm = context.window_manager
        self._timer = session.timer = wm.event_timer_add(TICK_SECONDS, window=context.window)
        wm.modal_handler_add(self)
        if request is not None:
            self._start_setup(context, request)
        else:
            self._started(context)
        compat.redraw_3d_views(context)
        return {"RUNNING_MODAL"}

    def execute(self, context):  # from scripts without an event: same as invoke
        return self.invoke(context, None)

    def _start_setup(self, context, request):
        self._request = request
        self._job = jobs.Job(request.build, "setting up")
        context.window_manager.progress_begin(0, 100)
        _status_text(context, "Lanteri: setting up the live stylization …  Esc cancels")
        try:
            self._session.object.lanteri.status = "Setting up … (Esc cancels)"
        except LanteriError:
            pass

    def _setup_done(self, context):
        job, self._job = self._job, None
        context.window_manager.progress_end()
        entry = job.wait()
        if self._session.stylizer is None:
            self._session.start(entry, self._request.reason)
        else:
            self._session.adopt(entry, self._request.reason)
        self._started(context)

    def _started(self, context):
        session = self._session
        _status_text(context, LIVE_HINT)
        note = "; ".join(session.notes)
        _ok(session.object, f"Live ({session.message}).", sentence(note) if note else "")

    def _in_viewport(self, event):
        """True if the mouse is over the 3D view's main region, not over its sidebar, header or
        toolbar (those may overlap it): clicks there belong to the panel's sliders."""
        area = self._area
        if area is None or event is None:
            return False
        try:
            x, y = event.mouse_x, event.mouse_y

            def inside(r):
                return r.x <= x < r.x + r.width and r.y <= y < r.y + r.height

            if not any(inside(r) for r in area.regions if r.type == "WINDOW"):
                return False
            return not any(inside(r) for r in area.regions
                           if r.type != "WINDOW" and r.width > 1 and r.height > 1)
        except ReferenceError:  # the area was closed
            return False

    def modal(self, context, event):
        session = self._session
        if session is None:
            return {"CANCELLED"}
        try:
            pressed = event.value == "PRESS"  # a release may end a menu's Esc: never ours
            if session.request == "cancel" or (pressed and (
                    event.type == "ESC" or _is_undo(event)
                    or (event.type == "RIGHTMOUSE" and self._in_viewport(event)))):
                return self._end(context, keep=False)
            if self._job is not None:  # setting up in the worker thread
                if event.type == "TIMER":
                    if self._job.done:
                        self._setup_done(context)
                    else:
                        job = self._job
                        context.window_manager.progress_update(int(100 * job.progress))
                        _status_text(context, f"Lanteri: {job.stage} … {job.seconds:.0f} s"
                                     "  ·  Esc cancels")
                return {"PASS_THROUGH"}
            if session.request == "finish" or (pressed and (
                    event.type in {"RET", "NUMPAD_ENTER"}
                    or (event.type == "LEFTMOUSE" and self._in_viewport(event)))):
                return self._end(context, keep=True)
            if event.type == "TIMER":
                self._tick(context)
                # sculpting or editing during Live: strokes and edits keep their own undo steps
                if session.object.mode == "OBJECT":
                    undo.hold()
                else:
                    undo.release()
        except Exception as error:
            self._end(context, keep=False)
            try:
                obj = session.object
            except LanteriError:
                obj = None
            return _fail(self, obj, error)
        return {"PASS_THROUGH"}  # a right-click over the sidebar is the sidebar's

    def _tick(self, context):
        rebuild = lambda request: self._start_setup(context, request)  # noqa: E731
        if self._session.tick(rebuild=rebuild):
            compat.redraw_3d_views(context)

    def _end(self, context, keep):
        session, self._session = self._session, None
        if self._job is not None:
            self._job.cancel()
            self._job = None
            context.window_manager.progress_end()
        try:
            if session is not None:
                if keep and session.stylizer is not None:
                    session.finish()
                else:
                    session.cancel()
                    keep = False
        finally:
            undo.release()  # before returning: FINISHED then pushes the session's one step
            self._remove_timer(context)
            if session is not None:
                session.timer = None
            if live.live_session() is session:
                live.set_live_session(None)
            _status_text(context, None)
            compat.redraw_3d_views(context)
        if session is not None:
            try:
                obj = session.object
                _ok(obj, f"Kept the stylization in the shape key '{obj.lanteri.shape_key}'."
                    if keep else "Restored the shape keys and the sliders.",
                    obj.lanteri.warning)
            except LanteriError:
                pass
        return {"FINISHED"} if keep else {"CANCELLED"}

    def _remove_timer(self, context):
        if self._timer is not None:
            context.window_manager.event_timer_remove(self._timer)
            self._timer = None

    def cancel(self, context):  # Blender ends the operator (file loaded, window closed)
        self._end(context, keep=False)


def _is_undo(event):
    """Ctrl+Z (Cmd+Z) pressed during Live: it undoes the session, as Esc does. Blender's own undo
    would go one step further back, since Live pushes no step until it ends."""
    return (event.type == "Z" and event.value == "PRESS" and not getattr(event, "shift", False)
            and (getattr(event, "ctrl", False) or getattr(event, "oskey", False)))


class LANTERI_OT_live_end(bpy.types.Operator):
    """End Lanteri Live"""

    bl_idname = "lanteri.live_end"
    bl_label = "End Lanteri Live"

    __annotations__ = {
        "action": EnumProperty(
            items=(("FINISH", "Keep", "Keep the stylized shape key"),
                   ("CANCEL", "Restore", "Restore the shape keys and sliders as they were")),
            name="Action",
            default="FINISH",
        ),
    }

    @classmethod
    def poll(cls, context):
        return live.live_session() is not None

    def execute(self, context):
        live.live_session().request = "finish" if self.action == "FINISH" else "cancel"
        return {"FINISHED"}


class LANTERI_OT_before_after(bpy.types.Operator):
    """Show the scan as it was (before) or stylized (after): mutes the result shape key"""

    bl_idname = "lanteri.before_after"
    bl_label = "Before / After"
    bl_options = {"REGISTER", "UNDO"}

    @classmethod
    def poll(cls, context):
        obj = _active_mesh(context)
        return obj is not None and live.result_key(obj) is not None

    def execute(self, context):
        obj = context.active_object
        block = live.result_key(obj)
        block.mute = not block.mute
        layer = obj.data.shape_keys.key_blocks.get(live.SCULPT_LAYER_NAME)
        if layer is not None:
            layer.mute = block.mute
        compat.tag_shape_changed(obj)
        _ok(obj, "Showing the scan as it was (before)." if block.mute
            else "Showing the stylization (after).")
        return {"FINISHED"}


class LANTERI_OT_select_border(bpy.types.Operator):
    """Select the border between two planes to give it its own settings"""

    bl_idname = "lanteri.select_border"
    bl_label = "Select Border"
    bl_options = {"REGISTER", "UNDO"}

    __annotations__ = {
        "region": IntProperty(name="Plane", default=0),
        "other": IntProperty(name="Other Plane", default=1),
    }

    @classmethod
    def poll(cls, context):
        return _active_mesh(context) is not None

    def execute(self, context):
        obj = context.active_object
        settings = obj.lanteri
        for index, border in enumerate(settings.borders):
            if {border.region, border.other} == {self.region, self.other}:
                settings.active_border_index = index
                _ok(obj, f"Border {border.region} | {border.other} selected.")
                return {"FINISHED"}
        return _fail(self, obj, LanteriError(
            f"Planes {self.region} and {self.other} do not share a border."))


class LANTERI_OT_select_non_manifold(bpy.types.Operator):
    """Select in Edit Mode the vertices where faces meet at a single point and the edges of three
    or more faces, which the stylized planes must not touch (not the scan's open edges): delete
    or split them, then segment again"""

    bl_idname = "lanteri.select_non_manifold"
    bl_label = "Select Non-Manifold Parts"
    bl_options = {"REGISTER", "UNDO"}

    @classmethod
    def poll(cls, context):
        return _active_mesh(context) is not None

    def execute(self, context):
        obj = context.active_object
        try:
            if obj.mode != "EDIT":
                bpy.ops.object.mode_set(mode="EDIT")
            bpy.ops.mesh.select_mode(type="VERT")
            bpy.ops.mesh.select_all(action="DESELECT")
            # Blender's defaults take the open boundary too: every edge of a scan's cut.
            bpy.ops.mesh.select_non_manifold(extend=False, use_wire=False, use_boundary=False,
                                             use_multi_face=True, use_non_contiguous=False,
                                             use_verts=True)
        except RuntimeError as error:
            return _fail(self, obj, LanteriError(f"Could not select them: {error}"))
        self.report({"INFO"}, "Selected the non-manifold parts: delete or split them "
                    "(Mesh > Split), then segment again.")
        return {"FINISHED"}


class LANTERI_OT_pick(bpy.types.Operator):
    """Click a plane or a border in the viewport to select it and show its settings; Esc or
    right-click ends picking"""

    bl_idname = "lanteri.pick"
    bl_label = "Pick Plane or Border"

    @classmethod
    def poll(cls, context):
        obj = _active_mesh(context)
        if obj is None or obj.lanteri.setup_faces < 0:
            compat.poll_message(cls, "Segment into planes first")
            return False
        return context.area is not None and context.area.type == "VIEW_3D"

    def invoke(self, context, event):
        context.window.cursor_modal_set("EYEDROPPER")
        context.window_manager.modal_handler_add(self)
        _status_text(context, "Lanteri: click a plane or a border  ·  Esc / Right-click: done")
        return {"RUNNING_MODAL"}

    def modal(self, context, event):
        if event.value == "PRESS" and event.type in {"ESC", "RIGHTMOUSE"}:
            return self._done(context)
        if event.type == "LEFTMOUSE" and event.value == "PRESS":
            region = context.region
            if region is None or region.type != "WINDOW":
                return {"PASS_THROUGH"}
            from bpy_extras import view3d_utils

            coord = (event.mouse_region_x, event.mouse_region_y)
            view = context.region_data
            origin = view3d_utils.region_2d_to_origin_3d(region, view, coord)
            direction = view3d_utils.region_2d_to_vector_3d(region, view, coord)
            pick_in_world(context.active_object, origin, direction)
            compat.redraw_3d_views(context)
            return {"RUNNING_MODAL"}
        return {"PASS_THROUGH"}

    def _done(self, context):
        context.window.cursor_modal_restore()
        _status_text(context, None)
        return {"FINISHED"}


def pick_in_world(obj, origin, direction):
    """Selects the plane or border under a world-space ray; returns what ``live.pick`` found."""
    inverse = obj.matrix_world.inverted()
    local_origin = inverse @ origin
    local_direction = (inverse.to_3x3() @ direction).normalized()
    found = live.pick(obj, local_origin, local_direction)
    settings = obj.lanteri
    if found is not None and found[0] == "border":
        settings.active_border_index = found[1]
        border = settings.borders[found[1]]
        _ok(obj, f"Border {border.region} | {border.other} selected.")
    elif found is not None:
        settings.active_region_index = found[1]
        _ok(obj, f"Plane {found[1]} selected.")
    return found


# --------------------------------------------------------------------------------------------
# Looks


class LANTERI_OT_save_look(bpy.types.Operator, ExportHelper):
    """Save every stylization setting (global, per border, per plane) to a look file, which the
    command-line tool reads too"""

    bl_idname = "lanteri.save_look"
    bl_label = "Save Look"
    filename_ext = ".json"
    __annotations__ = {
        "filter_glob": StringProperty(default="*.json", options={"HIDDEN"}),
    }

    @classmethod
    def poll(cls, context):
        return _active_mesh(context) is not None

    def execute(self, context):
        obj = context.active_object
        try:
            look = looks.from_settings(obj.lanteri, by_plane=True)
            looks.validate(look, obj.lanteri)
            looks.save(self.filepath, look)
        except OSError as error:
            return _fail(self, obj, LanteriError(f"Could not write the look: {error}"))
        except Exception as error:
            return _fail(self, obj, error)
        _ok(obj, f"Saved the look to {bpy.path.basename(self.filepath)}.")
        return {"FINISHED"}


class LANTERI_OT_apply_look(bpy.types.Operator, ImportHelper):
    """Load the settings of a look file (from Save Look or the command-line tool)"""

    bl_idname = "lanteri.apply_look"
    bl_label = "Apply Look"
    bl_options = {"REGISTER", "UNDO"}
    filename_ext = ".json"
    __annotations__ = {
        "filter_glob": StringProperty(default="*.json", options={"HIDDEN"}),
    }

    @classmethod
    def poll(cls, context):
        return _active_mesh(context) is not None

    def execute(self, context):
        obj = context.active_object
        try:
            look = looks.load(self.filepath)
        except (OSError, ValueError) as error:  # JSONDecodeError is a ValueError
            return _fail(self, obj, LanteriError(f"Could not read the look: {error}"))
        try:
            skipped = looks.apply(obj.lanteri, look)
        except Exception as error:
            return _fail(self, obj, error)
        note = (f"{skipped} of its entries do not match these planes" if skipped else "")
        _ok(obj, f"Applied the look {bpy.path.basename(self.filepath)}.", sentence(note))
        return {"FINISHED"}


class LANTERI_OT_apply_preset(bpy.types.Operator):
    """Apply one of Lanteri's preset looks"""

    bl_idname = "lanteri.apply_preset"
    bl_label = "Apply Preset Look"
    bl_options = {"REGISTER", "UNDO"}

    __annotations__ = {
        "preset": StringProperty(name="Preset", default="subtle"),
    }

    @classmethod
    def poll(cls, context):
        return _active_mesh(context) is not None and bool(looks.preset_names())

    def execute(self, context):
        obj = context.active_object
        try:
            skipped = looks.apply(obj.lanteri, looks.preset(self.preset))
        except Exception as error:
            return _fail(self, obj, error)
        note = (f"{skipped} of its entries name face-template planes these regions do not have "
                "(segment with the Face template to use them)" if skipped else "")
        _ok(obj, f"Applied the preset look '{self.preset}'.", sentence(note))
        return {"FINISHED"}


CLASSES = (
    LANTERI_OT_add_head,
    LANTERI_OT_segment,
    LANTERI_OT_update,
    LANTERI_OT_stylize_live,
    LANTERI_OT_live_end,
    LANTERI_OT_before_after,
    LANTERI_OT_select_border,
    LANTERI_OT_select_non_manifold,
    LANTERI_OT_pick,
    LANTERI_OT_save_look,
    LANTERI_OT_apply_look,
    LANTERI_OT_apply_preset,
)
