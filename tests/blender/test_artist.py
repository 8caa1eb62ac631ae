"""The add-on as an artist uses it: scripted operators, the modal loop's keys, sculpt round trips,
work that must never be lost, looks, menus, the turntable and the release zip.

Run: blender -b --factory-startup --python-exit-code 1 --python tests/blender/run.py -- -v
"""

import json
import math
import os
import subprocess
import sys
import types
from pathlib import Path

import bpy
import lanteri
import numpy as np
import pytest
from conftest import blender_command, coords, evaluated_coords, key_coords

from lanteri.blender import live, looks, menus, operators
from lanteri.blender.live import LiveSession
from lanteri.blender.meshio import LanteriError

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def key_names(obj):
    keys = obj.data.shape_keys
    return [] if keys is None else [k.name for k in keys.key_blocks]


def set_base(obj, co):
    """A sculpt of the base mesh as Sculpt Mode leaves it: the vertices and the basis key."""
    obj.data.vertices.foreach_set("co", co)
    keys = obj.data.shape_keys
    if keys is not None:
        keys.reference_key.data.foreach_set("co", co)
    obj.data.update()


def bump(obj, scale=0.3):
    """A smooth bump over the nose side of the built-in head (cm)."""
    co = coords(obj.data).reshape(-1, 3)
    centre = co[np.argmin(co[:, 1])]  # the face looks along -Y: the front-most vertex
    distance = np.linalg.norm(co - centre, axis=1)
    radius = 0.15 * float(np.ptp(co[:, 2]))
    out = co.copy()
    out[:, 1] -= scale * np.exp(-(distance / radius) ** 2)
    return out.ravel()


# ---------------------------------------------------------------------------------------------
# The modal operator, driven with events (a stand-in window manager: no event loop headless)


class FakeWindowManager:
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


class Driver:
    """The real LANTERI_OT_stylize_live methods on a plain object, so tests hand it events."""

    def __init__(self, obj):
        cls = operators.LANTERI_OT_stylize_live
        for name, value in vars(cls).items():
            if callable(value) and not name.startswith("__"):
                setattr(self, name, types.MethodType(value, self))
        self._timer = self._session = self._area = self._job = self._request = None
        self.reports = []
        self.context = types.SimpleNamespace(window_manager=FakeWindowManager(), window=None,
                                             area=None, workspace=None, active_object=obj)

    def report(self, kind, message):
        self.reports.append((set(kind), message))

    def invoke_(self):
        return self.invoke(self.context, None)

    def send(self, kind, value="PRESS"):
        # what bpy.types.Event has (no "timer": which timer fired is not exposed)
        event = types.SimpleNamespace(type=kind, value=value, mouse_x=0, mouse_y=0)
        return self.modal(self.context, event)

    def wait_for_setup(self):
        while self._job is not None:
            self._job.wait(60)
            self.send("TIMER")


def test_modal_live_update_keep_and_restore(segmented):
    base = coords(segmented.data).tobytes()
    driver = Driver(segmented)
    assert driver.invoke_() == {"RUNNING_MODAL"}
    driver.wait_for_setup()  # the set-up ran in a worker thread
    session = live.live_session()
    assert session is not None and session.stylizer is not None
    first = key_coords(segmented, "Lanteri")
    segmented.lanteri.exaggeration = 2.5
    assert driver.send("TIMER") == {"PASS_THROUGH"}
    assert session.ticks == 1
    assert np.abs(key_coords(segmented, "Lanteri") - first).max() > 1e-4
    # Esc released (the end of an Esc that closed a menu) is not ours: Live goes on
    assert driver.send("ESC", "RELEASE") == {"PASS_THROUGH"}
    assert live.live_session() is session
    # Esc pressed: restore keys and sliders
    assert driver.send("ESC") == {"CANCELLED"}
    assert live.live_session() is None
    assert segmented.data.shape_keys is None
    assert segmented.lanteri.exaggeration == pytest.approx(1.0)
    assert coords(segmented.data).tobytes() == base
    assert "Restored" in segmented.lanteri.status

    driver = Driver(segmented)
    assert driver.invoke_() == {"RUNNING_MODAL"}
    driver.wait_for_setup()
    segmented.lanteri.exaggeration = 2.0
    driver.send("TIMER")
    assert driver.send("RET") == {"FINISHED"}
    assert segmented.lanteri.exaggeration == pytest.approx(2.0)
    assert "Lanteri" in key_names(segmented)
    assert segmented.lanteri.written_hash  # a later sculpt on the key will be noticed


