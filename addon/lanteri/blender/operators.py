"""Operators: add the built-in head, segment, stylize live (modal), select a border, looks.

Operator properties are an explicit ``__annotations__`` dict (see properties.py for why).

Every operator turns a problem into one sentence in the panel (``obj.lanteri.error``) and in the
status bar (``self.report({'ERROR'}, ...)``); none lets a traceback reach the user.
"""

import json
import time
import traceback

import bpy
from bpy.props import EnumProperty, IntProperty, StringProperty
from bpy_extras.io_utils import ExportHelper, ImportHelper

try:
    from .. import api
except ImportError:  # the native core is missing: the panel shows lanteri.CORE_ERROR instead
    api = None
from . import compat, session
from .session import LanteriError

TICK_SECONDS = 1.0 / 30.0


def _fail(operator, obj, error):
    """Reports ``error`` without a traceback; returns the operator's CANCELLED result."""
    if isinstance(error, (LanteriError, ValueError)):  # InputError is a ValueError
        message = str(error)
    else:
        traceback.print_exc()
        message = f"internal error ({type(error).__name__}: {error}); see the system console"
    if obj is not None and hasattr(obj, "lanteri"):
        obj.lanteri.error = message
    operator.report({"ERROR"}, message)
    return {"CANCELLED"}


def _ok(obj, status):
    obj.lanteri.error = ""
    obj.lanteri.status = status


def _active_mesh(context):
    """The active object if it is a mesh (what the look and border operators need), else None."""
    obj = context.active_object
    return obj if obj is not None and obj.type == "MESH" else None


def _mesh_poll(cls, context):
    if api is None:
        compat.poll_message(cls, "The native core of Lanteri is missing (see the Lanteri tab)")
        return False
    obj = context.active_object
    if obj is None or obj.type != "MESH":
        compat.poll_message(cls, "Select a mesh object")
        return False
    if obj.mode != "OBJECT":
        compat.poll_message(cls, "Switch to Object Mode")
        return False
    live = session.live_session()
    if live is not None:
        compat.poll_message(cls, "A live stylization is running: press Enter or Esc first")
        return False
    return True


class LANTERI_OT_add_head(bpy.types.Operator):
    """Add Lanteri's built-in procedural bust, with its landmarks as vertex groups"""

    bl_idname = "lanteri.add_head"
    bl_label = "Add Lanteri Head"
    bl_options = {"REGISTER", "UNDO"}

    __annotations__ = {
        "subdivisions": IntProperty(name="Subdivisions", default=5, min=3, max=7),
    }

    @classmethod
    def poll(cls, context):
        return api is not None

    def execute(self, context):
        try:
            obj = add_head(context, self.subdivisions)
        except Exception as error:
            return _fail(self, None, error)
        _ok(obj, f"added a head with {len(obj.data.vertices)} vertices")
        return {"FINISHED"}


def add_head(context, subdivisions=5, name="LanteriHead"):
    """Links a new object made from ``api.builtin_head`` (cm) at 1 cm = 0.01 m."""
    if context.mode != "OBJECT":
        bpy.ops.object.mode_set(mode="OBJECT")
    V, F, landmarks = api.builtin_head(subdivisions)
    mesh = bpy.data.meshes.new(name)
    mesh.from_pydata(V.tolist(), [], F.tolist())
    compat.shade_smooth(mesh)
    mesh.update()
    obj = bpy.data.objects.new(name, mesh)
    obj.scale = (0.01, 0.01, 0.01)
    context.collection.objects.link(obj)
    session.write_landmarks(obj, landmarks)
    for other in context.selected_objects:
        other.select_set(False)
    obj.select_set(True)
    context.view_layer.objects.active = obj
    return obj


class LANTERI_OT_segment(bpy.types.Operator):
    """Find the regions (sculptor's planes) of the mesh with Variational Shape Approximation"""

    bl_idname = "lanteri.segment"
    bl_label = "Segment"
    bl_options = {"REGISTER", "UNDO"}

    @classmethod
    def poll(cls, context):
        return _mesh_poll(cls, context)

    def execute(self, context):
        obj = context.active_object
        settings = obj.lanteri
        try:
            start = time.perf_counter()
            result = session.segment(obj, settings.region_count, settings.seed)
        except Exception as error:
            return _fail(self, obj, error)
        status = (f"{result['regions']} regions, {result['borders']} borders "
                  f"({time.perf_counter() - start:.2f} s)")
        _ok(obj, status)
        if result["warnings"]:
            settings.error = "; ".join(result["warnings"])
            self.report({"WARNING"}, settings.error)
        else:
            self.report({"INFO"}, status)
        compat.redraw_3d_views(context)
        return {"FINISHED"}


