"""The stylization engine (issue: coarse energy + transfer) on heads made from ../shared, the
bunny, and the built-in bust: invariants, known cases and regression figures."""

from __future__ import annotations

import threading
import time

import numpy as np
import pytest
import meshgen
from conftest import face_normals, region_plane_angles, shared_or_skip
import look_figures

import lanteri

EXAGGERATIONS = (0.5, 1.0, 1.6, 2.3)


def make(mesh, regions=24, landmarks=True):
    V, F, *rest = mesh
    labels = lanteri.segment_vsa(V, F, regions=regions)
    lm = rest[0] if (rest and landmarks) else None
    return V, F, labels, lanteri.Stylizer(V, F, labels, lm)


@pytest.fixture(params=["builtin_head", "head_scan", "posed_scan", "bunny"])
def corpus(request):
    return request.getfixturevalue(request.param)


def test_identity_at_zero_exaggeration(corpus):
    V, F, labels, s = make(corpus)
    s.set_params(exaggeration=0.0, planarize=0.0)
    P = s.update()
    diag = np.linalg.norm(V.max(0) - V.min(0))
    assert np.abs(P - V).max() <= 1e-6 * diag


def test_angles_grow_with_exaggeration(corpus):
    V, F, labels, s = make(corpus)
    means = []
    for ld in EXAGGERATIONS:
        s.set_params(exaggeration=ld)
        s.update()
        means.append(region_plane_angles(s).mean())
    s.set_params(exaggeration=0.0)
    s.update()
    rest = region_plane_angles(s).mean()
    assert rest < means[0] and all(np.diff(means) > 0), (rest, means)


def region_flatness(P, F, labels) -> float:
    """RMS distance of each region's vertices to the region's own best-fit plane."""
    squares, count = 0.0, 0
    for r in np.unique(labels[labels >= 0]):
        points = P[np.unique(F[labels == r])].astype(np.float64)
        centred = points - points.mean(0)
        squares += np.linalg.svd(centred, compute_uv=False)[-1] ** 2
        count += len(points)
    return float(np.sqrt(squares / count))


def test_planarization_flattens_regions(corpus):
    # Flatness is measured against each region's own plane on the output: with landmarks, the
    # Lanteri constraints (which see planarization) turn the planes a little as they flatten.
    V, F, labels, s = make(corpus)
    labels = np.asarray(s.abstraction.labels)
    rms = []
    for mu in (0.0, 0.5, 1.0):
        s.set_params(exaggeration=0.0, planarize=mu)
        rms.append(region_flatness(s.update(), F, labels))
    assert rms[0] > rms[1] > rms[2], rms
    assert rms[2] < 0.6 * rms[0], rms


def min_angles(V, F) -> np.ndarray:
    """Smallest corner angle of each triangle, degrees."""
    out = np.full(len(F), 180.0)
    for k in range(3):
        a = V[F[:, (k + 1) % 3]] - V[F[:, k]]
        b = V[F[:, (k + 2) % 3]] - V[F[:, k]]
        cos = np.sum(a * b, 1) / np.maximum(np.linalg.norm(a, axis=1) * np.linalg.norm(b, axis=1), 1e-300)
        out = np.minimum(out, np.degrees(np.arccos(np.clip(cos, -1, 1))))
    return out


def test_no_flipped_triangles_at_default_settings(corpus):
    V, F, labels, s = make(corpus)
    s.set_params(exaggeration=1.0)
    P = s.update().astype(np.float64)
    flipped = np.sum(face_normals(V, F) * face_normals(P, F), axis=1) < 0
    # Slivers (a corner under 5 degrees, as the noisy centroid splits of a scan make) can flip
    # under any smooth deformation; well-shaped triangles must not, and slivers only rarely.
    well_shaped = min_angles(V, F) >= 5.0
    # With the anchor correction a small triangle can fold where the coarse anchors crowd, and
    # unfold() scales the correction there; on this code none flips on any of the four meshes
    # (nor any needle), and the bound leaves one for a compiler's rounding (the sanitizer build).
    assert flipped[well_shaped].sum() <= 1
    # Needles (under 1 degree) are left to fold: the anchor correction's gradient flips a few
    # more of them than a rigid transfer did (3e-4 of the faces, these scans' centroid splits).
    assert flipped.sum() <= 3e-4 * len(F)


def test_scale_invariance(head_scan):
    V, F, lm = head_scan
    labels = lanteri.segment_vsa(V, F, regions=24)
    outputs = []
    for scale in (1e-3, 1.0, 1e3):
        s = lanteri.Stylizer(V * scale, F, labels, lm)
        s.set_params(exaggeration=1.6, planarize=0.3)
        outputs.append(np.array(s.update(), dtype=np.float64) / scale)
    diag = np.linalg.norm(V.max(0) - V.min(0))
    assert np.abs(outputs[0] - outputs[1]).max() < 1e-4 * diag
    assert np.abs(outputs[2] - outputs[1]).max() < 1e-4 * diag