def test_panel_buttons_and_right_click_outside_viewport(segmented):
    driver = Driver(segmented)
    driver.invoke_()
    driver.wait_for_setup()
    # no viewport area known: a right-click is the sidebar's, not a cancel
    assert driver.send("RIGHTMOUSE") == {"PASS_THROUGH"}  # e.g. a slider's context menu
    assert live.live_session() is not None
    assert bpy.ops.lanteri.live_end(action="FINISH") == {"FINISHED"}
    assert driver.send("TIMER") == {"FINISHED"}
    assert live.live_session() is None


def test_undo_during_live_ends_it_without_writing(segmented):
    driver = Driver(segmented)
    driver.invoke_()
    driver.wait_for_setup()
    from lanteri.blender import _on_undo_pre

    _on_undo_pre()
    assert driver.send("TIMER") == {"CANCELLED"}
    assert live.live_session() is None


def undo_step_names(capfd):
    """The names on Blender's undo stack, oldest first (Blender prints them from C: flush C's
    stdout and read file descriptor 1)."""
    import ctypes
    import re

    capfd.readouterr()
    bpy.context.window_manager.print_undo_steps()
    ctypes.CDLL(None).fflush(None)
    return re.findall(r"name='(.*)'", capfd.readouterr().out)


def slider_moved(obj, value):
    """What moving the Exaggeration slider in the sidebar does: set it, push an undo step."""
    obj.lanteri.exaggeration = value
    bpy.ops.ed.undo_push(message="Exaggeration")


def test_one_undo_step_per_live_session(segmented, capfd):
    preferences = bpy.context.preferences
    steps, dirty = preferences.edit.undo_steps, preferences.is_dirty
    bpy.ops.ed.undo_push(message="before Live")  # (headless, this starts the undo stack)
    driver = Driver(segmented)
    driver.invoke_()
    driver.wait_for_setup()
    for value in (1.5, 2.0, 2.5):  # three slider moves: none pushes a step
        slider_moved(segmented, value)
        driver.send("TIMER")
    assert undo_step_names(capfd)[-1] == "before Live"
    assert driver.send("RET") == {"FINISHED"}
    assert (preferences.edit.undo_steps, preferences.is_dirty) == (steps, dirty)
    bpy.ops.ed.undo_push(message="Stylize Live")  # what Blender does after FINISHED (UNDO)
    assert undo_step_names(capfd)[-2:] == ["before Live", "Stylize Live"]

    # Esc: restored, and no step at all
    driver = Driver(segmented)
    driver.invoke_()
    driver.wait_for_setup()
    slider_moved(segmented, 1.2)
    driver.send("TIMER")
    assert driver.send("ESC") == {"CANCELLED"}
    assert undo_step_names(capfd)[-2:] == ["before Live", "Stylize Live"]
    assert (preferences.edit.undo_steps, preferences.is_dirty) == (steps, dirty)
    assert segmented.lanteri.exaggeration == pytest.approx(2.5)
    # after Live, a slider pushes its step again
    slider_moved(segmented, 1.1)
    assert undo_step_names(capfd)[-1] == "Exaggeration"


def test_ctrl_z_during_live_restores_like_esc(segmented):
    base = coords(segmented.data).tobytes()
    driver = Driver(segmented)
    driver.invoke_()
    driver.wait_for_setup()
    segmented.lanteri.exaggeration = 2.5
    driver.send("TIMER")
    shift_z = types.SimpleNamespace(type="Z", value="PRESS", ctrl=True, shift=True, oskey=False,
                                    mouse_x=0, mouse_y=0)
    assert driver.modal(driver.context, shift_z) == {"PASS_THROUGH"}  # redo is Blender's
    ctrl_z = types.SimpleNamespace(type="Z", value="PRESS", ctrl=True, shift=False, oskey=False,
                                   mouse_x=0, mouse_y=0)
    assert driver.modal(driver.context, ctrl_z) == {"CANCELLED"}
    assert live.live_session() is None
    assert segmented.data.shape_keys is None
    assert segmented.lanteri.exaggeration == pytest.approx(1.0)
    assert coords(segmented.data).tobytes() == base


