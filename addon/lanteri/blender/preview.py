"""The stylized surface drawn straight from the core's output while a slider is dragged.

Blender before 4.2 evaluates a shape key on a big mesh slowly: at 375k vertices, 3.4 takes about
100 ms to evaluate the key after each write, so a drag ran at 5-6 updates/s whatever the core
did. There, while a slider moves, Live hides the object and draws the core's float32 positions
through the ``gpu`` module (one vertex buffer filled per update, the triangles' index buffer
kept), lit by a headlight like the Solid shading; once the sliders rest (``live.REST``
seconds), or at Enter, the shape key is written and the object shown again. Blender 4.2 and
later, small meshes and background runs write the key at every update.

Drawn by the overlay's draw handler (overlay.py), first, so the borders draw on top.
``stop()`` shows the object again, and is called by every way a live session ends (Enter, Esc,
undo, a new file, disabling the add-on) and before a save (``register()`` adds that handler).
"""

import bpy

from . import compat

COLOR = (0.8, 0.8, 0.8)  # the Solid shading's default material grey

_registered = [False]
_state = {}  # "object": name, "batch", "triangles": (array, index buffer), "hidden", "selected"


def available():
    """True where a preview can be drawn: a window (not a background run) and a Blender whose
    shape keys are slow to evaluate."""
    return compat.SLOW_SHAPE_KEYS and not bpy.app.background and _registered[0]


def active(name=None):
    """True while a preview is drawn (for object ``name``, if given)."""
    return "batch" in _state and (name is None or _state.get("object") == name)


def previewed_object():
    """The object whose drag is drawn (hidden meanwhile), or None."""
    return bpy.data.objects.get(_state["object"]) if active() else None


def show(obj, positions, triangles):
    """Draws ``positions`` (#V by 3 float32, object space) over ``triangles`` (#T by 3) in place
    of ``obj`` until ``stop()``."""
    import gpu

    if _state.get("object") != obj.name:
        stop()  # another object's preview
    cached = _state.get("triangles")
    if cached is None or cached[0] is not triangles:
        _state["triangles"] = (triangles, gpu.types.GPUIndexBuf(type="TRIS", seq=triangles))
    fmt = gpu.types.GPUVertFormat()
    fmt.attr_add(id="pos", comp_type="F32", len=3, fetch_mode="FLOAT")
    vbo = gpu.types.GPUVertBuf(fmt, len(positions))
    vbo.attr_fill("pos", positions)
    _state["batch"] = gpu.types.GPUBatch(type="TRIS", buf=vbo, elem=_state["triangles"][1])
    hide(obj)


def hide(obj):
    """Hides ``obj`` while its preview is drawn (once), remembering whether it was selected:
    hiding deselects, showing does not select again."""
    _state["object"] = obj.name
    if "hidden" not in _state:
        _state["hidden"], _state["selected"] = obj.visible_get(), obj.select_get()
        if _state["hidden"]:
            obj.hide_set(True)


def stop():
    """Ends the preview: the object is shown again (if the preview hid it), selected if it was."""
    name, hidden = _state.pop("object", None), _state.pop("hidden", False)
    selected = _state.pop("selected", False)
    _state.pop("batch", None)
    obj = bpy.data.objects.get(name) if name else None
    if obj is not None and hidden:
        try:
            obj.hide_set(False)
            obj.select_set(selected)
        except RuntimeError:  # no longer in the view layer
            pass


def forget():
    """Drops the kept index buffer too (a new file, or the add-on disabled)."""
    stop()
    _state.clear()


def draw(context):
    """Draws the preview, if one is shown (called by the overlay's draw handler)."""
    batch = _state.get("batch")
    obj = bpy.data.objects.get(_state.get("object", ""))
    if batch is None or obj is None or context.region_data is None:
        return
    import gpu

    shader = compat.lit_shader()
    view = context.region_data
    light = view.view_matrix.inverted().col[2].xyz.normalized()  # toward the viewer
    gpu.state.depth_test_set("LESS_EQUAL")
    gpu.state.depth_mask_set(True)
    try:
        shader.bind()
        shader.uniform_float("ModelViewProjectionMatrix", view.perspective_matrix @ obj.matrix_world)
        shader.uniform_float("ModelMatrix", obj.matrix_world)
        shader.uniform_float("light", light)
        shader.uniform_float("color", COLOR)
        batch.draw(shader)
    finally:
        gpu.state.depth_mask_set(False)
        gpu.state.depth_test_set("NONE")


@bpy.app.handlers.persistent
def _on_save_pre(*_args):
    """A save during a drag: the file gets its finished result, the key written and the object
    shown."""
    from . import live

    session = live.live_session()
    if session is not None:
        session.settle()
    stop()


def register():
    _registered[0] = True
    if _on_save_pre not in bpy.app.handlers.save_pre:
        bpy.app.handlers.save_pre.append(_on_save_pre)


def unregister():
    forget()
    _registered[0] = False
    if _on_save_pre in bpy.app.handlers.save_pre:
        bpy.app.handlers.save_pre.remove(_on_save_pre)