def lanteri_changes(V, F, labels, lm, on: bool):
    s = lanteri.Stylizer(V, F, labels, lm)
    s.set_params(exaggeration=2.3, lanteri=on)
    P = np.array(s.update(), dtype=np.float64)
    return np.array(s.measure_changes(P)), s


def test_lanteri_constraints_keep_the_measurements(head_scan):
    V, F, lm = head_scan
    labels = lanteri.segment_vsa(V, F, regions=24)
    on, s = lanteri_changes(V, F, labels, lm, True)
    off, _ = lanteri_changes(V, F, labels, lm, False)
    assert len(s.measures) == 9
    table = "\n".join(f"{m:55s} on {a:6.2%} off {b:6.2%}" for m, a, b in zip(s.measures, on, off))
    assert on.max() <= 0.01, table
    # Without them the face drifts clearly more (the paper's Figure 9).
    assert off.max() > 2 * on.max() and off.mean() > 2 * on.mean(), table


def test_one_border_moves_mostly_its_neighbourhood(head_scan):
    V, F, lm = head_scan
    labels = lanteri.segment_vsa(V, F, regions=24)
    s = lanteri.Stylizer(V, F, labels, lm)
    s.set_params(exaggeration=1.0)
    base = np.array(s.update(), dtype=np.float64)
    a = s.abstraction
    # The longest region/region border.
    p = int(np.argmax(a.border_lengths))
    i, j = a.adjacency[p]
    s.set_border(int(i), int(j), exaggeration=3.0)
    moved = np.linalg.norm(np.array(s.update(), dtype=np.float64) - base, axis=1)
    vertex_region = np.full(len(V), -1)
    vertex_region[F.ravel()] = np.repeat(a.labels, 3)
    near = np.isin(vertex_region, [i, j]) | np.isin(
        vertex_region, a.adjacency[(a.adjacency == i).any(1) | (a.adjacency == j).any(1)].ravel()
    )
    # Most of the motion is in the two regions and their neighbours, and the far field barely moves.
    share = moved[near].sum() / moved.sum()
    assert share > 0.6, share
    assert np.median(moved[~near]) < 0.25 * np.median(moved[np.isin(vertex_region, [i, j])])


def test_transfer_only_changes_do_not_resolve(builtin_head):
    V, F, labels, s = make(builtin_head, landmarks=False)
    s.set_params(exaggeration=1.0)
    s.update()
    assert s.timings["solved"]
    s.set_params(planarize=0.4)
    s.update()
    assert not s.timings["solved"]
    s.set_params(smoothing=2.0)
    s.update()
    assert not s.timings["solved"]
    s.set_border(*map(int, s.abstraction.adjacency[0]), smoothing=0.5)
    s.update()
    assert not s.timings["solved"]
    s.set_params(exaggeration=1.2)
    s.update()
    assert s.timings["solved"]


def test_a_drag_solves_a_few_steps_and_the_rest_finishes_it(head_scan):
    """update(interactive=True), a slider being dragged: each solve stops after a few steps (the
    update's main solve and at most two re-solves after unfolding), the warm starts carry it on
    from update to update, and the next plain update finishes it where a solve from rest ends."""
    V, F, lm = head_scan
    labels = lanteri.segment_vsa(V, F, regions=24)
    diagonal = float(np.linalg.norm(np.ptp(V, axis=0)))
    cap = lanteri.Stylizer.INTERACTIVE_ITERATIONS
    ends = {}
    for interactive in (True, False):
        s = lanteri.Stylizer(V, F, labels, lm)
        s.set_params(exaggeration=1.0)
        s.update()
        stopped_short = False
        for mu in np.linspace(0.05, 0.5, 10):  # a Flatten drag: each step re-solves (Lanteri)
            s.set_params(planarize=float(mu))
            s.update(interactive)
            assert s.timings["solved"]
            if interactive:
                assert s.last_solve["iterations"] <= 3 * cap
                stopped_short |= not s.settled
            else:
                assert s.settled
        last_frame = np.array(s.update(interactive), dtype=np.float64)
        assert not s.timings["solved"] or interactive
        if interactive:
            assert stopped_short  # the cap did stop a solve: this drag tests something
            P = np.array(s.update(), dtype=np.float64)  # the slider rests
            assert s.timings["solved"] and s.settled
            s.update()
            assert not s.timings["solved"]  # settled: nothing left to finish
            ends["drag"] = last_frame
        else:
            P = last_frame
        ends[interactive] = P
    # The same settings solved from rest, in one update.
    s = lanteri.Stylizer(V, F, labels, lm)
    s.set_params(exaggeration=1.0, planarize=0.5)
    direct = np.array(s.update(), dtype=np.float64)
    # The last drag frame is already close to it (0.64 % of the diagonal, a temple region whose
    # capped solves lag; 0.56 % when folds the reliefs left scaled their regions' whole
    # correction), and the finished drag and the plain path end where it does (0.0002 and 0.16 %):
    # a drag's finish converges as a solve from rest does, and the unfolding relieves a face by a
    # share that grows continuously as it shrinks (Stylizer::kKeptArea), and patches it by an
    # amount that does (FoldRelief::patch), so paths that step differently unfold alike.
    # (Relieving to 0.8 of the share at which a face unfolds, the finished drag ended 0.57 %
    # away.) The plain path's figure is the least steady: with the chin_tip on the next vertices
    # of the chin's profile, a few mm apart, it ends 0.05-0.16 % away (0.16 at this head's
    # pogonion; a 0.7 mm difference at one mouth corner, where the plain path's energy is lower).
    assert np.abs(ends["drag"] - direct).max() < 7e-3 * diagonal
    assert np.abs(ends[True] - direct).max() < 1e-3 * diagonal
    assert np.abs(ends[False] - direct).max() < 2.5e-3 * diagonal


