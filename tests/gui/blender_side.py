"""The Blender side of the GUI tests: runs inside a real Blender window (on Xvfb) and does what
the driver (tests/gui/driver.py) asks, while the driver sends real input events with xdotool.

    blender --factory-startup --window-geometry 0 0 W H --python tests/gui/blender_side.py -- DIR

Every 50 ms a timer looks for DIR/command.json ({"id": n, "code": "..."}), runs the code with
helpers in scope (``view3d()``, ``override()``, ``state()``, ``lanteri``, ``bpy``), and writes
DIR/reply-<n>.json ({"result": ..., "error": ...}). The code sets ``result``.
"""

import hashlib
import json
import os
import sys
import traceback

import bpy
import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(os.path.dirname(os.path.dirname(HERE)), "addon"))

import lanteri  # noqa: E402

FOLDER = sys.argv[sys.argv.index("--") + 1]


def view3d():
    """(window, area, {region type: region}) of the first 3D view."""
    window = bpy.context.window_manager.windows[0]
    for area in window.screen.areas:
        if area.type == "VIEW_3D":
            return window, area, {r.type: r for r in area.regions}
    raise RuntimeError("no 3D view")


def override():
    window, area, regions = view3d()
    return bpy.context.temp_override(window=window, area=area, region=regions["WINDOW"],
                                     screen=window.screen)


def base_hash(obj):
    co = np.empty(len(obj.data.vertices) * 3, dtype=np.float32)
    obj.data.vertices.foreach_get("co", co)
    return hashlib.sha1(co.tobytes()).hexdigest()


def geometry():
    """Screen rectangles (x, y from the top-left, as xdotool counts) of the 3D view's regions."""
    window, area, regions = view3d()
    out = {"window": [window.x, window.y, window.width, window.height]}
    for kind, region in regions.items():
        out[kind] = [region.x, window.height - region.y - region.height, region.width,
                     region.height]
    return out


def state():
    from lanteri.blender import live

    session = live.live_session()
    obj = bpy.context.view_layer.objects.active
    out = {"live": session is not None, "ticks": session.ticks if session else 0,
           "mode": obj.mode if obj else None, "object": obj.name if obj else None}
    if obj is not None and obj.type == "MESH":
        keys = obj.data.shape_keys
        out.update(base=base_hash(obj), exaggeration=obj.lanteri.exaggeration,
                   keys=[k.name for k in keys.key_blocks] if keys else [],
                   borders=len(obj.lanteri.borders), status=obj.lanteri.status,
                   error=obj.lanteri.error, vertices=len(obj.data.vertices))
    return out


def _run(code):
    scope = {"bpy": bpy, "lanteri": lanteri, "view3d": view3d, "override": override,
             "state": state, "geometry": geometry, "base_hash": base_hash, "np": np,
             "result": None}
    exec(code, scope)
    return scope["result"]


def _poll():
    path = os.path.join(FOLDER, "command.json")
    if not os.path.exists(path):
        return 0.05
    try:
        with open(path) as f:
            command = json.load(f)
    except ValueError:  # still being written
        return 0.02
    os.remove(path)
    reply = {"result": None, "error": None}
    try:
        reply["result"] = _run(command["code"])
    except Exception:
        reply["error"] = traceback.format_exc()
    temporary = os.path.join(FOLDER, f"reply-{command['id']}.part")
    with open(temporary, "w") as f:
        json.dump(reply, f, default=str)
    os.replace(temporary, os.path.join(FOLDER, f"reply-{command['id']}.json"))
    return 0.05


lanteri.register()
bpy.app.timers.register(_poll, first_interval=0.5, persistent=True)
