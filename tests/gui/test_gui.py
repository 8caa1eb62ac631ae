"""Lanteri in a real Blender window on a virtual screen, driven with real mouse and keys (xdotool).

    /usr/bin/python3 -m pytest -q tests/gui            # Debian's Blender, Xvfb, xdotool
    LANTERI_GUI_SHOTS=/tmp/shots ... -s                 # keep the screenshots there

test_live_in_a_window: F3 finds Stylize Live; Esc that closes a menu leaves Live running; Esc on
the viewport restores sliders and mesh; Enter keeps; screenshots of the panel, the overlays on a
segmented head, and before/after. test_live_is_one_undo_step: Enter then one Ctrl+Z brings
back the state before Live; Esc leaves no undo step. test_abuse: what a hostile artist does
mid-session (undo x50 and redo, Edit and Sculpt Mode, a topology edit, rename, swap the mesh,
delete, reload, disable the add-on while Live, a Grid, a basis named "Lanteri"): no crash, the base mesh unchanged.
"""

import os
import sys
import tempfile

import pytest

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

from driver import BlenderGone, Session, missing_tools  # noqa: E402

pytestmark = pytest.mark.skipif(bool(missing_tools()),
                                reason=f"needs {', '.join(missing_tools())}")

SHOTS = os.environ.get("LANTERI_GUI_SHOTS") or tempfile.mkdtemp(prefix="lanteri-shots-")

SETUP = """
import math
from mathutils import Quaternion
from lanteri.blender import operators
with override():
    for o in list(bpy.data.objects):
        bpy.data.objects.remove(o)
    obj = operators.add_head(bpy.context, 5)
    obj.lanteri.method = "VSA"
    obj.lanteri.region_count = 24
    assert bpy.ops.lanteri.segment() == {"FINISHED"}, obj.lanteri.error
    obj.lanteri.vertex = 10.0  # a visible exaggeration
    obj.lanteri.planarize = 0.5
    window, area, regions = view3d()
    space = area.spaces.active
    space.show_region_ui = True
    space.region_3d.view_rotation = (Quaternion((0, 0, 1), math.radians(-35))
                                     @ Quaternion((1, 0, 0), math.radians(80)))
    space.region_3d.view_perspective = "PERSP"
    bpy.ops.view3d.view_selected()
result = 1
"""


@pytest.fixture(scope="module")
def blender():
    session = Session()
    yield session
    session.close()


def open_lanteri_tab(s):
    ui = s.geometry()["UI"]
    for _ in range(3):  # the sidebar's tabs: Item, Tool, View, then Lanteri
        s.move(ui[0] + ui[2] - 8, ui[1] + 40)
        s.xdotool("keydown", "ctrl")
        s.xdotool("click", 5)
        s.xdotool("keyup", "ctrl")
        s.pause(0.15)


def f3(s, text):
    """Runs an operator the way an artist finds it: F3 over the viewport, type, Enter."""
    s.move(*s.viewport_point())
    s.pause(0.1)
    s.key("F3")
    s.pause(0.4)
    s.xdotool("type", "--delay", 20, text)
    s.pause(0.4)
    s.key("Return")
    s.pause(0.6)


def wait_for(s, predicate, seconds=20):
    import time

    deadline = time.time() + seconds
    while time.time() < deadline:
        state = s.state()
        if predicate(state):
            return state
        s.pause(0.1)
    raise AssertionError(f"timed out; last state {state}")


def test_live_in_a_window(blender):
    s = blender
    s.call(SETUP)
    s.pause(0.3)
    open_lanteri_tab(s)
    s.pause(0.5)
    start = s.state()
    s.screenshot(os.path.join(SHOTS, "panel.png"))
    s.call("bpy.context.active_object.lanteri.show_regions = True\nresult = 1")
    s.pause(0.5)
    s.screenshot(os.path.join(SHOTS, "overlays.png"))
    s.call("bpy.context.active_object.lanteri.show_regions = False\nresult = 1")

    f3(s, "Stylize Live")
    state = wait_for(s, lambda st: st["live"] and "Lanteri" in st["keys"])
    s.call("bpy.context.active_object.lanteri.exaggeration = 2.5\nresult = 1")
    state = wait_for(s, lambda st: st["ticks"] >= 1)

    # Esc closing a menu is the menu's: Live goes on
    s.move(*s.viewport_point())
    s.key("shift+a")
    s.pause(0.5)
    s.screenshot(os.path.join(SHOTS, "menu_during_live.png"))
    s.key("Escape")
    s.pause(0.6)
    state = s.state()
    assert state["live"], "Esc on an open menu ended Live"
    s.screenshot(os.path.join(SHOTS, "live.png"))

    # Esc on the viewport: cancel, sliders and mesh as they were
    s.move(*s.viewport_point())
    s.key("Escape")
    state = wait_for(s, lambda st: not st["live"])
    assert state["exaggeration"] == pytest.approx(start["exaggeration"])
    assert state["keys"] == [] and state["base"] == start["base"]

    # Enter keeps; the before/after toggle shows the scan as it was
    f3(s, "Stylize Live")
    wait_for(s, lambda st: st["live"])
    s.call("bpy.context.active_object.lanteri.exaggeration = 2.5\nresult = 1")
    wait_for(s, lambda st: st["ticks"] >= 1)
    s.move(*s.viewport_point())
    s.key("Return")
    state = wait_for(s, lambda st: not st["live"])
    assert "Lanteri" in state["keys"] and state["base"] == start["base"]
    s.pause(0.4)
    s.screenshot(os.path.join(SHOTS, "after.png"))
    f3(s, "Before / After")
    muted = s.call("result = bpy.context.active_object.data.shape_keys"
                   ".key_blocks['Lanteri'].mute")
    assert muted
    s.pause(0.4)
    s.screenshot(os.path.join(SHOTS, "before.png"))
    f3(s, "Before / After")
    print(f"\nscreenshots in {SHOTS}")