def test_smoothing_after_planarizing_keeps_the_reliefs_and_the_solve():
    """A smoothing change only re-blends: after bench/bench_pipeline.py's sequence on its 30k head
    (exaggeration updates, an exaggeration and a Flatten drag, then planarization updates), the
    reliefs' shares hold the folds the last solves made, so small smoothing steps find few new
    ones and seldom re-solve (none of the four here). An update that re-solved once after its
    reliefs and left what that solve folded to the patches (2026-12-25, not kept) made each of
    these steps find those folds again and re-solve: 12-40 ms each instead of 3."""
    V, F, lm = shared_or_skip(meshgen.head_scan, 30000, seed=0)
    s = lanteri.Stylizer(V, F, lanteri.segment_vsa(V, F, regions=24), lm)
    for w in (1.0, 1.2, 0.9):
        s.set_params(exaggeration=w)
        s.update()
    for i in range(10):
        s.set_params(exaggeration=1.0 + 0.2 * np.sin(i))
        s.update()
    for change in ({"exaggeration": lambda i: 1.0 + 0.2 * np.sin(i)},
                   {"planarize": lambda i: 0.1 + 0.02 * i}):
        (name, value), = change.items()
        for i in range(10):
            s.set_params(**{name: float(value(i))})
            s.update(interactive=True)
        s.update()
    s.set_params(planarize=0.0)
    s.update()
    for i in range(5):
        s.set_params(planarize=0.1 + 0.02 * i)
        s.update()
    resolves = 0
    for i in range(1, 5):
        s.set_params(smoothing=1.0 + 0.05 * i)
        s.update()
        resolves += s.timings["solved"]
    assert resolves <= 1


def test_a_drags_frames_re_solve_only_where_the_landmarks_shares_move():
    """A drag's frame solves with the correction's shares at the landmarks as the last frame left
    them, and re-solves after a relief only where one moved by more than 0.02
    (Stylizer::kShareTolerance). On bench/bench_look.py's first head (30k), an exaggeration drag
    from 1 to 2.5 in 30 frames re-solves 4 times in all; when every frame took the whole
    correction and its reliefs scaled it back (until 2026-12-25), 11 times, once a frame from
    lambda_d 2. The Lanteri measurements hold in every frame, and the finish lands where a solve
    from rest does."""
    V, F, lm = shared_or_skip(meshgen.head_scan, 30000, seed=0)
    labels = lanteri.segment_vsa(V, F, regions=24)
    diagonal = float(np.linalg.norm(np.ptp(V, axis=0)))
    s = lanteri.Stylizer(V, F, labels, lm)
    s.set_params(exaggeration=1.0)
    s.update()
    resolves, lanteri_most = 0, 0.0
    for x in np.linspace(1.0, 2.5, 31)[1:]:
        s.set_params(exaggeration=float(x))
        P = s.update(interactive=True).astype(np.float64)
        resolves += s.timings["resolves"]
        lanteri_most = max(lanteri_most, max(s.measure_changes(P)))
    assert resolves <= 6, resolves
    assert lanteri_most < 5e-3, lanteri_most
    finished = s.update().astype(np.float64)
    direct = lanteri.Stylizer(V, F, labels, lm)
    direct.set_params(exaggeration=2.5)
    assert np.abs(finished - direct.update()).max() < 1e-3 * diagonal