def test_undo_steps_come_back_on_every_exit(segmented):
    from lanteri.blender import undo

    preferences = bpy.context.preferences
    steps = preferences.edit.undo_steps
    driver = Driver(segmented)
    driver.invoke_()
    driver.wait_for_setup()
    assert preferences.edit.undo_steps == 0 and undo.held()
    bpy.ops.object.mode_set(mode="SCULPT")  # strokes keep their own steps
    driver.send("TIMER")
    assert preferences.edit.undo_steps == steps
    bpy.ops.object.mode_set(mode="OBJECT")
    driver.send("TIMER")
    assert preferences.edit.undo_steps == 0
    segmented.data.vertices.add(1)  # a topology edit ends Live with a message
    driver.send("TIMER")
    assert live.live_session() is None and preferences.edit.undo_steps == steps

    head = operators.add_head(bpy.context, 4)
    head.lanteri.method = "VSA"
    head.lanteri.region_count = 8
    assert bpy.ops.lanteri.segment() == {"FINISHED"}
    driver = Driver(head)
    driver.invoke_()
    assert preferences.edit.undo_steps == 0
    import lanteri

    live.live_session().timer = None  # the stand-in window manager's timer is not Blender's
    lanteri.unregister()  # the add-on disabled while Live
    assert preferences.edit.undo_steps == steps and not undo.held()
    lanteri.register()


def test_undo_steps_recovered_after_a_crash_during_live(segmented):
    """Blender quit or crashed while Live held Undo Steps at 0: the next register gives them back."""
    import os

    from lanteri.blender import undo

    import lanteri

    preferences = bpy.context.preferences
    steps = preferences.edit.undo_steps
    driver = Driver(segmented)
    driver.invoke_()
    driver.wait_for_setup()
    note = undo._note_path()
    assert preferences.edit.undo_steps == 0 and os.path.exists(note)
    undo._held = None  # the crash: the session never gave the value back
    live.set_live_session(None)
    lanteri.unregister()
    assert preferences.edit.undo_steps == 0 and os.path.exists(note)
    lanteri.register()  # Blender starts again
    assert preferences.edit.undo_steps == steps and not os.path.exists(note)
    lanteri.unregister()  # a normal session leaves no note behind
    lanteri.register()
    assert preferences.edit.undo_steps == steps and not os.path.exists(note)


# ---------------------------------------------------------------------------------------------
# Scripts: segment, then update, without the modal


def test_segment_then_update_from_a_script(head):
    head.lanteri.method = "VSA"
    head.lanteri.region_count = 12
    assert bpy.ops.lanteri.segment() == {"FINISHED"}
    head.lanteri.exaggeration = 2.0
    head.lanteri.vertex = 10.0
    assert bpy.ops.lanteri.update() == {"FINISHED"}
    first = key_coords(head, "Lanteri")
    assert np.abs(first - coords(head.data)).max() > 1e-3
    head.lanteri.exaggeration = 0.0
    assert bpy.ops.lanteri.update() == {"FINISHED"}
    assert np.abs(key_coords(head, "Lanteri") - coords(head.data)).max() < 1e-4
    assert key_names(head) == ["Basis", "Lanteri"]


def test_per_border_edit_changes_the_result(segmented):
    bpy.ops.lanteri.update()
    before = key_coords(segmented, "Lanteri")
    border = max(segmented.lanteri.borders, key=lambda b: b.other)
    border.exaggeration = 3.0
    border.use_smoothing, border.smoothing = True, 0.2
    assert bpy.ops.lanteri.update() == {"FINISHED"}
    assert np.abs(key_coords(segmented, "Lanteri") - before).max() > 1e-5


# ---------------------------------------------------------------------------------------------
# Sculpt round trip


def test_sculpt_on_the_base_keeps_planes_and_edits(segmented):
    settings = segmented.lanteri
    settings.exaggeration = 0.0
    settings.borders[3].exaggeration = 2.5
    assert bpy.ops.lanteri.update() == {"FINISHED"}
    borders = [(b.region, b.other, b.exaggeration) for b in settings.borders]
    labels = live.meshio.polygon_labels(segmented).copy()
    sculpted = bump(segmented)
    set_base(segmented, sculpted)
    assert bpy.ops.lanteri.update() == {"FINISHED"}, settings.error
    assert "sculpted shape" in settings.status
    assert [(b.region, b.other, b.exaggeration) for b in settings.borders] == borders
    np.testing.assert_array_equal(live.meshio.polygon_labels(segmented), labels)
    # exaggeration 0 gives the (sculpted) scan back
    assert np.abs(key_coords(segmented, "Lanteri") - sculpted).max() < 1e-4


def test_sculpt_on_the_base_while_live(segmented):
    session = LiveSession(segmented)
    session.start()
    live.set_live_session(session)
    segmented.lanteri.exaggeration = 0.0
    sculpted = bump(segmented)
    session._mode = "SCULPT"  # as if the artist had been in Sculpt Mode
    set_base(segmented, sculpted)
    assert session.tick()  # back in Object Mode: set up again, then stylize the sculpt
    assert np.abs(key_coords(segmented, "Lanteri") - sculpted).max() < 1e-4
    session.finish()


