"""The add-on inside Blender: registration, segmentation, the live session, errors, persistence.

Run: blender -b --factory-startup --python-exit-code 1 --python tests/blender/run.py -- -v
"""

import json
import math
import types

import bmesh
import bpy
import numpy as np
import pytest
from conftest import blender_command, coords, evaluated_coords, key_coords

import lanteri
from lanteri.blender import meshio, operators
from lanteri.blender.live import (NOT_SEGMENTED, TOPOLOGY_CHANGED, LiveSession,
                                  ensure_overlay_data, live_session, set_live_session,
                                  settings_problem)
from lanteri.blender.meshio import LanteriError
from lanteri.blender.properties import LABEL_ATTRIBUTE, find_border


def labels_of(obj):
    values = np.empty(len(obj.data.polygons), dtype=np.int32)
    obj.data.attributes[LABEL_ATTRIBUTE].data.foreach_get("value", values)
    return values


def face_sets_of(obj):
    values = np.empty(len(obj.data.polygons), dtype=np.int32)
    obj.data.attributes[".sculpt_face_set"].data.foreach_get("value", values)
    return values


def make_mesh_object(name, vertices, faces):
    mesh = bpy.data.meshes.new(name)
    mesh.from_pydata(vertices, [], faces)
    obj = bpy.data.objects.new(name, mesh)
    bpy.context.collection.objects.link(obj)
    bpy.context.view_layer.objects.active = obj
    obj.select_set(True)
    return obj


def start_live(obj):
    live = LiveSession(obj)
    live.start()
    set_live_session(live)
    return live


# ---------------------------------------------------------------------------------------------
# Registration


def test_register_unregister_twice(addon):
    for _ in range(2):
        addon.unregister()
        assert not hasattr(bpy.types.Object, "lanteri")
        assert not hasattr(bpy.types, "LANTERI_PT_main")
        assert not hasattr(bpy.types, "LANTERI_OT_segment")
        with pytest.raises((KeyError, AttributeError)):
            bpy.ops.lanteri.segment.get_rna_type()
        addon.register()
        assert hasattr(bpy.types.Object, "lanteri")
        assert hasattr(bpy.types, "LANTERI_PT_main")
        assert hasattr(bpy.types, "LANTERI_OT_stylize_live")
    obj = operators.add_head(bpy.context, 3)
    assert obj.lanteri.exaggeration == pytest.approx(1.0)


def test_every_class_is_registered_once():
    from lanteri import blender

    names = [cls.__name__ for cls in blender.CLASSES]
    assert len(names) == len(set(names))
    for cls in blender.CLASSES:
        assert cls.is_registered, cls.__name__


# ---------------------------------------------------------------------------------------------
# Segmentation


def test_segment_builtin_head(head):
    head.lanteri.method = "VSA"
    head.lanteri.region_count = 20
    assert bpy.ops.lanteri.segment() == {"FINISHED"}, head.lanteri.error
    labels = labels_of(head)
    assert labels.shape == (len(head.data.polygons),)
    assert labels.min() >= 0 and labels.max() < 20
    assert len(np.unique(labels)) == 20
    np.testing.assert_array_equal(face_sets_of(head), labels + 1)
    settings = head.lanteri
    assert len(settings.regions) == 20
    assert len(settings.borders) > 20  # a planar region graph of 20 regions has more edges
    for border in settings.borders:
        assert 0 <= border.region < border.other < 20
    assert settings.setup_vertices == len(head.data.vertices)
    assert settings.setup_faces == len(head.data.polygons)
    assert settings.error == ""


def test_segment_is_deterministic_and_seeded(head):
    head.lanteri.method = "VSA"
    bpy.ops.lanteri.segment()
    first = labels_of(head)
    bpy.ops.lanteri.segment()
    np.testing.assert_array_equal(labels_of(head), first)
    head.lanteri.seed = 7
    bpy.ops.lanteri.segment()
    assert (labels_of(head) != first).any()