PREVIEW_STATE = """
from lanteri.blender import live, preview
obj = bpy.data.objects[NAME]
block = obj.data.shape_keys.key_blocks["Lanteri"]
co = np.empty(3 * len(block.data), np.float32)
block.data.foreach_get("co", co)
session = live.live_session()
window, area, regions = view3d()
with bpy.context.temp_override(window=window, area=area, region=regions["UI"], screen=window.screen):
    from lanteri.blender import panels
    shown = panels.panel_object(bpy.context)  # what the sidebar's panels draw
result = {"previewing": preview.active(obj.name), "visible": obj.visible_get(),
          "selected": obj.select_get(),
          "written": session is not None and session.positions is not None
          and bool(np.array_equal(co, session.positions.ravel())),
          "panel": shown is not None and shown.name == obj.name}
"""


def test_a_drag_on_a_big_mesh_is_drawn_as_a_preview(blender):
    """Where shape keys evaluate slowly (Blender before 4.2), a drag on a big mesh is drawn from
    the core's output, with the object hidden, and the key is written once the slider rests;
    Esc mid-drag shows the object again with the key as it was."""
    s = blender
    if not s.call("from lanteri.blender import preview\nresult = preview.available()"):
        pytest.skip("this Blender evaluates shape keys fast: no preview")
    s.call(SETUP)
    name = s.state()["object"]
    check = PREVIEW_STATE.replace("NAME", repr(name))
    # the test head is small, and the slider rests 1.5 s here so the preview can be looked at
    s.call("from lanteri.blender import live\n"
           "live.PREVIEW_MIN_VERTICES, live.REST = 0, 1.5\nresult = 1")
    try:
        open_lanteri_tab(s)
        f3(s, "Stylize Live")
        wait_for(s, lambda st: st["live"] and "Lanteri" in st["keys"])
        s.pause(2.0)  # the first update's preview settles
        assert s.call(check) == {"previewing": False, "visible": True, "selected": True,
                                 "written": True, "panel": True}
        ticks = s.state()["ticks"]
        s.call("bpy.context.active_object.lanteri.exaggeration = 2.5\nresult = 1")
        wait_for(s, lambda st: st["ticks"] > ticks)
        assert s.call(check) == {"previewing": True, "visible": False, "selected": False,
                                 "written": False, "panel": True}
        s.pause(0.3)
        s.screenshot(os.path.join(SHOTS, "preview.png"))
        s.pause(2.0)  # the slider rests: the key is written, the object shown and selected
        assert s.call(check) == {"previewing": False, "visible": True, "selected": True,
                                 "written": True, "panel": True}
        s.pause(0.3)
        s.screenshot(os.path.join(SHOTS, "preview_settled.png"))

        s.call("bpy.context.active_object.lanteri.exaggeration = 1.5\nresult = 1")
        wait_for(s, lambda st: st["ticks"] > ticks + 1)
        assert s.call(check)["previewing"]
        s.move(*s.viewport_point())
        s.key("Escape")  # mid-drag: the object comes back, with the keys as they were
        state = wait_for(s, lambda st: not st["live"])
        assert state["keys"] == [] and state["exaggeration"] == pytest.approx(1.0)
        assert s.call(f"result = bpy.data.objects[{name!r}].visible_get()")
        assert not s.call("from lanteri.blender import preview\nresult = preview.active()")
    finally:
        s.call("from lanteri.blender import live\n"
               "live.PREVIEW_MIN_VERTICES, live.REST = 100_000, 0.15\nresult = 1")