def test_base_moved_by_a_script_while_live_is_not_undone(segmented):
    session = LiveSession(segmented)
    session.start()
    segmented.lanteri.exaggeration = 0.0
    assert session.tick()
    moved = bump(segmented)
    segmented.data.vertices.foreach_set("co", moved)
    for _ in range(live.IDLE_CHECK_TICKS + 1):
        session.tick()
    assert np.abs(key_coords(segmented, "Lanteri") - moved).max() < 1e-4
    np.testing.assert_array_equal(coords(segmented.data), moved)
    session.finish()


def test_sculpt_on_the_result_key_is_kept_as_a_layer(segmented):
    segmented.lanteri.exaggeration = 1.5
    bpy.ops.lanteri.update()
    stylized = key_coords(segmented, "Lanteri")
    detail = np.zeros_like(stylized).reshape(-1, 3)
    detail[:50, 2] = 0.2
    block = segmented.data.shape_keys.key_blocks["Lanteri"]
    block.data.foreach_set("co", stylized + detail.ravel())  # the artist sculpts the key
    segmented.lanteri.exaggeration = 2.5
    assert bpy.ops.lanteri.update() == {"FINISHED"}
    assert "Lanteri Sculpt" in key_names(segmented)
    assert "kept" in segmented.lanteri.warning
    new = key_coords(segmented, "Lanteri")
    assert np.abs(new - stylized).max() > 1e-4  # restylized ...
    shown = evaluated_coords(segmented)
    np.testing.assert_allclose(shown - new, detail.ravel(), atol=2e-4)  # ... the detail on top


# ---------------------------------------------------------------------------------------------
# Work that must never be lost


def test_basis_key_named_lanteri_is_left_alone(segmented):
    segmented.shape_key_add(name="Lanteri")  # the basis, by that name
    base = coords(segmented.data)
    assert bpy.ops.lanteri.update() == {"FINISHED"}
    keys = segmented.data.shape_keys
    assert keys.reference_key.name == "Lanteri"
    np.testing.assert_array_equal(key_coords(segmented, "Lanteri"), base)
    assert segmented.lanteri.shape_key == "Lanteri.001"
    assert np.abs(key_coords(segmented, "Lanteri.001") - base).max() > 1e-4
    np.testing.assert_array_equal(coords(segmented.data), base)


def test_old_key_settings_do_not_hide_the_result_and_come_back(segmented):
    segmented.shape_key_add(name="Basis")
    other = segmented.shape_key_add(name="Other", from_mix=False)
    block = segmented.shape_key_add(name="Lanteri", from_mix=False)
    group = segmented.vertex_groups.new(name="half")
    group.add(list(range(100)), 1.0, "REPLACE")
    block.slider_max, block.value = 0.5, 0.3
    block.vertex_group, block.relative_key = "half", other
    session = LiveSession(segmented)
    session.start()
    assert (block.value, block.slider_max, block.vertex_group) == (1.0, 1.0, "")
    assert block.relative_key == segmented.data.shape_keys.reference_key
    np.testing.assert_allclose(evaluated_coords(segmented).reshape(-1, 3), session.positions,
                               atol=1e-5)
    session.cancel()
    assert block.slider_max == pytest.approx(0.5) and block.value == pytest.approx(0.3)
    assert block.vertex_group == "half" and block.relative_key.name == "Other"


def test_rename_or_swap_the_mesh_while_live_then_cancel(segmented):
    base = coords(segmented.data).tobytes()
    session = LiveSession(segmented)
    session.start()
    segmented.name = "Renamed"
    segmented.lanteri.exaggeration = 2.0
    assert session.tick()
    session.cancel()
    assert segmented.data.shape_keys is None

    session = LiveSession(segmented)
    session.start()
    original = segmented.data
    segmented.data = bpy.data.meshes.new("Other")
    with pytest.raises(LanteriError, match="another mesh"):
        session.tick()
    session.cancel()  # the original mesh's keys are put back (they did not exist)
    assert original.shape_keys is None or [k.name for k in original.shape_keys.key_blocks] \
        in ([], ["Basis"])
    assert coords(original).tobytes() == base