@pytest.mark.parametrize("primitive", ["uv_sphere", "cylinder_ngon"])
def test_segment_quads_and_ngons(primitive):
    if primitive == "uv_sphere":
        bpy.ops.mesh.primitive_uv_sphere_add(segments=32, ring_count=16)
    else:  # 32-gon caps
        bpy.ops.mesh.primitive_cylinder_add(vertices=32, end_fill_type="NGON")
    obj = bpy.context.active_object
    obj.lanteri.method = "VSA"
    sizes = {len(p.vertices) for p in obj.data.polygons}
    assert max(sizes) >= 4
    obj.lanteri.region_count = 8
    assert bpy.ops.lanteri.segment() == {"FINISHED"}, obj.lanteri.error
    labels = labels_of(obj)
    assert labels.min() >= 0 and labels.max() < 8
    np.testing.assert_array_equal(face_sets_of(obj), labels + 1)

    # a polygon's label is the majority of its loop triangles' VSA labels
    data = meshio.MeshData(obj.data)
    tri = lanteri.segment_vsa(data.V, data.F, regions=8, seed=0)
    for polygon in range(len(obj.data.polygons)):
        votes = np.bincount(tri[data.tri_polygon == polygon], minlength=8)
        assert votes[labels[polygon]] == votes.max()


def test_majority_per_polygon():
    tri_labels = np.array([3, 3, 1, 2, 2, 0, -1, -1, 4], dtype=np.int32)
    tri_polygon = np.array([0, 0, 0, 1, 1, 1, 2, 2, 2], dtype=np.int32)
    labels = meshio.majority_per_polygon(tri_labels, tri_polygon, 3)
    np.testing.assert_array_equal(labels, [3, 2, -1])


def test_a_triangle_mesh_reads_as_its_loop_triangles(head):
    """The fast path for scans (corners read at once) gives what the loop triangles give."""
    mesh = head.data
    assert len(mesh.loops) == 3 * len(mesh.polygons)
    F, tri_polygon = meshio.triangles(mesh)
    mesh.calc_loop_triangles()
    expected = np.empty(3 * len(mesh.loop_triangles), dtype=np.int32)
    mesh.loop_triangles.foreach_get("vertices", expected)
    np.testing.assert_array_equal(F, expected.reshape(-1, 3))
    np.testing.assert_array_equal(tri_polygon, np.arange(len(mesh.polygons)))
    labels = np.arange(len(F), dtype=np.int32) % 5
    np.testing.assert_array_equal(
        meshio.majority_per_polygon(labels, tri_polygon, len(mesh.polygons)), labels)


def test_landmarks_follow_the_vertex_groups(head):
    """read_landmarks keeps its last answer only while the groups still say the same."""
    found = meshio.read_landmarks(head)
    assert "nose_tip" in found
    group = head.vertex_groups[meshio.LANDMARK_GROUP_PREFIX + "nose_tip"]
    moved = (found["nose_tip"] + 1) % len(head.data.vertices)
    group.remove([found["nose_tip"]])  # the artist moves the landmark to the next vertex
    group.add([moved], 1.0, "REPLACE")
    assert meshio.read_landmarks(head)["nose_tip"] == moved
    head.vertex_groups.remove(head.vertex_groups[meshio.LANDMARK_GROUP_PREFIX + "chin_tip"])
    again = meshio.read_landmarks(head)
    assert "chin_tip" not in again and again["nose_tip"] == moved
    group.add([moved], 0.0, "REPLACE")  # weight 0: not a landmark any more
    assert "nose_tip" not in meshio.read_landmarks(head)


def test_landmarks_are_found_again_after_a_reload_without_a_walk(head, tmp_path):
    """The last answer is kept in the object's settings: after a reload (no in-memory cache) it
    is checked, not searched for; a stale one (changed by hand) still gives the right vertex."""
    found = meshio.read_landmarks(head)
    name, path = head.name, str(tmp_path / "landmarks.blend")
    bpy.ops.wm.save_as_mainfile(filepath=path)
    bpy.ops.wm.open_mainfile(filepath=path)
    head = bpy.data.objects[name]
    meshio._landmark_cache.clear()

    class Unwalkable:  # the vertices can be counted, not iterated
        def __init__(self, vertices):
            self._n = len(vertices)

        def __len__(self):
            return self._n

        def __iter__(self):
            raise AssertionError("walked the vertices")

    class Watched:
        def __init__(self, obj):
            self._obj = obj
            self.data = types.SimpleNamespace(vertices=Unwalkable(obj.data.vertices))

        def __getattr__(self, attribute):
            return getattr(self._obj, attribute)

    assert meshio.read_landmarks(Watched(head)) == found
    assert found["chin_tip"] > 0
    earlier = found["chin_tip"] // 2
    group = head.vertex_groups[meshio.LANDMARK_GROUP_PREFIX + "chin_tip"]
    group.add([earlier], 1.0, "REPLACE")  # a second vertex, earlier in order: it is the first
    group.remove([found["chin_tip"]])
    meshio._landmark_cache.clear()
    assert meshio.read_landmarks(head) == {**found, "chin_tip": earlier}


