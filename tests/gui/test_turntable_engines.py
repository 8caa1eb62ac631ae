"""The turntable with the engines that need a graphics context (Workbench, EEVEE) and as a video.

Blender renders them in background mode when it has a display: here a virtual one (xvfb-run,
Mesa's software OpenGL). The headless suites render the turntable with Cycles only.
"""

import json
import os
import shutil
import subprocess
import sys

import pytest

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))

pytestmark = pytest.mark.skipif(
    not (shutil.which("xvfb-run") and shutil.which("blender")), reason="needs xvfb-run and blender")

SCRIPT = """
import json, os, sys
import bpy
sys.path.insert(0, {addon!r})
import lanteri
lanteri.register()
from lanteri.blender import operators
head = operators.add_head(bpy.context, 4)
head.lanteri.method = "VSA"
head.lanteri.region_count = 8
assert bpy.ops.lanteri.segment() == {{"FINISHED"}}, head.lanteri.error
head.lanteri.exaggeration = 2.0
assert bpy.ops.lanteri.update() == {{"FINISHED"}}, head.lanteri.error
settings = bpy.context.scene.lanteri_turntable
found = {{}}
for name, engine, output, layout in (("workbench", "WORKBENCH", "IMAGES", "SIDE_BY_SIDE"),
                                     ("eevee", "EEVEE", "IMAGES", "SIDE_BY_SIDE"),
                                     ("video", "WORKBENCH", "VIDEO", "ALTERNATE")):
    folder = os.path.join({out!r}, name) + os.sep
    settings.frames, settings.resolution = 3, 48
    settings.engine, settings.output, settings.layout = engine, output, layout
    settings.filepath = folder
    result = bpy.ops.lanteri.turntable()
    files = sorted(os.listdir(folder))
    first = bpy.data.images.load(os.path.join(folder, files[0])) if files else None
    pixels = list(first.pixels) if first else []
    grey = pixels[0::4]
    found[name] = {{"result": sorted(result), "files": files,
                   "size": list(first.size) if first else None,
                   "spread": (max(grey) - min(grey)) if grey else 0.0,
                   "bytes": {{f: os.path.getsize(os.path.join(folder, f)) for f in files}}}}
with open(os.path.join({out!r}, "found.json"), "w") as f:
    json.dump(found, f)
"""


def test_workbench_eevee_and_video(tmp_path):
    script = tmp_path / "turntable.py"
    script.write_text(SCRIPT.format(addon=os.path.join(ROOT, "addon"), out=str(tmp_path)))
    p = subprocess.run(["xvfb-run", "-a", "-s", "-screen 0 1280x720x24", "blender", "-b",
                        "--factory-startup", "--python-exit-code", "1", "--python", str(script)],
                       capture_output=True, text=True, timeout=600)
    assert p.returncode == 0, p.stdout[-3000:] + p.stderr[-3000:]
    found = json.loads((tmp_path / "found.json").read_text())
    for name in ("workbench", "eevee"):
        run = found[name]
        assert run["result"] == ["FINISHED"], run
        assert run["files"] == [f"turntable_{k:04d}.png" for k in range(1, 4)], run
        assert run["size"] == [96, 48], run  # before | after, side by side
        assert run["spread"] > 0.2, f"{name}: the frame is blank ({run['spread']:.2f})"
    video = found["video"]
    assert "turntable.mp4" in video["files"] and video["bytes"]["turntable.mp4"] > 1000, video
    # alternating: the before orbit, then the after orbit, one frame size
    assert [f for f in video["files"] if f.endswith(".png")] == \
        [f"turntable_{k:04d}.png" for k in range(1, 7)], video
    assert video["size"] == [48, 48], video
    print(json.dumps({k: (v["result"], len(v["files"])) for k, v in found.items()}),
          file=sys.stderr)