def test_cancel_restores_the_sliders(segmented):
    settings = segmented.lanteri
    settings.borders[0].exaggeration = 1.5
    session = LiveSession(segmented)
    session.start()
    settings.exaggeration, settings.planarize = 2.7, 0.9
    settings.borders[0].exaggeration = 0.2
    settings.regions[0].use_planarize = True
    session.tick()
    session.cancel()
    assert settings.exaggeration == pytest.approx(1.0) and settings.planarize == 0.0
    assert settings.borders[0].exaggeration == pytest.approx(1.5)
    assert not settings.regions[0].use_planarize


# ---------------------------------------------------------------------------------------------
# Looks


def test_a_bad_look_changes_nothing(segmented, tmp_path):
    settings = segmented.lanteri
    settings.borders[2].exaggeration = 2.0
    good = looks.from_settings(settings)
    bad_looks = [
        {"exaggeration": math.nan},
        {"exaggeration": 1.2, "borders": [{"regions": [0, 1], "exaggeration": "x"}]},
        {"exaggeration": 1.2, "vertex": -5},
        {"exagerration": 1.2},  # misspelled
        {"exaggeration": 1.2, "borders": [{"regions": [0]}]},
        {"exaggeration": 1.2, "regions": [{"region": 0, "planarize": 1e300}]},
    ]
    for look in bad_looks:
        path = str(tmp_path / "bad.json")
        with open(path, "w") as f:
            f.write(json.dumps(look).replace("NaN", "NaN"))
        with pytest.raises(RuntimeError):
            bpy.ops.lanteri.apply_look(filepath=path)
        assert looks.from_settings(settings) == good, look
        assert settings.error


def test_cli_look_keeps_every_control(segmented, tmp_path):
    look = {"exaggeration": 1.4, "planarity": 3.0, "area": 20.0, "edge": 2.0, "normal": 0.5,
            "vertex": 30.0, "planarize": 0.2, "smoothing": 1.2, "lanteri": False,
            "lanteri_weight": 5.0, "borders": [], "regions": []}
    path = str(tmp_path / "cli.json")
    json.dump(look, open(path, "w"))
    assert bpy.ops.lanteri.apply_look(filepath=path) == {"FINISHED"}
    saved = str(tmp_path / "saved.json")
    assert bpy.ops.lanteri.save_look(filepath=saved) == {"FINISHED"}
    again = json.load(open(saved))
    for name, value in look.items():
        assert again[name] == pytest.approx(value), name


# ---------------------------------------------------------------------------------------------
# Findable: menus, labels, tooltips


class _Recorder:
    def __init__(self):
        self.operators, self.menus = [], []

    def operator(self, idname, **kwargs):
        self.operators.append(idname)
        return types.SimpleNamespace()

    def menu(self, idname, **kwargs):
        self.menus.append(idname)

    def separator(self):
        pass


def test_every_operator_is_in_a_menu():
    layout = _Recorder()
    menus.LANTERI_MT_object.draw(types.SimpleNamespace(layout=layout), bpy.context)
    menus._add_menu(types.SimpleNamespace(layout=layout), bpy.context)
    in_menus = set(layout.operators)
    hidden = {"lanteri.live_end", "lanteri.select_border", "lanteri.apply_preset",
              "lanteri.select_non_manifold"}  # panel-only
    from lanteri import blender

    for cls in blender.CLASSES:
        idname = getattr(cls, "bl_idname", "")
        if issubclass(cls, bpy.types.Operator) and idname not in hidden:
            assert idname in in_menus, idname
    assert operators.LANTERI_OT_segment.bl_label == "Segment into Planes"
    assert operators.LANTERI_OT_stylize_live.bl_label == "Stylize Live"


def test_help_menu_offers_the_manual_and_a_bug_report(segmented):
    layout = _Recorder()
    menus._help_menu(types.SimpleNamespace(layout=layout), bpy.context)
    assert layout.menus == ["LANTERI_MT_help"]
    assert bpy.ops.lanteri.manual() == {"FINISHED"}
    manual = bpy.data.texts["Lanteri Manual"].as_string()
    with open(os.path.join(ROOT, "README.md"), encoding="utf-8") as f:
        assert manual == f.read()
    segmented.lanteri.warning = "1 region has no anchors."
    assert bpy.ops.lanteri.bug_report() == {"FINISHED"}
    report = bpy.data.texts["Lanteri Bug Report"].as_string()
    assert f"Blender {bpy.app.version_string}" in report
    assert f"{len(segmented.data.vertices)} vertices" in report
    assert f"{len(segmented.lanteri.regions)} planes" in report
    assert "last warning: 1 region has no anchors." in report
    assert "native core: loaded" in report
    assert bpy.ops.lanteri.bug_report() == {"FINISHED"}  # again: the same text, rewritten
    assert bpy.data.texts["Lanteri Bug Report"].as_string() == report


