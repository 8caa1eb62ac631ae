"""A before/after turntable of the stylized head: a camera orbit and lights, rendered to images
or a video with Workbench or EEVEE. A turntable belongs to the scene: its settings are on
``Scene.lanteri_turntable``.

``build_rig`` adds (or re-uses) a camera on an orbit around the object and three lights, in a
collection "Lanteri Turntable"; ``render`` renders each frame before (result key muted) and after,
either side by side in one image or alternating (all "before" frames, then all "after"), and
restores the key as it was. The operator steps one frame per timer tick with a progress bar;
Esc stops it.
"""

import math
import os

import bpy
import numpy as np
from bpy.props import EnumProperty, IntProperty, PointerProperty, StringProperty

from . import compat, live
from .meshio import LanteriError

RIG_COLLECTION = "Lanteri Turntable"


class LanteriTurntableSettings(bpy.types.PropertyGroup):
    __annotations__ = {
        "frames": IntProperty(name="Frames", description="Length of one full turn, in frames",
                              default=96, min=2, soft_max=480, max=10000),
        "resolution": IntProperty(name="Resolution",
                                  description="Height of each image in pixels (square views)",
                                  default=540, min=16, max=4096),
        "engine": EnumProperty(
            name="Engine",
            items=(("WORKBENCH", "Workbench", "Fast clay-like shading, good for judging form"),
                   ("EEVEE", "EEVEE", "Real-time render with the scene's materials"),
                   ("CYCLES", "Cycles", "Path-traced on the CPU: slow, but renders without a "
                    "graphics card")),
            default="WORKBENCH"),
        "layout": EnumProperty(
            name="Layout",
            items=(("SIDE_BY_SIDE", "Side by Side", "Before on the left, after on the right"),
                   ("ALTERNATE", "Alternating", "One turn before, then one turn after")),
            default="SIDE_BY_SIDE"),
        "output": EnumProperty(
            name="Output",
            items=(("IMAGES", "Images", "A numbered PNG per frame"),
                   ("VIDEO", "Video", "An MPEG-4 video (frames are rendered first, then joined)")),
            default="IMAGES"),
        "filepath": StringProperty(name="Folder", description="Where the turntable is written",
                                   default="//turntable/", subtype="DIR_PATH"),
    }


def _center_and_radius(obj):
    corners = np.array([obj.matrix_world @ _vector(c) for c in obj.bound_box])
    center = corners.mean(axis=0)
    radius = float(np.linalg.norm(corners - center, axis=1).max())
    return center, max(radius, 1e-6)


def _vector(c):
    from mathutils import Vector

    return Vector(c)


def build_rig(scene, obj):
    """A camera orbiting ``obj`` once over ``frames`` (an empty at its centre turns), three area
    lights; returns the camera. Re-running replaces the previous rig."""
    settings = scene.lanteri_turntable
    collection = bpy.data.collections.get(RIG_COLLECTION)
    if collection is None:
        collection = bpy.data.collections.new(RIG_COLLECTION)
        scene.collection.children.link(collection)
    for old in list(collection.objects):
        bpy.data.objects.remove(old)
    center, radius = _center_and_radius(obj)

    pivot = bpy.data.objects.new("Lanteri Orbit", None)
    pivot.location = center.tolist()
    collection.objects.link(pivot)
    camera_data = bpy.data.cameras.new("Lanteri Camera")
    camera_data.lens = 85.0
    camera = bpy.data.objects.new("Lanteri Camera", camera_data)
    collection.objects.link(camera)
    camera.parent = pivot
    distance = radius * 3.2
    camera.location = (0.0, -distance, radius * 0.25)  # the face looks along -Y
    camera.rotation_euler = (math.radians(86.0), 0.0, 0.0)
    camera_data.clip_start, camera_data.clip_end = radius * 0.05, radius * 20

    for name, angle, height, energy in (("Key", -40, 0.8, 1.0), ("Fill", 50, 0.2, 0.4),
                                        ("Rim", 160, 1.0, 0.7)):
        light_data = bpy.data.lights.new(f"Lanteri {name}", "AREA")
        light_data.energy = energy * 400.0 * radius * radius
        light_data.size = radius
        light = bpy.data.objects.new(f"Lanteri {name}", light_data)
        a = math.radians(angle)
        light.location = (center[0] + math.sin(a) * distance, center[1] - math.cos(a) * distance,
                          center[2] + height * radius * 2)
        constraint = light.constraints.new("TRACK_TO")
        constraint.target = pivot
        collection.objects.link(light)

    frames = settings.frames
    scene.frame_start, scene.frame_end = 1, frames
    edit = bpy.context.preferences.edit
    interpolation, edit.keyframe_new_interpolation_type = (
        edit.keyframe_new_interpolation_type, "LINEAR")  # a steady turn, no ease in or out
    try:
        pivot.rotation_euler = (0.0, 0.0, 0.0)
        pivot.keyframe_insert("rotation_euler", index=2, frame=1)
        pivot.rotation_euler = (0.0, 0.0, 2 * math.pi)  # frame frames + 1 is frame 1 again
        pivot.keyframe_insert("rotation_euler", index=2, frame=frames + 1)
    finally:
        edit.keyframe_new_interpolation_type = interpolation
    scene.camera = camera
    return camera