def test_a_plain_update_re_solves_only_where_the_landmarks_shares_move():
    """A plain update re-solves after a relief only where a landmark's share of the correction
    moved by more than 0.005 from the one its solve took (Stylizer::kSettledShareTolerance). On
    bench/bench_look.py's first head at 375k, twelve exaggeration updates around lambda_d 1
    re-solve 12 times, once each after the first relief; when any change re-solved (until
    2026-12-25), 28 times, the later re-solves for shares that had moved by 0.0004-0.003. The
    Lanteri measurements hold as they did (0.11 % at worst either way)."""
    V, F, lm = shared_or_skip(meshgen.head_scan, 375000, seed=0)
    s = lanteri.Stylizer(V, F, lanteri.segment_vsa(V, F, regions=24), lm)
    for warm in (1.0, 1.2, 0.9):
        s.set_params(exaggeration=warm)
        s.update()
    resolves, lanteri_most = 0, 0.0
    for i in range(12):
        s.set_params(exaggeration=1.0 + 0.2 * np.sin(i))
        P = s.update().astype(np.float64)
        resolves += s.timings["resolves"]
        lanteri_most = max(lanteri_most, max(s.measure_changes(P)))
    assert resolves <= 16, resolves
    assert lanteri_most < 2e-3, lanteri_most


def test_lanteri_constraints_see_planarization(head_scan):
    """T(p) includes T^p(mu) (Eq. 3, 11): with landmarks, planarizing re-solves and the
    measurements stay closer than with the constraints off."""
    V, F, lm = head_scan
    labels = lanteri.segment_vsa(V, F, regions=24)
    changes = {}
    for on in (True, False):
        s = lanteri.Stylizer(V, F, labels, lm)
        s.set_params(exaggeration=1.0, lanteri=on)
        s.update()
        s.set_params(planarize=0.5)
        P = np.array(s.update(), dtype=np.float64)
        assert s.timings["solved"] == on
        changes[on] = np.array(s.measure_changes(P))
    # Flattening moves a nose tip toward its plane, which no rigid region motion fully undoes,
    # but the constraints take a third or more off the drift.
    assert changes[True].max() < 0.75 * changes[False].max(), changes
    assert changes[True].mean() < 0.75 * changes[False].mean(), changes


def test_one_border_smoothing_touches_two_regions(builtin_head):
    V, F, labels, s = make(builtin_head)
    s.update()
    i, j = s.abstraction.adjacency[0]
    before = np.array(s.smoothing_field)
    s.set_border(int(i), int(j), smoothing=3.0)
    s.update()
    assert s.timings["smoothing_regions"] == 2
    after = np.array(s.smoothing_field)
    changed = np.flatnonzero(np.abs(after - before) > 1e-6)
    assert len(changed) > 0
    vertex_regions = [set() for _ in range(len(V))]
    for f, r in enumerate(s.abstraction.labels):
        for v in F[f]:
            vertex_regions[v].add(int(r))
    assert all(vertex_regions[v] & {int(i), int(j)} for v in changed)


def test_smoothing_changes_the_blend_not_the_planes(builtin_head):
    V, F, labels, s = make(builtin_head)
    s.set_params(exaggeration=1.6, smoothing=0.0)
    sharp = np.array(s.update())
    normals = np.array(s.region_normals_current)
    s.set_params(smoothing=3.0)
    smooth = np.array(s.update())
    assert np.allclose(normals, np.array(s.region_normals_current))
    assert np.abs(sharp - smooth).max() > 1e-4 * np.linalg.norm(V.max(0) - V.min(0))


def test_per_region_planarize_overrides_global(builtin_head):
    V, F, labels, s = make(builtin_head)
    s.set_params(exaggeration=0.0, planarize=0.0)
    base = np.array(s.update())
    s.set_region(3, planarize=1.0)
    P = np.array(s.update())
    moved = np.linalg.norm(P - base, axis=1)
    in_region = np.zeros(len(V), bool)
    in_region[F[s.abstraction.labels == 3].ravel()] = True
    assert moved[in_region].mean() > 10 * max(moved[~in_region].mean(), 1e-12)


def test_update_returns_a_read_only_view(builtin_head):
    V, F, labels, s = make(builtin_head)
    P = s.update()
    assert P.shape == V.shape and P.dtype == np.float32
    assert not P.flags.writeable
    assert np.isfinite(P).all()


def test_bad_parameters_are_refused(builtin_head):
    V, F, labels, s = make(builtin_head)
    with pytest.raises(ValueError, match="exaggeration"):
        s.set_params(exaggeration=3.5)
    with pytest.raises(ValueError, match="planarize"):
        s.set_params(planarize=-0.1)
    with pytest.raises(ValueError, match="did you mean \"exaggeration\""):
        s.set_params(exageration=1.0)
    with pytest.raises(ValueError, match="do not share a border"):
        s.set_border(0, 0, exaggeration=2.0)
    with pytest.raises(ValueError, match="no region"):
        s.set_region(999, planarize=0.5)
    with pytest.raises(ValueError, match="unknown landmark"):
        lanteri.Stylizer(V, F, labels, {"nose": 0})


def test_non_manifold_stylized_area_is_refused():
    # Three triangles on one edge.
    V = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1]], float)
    F = np.array([[0, 1, 2], [1, 0, 3], [0, 1, 4]], np.int32)
    with pytest.raises(lanteri.InputError, match="not manifold"):
        lanteri.Stylizer(V, F, np.zeros(3, np.int32))


