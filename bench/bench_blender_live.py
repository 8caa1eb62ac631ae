"""How fast Lanteri Live is inside Blender, at 30k and 375k vertices (issue: interactive at scale).

    blender -b --factory-startup --python bench/bench_blender_live.py -- [--quick] [--flatten]
    build/venv-bpy-4.5.15/bin/python bench/bench_blender_live.py [--quick] [--flatten]
    xvfb-run -a -s "-screen 0 1600x900x24" blender --factory-startup \
        --python bench/bench_blender_live.py -- [--quick] [--flatten]     # in a window

For each mesh: segment (VSA, 24 planes) and set up once, then N slider changes, each timed from
the property change to the new positions in what the viewport draws — the core's update, the
shape key written, and the depsgraph evaluated (``view_layer.update()``), rasterization excluded.
Each update is the one Live's tick makes during a drag (``update(interactive=True)``: its solve
stops after a few steps); the slider at rest finishes the solve, and that is timed too.
In a window on Blender before 4.2, a mesh of live.PREVIEW_MIN_VERTICES or more is dragged as
Live drags it there: the core's positions filled into the preview's GPU buffer (preview.py) in
place of the key, which is written (and evaluated) once, when the slider rests.
Prints the median and the 95th percentile of each part, and updates per second at the median.
The slider dragged is Exaggeration, or with --flatten Flatten (planarization, which the Lanteri
constraints see, so it re-solves too).
Meshes: ICT head scans re-triangulated to 30k and 375k vertices (from ../shared); without
../shared, the built-in bust at 37k and 149k vertices.
"""

import os
import statistics
import sys
import time

import bpy
import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
sys.path.insert(0, os.path.join(ROOT, "addon"))
sys.path.insert(0, os.path.join(ROOT, "tests", "python"))

import lanteri  # noqa: E402

ARGS = sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else sys.argv[1:]
QUICK = "--quick" in ARGS
FLATTEN = "--flatten" in ARGS


ICT_VERTICES = {"30k": 30000, "375k": 375000}
BUILTIN = {"30k": ("builtin-37k", 6), "375k": ("builtin-149k", 7)}  # name, subdivisions


def meshes(sizes):
    """{name: build()} for each size: ICT head scans, or the built-in bust without ../shared."""
    try:
        import meshgen

        meshgen.shared_path("data", "ict", "identity_modes.npy")
        return {f"head-{size}": lambda n=ICT_VERTICES[size]: meshgen.head_scan(n, seed=0)
                for size in sizes}
    except Exception as error:  # SharedDataMissing, or no ../shared
        print(f"(no ICT heads: {error}; the built-in bust stands in)")
        return {BUILTIN[size][0]: lambda k=BUILTIN[size][1]: lanteri.builtin_head(k)
                for size in sizes}


def percentile(values, q):
    return float(np.percentile(np.asarray(values), q))


def make_object(name, V, F):
    mesh = bpy.data.meshes.new(name)
    mesh.vertices.add(len(V))
    mesh.vertices.foreach_set("co", np.asarray(V, dtype=np.float32).ravel())
    mesh.loops.add(3 * len(F))
    mesh.loops.foreach_set("vertex_index", np.asarray(F, dtype=np.int32).ravel())
    mesh.polygons.add(len(F))
    mesh.polygons.foreach_set("loop_start", np.arange(0, 3 * len(F), 3, dtype=np.int32))
    if hasattr(mesh.polygons[0], "loop_total") and bpy.app.version < (4, 0, 0):
        mesh.polygons.foreach_set("loop_total", np.full(len(F), 3, dtype=np.int32))
    mesh.update()
    mesh.validate()
    obj = bpy.data.objects.new(name, mesh)
    bpy.context.collection.objects.link(obj)
    bpy.context.view_layer.objects.active = obj
    return obj