def slider(s, name, value):
    """What moving a slider of the sidebar does: set the property and push an undo step (the UI
    calls the same ED_undo_push as ``ed.undo_push``)."""
    s.call(f"""
bpy.context.active_object.lanteri.{name} = {value!r}
with override():
    bpy.ops.ed.undo_push(message={name.title()!r})
result = 1
""")


def undone(s):
    return s.call("""
obj = bpy.context.view_layer.objects.active
result = dict(state(), planarize=obj.lanteri.planarize)
""")


def test_live_is_one_undo_step(blender):
    s = blender
    s.call(SETUP)
    s.pause(0.3)
    slider(s, "planarize", 0.3)  # a step just before Live
    start = undone(s)
    point = s.viewport_point()

    # Enter, then one Ctrl+Z: the state before Live (no shape key, the sliders as they were)
    f3(s, "Stylize Live")
    wait_for(s, lambda st: st["live"])
    for value in (1.5, 2.0, 2.5):
        slider(s, "exaggeration", value)
    wait_for(s, lambda st: st["ticks"] >= 1)
    s.move(*point)
    s.key("Return")
    state = wait_for(s, lambda st: not st["live"])
    assert "Lanteri" in state["keys"] and state["exaggeration"] == pytest.approx(2.5)
    s.key("ctrl+z")
    s.pause(0.8)
    state = undone(s)
    assert state["keys"] == [] and state["exaggeration"] == pytest.approx(start["exaggeration"])
    assert state["planarize"] == pytest.approx(0.3) and state["base"] == start["base"]
    s.key("ctrl+shift+z")  # and redo brings the stylization back
    s.pause(0.8)
    state = undone(s)
    assert "Lanteri" in state["keys"] and state["exaggeration"] == pytest.approx(2.5)

    # Esc leaves no step: the next Ctrl+Z takes back the first session, not the second
    f3(s, "Stylize Live")
    wait_for(s, lambda st: st["live"])
    slider(s, "exaggeration", 1.2)
    wait_for(s, lambda st: st["ticks"] >= 1)
    s.move(*point)
    s.key("Escape")
    state = wait_for(s, lambda st: not st["live"])
    assert state["exaggeration"] == pytest.approx(2.5)
    s.key("ctrl+z")
    s.pause(0.8)
    state = undone(s)
    assert state["keys"] == [] and state["exaggeration"] == pytest.approx(start["exaggeration"])
    assert s.call("result = bpy.context.preferences.edit.undo_steps") == 32


ABUSE_START = """
obj = bpy.context.active_object
with override():
    assert bpy.ops.lanteri.stylize_live('INVOKE_DEFAULT') == {'RUNNING_MODAL'}, obj.lanteri.error
result = 1
"""


def start_live(s):
    s.call(ABUSE_START)
    return wait_for(s, lambda st: st["live"])