def test_memory_per_vertex(head_scan):
    V, F, lm = head_scan
    s = lanteri.Stylizer(V, F, lanteri.segment_vsa(V, F), lm)
    assert s.memory_bytes / len(V) < 300


def icosphere():
    t = (1 + 5**0.5) / 2
    V = np.array([[-1, t, 0], [1, t, 0], [-1, -t, 0], [1, -t, 0], [0, -1, t], [0, 1, t],
                  [0, -1, -t], [0, 1, -t], [t, 0, -1], [t, 0, 1], [-t, 0, -1], [-t, 0, 1]], float)
    F = np.array([[0, 11, 5], [0, 5, 1], [0, 1, 7], [0, 7, 10], [0, 10, 11], [1, 5, 9],
                  [5, 11, 4], [11, 10, 2], [10, 7, 6], [7, 1, 8], [3, 9, 4], [3, 4, 2],
                  [3, 2, 6], [3, 6, 8], [3, 8, 9], [4, 9, 5], [2, 4, 11], [6, 2, 10],
                  [8, 6, 7], [9, 8, 1]], np.int32)
    return V / np.linalg.norm(V, axis=1, keepdims=True), F


def test_a_closed_region_on_its_own_stays_as_it_is():
    V, F = icosphere()
    s = lanteri.Stylizer(V, F, np.zeros(len(F), np.int32))
    assert any("no border" in w for w in s.warnings)
    s.set_params(exaggeration=2.0, planarize=1.0)
    assert np.abs(s.update() - V).max() < 1e-6


def test_a_region_without_area_is_left_alone():
    V = np.array([[0, 0, 0], [1, 0, 0], [2, 0, 0], [1, 1, 0], [3, 0, 0]], float)
    F = np.array([[0, 1, 3], [1, 2, 3], [1, 4, 2]], np.int32)  # face 2 is a segment
    s = lanteri.Stylizer(V, F, [0, 0, 1])
    assert any("no area" in w for w in s.warnings)
    s.set_params(exaggeration=2.0, planarize=0.5)
    assert np.isfinite(s.update()).all()


def test_label_ids_must_fit():
    V, F = icosphere()
    labels = np.zeros(len(F), np.int32)
    labels[0] = 70000
    with pytest.raises(lanteri.InputError, match="too large"):
        lanteri.Stylizer(V, F, labels)


def test_bad_border_values_and_positions(builtin_head):
    V, F, labels, s = make(builtin_head)
    i, j = map(int, s.abstraction.adjacency[0])
    with pytest.raises(ValueError, match="finite"):
        s.set_border(i, j, exaggeration=float("inf"))
    with pytest.raises(ValueError, match="positions"):
        s.measure_changes(V[:5])
    face = int(np.flatnonzero((F == 0).any(1))[0])
    with pytest.raises(ValueError, match="barycentric"):
        lanteri.Stylizer(V, F, labels, {"nose_tip": (face, [0.5, 0.5, 0.5])})
    s2 = lanteri.Stylizer(V, F, labels, {"nose_tip": (face, [0.2, 0.3, 0.5])})
    assert s2.measures == ["nose_tip (position)"]


def test_setup_reports_progress_and_cancels(builtin_head):
    V, F, landmarks = builtin_head
    labels = lanteri.segment_vsa(V, F, 24)
    seen = []
    s = lanteri.Stylizer(V, F, labels, landmarks,
                         progress=lambda f, stage: seen.append((f, stage)) or True)
    fractions = [f for f, _ in seen]
    assert fractions[0] == 0 and fractions[-1] == 1 and np.all(np.diff(fractions) >= 0)
    assert "diffusing the skinning weights" in {stage for _, stage in seen}
    unwatched = lanteri.Stylizer(V, F, labels, landmarks)
    assert np.array_equal(s.update(), unwatched.update())  # watching changes nothing

    with pytest.raises(lanteri.Cancelled):
        lanteri.Stylizer(V, F, labels, landmarks, progress=lambda f, stage: f < 0.5)

    def broken(f, stage):  # an error in the callback, raised from inside a parallel stage
        if f > 0.3:
            raise KeyError("from the callback")
        return True

    with pytest.raises(KeyError, match="from the callback"):
        lanteri.Stylizer(V, F, labels, landmarks, progress=broken)
    with pytest.raises(ValueError, match="progress must be a function"):
        lanteri.Stylizer(V, F, labels, landmarks, progress=0.5)