def bench(name, build):
    from lanteri.blender import live

    V, F, landmarks = build()
    obj = make_object(name, V, F)
    from lanteri.blender import meshio

    meshio.write_landmarks(obj, landmarks or {})
    obj.lanteri.method = "VSA"  # 24 planes, as the README's speed table (not the face template)
    obj.lanteri.region_count = 24
    t = time.perf_counter()
    assert bpy.ops.lanteri.segment() == {"FINISHED"}, obj.lanteri.error
    segment_seconds = time.perf_counter() - t
    session = live.LiveSession(obj)
    t = time.perf_counter()
    session.start()
    setup_seconds = time.perf_counter() - t
    view_layer = bpy.context.view_layer
    view_layer.update()

    runs = 10 if QUICK else 40
    previews = session.previews()
    parts = {"core update": [], "fill preview" if previews else "write key": [], "evaluate": [],
             "total": []}
    for k in range(runs):
        step = ((k * 7) % runs) / runs  # a slider being dragged
        if FLATTEN:
            obj.lanteri.planarize = 0.1 + 0.8 * step
        else:
            obj.lanteri.exaggeration = 0.8 + 1.2 * step
        t0 = time.perf_counter()
        session.apply_properties()
        session.update(interactive=True)  # as Live's tick: a drag's solve takes a few steps
        t1 = time.perf_counter()
        if previews:  # what the viewport draws: the preview's buffer; the key waits
            session.show_preview()
            t3 = t2 = time.perf_counter()
        else:
            session.write_shape_key()
            t2 = time.perf_counter()
            view_layer.update()  # the depsgraph evaluates the object: what the viewport draws
            t3 = time.perf_counter()
        parts["core update"].append(t1 - t0)
        parts["fill preview" if previews else "write key"].append(t2 - t1)
        parts["evaluate"].append(t3 - t2)
        parts["total"].append(t3 - t0)
    # The slider rests: the solve is finished, the key written (and a preview's object shown).
    t = time.perf_counter()
    session.settle()
    view_layer.update()
    settle = time.perf_counter() - t
    value_only = []
    block = obj.data.shape_keys.key_blocks[live.SHAPE_KEY_NAME]
    for k in range(runs // 2):
        block.value = 1.0 if k % 2 else 0.99
        t = time.perf_counter()
        view_layer.update()
        value_only.append(time.perf_counter() - t)
    session.finish()

    print(f"\n{name}: {len(obj.data.vertices)} vertices, Blender {bpy.app.version_string}; "
          f"segment {segment_seconds:.2f} s, live set-up {setup_seconds:.2f} s; {runs} updates "
          f"of {'Flatten' if FLATTEN else 'Exaggeration'}")
    for part, values in parts.items():
        print(f"  {part:12s} median {statistics.median(values) * 1000:7.1f} ms   "
              f"p95 {percentile(values, 95) * 1000:7.1f} ms")
    print(f"  when the slider rests: solve finished, key written and evaluated in "
          f"{settle * 1000:.1f} ms")
    print(f"  (a shape key value change alone evaluates in median "
          f"{statistics.median(value_only) * 1000:.1f} ms)")
    median = statistics.median(parts["total"])
    print(f"  => {1.0 / median:.1f} updates/s at the median, "
          f"{1.0 / percentile(parts['total'], 95):.1f} at the 95th percentile")
    bpy.data.objects.remove(obj)


def run(bench_one, sizes=("30k", "375k")):
    """bench_one(name, build) for each mesh, in an empty scene with Lanteri registered."""
    bpy.ops.wm.read_homefile(use_empty=True)
    lanteri.register()
    try:
        for name, build in meshes(sizes).items():
            bench_one(name, build)
    finally:
        lanteri.unregister()


def in_window():
    """Once the window is up (a startup script runs before it): the bench, then quit."""
    try:
        for obj in list(bpy.data.objects):
            bpy.data.objects.remove(obj)
        lanteri.register()
        try:
            for name, build in meshes(("30k", "375k")).items():
                bench(name, build)
        finally:
            lanteri.unregister()
    finally:
        bpy.ops.wm.quit_blender()


if __name__ == "__main__":
    if bpy.app.background:
        run(bench)
    else:
        bpy.app.timers.register(in_window, first_interval=1.0)