def test_segment_never_touches_the_base_mesh(head):
    head.lanteri.method = "VSA"
    before = coords(head.data).tobytes()
    bpy.ops.lanteri.segment()
    assert coords(head.data).tobytes() == before


# ---------------------------------------------------------------------------------------------
# The live session


def test_live_writes_the_shape_key_and_never_the_base_mesh(segmented):
    base = coords(segmented.data)
    base_bytes = base.tobytes()
    live = start_live(segmented)
    keys = segmented.data.shape_keys.key_blocks
    assert [k.name for k in keys] == ["Basis", "Lanteri"]
    assert keys["Lanteri"].value == 1.0
    stylized = key_coords(segmented, "Lanteri")
    assert np.abs(stylized - base).max() > 1e-3
    np.testing.assert_array_equal(key_coords(segmented, "Basis"), base)
    np.testing.assert_allclose(stylized.reshape(-1, 3), live.positions, atol=0)
    # the depsgraph sees the new shape (the mesh was tagged)
    np.testing.assert_allclose(evaluated_coords(segmented), stylized, atol=1e-6)
    segmented.lanteri.exaggeration = 2.5
    assert live.tick()
    live.finish()
    assert coords(segmented.data).tobytes() == base_bytes


def test_a_previewed_drag_writes_the_key_when_the_slider_rests(segmented, monkeypatch):
    """Where a drag is drawn as a preview (Blender before 4.2 in a window, big meshes), ticks
    leave the key alone while the slider moves; it is written once the slider rests, at Enter,
    and before a save; Esc puts back the key as it was. (The gpu side stands in here: background
    Blender draws nothing; tests/gui draws it.)"""
    from lanteri.blender import live, preview

    shown = []
    monkeypatch.setattr(preview, "available", lambda: True)
    monkeypatch.setattr(preview, "show", lambda obj, p, t: shown.append(p.copy()))
    monkeypatch.setattr(live, "PREVIEW_MIN_VERTICES", 0)
    session = start_live(segmented)  # the set-up's first update writes the key at once
    before = key_coords(segmented, "Lanteri").copy()
    np.testing.assert_array_equal(before.reshape(-1, 3), session.positions)

    segmented.lanteri.exaggeration = 2.5  # the slider moves: a preview, the key unchanged
    assert session.tick() and len(shown) == 1
    np.testing.assert_array_equal(shown[-1], session.positions)
    np.testing.assert_array_equal(key_coords(segmented, "Lanteri"), before)
    assert not session.tick()  # at rest, but not long enough yet
    np.testing.assert_array_equal(key_coords(segmented, "Lanteri"), before)
    monkeypatch.setattr(live, "REST", 0.0)
    assert session.tick()  # rested: the key is written
    np.testing.assert_array_equal(key_coords(segmented, "Lanteri").reshape(-1, 3),
                                  session.positions)
    written = key_coords(segmented, "Lanteri").copy()

    segmented.lanteri.exaggeration = 2.0  # a save mid-drag writes the key first
    monkeypatch.setattr(live, "REST", 10.0)
    assert session.tick()
    preview._on_save_pre()
    np.testing.assert_array_equal(key_coords(segmented, "Lanteri").reshape(-1, 3),
                                  session.positions)

    segmented.lanteri.exaggeration = 1.5  # Esc mid-drag: the key and sliders as before Live
    assert session.tick()
    session.cancel()
    set_live_session(None)
    assert segmented.lanteri.exaggeration == pytest.approx(1.0)
    assert segmented.data.shape_keys is None or "Lanteri" not in segmented.data.shape_keys.key_blocks
    assert np.abs(written - before).max() > 0

    segmented.lanteri.exaggeration = 2.5  # Enter mid-drag keeps what the preview showed
    session = start_live(segmented)
    segmented.lanteri.exaggeration = 1.2
    assert session.tick()
    session.finish()
    set_live_session(None)
    np.testing.assert_array_equal(key_coords(segmented, "Lanteri").reshape(-1, 3),
                                  session.positions)