def test_cancelling_from_another_thread_stops_the_setup_soon():
    """What Esc does in Blender: the worker's set-up ends within a fraction of its length."""
    V, F, landmarks = lanteri.builtin_head(6)
    labels = lanteri.segment_vsa(V, F, 24)
    t = time.perf_counter()
    lanteri.Stylizer(V, F, labels, landmarks)
    full = time.perf_counter() - t
    stop = threading.Event()
    outcome = {}

    def work():
        try:
            lanteri.Stylizer(V, F, labels, landmarks, progress=lambda f, stage: not stop.is_set())
        except lanteri.Cancelled:
            outcome["ended"] = time.perf_counter()

    worker = threading.Thread(target=work)
    worker.start()
    time.sleep(0.3 * full)
    stop.set()
    asked = time.perf_counter()
    worker.join(timeout=60)
    assert "ended" in outcome, "the set-up was not cancelled"
    assert outcome["ended"] - asked < 0.5 * full, (outcome["ended"] - asked, full)


def dense_plane_opening(V, P, F, labels, pairs) -> float:
    """Mean |change| (degrees) of the angle between adjacent regions' planes refitted on the
    dense mesh (area-weighted normals), from V to P."""
    K = labels.max() + 1

    def angles(X):
        n = look_figures.region_planes(X, F, labels, K)
        return look_figures.angle(n[pairs[:, 0]], n[pairs[:, 1]])
    return float(np.mean(np.abs(angles(P.astype(np.float64)) - angles(V))))


def test_the_exaggeration_reads_the_same_at_a_finer_resolution():
    # One head at 30k and 120k vertices: the sliver guard once measured the dense border, whose
    # length grows with the resolution, and a finer scan came out 0.67x as exaggerated.
    openings = []
    for n in (30000, 120000):
        V, F, lm = shared_or_skip(meshgen.head_scan, n, seed=0)
        labels = np.asarray(lanteri.segment_vsa(V, F, regions=24))
        s = lanteri.Stylizer(V, F, labels, lm)
        s.set_params(exaggeration=1.0)
        P = s.update()
        openings.append(dense_plane_opening(V, P, F, labels, s.abstraction.adjacency[:, :2]))
    assert 0.75 < openings[1] / openings[0] < 1.33, openings


def look_table_rows(V, F, labels, lm):
    """bench/bench_look.py's pass over one head: for each lambda_d of its table in turn, on one
    Stylizer, (lambda_d, the output, its look figures, a function giving its transfer figures)."""
    s = lanteri.Stylizer(V, F, labels, lm)
    abstract_labels = np.asarray(s.abstraction.labels)
    K = s.abstraction.region_count
    for lam in look_figures.EXAGGERATIONS:
        s.set_params(exaggeration=lam)
        P = s.update().astype(np.float64)
        figures = look_figures.look_figures(s, V, F, abstract_labels, K, P)
        transfer = lambda P=P: look_figures.transfer_figures(s, V, F, abstract_labels, K, P)  # noqa: E731
        yield lam, P, figures, transfer


def test_the_look_table_holds_on_the_first_head():
    """Issue 8's table on bench/bench_look.py's first head (ICT identity 0, 30k, cm, 24 VSA regions,
    chord 0.2, its exact landmarks, Lanteri on): lambda_d 0 gives the scan back, 1 opens the
    planes 1.5-2.5 degrees and moves the head 1-1.5 % of its diagonal, 2.3 5-8 degrees and 3-5 %,
    2.9 under 8 %, the Lanteri measurements within 0.5 / 1 / 1.5 %, no well-shaped triangle flips.
    The table is read on one head's variants (README, "The look, measured"); other identities
    open more (the conftest's head_scan, identity 3, opens 3.4 degrees at 1)."""
    V, F, lm = shared_or_skip(meshgen.head_scan, 30000, seed=0)
    labels = np.asarray(lanteri.segment_vsa(V, F, regions=24, seed=0))
    for lam, P, figures, transfer_figures in look_table_rows(V, F, labels, lm):
        (open_lo, open_hi), (move_lo, move_hi), lanteri_most = look_figures.TARGETS[lam]
        # Regression figures: 0 / 2.21 / 5.41 / 8.55 degrees, 0 / 1.30 / 3.29 / 4.08 %, Lanteri
        # 0 / 0.14 / 0.36 / 0.46 %, no flips.
        if lam == 0.0:  # the scan back, to the output's float32
            assert np.array_equal(P, V.astype(np.float32).astype(np.float64))
            continue
        assert open_lo <= figures["planes_open_deg"] <= open_hi, (lam, figures)
        assert move_lo <= figures["max_displacement_pct"] <= move_hi, (lam, figures)
        assert figures["lanteri_pct"] <= lanteri_most, (lam, figures)
        assert figures["flips"] == 0, (lam, figures)
        if lam == 2.3:
            # The transfer (issue 8, item 2), where this head meets it: the refitted planes turn
            # with the coarse ones on the whole (area-weighted 1.00), and the output lands within
            # 20 % of every moving anchor's coarse motion (0 of 57 over). Their least region
            # (0.60) is short of 0.85: README, "The look, measured".
            transfer = transfer_figures()
            assert 0.85 <= transfer["rotation_ratio_mean"] <= 1.15, transfer
            assert transfer["anchors_over_20pct"] == 0, transfer


