"""Viewport overlay: region borders as lines, the abstracted mesh's anchors and the landmarks
(vertex groups "Lanteri: <name>", found by the face template or set by hand) as points, and the
planes tinted in their own colours.

After ``templates_py/operator_modal_draw.py``, with the ``gpu`` module only (no ``bgl``). One
POST_VIEW draw handler and one depsgraph handler, added by ``register()`` and removed by
``unregister()``. The overlay is drawn on the evaluated mesh (shape keys, the kept result,
deforming modifiers; with a Subdivision modifier on its first #V vertices, which are the original
vertices moved to the limit surface), or at the live positions while a session runs. The
selected border is drawn highlighted. The same draw handler draws the live preview first
(preview.py), so the borders draw on top of it.
"""

import bpy
import numpy as np

from . import compat, live, preview, properties

BORDER_COLOR = (0.05, 0.05, 0.05, 0.85)
SELECTED_COLOR = (1.0, 0.15, 0.6, 1.0)  # not the orange of Blender's selection outline
ANCHOR_COLOR = (0.1, 0.45, 1.0, 1.0)
LANDMARK_COLOR = (1.0, 0.85, 0.1, 1.0)
LANDMARK_SIZE = 11.0
BORDER_WIDTH = 1.5
SELECTED_WIDTH = 4.0
ANCHOR_SIZE = 7.0
LIFT = 2e-3  # borders are lifted off the surface along the normals by this fraction of its size

REGION_ALPHA = 0.35

_handle = None
_batches = {}  # object name -> (key, batches)
_evaluated = {}  # object name -> (version, #V by 3 float32 evaluated positions)
_geometry_version = [0]  # bumped by the depsgraph handler when a mesh's geometry changed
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


def region_colours(count):
    """``count`` distinct RGBA colours (golden-angle hues)."""
    import colorsys

    return np.array([(*colorsys.hsv_to_rgb((0.618034 * k) % 1.0, 0.55, 0.95), REGION_ALPHA)
                     for k in range(max(count, 1))], dtype=np.float32)


def evaluated_positions(obj, count):
    """#V by 3 float32 positions of the evaluated mesh's first ``count`` vertices, or None
    (a modifier changed the vertex count downwards, or the evaluation is unavailable)."""
    cached = _evaluated.get(obj.name)
    if cached is not None and cached[0] == _geometry_version[0] and len(cached[1]) == count:
        return cached[1]
    try:
        depsgraph = bpy.context.evaluated_depsgraph_get()
        mesh = obj.evaluated_get(depsgraph).data
    except (AttributeError, RuntimeError, ReferenceError):
        return None
    if len(mesh.vertices) < count:
        return None
    co = np.empty(len(mesh.vertices) * 3, dtype=np.float32)
    mesh.vertices.foreach_get("co", co)
    positions = co.reshape(-1, 3)[:count].copy()
    _evaluated[obj.name] = (_geometry_version[0], positions)
    return positions


@bpy.app.handlers.persistent
def _on_depsgraph_update(scene, depsgraph):
    for update in depsgraph.updates:
        if update.is_updated_geometry and isinstance(update.id, (bpy.types.Object,
                                                                bpy.types.Mesh)):
            _geometry_version[0] += 1
            return