def test_the_panels_show_the_object_its_preview_hides(segmented):
    """Hidden while its drag is drawn as a preview, the object is not the sidebar's active object
    any more (its context says None; tests/gui sees it); the panels keep showing it, so the
    slider being dragged stays under the mouse. (Background Blender has no GPU to draw and no
    sidebar: a stand-in batch marks the preview, a stand-in context the sidebar's.)"""
    from lanteri.blender import panels, preview

    sidebar = types.SimpleNamespace(active_object=None)
    assert panels.panel_object(sidebar) is None
    preview.hide(segmented)
    preview._state["batch"] = object()
    try:
        assert not segmented.visible_get()
        assert panels.panel_object(sidebar) == segmented
    finally:
        preview.stop()
    assert segmented.visible_get() and panels.panel_object(sidebar) is None


def test_a_drag_finishes_its_solve_when_the_sliders_rest(segmented, monkeypatch):
    """A tick during a drag solves a few steps and writes them; once the sliders rest, a tick
    finishes the solve and writes the key: where a plain update ends."""
    from lanteri.blender import live

    monkeypatch.setattr(live, "PREVIEW_MIN_VERTICES", 10**9)  # the key at every tick
    session = start_live(segmented)
    segmented.lanteri.exaggeration = 2.5  # a jump: more than a drag's few steps
    assert session.tick()
    assert not session.stylizer.settled
    np.testing.assert_array_equal(key_coords(segmented, "Lanteri").reshape(-1, 3),
                                  session.positions)
    dragged = session.positions.copy()
    assert not session.tick()  # at rest, but not long enough yet
    monkeypatch.setattr(live, "REST", 0.0)
    assert session.tick()  # rested: the solve is finished and the key written
    assert session.stylizer.settled and not session.tick()
    settled = key_coords(segmented, "Lanteri").reshape(-1, 3)
    np.testing.assert_array_equal(settled, session.positions)
    assert np.abs(settled - dragged).max() > 0
    session.finish()
    set_live_session(None)
    stylizer = session.stylizer  # the plain path to the same look
    stylizer.set_params(exaggeration=1.0)
    stylizer.update()
    stylizer.set_params(exaggeration=2.5)
    plain = np.asarray(stylizer.update())
    size = float(np.linalg.norm(np.ptp(plain, axis=0)))
    assert np.abs(settled - plain).max() < 2e-3 * size


def test_the_preview_shows_the_object_again_as_it_was(segmented):
    """Hidden while its drag is previewed, the object comes back visible and selected."""
    from lanteri.blender import preview

    segmented.select_set(True)
    preview.hide(segmented)
    preview.hide(segmented)  # every update of the drag: still one hiding
    assert not segmented.visible_get()
    preview.stop()
    assert segmented.visible_get() and segmented.select_get()
    assert bpy.context.view_layer.objects.active == segmented


def test_exaggeration_zero_is_the_identity(segmented):
    segmented.lanteri.exaggeration = 0.0
    start_live(segmented)
    difference = np.abs(key_coords(segmented, "Lanteri") - coords(segmented.data)).max()
    assert difference < 1e-5  # absolute, in the head's cm
    segmented.lanteri.exaggeration = 1.0  # and it does move when exaggeration is back
    assert live_session().tick()
    assert np.abs(key_coords(segmented, "Lanteri") - coords(segmented.data)).max() > 1e-3


def test_tick_reupdates_only_when_a_property_changed(segmented):
    live = start_live(segmented)
    assert not live.tick()
    first = key_coords(segmented, "Lanteri")
    segmented.lanteri.exaggeration = 2.0
    assert live.tick()
    second = key_coords(segmented, "Lanteri")
    assert np.abs(second - first).max() > 1e-4
    assert not live.tick()

    # the longest border: its dihedral weight w_ij (border length / mean) is the largest
    abstraction = live.stylizer.abstraction
    i, j = abstraction.adjacency[int(np.argmax(abstraction.border_lengths))]
    border = find_border(segmented.lanteri, int(i), int(j))
    border.exaggeration = 3.0
    assert live.tick()
    third = key_coords(segmented, "Lanteri")
    assert np.abs(third - second).max() > 1e-5

    border.use_smoothing, border.smoothing = True, 5.0
    assert live.tick()
    assert np.abs(key_coords(segmented, "Lanteri") - third).max() > 1e-6

    region = segmented.lanteri.regions[0]
    before = key_coords(segmented, "Lanteri")
    region.use_planarize, region.planarize = True, 1.0
    assert live.tick()
    assert np.abs(key_coords(segmented, "Lanteri") - before).max() > 1e-5
    live.finish()


