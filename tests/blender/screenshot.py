"""Real-window check of the add-on (not run by pytest): panel, overlay, and the modal loop.

    xvfb-run -a -s "-screen 0 1600x900x24" blender --factory-startup --enable-event-simulate \
        --python tests/blender/screenshot.py -- /tmp/lanteri_screenshot.png

It registers the add-on, adds the built-in head, segments it, starts the live operator
('INVOKE_DEFAULT', a real modal loop with its timer), opens the sidebar on the "Lanteri" tab
(Ctrl+Wheel over the sidebar, with simulated events), takes a screenshot after the UI has drawn,
then presses Esc (simulated) and checks the shape keys were restored, starts again and presses
Enter, checks the result was kept, and quits. Prints "SCREENSHOT OK" / "SCREENSHOT FAILED: ...".
"""

import math
import os
import sys
import traceback

import bpy
from mathutils import Quaternion

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(os.path.dirname(os.path.dirname(HERE)), "addon"))

import lanteri  # noqa: E402

OUT = sys.argv[sys.argv.index("--") + 1] if "--" in sys.argv else "/tmp/lanteri_screenshot.png"
results = []


def view3d():
    window = bpy.context.window_manager.windows[0]
    for area in window.screen.areas:
        if area.type == "VIEW_3D":
            regions = {r.type: r for r in area.regions}
            return window, area, regions
    raise RuntimeError("no 3D view")


def session_mesh(obj):
    from lanteri.blender import session

    data = session.MeshData(obj.data)
    return data.V, data.F, session.polygon_labels(obj)[data.tri_polygon]


def setup():
    from lanteri.blender import operators

    window, area, regions = view3d()
    with bpy.context.temp_override(window=window, area=area, region=regions["WINDOW"]):
        for obj in list(bpy.data.objects):
            if obj.type == "MESH":
                bpy.data.objects.remove(obj)
        obj = operators.add_head(bpy.context, 5)
        obj.lanteri.region_count = 24
        assert bpy.ops.lanteri.segment() == {"FINISHED"}, obj.lanteri.error
        obj.lanteri.exaggeration = 2.0
        obj.lanteri.planarize = 0.7  # a visible change (exaggeration alone moves < 0.3 %)
        # highlight the longest border (on the face, in view)
        abstraction = lanteri.abstract(*session_mesh(obj))
        i, j = sorted(map(int, abstraction.adjacency[abstraction.border_lengths.argmax()]))
        obj.lanteri.active_border_index = [(b.region, b.other) for b in obj.lanteri.borders
                                           ].index((i, j))
        space = area.spaces.active
        space.show_region_ui = True
        space.shading.type = "SOLID"
        # the face looks along -Y: a front view turned 35 degrees, from slightly above
        space.region_3d.view_rotation = (Quaternion((0, 0, 1), math.radians(-35))
                                         @ Quaternion((1, 0, 0), math.radians(80)))
        space.region_3d.view_perspective = "PERSP"
        bpy.ops.view3d.view_selected()
        assert bpy.ops.lanteri.stylize_live("INVOKE_DEFAULT") == {"RUNNING_MODAL"}, \
            obj.lanteri.error
    return obj


def simulate(event_type, value="PRESS", **kwargs):
    window, area, regions = view3d()
    window.event_simulate(event_type, value, **kwargs)


def over_sidebar():
    """A point on the sidebar's tab strip (its right edge, near the top): Ctrl+Wheel there
    changes the tab (over a number field it would change the field)."""
    _, _, regions = view3d()
    ui = regions["UI"]
    return {"x": ui.x + ui.width - 8, "y": ui.y + ui.height - 40}


def over_viewport():
    _, _, regions = view3d()
    window_region = regions["WINDOW"]
    return {"x": window_region.x + 200, "y": window_region.y + 200}


def steps():
    """A generator stepped by a timer: each ``yield`` lets Blender handle events and redraw."""
    from lanteri.blender import session

    yield 1.0
    # the splash screen closes when the mouse leaves it and clicks elsewhere (the status bar)
    window, _, _ = view3d()
    simulate("MOUSEMOVE", "NOTHING", x=window.width - 40, y=8)
    simulate("LEFTMOUSE", "PRESS", x=window.width - 40, y=8)
    simulate("LEFTMOUSE", "RELEASE", x=window.width - 40, y=8)
    yield 0.3
    obj = setup()
    yield 0.5
    # the sidebar's tabs: Item, Tool, View, then add-ons; Ctrl+Wheel steps through them
    for _ in range(3):
        simulate("MOUSEMOVE", "NOTHING", **over_sidebar())
        simulate("WHEELDOWNMOUSE", ctrl=True, **over_sidebar())
        yield 0.2
    obj.lanteri.exaggeration = 2.5  # a property change: the next timer tick re-stylizes
    yield 1.0
    live = session.live_session()
    results.append(f"live ticks after the property change: {live.ticks if live else None}")
    window, area, regions = view3d()
    with bpy.context.temp_override(window=window, area=area):
        bpy.ops.screen.screenshot(filepath=OUT)
    results.append(f"screenshot written: {OUT}")
    yield 0.3

    # Esc over the viewport: cancel, shape keys restored (they did not exist before)
    simulate("MOUSEMOVE", "NOTHING", **over_viewport())
    simulate("ESC", "PRESS", **over_viewport())
    simulate("ESC", "RELEASE", **over_viewport())
    yield 0.5
    assert session.live_session() is None, "Esc did not end the live session"
    assert obj.data.shape_keys is None, "Esc did not restore the shape keys"
    results.append("Esc: live session ended, shape keys restored (none)")

    with bpy.context.temp_override(window=window, area=area, region=regions["WINDOW"]):
        assert bpy.ops.lanteri.stylize_live("INVOKE_DEFAULT") == {"RUNNING_MODAL"}
    yield 0.5
    simulate("RET", "PRESS", **over_viewport())
    simulate("RET", "RELEASE", **over_viewport())
    yield 0.5
    assert session.live_session() is None, "Enter did not end the live session"
    keys = obj.data.shape_keys
    assert keys is not None and "Lanteri" in keys.key_blocks, "Enter did not keep the result"
    results.append("Enter: live session ended, shape key 'Lanteri' kept")


def main():
    lanteri.register()
    runner = steps()

    def tick():
        try:
            return next(runner)
        except StopIteration:
            print("SCREENSHOT OK\n  " + "\n  ".join(results))
        except Exception:
            traceback.print_exc()
            print("SCREENSHOT FAILED:\n  " + "\n  ".join(results))
        bpy.ops.wm.quit_blender()
        return None

    bpy.app.timers.register(tick, first_interval=1.0)


main()