def test_tooltips_speak_words_first():
    """Tooltips are words; the paper's symbol, if any, comes last in parentheses."""
    import re

    from lanteri.blender.properties import (LanteriBorderSettings, LanteriObjectSettings,
                                            LanteriRegionSettings)

    symbol = r"\b(lambda_\w+|mu(_r)?|s_ij|s)\b"
    for cls in (LanteriObjectSettings, LanteriBorderSettings, LanteriRegionSettings):
        for name, prop in cls.bl_rna.properties.items():
            text = prop.description
            if re.search(r"\b(lambda_\w+|mu(_r)?|s_ij)\b", text):
                assert re.search(r"\([^()]*" + symbol + r"[^()]*\)$", text), (name, text)
                assert not re.match(symbol, text), (name, text)


def test_warning_grammar():
    assert operators.readable("1 regions have borders that cross") == \
        "1 region has borders that cross."
    assert operators.readable("region 3 was in 2 separate patches; the smaller ones became "
                              "regions 24") == ("Region 3 was in 2 separate patches; the smaller "
                                                "ones became region 24.")
    assert operators.readable("2 regions have x") == "2 regions have x."


# ---------------------------------------------------------------------------------------------
# Turntable


def test_four_frame_turntable(segmented, tmp_path):
    segmented.lanteri.exaggeration = 2.0
    bpy.ops.lanteri.update()
    scene = bpy.context.scene
    settings = scene.lanteri_turntable
    settings.frames, settings.resolution = 4, 24
    settings.engine = "CYCLES"  # renders without a graphics card
    scene.cycles.samples = 1
    scene.cycles.use_denoising = False
    settings.filepath = str(tmp_path) + os.sep
    muted = segmented.data.shape_keys.key_blocks["Lanteri"].mute
    assert bpy.ops.lanteri.turntable() == {"FINISHED"}
    written = sorted(os.listdir(tmp_path))
    assert written == [f"turntable_{k:04d}.png" for k in range(1, 5)]
    image = bpy.data.images.load(str(tmp_path / written[0]))
    assert tuple(image.size) == (48, 24)  # before | after
    assert segmented.data.shape_keys.key_blocks["Lanteri"].mute == muted
    assert scene.camera is not None and scene.frame_end == 4


# ---------------------------------------------------------------------------------------------
# Release zip


def test_release_zip_installs(tmp_path):
    """The zip from scripts/make_release.sh installs as a legacy add-on (3.x) or an extension
    (4.2+) in a fresh Blender with its own user folders, and segments a head."""
    zips = sorted(p for p in os.listdir(os.path.join(ROOT, "build"))
                  if p.startswith("lanteri-") and p.endswith(".zip")) \
        if os.path.isdir(os.path.join(ROOT, "build")) else []
    if not zips:
        pytest.skip("no build/lanteri-<version>.zip: run scripts/make_release.sh")
    archive = os.path.join(ROOT, "build", zips[-1])
    script = tmp_path / "install.py"
    script.write_text(f"""
import sys, bpy, addon_utils
archive = {archive!r}
if bpy.app.version >= (4, 2, 0):
    bpy.ops.extensions.package_install_files(filepath=archive, repo="user_default",
                                             enable_on_install=True)
    module = "bl_ext.user_default.lanteri"
else:
    bpy.ops.preferences.addon_install(filepath=archive)
    module = "lanteri"
    addon_utils.enable(module, default_set=True, handle_error=None)
assert sys.modules[module].CORE_ERROR is None, sys.modules[module].CORE_ERROR
assert sys.modules[module].__file__.startswith({str(tmp_path)!r}), sys.modules[module].__file__
bpy.ops.lanteri.add_head(subdivisions=3)
assert bpy.ops.lanteri.segment() == {{"FINISHED"}}
assert bpy.ops.lanteri.update() == {{"FINISHED"}}
assert bpy.ops.lanteri.manual() == {{"FINISHED"}}  # the README shipped in the zip
assert bpy.data.texts["Lanteri Manual"].lines[0].body.startswith("# Lanteri")
print("INSTALL-OK")
""")
    env = dict(os.environ, BLENDER_USER_SCRIPTS=str(tmp_path / "scripts"),
               BLENDER_USER_CONFIG=str(tmp_path / "config"),
               BLENDER_USER_EXTENSIONS=str(tmp_path / "extensions"),
               BLENDER_USER_RESOURCES=str(tmp_path / "resources"))
    env.pop("PYTHONPATH", None)
    result = subprocess.run(blender_command(script), capture_output=True, text=True,
                            timeout=180, env=env, cwd=str(tmp_path))
    assert "INSTALL-OK" in result.stdout, result.stdout[-3000:] + result.stderr[-3000:]