class LANTERI_OT_stylize_live(bpy.types.Operator):
    """Stylize interactively into the "Lanteri" shape key: move the sliders, then Enter or
    left-click in the viewport to keep, Esc or right-click to restore"""

    bl_idname = "lanteri.stylize_live"
    bl_label = "Stylize Live"
    bl_options = {"REGISTER", "UNDO"}

    _timer = None
    _session = None
    _area = None

    @classmethod
    def poll(cls, context):
        return _mesh_poll(cls, context)

    def invoke(self, context, event):
        obj = context.active_object
        live = session.LiveSession(obj)
        try:
            message = live.start()
        except Exception as error:
            live.cancel()
            return _fail(self, obj, error)
        self._session = live
        session.set_live_session(live)
        self._area = context.area if context.area and context.area.type == "VIEW_3D" else None
        wm = context.window_manager
        self._timer = wm.event_timer_add(TICK_SECONDS, window=context.window)
        wm.modal_handler_add(self)
        _ok(obj, f"live ({message}): Enter keeps, Esc restores")
        compat.redraw_3d_views(context)
        return {"RUNNING_MODAL"}

    def execute(self, context):  # from scripts without an event: same as invoke
        return self.invoke(context, None)

    def _in_viewport(self, event):
        """True if the mouse is over the 3D view's main region, not over its sidebar, header or
        toolbar (those may overlap it): clicks there belong to the panel's sliders."""
        area = self._area
        if area is None:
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
        live = self._session
        try:
            pressed = event.value == "PRESS"
            if (live.request == "cancel" or event.type == "ESC"
                    or (event.type == "RIGHTMOUSE" and pressed and self._in_viewport(event))):
                return self._end(context, keep=False)
            if (live.request == "finish" or (event.type in {"RET", "NUMPAD_ENTER"} and pressed)
                    or (event.type == "LEFTMOUSE" and pressed and self._in_viewport(event))):
                return self._end(context, keep=True)
            if event.type == "TIMER" and live.tick():
                obj = live.object
                obj.lanteri.status = (f"live: {live.last_tick_seconds * 1000:.0f} ms per update; "
                                      "Enter keeps, Esc restores")
                compat.redraw_3d_views(context)
        except Exception as error:
            self._end(context, keep=False)
            try:
                obj = live.object
            except LanteriError:
                obj = None
            return _fail(self, obj, error)
        return {"PASS_THROUGH"}

    def _end(self, context, keep):
        live, self._session = self._session, None
        try:
            if live is not None:
                live.finish() if keep else live.cancel()
        finally:
            self._remove_timer(context)
            if session.live_session() is live:
                session.set_live_session(None)
            compat.redraw_3d_views(context)
        if live is not None:
            try:
                _ok(live.object, "kept the stylization in the shape key 'Lanteri'" if keep
                    else "restored the shape keys")
            except LanteriError:
                pass
        return {"FINISHED"} if keep else {"CANCELLED"}

    def _remove_timer(self, context):
        if self._timer is not None:
            context.window_manager.event_timer_remove(self._timer)
            self._timer = None

    def cancel(self, context):  # Blender ends the operator (file loaded, window closed)
        self._end(context, keep=False)


class LANTERI_OT_live_end(bpy.types.Operator):
    """End the live stylization"""

    bl_idname = "lanteri.live_end"
    bl_label = "End Live Stylization"

    __annotations__ = {
        "action": EnumProperty(
            items=(("FINISH", "Keep", "Keep the stylized shape key"),
                   ("CANCEL", "Restore", "Restore the shape keys as they were")),
            name="Action",
            default="FINISH",
        ),
    }

    @classmethod
    def poll(cls, context):
        return session.live_session() is not None

    def execute(self, context):
        session.live_session().request = "finish" if self.action == "FINISH" else "cancel"
        return {"FINISHED"}


class LANTERI_OT_select_border(bpy.types.Operator):
    """Select the border between regions i and j for its own controls"""

    bl_idname = "lanteri.select_border"
    bl_label = "Select Border"
    bl_options = {"REGISTER", "UNDO"}

    __annotations__ = {
        "region": IntProperty(name="Region i", default=0),
        "other": IntProperty(name="Region j", default=1),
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
                _ok(obj, f"border {border.region} | {border.other} selected")
                return {"FINISHED"}
        return _fail(self, obj, LanteriError(
            f"regions {self.region} and {self.other} do not share a border"))


class LANTERI_OT_save_look(bpy.types.Operator, ExportHelper):
    """Save all stylization controls (global, per border, per region) to a JSON file"""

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
            with open(self.filepath, "w", encoding="utf-8") as f:
                json.dump(session.params_to_dict(obj.lanteri), f, indent=2)
        except OSError as error:
            return _fail(self, obj, LanteriError(f"could not write the look: {error}"))
        _ok(obj, f"saved the look to {bpy.path.basename(self.filepath)}")
        return {"FINISHED"}


class LANTERI_OT_apply_look(bpy.types.Operator, ImportHelper):
    """Load stylization controls from a JSON file saved with Save Look"""

    bl_idname = "lanteri.apply_look"
    bl_label = "Apply Look"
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
            with open(self.filepath, encoding="utf-8") as f:
                look = json.load(f)
            skipped = session.apply_look(obj.lanteri, look)
        except (OSError, json.JSONDecodeError) as error:
            return _fail(self, obj, LanteriError(f"could not read the look: {error}"))
        except Exception as error:
            return _fail(self, obj, error)
        note = f" ({skipped} entries do not match these regions)" if skipped else ""
        _ok(obj, f"applied the look {bpy.path.basename(self.filepath)}{note}")
        return {"FINISHED"}


CLASSES = (
    LANTERI_OT_add_head,
    LANTERI_OT_segment,
    LANTERI_OT_stylize_live,
    LANTERI_OT_live_end,
    LANTERI_OT_select_border,
    LANTERI_OT_save_look,
    LANTERI_OT_apply_look,
)