def test_cancel_restores_an_existing_shape_key(segmented):
    # a "Lanteri" key from an earlier session, edited by hand
    live = start_live(segmented)
    live.finish()
    block = segmented.data.shape_keys.key_blocks["Lanteri"]
    previous = coords(segmented.data) + 0.5
    block.data.foreach_set("co", previous)
    block.value = 0.25
    base_bytes = coords(segmented.data).tobytes()

    live = start_live(segmented)
    segmented.lanteri.exaggeration = 2.5
    live.tick()
    assert np.abs(key_coords(segmented, "Lanteri") - previous).max() > 1e-3
    live.cancel()
    np.testing.assert_array_equal(key_coords(segmented, "Lanteri"), previous)
    assert segmented.data.shape_keys.key_blocks["Lanteri"].value == pytest.approx(0.25)
    assert coords(segmented.data).tobytes() == base_bytes


def test_cancel_removes_the_keys_it_added(segmented):
    base_bytes = coords(segmented.data).tobytes()
    live = start_live(segmented)
    assert segmented.data.shape_keys is not None
    live.cancel()
    assert segmented.data.shape_keys is None
    assert coords(segmented.data).tobytes() == base_bytes
    np.testing.assert_array_equal(evaluated_coords(segmented), coords(segmented.data))


def test_cancel_keeps_other_shape_keys(segmented):
    segmented.shape_key_add(name="Basis")
    smile = segmented.shape_key_add(name="Smile", from_mix=False)
    smile_co = coords(segmented.data) * 1.01
    smile.data.foreach_set("co", smile_co)
    live = start_live(segmented)
    live.cancel()
    assert [k.name for k in segmented.data.shape_keys.key_blocks] == ["Basis", "Smile"]
    np.testing.assert_array_equal(key_coords(segmented, "Smile"), smile_co)


def test_stylizer_is_cached_and_rebuilt_when_regions_change(segmented):
    first = LiveSession(segmented)
    assert first.start() == "set up"
    first.finish()
    second = LiveSession(segmented)
    assert second.start() == "reusing the set-up"
    assert second.stylizer is first.stylizer
    second.finish()
    segmented.lanteri.seed = 3
    bpy.ops.lanteri.segment()
    third = LiveSession(segmented)
    third.start()
    assert third.stylizer is not first.stylizer


def test_moved_vertex_is_a_sculpt_not_an_error(segmented):
    borders = [(b.region, b.other) for b in segmented.lanteri.borders]
    labels = labels_of(segmented)
    assert LiveSession(segmented).start() == "set up"
    segmented.data.vertices[10].co.x += 0.5
    live = LiveSession(segmented)
    assert live.start() == "set up again for the sculpted shape"
    live.finish()
    assert [(b.region, b.other) for b in segmented.lanteri.borders] == borders
    np.testing.assert_array_equal(labels_of(segmented), labels)


def test_topology_edit_is_detected_while_live(segmented):
    live = start_live(segmented)
    live.finish()
    mesh = segmented.data
    bm = bmesh.new()
    bm.from_mesh(mesh)
    bm.faces.ensure_lookup_table()
    bmesh.ops.delete(bm, geom=[bm.faces[0]], context="FACES_ONLY")
    bm.to_mesh(mesh)
    bm.free()
    assert settings_problem(segmented) == TOPOLOGY_CHANGED
    live = LiveSession(segmented)
    with pytest.raises(LanteriError, match="press Segment into Planes again"):
        live.start()


def test_live_operator_without_segmentation_explains(head):
    with pytest.raises(RuntimeError, match="press Segment into Planes first"):
        bpy.ops.lanteri.stylize_live()
    assert head.lanteri.error == NOT_SEGMENTED
    assert live_session() is None