def test_abuse(blender, tmp_path):
    s = blender
    s.call(SETUP)
    s.pause(0.3)
    base = s.state()["base"]
    point = s.viewport_point()
    saved = str(tmp_path / "abuse.blend")

    # Undo x50 and Redo during Live (real keys): no crash; Live ends if an undo step ran
    # (the undo_pre handler), else Esc ends it; the base is the base either way
    start_live(s)
    s.call("bpy.context.active_object.lanteri.exaggeration = 2.2\nresult = 1")
    wait_for(s, lambda st: st["ticks"] >= 1)
    s.move(*point)
    for _ in range(50):
        s.xdotool("key", "ctrl+z")
    for _ in range(5):
        s.xdotool("key", "ctrl+shift+z")
    s.pause(0.5)
    if s.state()["live"]:
        s.move(*point)
        s.key("Escape")
    wait_for(s, lambda st: not st["live"])
    s.call(SETUP)  # undo may have taken the head away: start again from a fresh one
    base = s.state()["base"]

    # Edit Mode and Sculpt Mode and back, mid-session (Tab, and Ctrl+Tab's mode menu)
    start_live(s)
    s.move(*point)
    s.key("Tab")
    wait_for(s, lambda st: st["mode"] == "EDIT")
    s.key("Tab")
    wait_for(s, lambda st: st["mode"] == "OBJECT")
    s.call("""
with override():
    bpy.ops.object.mode_set(mode='SCULPT')
result = 1
""")
    wait_for(s, lambda st: st["mode"] == "SCULPT")
    s.call("""
with override():
    bpy.ops.object.mode_set(mode='OBJECT')
result = 1
""")
    state = wait_for(s, lambda st: st["mode"] == "OBJECT")
    assert state["live"] and state["base"] == base

    # a topology change mid-session (Edit Mode: delete a face): Live ends with a message
    s.call("""
import bmesh
obj = bpy.context.active_object
with override():
    bpy.ops.object.mode_set(mode='EDIT')
    bm = bmesh.from_edit_mesh(obj.data)
    bm.faces.ensure_lookup_table()
    bmesh.ops.delete(bm, geom=[bm.faces[0]], context='FACES_ONLY')
    bmesh.update_edit_mesh(obj.data)
    bpy.ops.object.mode_set(mode='OBJECT')
result = 1
""")
    state = wait_for(s, lambda st: not st["live"])
    assert "Segment into Planes again" in state["error"], state

    # rename, swap the mesh, delete the object while Live; then Esc
    s.call(SETUP)
    base = s.state()["base"]
    start_live(s)
    s.call("bpy.context.active_object.name = 'Renamed'\nresult = 1")
    s.pause(0.3)
    s.move(*point)
    s.key("Escape")
    state = wait_for(s, lambda st: not st["live"])
    assert state["keys"] == [] and state["base"] == base
    start_live(s)
    mesh_name = s.call("""
obj = bpy.context.active_object
result = obj.data.name
obj.data = bpy.data.meshes.new('Other')
""")
    s.pause(0.3)
    state = wait_for(s, lambda st: not st["live"])
    original = s.call(f"""
mesh = bpy.data.meshes[{mesh_name!r}]
co = np.empty(len(mesh.vertices) * 3, dtype=np.float32)
mesh.vertices.foreach_get('co', co)
import hashlib
result = [hashlib.sha1(co.tobytes()).hexdigest(), mesh.shape_keys is None]
""")
    assert original == [base, True], "swapping the mesh lost the original's state"
    s.call(SETUP)
    base = s.state()["base"]
    start_live(s)
    s.call("bpy.data.objects.remove(bpy.context.active_object)\nresult = 1")
    wait_for(s, lambda st: not st["live"])

    # save, reload while Live: state restored from the file
    s.call(SETUP)
    s.call(f"""
obj = bpy.context.active_object
obj.lanteri.exaggeration = 1.7
obj.lanteri.borders[2].exaggeration = 2.5
bpy.ops.wm.save_as_mainfile(filepath={saved!r})
result = 1
""")
    base = s.state()["base"]
    start_live(s)
    s.call(f"""
with override():
    bpy.ops.wm.open_mainfile(filepath={saved!r})
result = 1
""")
    s.pause(1.0)
    state = s.call("""
obj = bpy.data.objects['LanteriHead']
bpy.context.view_layer.objects.active = obj
result = dict(state(), border=obj.lanteri.borders[2].exaggeration)
""")
    assert not state["live"] and state["base"] == base
    assert state["exaggeration"] == pytest.approx(1.7) and state["border"] == pytest.approx(2.5)

    # disable the add-on while Live, enable it again
    start_live(s)
    s.call("lanteri.unregister()\nresult = 1")
    s.pause(0.5)
    s.move(*point)
    s.key("Escape")  # the modal is gone: Esc is Blender's own now
    s.call("lanteri.register()\nresult = 1")
    state = s.state()
    assert not state["live"] and state["base"] == base and state["keys"] == []

    # a Grid primitive, segmented and stylized
    s.call("""
for o in list(bpy.data.objects):
    bpy.data.objects.remove(o)
with override():
    bpy.ops.mesh.primitive_grid_add(x_subdivisions=30, y_subdivisions=30)
    obj = bpy.context.active_object
    obj.lanteri.method = "VSA"
    obj.lanteri.region_count = 8
    bpy.ops.lanteri.segment()
result = 1
""")
    grid_base = s.state()["base"]
    s.call("""
with override():
    if bpy.context.active_object.lanteri.setup_faces >= 0:
        bpy.ops.lanteri.update()
result = 1
""")
    assert s.state()["base"] == grid_base

    # a basis shape key named "Lanteri"
    s.call(SETUP)
    s.call("""
obj = bpy.context.active_object
obj.shape_key_add(name='Lanteri')
with override():
    assert bpy.ops.lanteri.update() == {'FINISHED'}, obj.lanteri.error
result = 1
""")
    state = s.state()
    assert state["keys"] == ["Lanteri", "Lanteri.001"]
    s.move(*point)
    s.key("Tab")
    wait_for(s, lambda st: st["mode"] == "EDIT")
    s.key("Tab")
    state = wait_for(s, lambda st: st["mode"] == "OBJECT")
    assert state["base"] == s.call("result = base_hash(bpy.context.active_object)")
    head_base = s.call("""
obj = bpy.context.active_object
kb = obj.data.shape_keys.key_blocks['Lanteri']
co = np.empty(len(kb.data) * 3, dtype=np.float32)
kb.data.foreach_get('co', co)
import hashlib
result = [hashlib.sha1(co.tobytes()).hexdigest(), base_hash(obj)]
""")
    assert head_base[0] == head_base[1]  # the basis "Lanteri" still holds the base mesh
    try:
        s.state()
    except BlenderGone:
        pytest.fail("Blender crashed")