def _configure_render(scene):
    settings = scene.lanteri_turntable
    render = scene.render
    render.engine = compat.render_engine(settings.engine)
    render.resolution_x = render.resolution_y = settings.resolution
    render.resolution_percentage = 100
    render.image_settings.file_format = "PNG"
    render.film_transparent = False


def _render_image(scene):
    """Renders the current frame; returns #H by #W by 4 float32 pixels."""
    path = os.path.join(bpy.app.tempdir or "/tmp", "lanteri_turntable_frame.png")
    scene.render.filepath = path
    bpy.ops.render.render(write_still=True, scene=scene.name)
    image = bpy.data.images.load(path, check_existing=False)
    try:
        pixels = np.empty(image.size[0] * image.size[1] * 4, dtype=np.float32)
        image.pixels.foreach_get(pixels)
        return pixels.reshape(image.size[1], image.size[0], 4)
    finally:
        bpy.data.images.remove(image)


def _save_image(pixels, path):
    height, width = pixels.shape[:2]
    image = bpy.data.images.new("Lanteri Turntable", width, height, alpha=True)
    try:
        image.pixels.foreach_set(np.ascontiguousarray(pixels, dtype=np.float32).ravel())
        image.filepath_raw = path
        image.file_format = "PNG"
        image.save()
    finally:
        bpy.data.images.remove(image)


class Render:
    """One turntable render, stepped frame by frame (``step()`` returns False when done)."""

    def __init__(self, scene, obj):
        self.scene, self.object_name = scene, obj.name
        block = live.result_key(obj)
        if block is None:
            raise LanteriError("Stylize first: there is no result shape key to compare.")
        self.key_name = block.name
        self.was_muted = block.mute
        settings = scene.lanteri_turntable
        self.folder = bpy.path.abspath(settings.filepath)
        os.makedirs(self.folder, exist_ok=True)
        self.frames = settings.frames
        self.layout = settings.layout
        build_rig(scene, obj)
        _configure_render(scene)
        self.frame = 0
        self.written = []
        self.total = self.frames * (2 if self.layout == "ALTERNATE" else 1)

    def _show(self, after):
        obj = bpy.data.objects[self.object_name]
        keys = obj.data.shape_keys
        keys.key_blocks[self.key_name].mute = not after
        layer = keys.key_blocks.get(live.SCULPT_LAYER_NAME)
        if layer is not None:
            layer.mute = not after
        compat.tag_shape_changed(obj)

    def step(self):
        if self.frame >= self.total:
            return False
        scene = self.scene
        if self.layout == "SIDE_BY_SIDE":
            scene.frame_set(1 + self.frame)
            self._show(False)
            before = _render_image(scene)
            self._show(True)
            after = _render_image(scene)
            pixels = np.concatenate([before, after], axis=1)
        else:
            scene.frame_set(1 + self.frame % self.frames)
            self._show(self.frame >= self.frames)
            pixels = _render_image(scene)
        path = os.path.join(self.folder, f"turntable_{self.frame + 1:04d}.png")
        _save_image(pixels, path)
        self.written.append(path)
        self.frame += 1
        return self.frame < self.total

    def finish(self, output="IMAGES"):
        obj = bpy.data.objects.get(self.object_name)
        if obj is not None and obj.data.shape_keys is not None:
            block = obj.data.shape_keys.key_blocks.get(self.key_name)
            if block is not None:
                block.mute = self.was_muted
                layer = obj.data.shape_keys.key_blocks.get(live.SCULPT_LAYER_NAME)
                if layer is not None:
                    layer.mute = self.was_muted
                compat.tag_shape_changed(obj)
        if output == "VIDEO" and self.written:
            return _join_video(self.written, os.path.join(self.folder, "turntable.mp4"))
        return self.folder

    def cancel(self):
        self.finish("IMAGES")


