"""How long Blender's UI thread is held while the slow steps run (issue: never freeze > 0.2 s).

    blender -b --factory-startup --python bench/bench_blender_stall.py -- [--quick]
    build/venv-bpy-4.5.15/bin/python bench/bench_blender_stall.py [--quick]

Drives the real modal operators (Segment into Planes, then Stylize Live's set-up and a few slider
updates) the way Blender's event loop does: a TIMER event, then the UI thread free for one tick
(1/60 s) while the worker thread computes. A *slice* is the time the UI thread spends in one
operator call plus how late it wakes from its tick (the worker holding the GIL in Python code
delays it just as it would delay drawing). Prints, per step, the longest slice and where it was.
Meshes: an ICT head scan re-triangulated to 375k vertices (from ../shared), else the built-in
bust at 149k.
"""

import os
import sys
import time
import types

import bpy

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
sys.path.insert(0, os.path.join(ROOT, "addon"))
sys.path.insert(0, os.path.join(ROOT, "tests", "python"))
sys.path.insert(0, HERE)

from bench_blender_live import make_object, run  # noqa: E402

ARGS = sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else sys.argv[1:]
QUICK = "--quick" in ARGS
TICK = 1.0 / 60.0
LIMIT = 0.2  # the budget for one freeze


class WindowManager:
    """What the operators ask of the window manager, minus the event loop (this script is it)."""

    windows = ()

    def event_timer_add(self, step, window=None):
        return types.SimpleNamespace(step=step)

    def event_timer_remove(self, timer):
        pass

    def modal_handler_add(self, operator):
        pass

    def progress_begin(self, low, high):
        pass

    def progress_update(self, value):
        pass

    def progress_end(self):
        pass


def operator(cls, obj):
    """The real operator's methods on a plain object (Blender makes operator instances itself)."""
    op = types.SimpleNamespace(reports=[])
    for name, value in vars(cls).items():
        if callable(value) and not name.startswith("__"):
            setattr(op, name, types.MethodType(value, op))
    for name in ("_timer", "_session", "_area", "_job", "_request"):
        setattr(op, name, None)
    op.report = lambda kind, message: op.reports.append(message)
    op.context = types.SimpleNamespace(window_manager=WindowManager(), window=None, area=None,
                                       workspace=None, active_object=obj)
    return op


def timer_event():
    return types.SimpleNamespace(type="TIMER", value="NOTHING", mouse_x=0, mouse_y=0,
                                 ctrl=False, shift=False, oskey=False)


class Slices:
    def __init__(self):
        self.slices = []  # (seconds, where)

    def call(self, where, fn, *args):
        t = time.perf_counter()
        result = fn(*args)
        self.slices.append((time.perf_counter() - t, where))
        return result

    def tick(self):
        """One tick of the event loop with the UI thread idle: how late it wakes is frozen UI."""
        t = time.perf_counter()
        time.sleep(TICK)
        late = time.perf_counter() - t - TICK
        self.slices.append((max(late, 0.0), "waiting for the worker (GIL)"))

    def report(self, step, total):
        ranked = sorted(self.slices, reverse=True)
        worst = ranked[0][0]
        verdict = "ok" if worst <= LIMIT else "OVER"
        print(f"  {step:26s} {total:6.2f} s in all, {len(self.slices)} UI slices; longest "
              f"{worst * 1000:.0f} ms [{verdict} vs {LIMIT * 1000:.0f} ms]: "
              + ", ".join(f"{where} {seconds * 1000:.0f} ms" for seconds, where in ranked[:3]))


def run_modal(op, slices, first):
    """Invokes, then feeds timer ticks until the operator stops running modally."""
    t0 = time.perf_counter()
    state = slices.call(f"{first} (invoke)", op.invoke, op.context, None)
    while state == {"RUNNING_MODAL"} or (state == {"PASS_THROUGH"} and op._job is not None):
        slices.tick()
        state = slices.call("timer poll", op.modal, op.context, timer_event())
        if op._job is None or state == {"FINISHED"}:  # this poll stored the result
            slices.slices[-1] = (slices.slices[-1][0], "result stored")
    return state, time.perf_counter() - t0


def bench(name, build):
    from lanteri.blender import live, meshio, operators

    V, F, landmarks = build()
    obj = make_object(name, V, F)
    meshio.write_landmarks(obj, landmarks or {})
    obj.lanteri.method = "VSA"
    obj.lanteri.region_count = 24
    print(f"\n{name}: {len(obj.data.vertices)} vertices, Blender {bpy.app.version_string}")

    segment = Slices()
    state, seconds = run_modal(operator(operators.LANTERI_OT_segment, obj), segment,
                               "mesh read")
    assert state == {"FINISHED"}, (state, obj.lanteri.error)
    segment.report("segment", seconds)

    setup = Slices()
    op = operator(operators.LANTERI_OT_stylize_live, obj)
    state, seconds = run_modal(op, setup, "mesh read")
    assert state == {"PASS_THROUGH"} and live.live_session() is not None, obj.lanteri.error
    setup.report("live set-up (+ first key)", seconds)

    dragging = Slices()
    t0 = time.perf_counter()
    for k in range(5 if QUICK else 20):
        obj.lanteri.exaggeration = 0.8 + 0.06 * k
        dragging.call("update tick", op.modal, op.context, timer_event())
    dragging.report("slider updates", time.perf_counter() - t0)
    esc = types.SimpleNamespace(type="ESC", value="PRESS", mouse_x=0, mouse_y=0, ctrl=False,
                                shift=False, oskey=False)
    op.modal(op.context, esc)
    bpy.data.objects.remove(obj)


if __name__ == "__main__":
    run(bench, sizes=("375k",))