def _build(obj, data, positions, selected, with_regions):
    from gpu_extras.batch import batch_for_shader

    line_shader = compat.builtin_shader("POLYLINE_UNIFORM_COLOR")
    point_shader = compat.builtin_shader("POINT_UNIFORM_COLOR")
    lifted = _lifted(obj, data, positions)
    lines, chosen = data.segments(lifted, selected)
    anchors = lifted[data.anchors] if len(data.anchors) else np.zeros((0, 3), np.float32)
    regions = None
    if with_regions and data.tri_labels is not None:
        colours = region_colours(int(data.tri_labels.max()) + 1)
        inside = data.tri_labels >= 0
        triangles = data.triangles[inside]
        colour = np.repeat(colours[data.tri_labels[inside]], 3, axis=0)
        flat_shader = compat.builtin_shader("FLAT_COLOR")
        regions = batch_for_shader(flat_shader, "TRIS", {
            "pos": np.ascontiguousarray(lifted[triangles.ravel()]), "color": colour})
    landmarks = lifted[data.landmarks] if len(data.landmarks) else None
    return {
        "regions": regions,
        "landmarks": batch_for_shader(point_shader, "POINTS", {"pos": landmarks})
        if landmarks is not None else None,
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
        preview.draw(bpy.context)  # first: the borders draw on top of it
        _draw(bpy.context)
    except Exception as error:  # a broken overlay must not spam or take the viewport down
        if not _failed[0]:
            _failed[0] = True
            print(f"Lanteri: the overlay or the live preview could not be drawn: {error}")


def _draw(context):
    obj = context.active_object or preview.previewed_object()  # hidden while a drag previews
    if obj is None or obj.type != "MESH" or not obj.lanteri.show_overlay:
        return
    settings = obj.lanteri
    if not (settings.show_overlay or settings.show_regions):
        return
    data = live.ensure_overlay_data(obj)
    if data is None:
        return
    import gpu

    session = live.live_session()
    positions, source = None, None
    if (session is not None and session.object_name == obj.name
            and session.positions is not None):
        if len(session.positions) == len(data.rest):
            positions, source = session.positions, ("live", data.version)
    if positions is None:
        positions = evaluated_positions(obj, len(data.rest))
        source = ("evaluated", _geometry_version[0])
    if positions is None:
        positions, source = data.rest, ("rest",)
    border = properties.active_border(settings)
    selected = (border.region, border.other) if border is not None else None
    key = (id(data), source, selected, settings.show_regions)
    cached = _batches.get(obj.name)
    if cached is None or cached[0] != key:
        cached = _batches[obj.name] = (key, _build(obj, data, positions, selected,
                                                   settings.show_regions))
    batches = cached[1]

    region = context.region
    gpu.state.blend_set("ALPHA")
    gpu.state.depth_test_set("LESS_EQUAL")
    gpu.matrix.push()
    gpu.matrix.multiply_matrix(obj.matrix_world)
    try:
        if batches["regions"] is not None:
            shader = compat.builtin_shader("FLAT_COLOR")
            shader.bind()
            batches["regions"].draw(shader)
        if not settings.show_overlay:
            return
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
        if batches["landmarks"] is not None:  # the Lanteri constraints' measuring points
            shader = compat.builtin_shader("POINT_UNIFORM_COLOR")
            shader.bind()
            shader.uniform_float("color", LANDMARK_COLOR)
            gpu.state.depth_test_set("ALWAYS")
            gpu.state.point_size_set(LANDMARK_SIZE)
            batches["landmarks"].draw(shader)
            gpu.state.point_size_set(1.0)
    finally:
        gpu.matrix.pop()
        gpu.state.depth_test_set("NONE")
        gpu.state.blend_set("NONE")


def forget():
    """Drops every cached batch and evaluated position (a new file)."""
    _batches.clear()
    _evaluated.clear()


def register():
    global _handle
    if _handle is None and not bpy.app.background:
        _handle = bpy.types.SpaceView3D.draw_handler_add(draw, (), "WINDOW", "POST_VIEW")
    if _on_depsgraph_update not in bpy.app.handlers.depsgraph_update_post:
        bpy.app.handlers.depsgraph_update_post.append(_on_depsgraph_update)
    _failed[0] = False


def unregister():
    global _handle
    if _handle is not None:
        bpy.types.SpaceView3D.draw_handler_remove(_handle, "WINDOW")
        _handle = None
    if _on_depsgraph_update in bpy.app.handlers.depsgraph_update_post:
        bpy.app.handlers.depsgraph_update_post.remove(_on_depsgraph_update)
    forget()
    compat.clear_shader_cache()