# ---------------------------------------------------------------------------------------------
# Picking in the viewport


def test_pick_a_plane_and_a_border(segmented):
    from mathutils import Vector

    from lanteri.blender import meshio

    bpy.ops.lanteri.update()  # picking works on the stylized (evaluated) shape
    data = live.ensure_overlay_data(segmented)
    labels = meshio.polygon_labels(segmented)
    # a ray at the middle of a plane: the plane
    polygon = int(np.argmax(labels == labels[0]))
    centre = segmented.data.polygons[polygon].center
    normal = segmented.data.polygons[polygon].normal
    found = live.pick(segmented, centre + normal * 50.0, -normal)
    assert found is not None and found[0] in ("region", "border")
    # a ray at a border vertex: that border (or one of its neighbours at a corner)
    i, j, vertices, _ = next(b for b in data.borders if b[1] >= 0 and len(b[2]) > 8)
    vertex = segmented.data.vertices[int(vertices[len(vertices) // 2])]
    point = Vector(key_coords(segmented, "Lanteri").reshape(-1, 3)[vertex.index])
    found = operators.pick_in_world(segmented, segmented.matrix_world @ (point + vertex.normal
                                                                         * 50.0),
                                    (segmented.matrix_world.to_3x3() @ -vertex.normal))
    assert found is not None and found[0] == "border"
    border = segmented.lanteri.borders[segmented.lanteri.active_border_index]
    assert i in (border.region, border.other) or j in (border.region, border.other)


def test_face_template_segments_a_head_and_finds_landmarks(head):
    from lanteri.blender import regions

    if not regions.template_available():
        pytest.skip("this build has no lanteri.fit_template")
    for group in list(head.vertex_groups):  # the template finds the landmarks itself
        head.vertex_groups.remove(group)
    head.lanteri.method = "TEMPLATE"
    assert bpy.ops.lanteri.segment() == {"FINISHED"}, head.lanteri.error
    labels = live.meshio.polygon_labels(head)
    assert len(np.unique(labels[labels >= 0])) >= 20
    found = live.meshio.read_landmarks(head)
    assert {"nose_tip", "chin_tip"} <= set(found)
    assert bpy.ops.lanteri.update() == {"FINISHED"}, head.lanteri.error


def test_the_face_template_sees_the_head_as_the_viewport_shows_it(head):
    """Scans often come in lying down or turned, and the artist turns the object upright: Segment
    fits the template along the scene's axes (face towards -Y, top towards +Z), so a mesh lying
    on its back, facing +X or upside down in its own coordinates gets the planes an upright one
    gets, with no warning. The head's own landmark groups (ear bases on its tragus) are kept."""
    import math

    from mathutils import Matrix

    from lanteri.blender import regions

    if not regions.template_available():
        pytest.skip("this build has no lanteri.fit_template")
    head.lanteri.method = "TEMPLATE"
    assert bpy.ops.lanteri.segment() == {"FINISHED"}, head.lanteri.error
    assert "face template" not in head.lanteri.warning, head.lanteri.warning

    def segment_by_the_axes_alone():  # Segment leaves the landmarks it found as groups
        for group in list(head.vertex_groups):
            head.vertex_groups.remove(group)
        assert bpy.ops.lanteri.segment() == {"FINISHED"}, head.lanteri.error

    segment_by_the_axes_alone()
    upright = live.meshio.polygon_labels(head)
    for axis, degrees in (("X", 90), ("Z", 90), ("Y", 180)):
        turn = Matrix.Rotation(math.radians(degrees), 4, axis)
        head.data.transform(turn.inverted())  # the mesh as it came in ...
        head.matrix_world = turn              # ... and the object turned upright
        segment_by_the_axes_alone()
        assert "face template" not in head.lanteri.warning, (axis, head.lanteri.warning)
        assert np.mean(live.meshio.polygon_labels(head) == upright) >= 0.97, axis
        head.data.transform(turn)
        head.matrix_world = Matrix.Identity(4)


def test_a_face_template_warning_says_what_to_do_in_blender():
    """A sphere is no face: the warning's advice is Blender's (turn the object, mark landmark
    groups), not the command line's flags."""
    from lanteri.blender import regions

    if not regions.template_available():
        pytest.skip("this build has no lanteri.fit_template")
    bpy.ops.mesh.primitive_uv_sphere_add(segments=64, ring_count=32, radius=0.1)
    sphere = bpy.context.active_object
    sphere.lanteri.method = "TEMPLATE"
    assert bpy.ops.lanteri.segment() == {"FINISHED"}, sphere.lanteri.error
    warning = sphere.lanteri.warning
    assert "may not be a face" in warning and "Front view" in warning, warning
    assert "--up" not in warning and '"Lanteri: nose_tip"' in warning, warning


def test_a_fold_in_the_coarse_triangles_is_not_an_artists_warning():
    """A scan made from the ICT head (../shared) whose mouth corner folds over in its own plane
    at the mouth's opening: that changes only the coarse triangles, which the add-on never
    draws, so the panel does not warn about it (it did, advising more regions of the face
    template, which has 32)."""
    from lanteri.blender import regions

    if not regions.template_available():
        pytest.skip("this build has no lanteri.fit_template")
    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "python"))
    import face_scans
    import meshgen

    try:
        V, F, _ = face_scans.face_scan(21, 12000)
    except meshgen.SharedDataMissing as missing:
        pytest.skip(str(missing))
    mesh = bpy.data.meshes.new("scan")
    mesh.from_pydata(V.tolist(), [], F.tolist())
    obj = bpy.data.objects.new("scan", mesh)
    bpy.context.collection.objects.link(obj)
    bpy.context.view_layer.objects.active = obj
    obj.lanteri.method = "TEMPLATE"
    assert bpy.ops.lanteri.segment() == {"FINISHED"}, obj.lanteri.error
    assert obj.lanteri.status.startswith("32 planes"), obj.lanteri.status
    assert api_fold(V, F), "this scan's fold is the case under test"
    assert "cross in" not in obj.lanteri.warning and "more regions" not in obj.lanteri.warning, \
        obj.lanteri.warning


def api_fold(V, F):
    fit = lanteri.api.fit_template(V, F)
    return lanteri.api.abstract(V, F, fit.labels).folded_regions


def test_template_planes_are_named_and_a_preset_sets_borders_by_name(head, tmp_path):
    """Segmented by the face template, the region list shows plane names; `sculpted` names its
    eight brow/cheekbone-to-eye-socket borders, which get their scale here; Save Look writes the
    names, so the look carries over to another scan the template segmented."""
    from lanteri.blender import looks, regions

    if not regions.template_available():
        pytest.skip("this build has no lanteri.fit_template")
    head.lanteri.method = "TEMPLATE"
    assert bpy.ops.lanteri.segment() == {"FINISHED"}, head.lanteri.error
    settings = head.lanteri
    planes = {r.region: r.plane for r in settings.regions}
    assert {"brow_l", "upper_eye_socket_l", "nose_tip", "chin"} <= set(planes.values())
    assert bpy.ops.lanteri.apply_preset(preset="sculpted") == {"FINISHED"}, settings.error
    named = looks.preset("sculpted")["borders"]
    scale = named[0]["exaggeration"]
    assert scale > 1 and all(b["exaggeration"] == scale for b in named)
    scaled = {frozenset((planes[b.region], planes[b.other])) for b in settings.borders
              if b.other >= 0 and b.exaggeration == pytest.approx(scale)}
    wanted = {frozenset(b["regions"]) for b in named}
    assert scaled == wanted
    from lanteri.blender import panels

    brow = next(r.region for r in settings.regions if r.plane == "brow_l")
    assert panels.side_name(settings, brow) == "brow l" and panels.side_name(settings, -1) == "out"
    look = looks.from_settings(settings, by_plane=True)
    assert {frozenset(b["regions"]) for b in look["borders"]} == wanted
    assert bpy.ops.lanteri.update() == {"FINISHED"}, settings.error


def test_a_preset_says_when_its_named_planes_are_missing(segmented):
    """On VSA regions `sculpted`'s eight named borders cannot apply: the preset's globals do, and
    the status line says what was skipped and how to get them."""
    assert bpy.ops.lanteri.apply_preset(preset="sculpted") == {"FINISHED"}, segmented.lanteri.error
    preset = lanteri.preset("sculpted")
    assert segmented.lanteri.exaggeration == pytest.approx(preset["exaggeration"])
    assert "8 of its entries name face-template planes" in segmented.lanteri.warning
    assert all(b.exaggeration == 1.0 for b in segmented.lanteri.borders)