def test_the_scans_noise_triangles_do_not_flip_on_the_templates_planes():
    """The unfolding watches the triangles of a scan's noise that face against the surface too: on
    bench/bench_look.py's first head on the face template's planes, lambda_d 1 / 2.3 / 2.9 flip no
    well-shaped triangle (three of those flipped at 2.9 while they were left unwatched)."""
    V, F, lm = shared_or_skip(meshgen.head_scan, 30000, seed=0)
    labels = np.asarray(lanteri.fit_template(V, F, up="y", forward="z").labels)
    for lam, _, figures, _ in look_table_rows(V, F, labels, lm):
        assert figures["flips"] == 0, (lam, figures)


def anchor_errors(s, V, P):
    """|output - coarse motion| / |coarse motion| at the anchors that move at least a tenth of
    the most (from the rest state, which the transfer maps from)."""
    anchors = np.asarray(s.abstraction.anchors)
    coarse = np.asarray(s.anchors_current) - np.asarray(s.anchors_rest)
    moved = np.linalg.norm(coarse, axis=1)
    big = moved >= 0.1 * moved.max()
    return np.linalg.norm(P[anchors] - V[anchors] - coarse, axis=1)[big] / moved[big]


def test_strong_exaggeration_keeps_the_anchors_and_folds_little(head_scan):
    V, F, lm = head_scan
    labels = np.asarray(lanteri.segment_vsa(V, F, regions=24))
    s = lanteri.Stylizer(V, F, labels, lm)
    s.set_params(exaggeration=2.3)
    P = s.update().astype(np.float64)
    # The unfolding lowers the correction around the folding faces alone, and every region
    # blended in at an anchor is held there, so the output at the anchors follows the coarse
    # solution.
    error = anchor_errors(s, V, P)
    # Regression figures on this head (seed 3): median 0.0009, 90th percentile 0.045 (0.014 /
    # 0.15 while each correction was held at its own region's borders alone; 0.02 / 0.21 before
    # the coarse mesh's fold guards; 0.21 / 0.48 while a fold scaled its regions' whole
    # correction, and the sliver guard scaled theirs); no well-shaped triangle flipped (README,
    # "The look, measured").
    assert np.median(error) < 0.01, np.median(error)
    assert np.percentile(error, 90) < 0.1, np.percentile(error, 90)
    flipped = np.sum(face_normals(V, F) * face_normals(P, F), axis=1) < 0
    assert flipped[min_angles(V, F) >= 5.0].sum() <= 2


def test_a_wide_blend_still_lands_on_the_anchors(head_scan):
    """At twice the default smoothing, regions reach anchors two borders away; their corrections
    are held at those borders too (transfer/anchor_correction.h, kHoldWeight), so the output
    still follows the coarse anchors."""
    V, F, lm = head_scan
    labels = np.asarray(lanteri.segment_vsa(V, F, regions=24))
    s = lanteri.Stylizer(V, F, labels, lm)
    s.set_params(exaggeration=2.3, smoothing=2.0)
    error = anchor_errors(s, V, s.update().astype(np.float64))
    # Regression figures (seed 3): median 0.027, 90th percentile 0.12, 5 of 60 anchors over 0.2;
    # held at their own region's borders alone, 0.096 / 0.36 and 16 of 60.
    assert np.median(error) < 0.06, np.median(error)
    assert np.percentile(error, 90) < 0.2, np.percentile(error, 90)


def test_a_planar_study_folds_little(head_scan):
    """Flattened nearly flat (the planar-study preset), the correction folds many small triangles;
    what the reliefs leave folded takes a harmonic patch of the output's displacement
    (FoldRelief::patch), so few well-shaped triangles flip."""
    V, F, lm = head_scan
    look = lanteri.preset("planar-study")
    s = lanteri.Stylizer(V, F, lanteri.segment_vsa(V, F, regions=24), lm)
    s.set_params(**{k: look[k] for k in ("exaggeration", "planarize", "smoothing")})
    P = s.update().astype(np.float64)
    flipped = np.sum(face_normals(V, F) * face_normals(P, F), axis=1) < 0
    # Regression figure (seed 3): 43, on the nose and at the mouth corner; 163 while the passes
    # after the third scaled the folds' regions' whole correction instead.
    assert flipped[min_angles(V, F) >= 5.0].sum() <= 80
    assert s.timings["patch_passes"] > 0