def test_live_operator_runs_modal(segmented):
    assert bpy.ops.lanteri.stylize_live() == {"RUNNING_MODAL"}
    live = live_session()
    assert live is not None and live.object_name == segmented.name
    assert not bpy.ops.lanteri.segment.poll()  # no re-segmenting under a running session
    assert bpy.ops.lanteri.live_end(action="CANCEL") == {"FINISHED"}
    assert live.request == "cancel"


# ---------------------------------------------------------------------------------------------
# Errors


def test_non_mesh_object_fails_poll_with_a_message():
    bpy.ops.object.empty_add()
    assert not bpy.ops.lanteri.segment.poll()
    assert not bpy.ops.lanteri.stylize_live.poll()
    with pytest.raises(LanteriError, match="not a mesh"):
        meshio.mesh_object(bpy.context.active_object)
    with pytest.raises(RuntimeError):  # Blender's "poll() failed" for bpy.ops calls
        bpy.ops.lanteri.segment()


def test_empty_mesh_message():
    obj = make_mesh_object("Empty", [], [])
    with pytest.raises(RuntimeError, match="empty"):
        bpy.ops.lanteri.segment()
    assert "empty" in obj.lanteri.error
    assert LABEL_ATTRIBUTE not in obj.data.attributes


def test_nan_vertex_message(head):
    head.data.vertices[5].co = (math.nan, 0.0, 0.0)
    with pytest.raises(RuntimeError, match="NaN"):
        bpy.ops.lanteri.segment()
    assert "NaN" in head.lanteri.error
    assert "Traceback" not in head.lanteri.error
    assert LABEL_ATTRIBUTE not in head.data.attributes


def test_non_manifold_mesh_is_reported_not_crashed():
    bpy.ops.mesh.primitive_uv_sphere_add(segments=16, ring_count=8)
    obj = bpy.context.active_object
    mesh = obj.data
    bm = bmesh.new()
    bm.from_mesh(mesh)
    bm.edges.ensure_lookup_table()
    edge = bm.edges[0]
    shared = {edge.verts[0].index, edge.verts[1].index}
    fin = bm.verts.new((2.0, 2.0, 2.0))
    bm.faces.new((edge.verts[0], edge.verts[1], fin))  # a third face on one edge
    bm.to_mesh(mesh)
    bm.free()
    obj.lanteri.method = "VSA"
    obj.lanteri.region_count = 6
    result = bpy.ops.lanteri.segment()
    assert "non-manifold" in obj.lanteri.warning and obj.lanteri.error == ""
    assert "1 non-manifold edge " in obj.lanteri.warning  # the singular
    if result == {"FINISHED"}:  # segmented, with the warning; the live set-up may refuse it
        try:
            LiveSession(obj).start()
        except (LanteriError, ValueError) as error:
            assert str(error)
    # Stylize refuses the fin's regions, with advice that an artist can follow: Blender's Non
    # Manifold selection with its defaults would take the sphere's new open edges too.
    with pytest.raises(RuntimeError):  # the operator's error report
        bpy.ops.lanteri.update()
    error = obj.lanteri.error
    assert "1 non-manifold edge" in error and "Multiple Faces and Vertices" in error, error
    assert "-1" not in error, error
    # The panel's button selects exactly the fin's edge, not the fin's open edges too.
    assert bpy.ops.lanteri.select_non_manifold() == {"FINISHED"}
    assert obj.mode == "EDIT"
    bpy.ops.object.mode_set(mode="OBJECT")
    assert {v.index for v in mesh.vertices if v.select} == shared