def _join_video(paths, target):
    """Joins the PNG frames into an MPEG-4 video with the sequencer of a temporary scene."""
    scene = bpy.data.scenes.new("Lanteri Turntable Video")
    try:
        sequences = compat.sequence_strips(scene)
        strip = sequences.new_image("frames", paths[0], channel=1, frame_start=1)
        for path in paths[1:]:
            strip.elements.append(os.path.basename(path))
        image = bpy.data.images.load(paths[0], check_existing=False)
        scene.render.resolution_x, scene.render.resolution_y = image.size
        bpy.data.images.remove(image)
        scene.render.resolution_percentage = 100
        scene.frame_start, scene.frame_end = 1, len(paths)
        scene.render.image_settings.file_format = "FFMPEG"
        scene.render.ffmpeg.format = "MPEG4"
        scene.render.ffmpeg.codec = "H264"
        scene.render.filepath = target
        bpy.ops.render.render(animation=True, scene=scene.name)
    finally:
        bpy.data.scenes.remove(scene)
    return target


class LANTERI_OT_turntable(bpy.types.Operator):
    """Set up a camera orbit and lights around the active object and render a before/after
    turntable (Scene > Lanteri Turntable settings). Esc stops it"""

    bl_idname = "lanteri.turntable"
    bl_label = "Render Turntable"

    _render = None
    _timer = None

    @classmethod
    def poll(cls, context):
        obj = context.active_object
        if obj is None or obj.type != "MESH" or live.result_key(obj) is None:
            compat.poll_message(cls, "Stylize a mesh first (there is no result shape key)")
            return False
        return live.live_session() is None

    def execute(self, context):  # scripts: all frames now
        try:
            render = Render(context.scene, context.active_object)
            while render.step():
                pass
            where = render.finish(context.scene.lanteri_turntable.output)
        except Exception as error:
            self.report({"ERROR"}, str(error))
            return {"CANCELLED"}
        self.report({"INFO"}, f"Turntable written to {where}")
        return {"FINISHED"}

    def invoke(self, context, event):
        try:
            self._render = Render(context.scene, context.active_object)
        except Exception as error:
            self.report({"ERROR"}, str(error))
            return {"CANCELLED"}
        wm = context.window_manager
        wm.progress_begin(0, self._render.total)
        self._timer = wm.event_timer_add(0.01, window=context.window)
        wm.modal_handler_add(self)
        return {"RUNNING_MODAL"}

    def modal(self, context, event):
        if event.type == "ESC" and event.value == "PRESS":
            self._stop(context)
            self._render.cancel()
            self.report({"INFO"}, f"Turntable stopped after {self._render.frame} frames")
            return {"CANCELLED"}
        if event.type != "TIMER":
            return {"PASS_THROUGH"}
        try:
            more = self._render.step()
        except Exception as error:
            self._stop(context)
            self._render.cancel()
            self.report({"ERROR"}, str(error))
            return {"CANCELLED"}
        context.window_manager.progress_update(self._render.frame)
        if more:
            return {"RUNNING_MODAL"}
        self._stop(context)
        where = self._render.finish(context.scene.lanteri_turntable.output)
        self.report({"INFO"}, f"Turntable written to {where}")
        return {"FINISHED"}

    def _stop(self, context):
        wm = context.window_manager
        if self._timer is not None:
            wm.event_timer_remove(self._timer)
            self._timer = None
        wm.progress_end()

    def cancel(self, context):
        self._stop(context)
        if self._render is not None:
            self._render.cancel()


class LANTERI_PT_turntable(bpy.types.Panel):
    bl_space_type = "VIEW_3D"
    bl_region_type = "UI"
    bl_category = "Lanteri"
    bl_label = "Turntable"
    bl_parent_id = "LANTERI_PT_main"
    bl_options = {"DEFAULT_CLOSED"}

    @classmethod
    def poll(cls, context):
        obj = context.active_object
        return obj is not None and obj.type == "MESH"

    def draw(self, context):
        layout = self.layout
        settings = context.scene.lanteri_turntable
        layout.use_property_split = True
        layout.use_property_decorate = False
        column = layout.column(align=True)
        column.prop(settings, "frames")
        column.prop(settings, "resolution")
        layout.prop(settings, "engine")
        layout.prop(settings, "layout")
        layout.prop(settings, "output")
        layout.prop(settings, "filepath")
        layout.operator("lanteri.turntable", icon="RENDER_ANIMATION")


PROPERTY_CLASSES = (LanteriTurntableSettings,)
CLASSES = (LANTERI_OT_turntable,)
PANEL_CLASSES = (LANTERI_PT_turntable,)


def register():
    bpy.types.Scene.lanteri_turntable = PointerProperty(type=LanteriTurntableSettings)


def unregister():
    del bpy.types.Scene.lanteri_turntable
