"""Viewport overlay: region borders as lines and the abstracted mesh's anchors as points.

After ``templates_py/operator_modal_draw.py``, with the ``gpu`` module only (no ``bgl``). One
POST_VIEW draw handler, added by ``register()`` and removed by ``unregister()``; it draws the
active object when its "Show Borders" property is on, at the live stylized positions while a
live session runs on it. The selected border is drawn highlighted.
"""

import bpy
import numpy as np

from . import compat, properties, session

BORDER_COLOR = (0.05, 0.05, 0.05, 0.85)
SELECTED_COLOR = (1.0, 0.15, 0.6, 1.0)  # not the orange of Blender's selection outline
ANCHOR_COLOR = (0.1, 0.45, 1.0, 1.0)
BORDER_WIDTH = 1.5
SELECTED_WIDTH = 4.0
ANCHOR_SIZE = 7.0
LIFT = 2e-3  # borders are lifted off the surface along the normals by this fraction of its size

_handle = None
_batches = {}  # object name -> (key, batches)
_failed = [False]  # a draw error is printed once, not at every redraw


def _lifted(obj, data, positions):
    """Positions moved off the surface a little along the base normals, so the lines are not
    hidden by the faces they lie on (z-fighting)."""
    normals = getattr(data, "normals", None)
    if normals is None or len(normals) != len(positions):
        normals = data.normals = compat.vertex_normals(obj.data)
        extent = data.rest.max(axis=0) - data.rest.min(axis=0)
        data.lift = float(np.linalg.norm(extent)) * LIFT
    return positions + normals * data.lift


def _build(obj, data, positions, selected):
    from gpu_extras.batch import batch_for_shader

    line_shader = compat.builtin_shader("POLYLINE_UNIFORM_COLOR")
    point_shader = compat.builtin_shader("POINT_UNIFORM_COLOR")
    lifted = _lifted(obj, data, positions)
    lines, chosen = data.segments(lifted, selected)
    anchors = lifted[data.anchors] if len(data.anchors) else np.zeros((0, 3), np.float32)
    return {
        "lines": batch_for_shader(line_shader, "LINES", {"pos": lines}) if len(lines) else None,
        "chosen": batch_for_shader(line_shader, "LINES", {"pos": chosen}) if len(chosen) else None,
        "anchors": batch_for_shader(point_shader, "POINTS", {"pos": anchors})
        if len(anchors) else None,
    }


def _draw_lines(batch, color, width, region):
    if batch is None:
        return
    shader = compat.builtin_shader("POLYLINE_UNIFORM_COLOR")
    shader.bind()
    shader.uniform_float("viewportSize", (region.width, region.height))
    shader.uniform_float("lineWidth", width)
    shader.uniform_float("color", color)
    batch.draw(shader)


def draw():
    try:
        _draw(bpy.context)
    except Exception as error:  # a broken overlay must not spam or take the viewport down
        if not _failed[0]:
            _failed[0] = True
            print(f"Lanteri: the border overlay could not be drawn: {error}")


def _draw(context):
    obj = context.active_object
    if obj is None or obj.type != "MESH" or not obj.lanteri.show_overlay:
        return
    data = session.ensure_overlay_data(obj)
    if data is None:
        return
    import gpu

    live = session.live_session()
    positions = data.rest
    if live is not None and live.object_name == obj.name and live.positions is not None:
        if len(live.positions) == len(data.rest):
            positions = live.positions
    settings = obj.lanteri
    border = properties.active_border(settings)
    selected = (border.region, border.other) if border is not None else None
    key = (id(data), data.version, positions is data.rest, selected)
    cached = _batches.get(obj.name)
    if cached is None or cached[0] != key:
        cached = _batches[obj.name] = (key, _build(obj, data, positions, selected))
    batches = cached[1]

    region = context.region
    gpu.state.blend_set("ALPHA")
    gpu.state.depth_test_set("LESS_EQUAL")
    gpu.matrix.push()
    gpu.matrix.multiply_matrix(obj.matrix_world)
    try:
        _draw_lines(batches["lines"], BORDER_COLOR, BORDER_WIDTH, region)
        gpu.state.depth_test_set("ALWAYS")  # the selected border shows through
        _draw_lines(batches["chosen"], SELECTED_COLOR, SELECTED_WIDTH, region)
        gpu.state.depth_test_set("LESS_EQUAL")
        if batches["anchors"] is not None:
            shader = compat.builtin_shader("POINT_UNIFORM_COLOR")
            shader.bind()
            shader.uniform_float("color", ANCHOR_COLOR)
            gpu.state.point_size_set(ANCHOR_SIZE)
            batches["anchors"].draw(shader)
            gpu.state.point_size_set(1.0)
    finally:
        gpu.matrix.pop()
        gpu.state.depth_test_set("NONE")
        gpu.state.blend_set("NONE")


def register():
    global _handle
    if _handle is None and not bpy.app.background:
        _handle = bpy.types.SpaceView3D.draw_handler_add(draw, (), "WINDOW", "POST_VIEW")
    _failed[0] = False


def unregister():
    global _handle
    if _handle is not None:
        bpy.types.SpaceView3D.draw_handler_remove(_handle, "WINDOW")
        _handle = None
    _batches.clear()
    compat.clear_shader_cache()