def test_loose_pieces_are_told_not_warned():
    """A scan's stray fragments need no action: the panel tells them with its status, without
    the warning icon, and Stylize works on each part and leaves the loose vertex where it is."""
    bpy.ops.mesh.primitive_ico_sphere_add(subdivisions=3, location=(0, 0, 0))
    obj = bpy.context.active_object
    bpy.ops.mesh.primitive_ico_sphere_add(subdivisions=3, radius=0.5, location=(3, 0, 0))
    fragment = bpy.context.active_object
    fragment.select_set(True)
    obj.select_set(True)
    bpy.context.view_layer.objects.active = obj
    bpy.ops.object.join()
    bm = bmesh.new()
    bm.from_mesh(obj.data)
    bm.verts.new((0.0, 0.0, 5.0))  # used by no face
    bm.to_mesh(obj.data)
    bm.free()
    loose = len(obj.data.vertices) - 1
    obj.lanteri.method = "VSA"
    obj.lanteri.region_count = 12
    assert bpy.ops.lanteri.segment() == {"FINISHED"}, obj.lanteri.error
    assert obj.lanteri.warning == "", obj.lanteri.warning
    status = obj.lanteri.status
    assert "2 separate parts (loose pieces): no plane spans two of them." in status, status
    assert "1 loose vertex used by no face" in status, status
    obj.lanteri.exaggeration = 2.0
    assert bpy.ops.lanteri.update() == {"FINISHED"}, obj.lanteri.error
    assert obj.lanteri.warning == "", obj.lanteri.warning
    rest = coords(obj.data).reshape(-1, 3)
    styled = key_coords(obj, "Lanteri").reshape(-1, 3)
    assert np.array_equal(styled[loose], rest[loose])
    assert np.abs(styled - rest).max() > 1e-3  # the parts were stylized


# ---------------------------------------------------------------------------------------------
# Persistence and looks


def test_state_survives_save_and_reload(segmented, tmp_path):
    settings = segmented.lanteri
    settings.exaggeration, settings.planarize, settings.smoothing = 1.7, 0.3, 1.5
    settings.lanteri, settings.lanteri_weight = False, 4.0
    settings.borders[2].exaggeration = 2.25
    settings.borders[2].use_smoothing, settings.borders[2].smoothing = True, 2.25
    settings.regions[1].use_planarize, settings.regions[1].planarize = True, 0.8
    settings.active_border_index = 2
    labels = labels_of(segmented)
    live = start_live(segmented)
    live.finish()
    set_live_session(None)
    stylized = key_coords(segmented, "Lanteri")
    path = str(tmp_path / "head.blend")
    bpy.ops.wm.save_as_mainfile(filepath=path)
    bpy.ops.wm.open_mainfile(filepath=path)

    obj = bpy.data.objects["LanteriHead"]
    s = obj.lanteri
    assert (s.exaggeration, s.planarize, s.smoothing) == pytest.approx((1.7, 0.3, 1.5))
    assert s.lanteri is False and s.lanteri_weight == pytest.approx(4.0)
    assert s.borders[2].exaggeration == pytest.approx(2.25)
    assert s.borders[2].use_smoothing and s.borders[2].smoothing == pytest.approx(2.25)
    assert s.regions[1].use_planarize and s.regions[1].planarize == pytest.approx(0.8)
    assert s.active_border_index == 2 and s.region_count == 16
    np.testing.assert_array_equal(labels_of(obj), labels)
    np.testing.assert_array_equal(key_coords(obj, "Lanteri"), stylized)
    # no re-segmenting needed after reload; same controls, same result
    bpy.context.view_layer.objects.active = obj
    live = LiveSession(obj)
    assert live.start() == "set up"
    np.testing.assert_allclose(key_coords(obj, "Lanteri"), stylized, atol=1e-5)
    live.finish()


def test_the_panel_starts_at_the_cores_defaults(segmented):
    """Each global slider starts where the CLI and Python start, and is named, described and
    bounded as the core's table says (an error names the slider the artist sees)."""
    settings = segmented.lanteri
    for c in lanteri.CONTROLS:
        prop = settings.bl_rna.properties[c.name]
        assert getattr(settings, c.name) == pytest.approx(c.default), c.name
        assert prop.name == c.label and prop.description == c.tooltip, c.name
        if c.kind == "float":
            assert prop.hard_min == pytest.approx(c.min), c.name
            assert prop.hard_max <= c.max and (prop.hard_max < c.max or not c.max_open), c.name
            assert prop.soft_max > c.default, c.name