def test_the_coarse_mesh_does_not_fold_at_the_sliders_end(head_scan):
    """The fold guards (stylization/coarse_solve.h): at lambda_d 2.9 no coarse triangle keeps
    under half its area, nor does a short coarse edge turn over. Without them, on this head, a
    coarse triangle flipped (-1.15 of its area) and a short edge's ends moved 1.66 of its length
    apart (0.47 and 0.52 with them)."""
    V, F, lm = head_scan
    s = lanteri.Stylizer(V, F, lanteri.segment_vsa(V, F, regions=24), lm)
    s.set_params(exaggeration=2.9)
    s.update()
    rest, now = np.asarray(s.abstraction.anchor_positions), np.asarray(s.anchors_current)
    T = np.asarray(s.abstraction.coarse_triangles)
    def doubled_areas(X):
        return np.cross(X[T[:, 1]] - X[T[:, 0]], X[T[:, 2]] - X[T[:, 0]])
    kept = np.sum(doubled_areas(rest) * doubled_areas(now), 1) / np.sum(doubled_areas(rest) ** 2, 1)
    assert kept.min() > 0.4, kept.min()
    border = np.asarray(s.abstraction.coarse_edges)[:, :2]
    mean_edge = np.linalg.norm(rest[border[:, 0]] - rest[border[:, 1]], axis=1).mean()
    edges = np.unique(np.sort(np.concatenate([border] + [T[:, [k, (k + 1) % 3]] for k in range(3)]),
                              axis=1), axis=0)
    length = np.linalg.norm(rest[edges[:, 0]] - rest[edges[:, 1]], axis=1)
    short = edges[length < 0.3 * mean_edge]
    assert len(short) >= 10  # this head has 33
    moved = (np.linalg.norm((now - rest)[short[:, 0]] - (now - rest)[short[:, 1]], axis=1)
             / length[length < 0.3 * mean_edge])
    assert moved.max() < 0.65, moved.max()


def cotangent_laplacian(V, F, D):
    """Each row of D less its neighbours' (cotangent weights, per unit of the vertex's
    barycentric area) times the mean vertex area: a length, and the same for a smooth field on
    small triangles as on large ones."""
    around = np.zeros_like(D)
    area = np.zeros(len(V))
    doubled = np.linalg.norm(np.cross(V[F[:, 1]] - V[F[:, 0]], V[F[:, 2]] - V[F[:, 0]]), axis=1)
    for k in range(3):
        i, j, o = F[:, k], F[:, (k + 1) % 3], F[:, (k + 2) % 3]
        a, b = V[i] - V[o], V[j] - V[o]
        w = np.clip(0.5 * np.einsum("ij,ij->i", a, b)
                    / np.maximum(np.linalg.norm(np.cross(a, b), axis=1), 1e-300), -1e3, 1e3)
        np.add.at(around, i, w[:, None] * (D[i] - D[j]))
        np.add.at(around, j, w[:, None] * (D[j] - D[i]))
        np.add.at(area, F[:, k], doubled / 6)
    return around / np.maximum(area, 1e-300)[:, None] * area.mean()


def plane_interior(F, labels, n_vertices):
    """Vertices whose faces all lie in one plane (label >= 0)."""
    low, high = np.full(n_vertices, 1 << 30), np.full(n_vertices, -(1 << 30))
    for k in range(3):
        np.minimum.at(low, F[:, k], labels)
        np.maximum.at(high, F[:, k], labels)
    return (low == high) & (low >= 0)


def test_the_sculpted_bust_has_no_dimples_inside_its_planes():
    """The main job (the built-in bust, the face template, `sculpted`): inside each plane the
    displacement stays smooth. With four anchor-correction weights per vertex, dimples showed
    where a fifth anchor took over (forehead, cheeks in the renders): the 99.9th percentile of the
    displacement's cotangent Laplacian over the planes' interior vertices, in units of the
    diagonal, was 4.9e-3 with four and 3.1e-3 with five (2.2e-3 now; 5.6e-3 and 4.25e-3 while
    the skinning weights were Jacobi-smoothed and the blend cut its fifth region plainly). The
    look's eye-socket borders name template planes, so the Stylizer needs the region names, as
    the main job's has (without them they were skipped here). A uniform Laplacian,
    which this test measured first, also grows where a smooth field meets triangles of uneven
    size: it read the metric weights' wider blends on the bust's small triangles as 1.49e-3
    against 1.06e-3."""
    V, F, _ = lanteri.builtin_head()
    fit = lanteri.fit_template(V, F)
    labels = np.asarray(fit.labels)
    landmarks = {l.name: (l.face, np.asarray(l.barycentric)) for l in fit.landmarks}
    s = lanteri.Stylizer(V, F, labels, landmarks, region_names=fit.region_names)
    assert s.apply_look(lanteri.preset("sculpted")) == 0  # its eye-socket borders apply, as there
    D = np.array(s.update(), dtype=np.float64) - V
    roughness = np.linalg.norm(cotangent_laplacian(V, F, D), axis=1)
    inside = plane_interior(F, labels, len(V))
    assert inside.sum() > 5000
    diagonal = np.linalg.norm(V.max(0) - V.min(0))
    assert np.percentile(roughness[inside], 99.9) <= 4.0e-3 * diagonal