def test_look_round_trip(segmented, tmp_path):
    settings = segmented.lanteri
    settings.exaggeration = 2.2
    settings.borders[1].exaggeration = 0.5
    settings.regions[3].use_planarize, settings.regions[3].planarize = True, 0.6
    path = str(tmp_path / "look.json")
    assert bpy.ops.lanteri.save_look(filepath=path) == {"FINISHED"}
    look = json.load(open(path))
    assert look["exaggeration"] == pytest.approx(2.2)
    # The CLI's --params format: borders by their region pair, regions by index.
    border = settings.borders[1]
    assert look["borders"] == [{"regions": [border.region, border.other], "exaggeration": 0.5}]
    assert look["regions"] == [{"region": 3, "planarize": pytest.approx(0.6)}]
    defaults = {c.name: c.default for c in lanteri.CONTROLS}
    assert look["vertex"] == pytest.approx(defaults["vertex"])
    assert look["lanteri_weight"] == pytest.approx(defaults["lanteri_weight"])
    settings.exaggeration = 1.0
    settings.borders[1].exaggeration = 1.0
    settings.regions[3].use_planarize = False
    assert bpy.ops.lanteri.apply_look(filepath=path) == {"FINISHED"}
    assert settings.exaggeration == pytest.approx(2.2)
    assert settings.borders[1].exaggeration == pytest.approx(0.5)
    assert settings.regions[3].use_planarize and settings.regions[3].planarize == \
        pytest.approx(0.6)
    with open(path, "w") as f:
        f.write("{not json")
    with pytest.raises(RuntimeError, match="Could not read the look"):
        bpy.ops.lanteri.apply_look(filepath=path)
    assert "Could not read the look" in settings.error


def test_select_border(segmented):
    border = segmented.lanteri.borders[4]
    assert bpy.ops.lanteri.select_border(region=border.other, other=border.region) == \
        {"FINISHED"}
    assert segmented.lanteri.active_border_index == 4
    with pytest.raises(RuntimeError, match="do not share a border"):
        bpy.ops.lanteri.select_border(region=0, other=999)
    assert "do not share a border" in segmented.lanteri.error


def test_overlay_segments_follow_the_live_positions(segmented):
    data = ensure_overlay_data(segmented)
    assert data is not None
    border = segmented.lanteri.borders[0]
    lines, chosen = data.segments(data.rest, (border.region, border.other))
    assert len(lines) > 0 and len(chosen) > 0 and len(lines) % 2 == 0
    live = start_live(segmented)
    moved, _ = data.segments(live.positions, None)
    assert len(moved) == len(lines) + len(chosen)
    rest_all, _ = data.segments(data.rest, None)
    assert np.abs(moved - rest_all).max() > 1e-4
    live.finish()


def test_missing_core_registers_and_explains(tmp_path):
    """A Blender whose Python cannot load _core: the add-on still registers, its panel shows
    lanteri.CORE_ERROR, and the operators are greyed out (run in a separate Blender)."""
    import os
    import subprocess

    script = tmp_path / "missing_core.py"
    script.write_text(f"""
import sys
sys.path.insert(0, {os.path.join(os.path.dirname(lanteri.__file__), os.pardir)!r})
sys.modules["lanteri._core"] = None  # makes "from . import _core" raise ImportError
import bpy, lanteri
assert lanteri.CORE_ERROR is not None
lanteri.register()
bpy.ops.mesh.primitive_uv_sphere_add()
assert not bpy.ops.lanteri.segment.poll()
assert not bpy.ops.lanteri.stylize_live.poll()
assert bpy.types.LANTERI_PT_main.is_registered
lanteri.unregister()
print("MISSING-CORE-OK")
""")
    result = subprocess.run(blender_command(script), capture_output=True, text=True, timeout=120)
    assert "MISSING-CORE-OK" in result.stdout, result.stdout + result.stderr


def test_esc_stops_the_core_work_not_just_the_wait(segmented):
    """A cancelled job's segmentation or set-up raises Cancelled from inside the core (the CPU
    stops), and a job let run reports its progress up to the end."""
    from lanteri.blender import jobs, live, regions

    def cancelled_at_once(work):
        def run(job):
            job.cancel()
            return work(job)
        return jobs.Job(run)

    _, setup = live.setup_request(segmented)  # nothing cached yet: a request
    with pytest.raises(lanteri.Cancelled):
        cancelled_at_once(setup.build).wait(60)
    segment = regions.prepare(segmented)
    with pytest.raises(lanteri.Cancelled):
        cancelled_at_once(lambda job: regions.compute(segment, job)).wait(60)

    job = jobs.Job(setup.build)
    job.wait(60)
    assert job.progress == 1.0 and job.stage == "setting up the solver"
