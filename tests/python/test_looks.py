"""Looks: one table of controls, one format, one validation, shared by the CLI and Python."""

from __future__ import annotations

import json
import math
import subprocess
from pathlib import Path

import numpy as np
import pytest

import lanteri
from lanteri import looks

ROOT = Path(__file__).resolve().parents[2]
CLI = ROOT / "build" / "cli" / "lanteri"
needs_cli = pytest.mark.skipif(not CLI.exists(), reason="build/cli/lanteri is not built")
GLOBALS = ("exaggeration", "planarity", "area", "edge", "vertex", "normal", "lanteri_weight",
           "planarize", "smoothing", "lanteri")


def cli(*args, code=0):
    p = subprocess.run([str(CLI), *map(str, args)], capture_output=True, text=True, timeout=300)
    assert p.returncode == code, f"lanteri {' '.join(map(str, args))} -> {p.returncode}: {p.stderr}"
    return p


@pytest.fixture(scope="module")
def head(tmp_path_factory):
    """The built-in head (5 subdivisions), its VSA labels and the labels file the CLI reads."""
    V, F, landmarks = lanteri.builtin_head(5)
    labels = lanteri.segment_vsa(V, F, regions=24)
    path = tmp_path_factory.mktemp("head") / "labels.json"
    path.write_text(json.dumps({"labels": labels.tolist()}))
    return V, F, landmarks, labels, path


@pytest.fixture(scope="module")
def head_border(head):
    V, F, _, labels, _ = head
    i, j = lanteri.abstract(V, F, labels).adjacency[0][:2]
    return int(i), int(j)


def a_border(stylizer):
    i, j = stylizer.abstraction.adjacency[0][:2]
    return int(i), int(j)


def test_controls_table():
    assert tuple(c.name for c in lanteri.CONTROLS) == GLOBALS
    by_name = {c.name: c for c in lanteri.CONTROLS}
    assert by_name["vertex"].label == "Stiffness" and by_name["vertex"].min == 0.01
    assert by_name["exaggeration"].max_open and by_name["exaggeration"].range_text == "[0, 3)"
    assert by_name["lanteri"].kind == "bool" and by_name["lanteri"].default is True
    for c in lanteri.CONTROLS + lanteri.BORDER_CONTROLS + lanteri.REGION_CONTROLS:
        assert c.label and c.tooltip.endswith(f"({c.symbol})"), c
        assert c.kind == "bool" or c.allows(c.default), c
    # The defaults are what an empty look and a fresh Stylizer hold.
    defaults = {c.name: c.default for c in lanteri.CONTROLS}
    assert {k: v for k, v in lanteri.load_look({}).items() if k in GLOBALS} == defaults


def test_stylizer_starts_at_the_table_defaults(head):
    V, F, _, labels, _ = head
    s = lanteri.Stylizer(V, F, labels)
    assert s.params == {c.name: c.default for c in lanteri.CONTROLS}


@needs_cli
def test_a_cli_look_round_trips_through_python(tmp_path, head, head_border):
    *_, labels_path = head
    saved = tmp_path / "cli.json"
    cli("stylize", "builtin:head:4", "--preset", "sculpted", "--exaggeration", 1.3,
        "-o", tmp_path / "out.ply", "--save-params", saved)
    on_disk = json.loads(saved.read_text())
    assert set(GLOBALS) <= set(on_disk)  # planarity, area, edge, normal included
    assert on_disk["exaggeration"] == 1.3
    assert on_disk["planarize"] == lanteri.preset("sculpted")["planarize"]
    look = lanteri.load_look(saved)
    assert look == on_disk
    again = tmp_path / "python.json"
    lanteri.save_look(again, look)
    assert again.read_text() == saved.read_text()
    # A look with per-border and per-region values, through the CLI and back.
    look["vertex"], look["normal"], look["lanteri"] = 30.0, 2.0, False
    look["borders"] = [{"regions": list(head_border), "exaggeration": 2.5, "smoothing": 0.5}]
    look["regions"] = [{"region": 2, "planarize": 0.75}]
    lanteri.save_look(again, look)
    cli("stylize", "builtin:head:5", "--labels", labels_path, "--params", again,
        "-o", tmp_path / "out.ply", "--save-params", saved)
    assert lanteri.load_look(saved) == look


@needs_cli
@pytest.mark.parametrize("name", ["caricature", "planar-study"])
def test_a_preset_is_the_same_through_the_cli_and_python(tmp_path, head, name):
    V, F, landmarks, labels, labels_path = head
    out = tmp_path / "out.ply"
    cli("stylize", "builtin:head:5", "--labels", labels_path, "--preset", name, "-o", out)
    from_cli, _ = lanteri.load_mesh(out)
    s = lanteri.Stylizer(V, F, labels, landmarks)
    s.apply_look(lanteri.preset(name))
    from_python = np.array(s.update())
    assert np.abs(from_python - from_cli).max() <= 1e-6 * np.abs(V).max()
    assert np.abs(from_python - V).max() > 1e-3 * np.abs(V).max()  # the preset did something


def test_a_malformed_look_never_half_applies(head):
    V, F, _, labels, _ = head
    s = lanteri.Stylizer(V, F, labels)
    i, j = a_border(s)
    s.set_params(exaggeration=1.5, planarize=0.2)
    s.set_border(i, j, exaggeration=2.0)
    s.set_region(0, planarize=0.5)
    before = np.array(s.update())
    params = s.params
    bad_looks = [
        {"exaggeration": 0.5, "borders": [{"regions": [i, j], "exaggeration": 1e300}]},
        {"exaggeration": 0.5, "borders": [{"regions": [i, j], "exaggeration": -5}]},
        {"exaggeration": 0.5, "regions": [{"region": 0, "planarize": math.nan}]},
        {"exaggeration": 0.5, "borders": [{"regions": [0, 0], "exaggeration": 2.0}]},
        {"exaggeration": 0.5, "regions": [{"region": 999, "planarize": 0.1}]},
        {"exaggeration": 0.5, "vertex": -1},
        {"exaggeration": 0.5, "smoothing": "1"},
        {"planarize": 0.9, "exageration": 0.5},
    ]
    for look in bad_looks:
        with pytest.raises(ValueError):
            s.apply_look(look)
        assert s.params == params
        assert np.array_equal(np.array(s.update()), before), look
    # A look from another scan can skip what this mesh lacks.
    assert s.apply_look(bad_looks[3], skip_missing=True) == 1
    assert s.params["exaggeration"] == 0.5 and s.params["planarize"] == 0.0


def test_apply_look_resets_what_it_does_not_list(head):
    V, F, _, labels, _ = head
    s = lanteri.Stylizer(V, F, labels)
    i, j = a_border(s)
    s.apply_look({"exaggeration": 1.2})
    plain = np.array(s.update())
    s.set_border(i, j, exaggeration=3.0, smoothing=0.2)
    s.set_region(1, planarize=1.0)
    changed = np.abs(np.array(s.update()) - plain).max()
    s.apply_look({"exaggeration": 1.2})
    # Back to the plain look, up to the solver's tolerance (it warm-starts from the last solve).
    back = np.abs(np.array(s.update()) - plain).max()
    assert back < 0.05 * changed, (back, changed)


def test_error_messages(tmp_path):
    cases = [
        ({"exageration": 1}, 'unknown control "exageration": did you mean "exaggeration"?'),
        ({"exaggeration": 7}, "exaggeration must be in [0, 3), got 7 (Exaggeration slider)"),
        ({"vertex": -1}, "vertex must be in [0.01, 10000], got -1 (Stiffness slider)"),
        ({"smoothing": math.inf}, "smoothing must be a finite number, got inf"),
        ({"exaggeration": math.nan}, "exaggeration must be a finite number, got nan"),
        ({"exaggeration": "2"}, 'exaggeration must be a number, got the string "2"'),
        ({"lanteri": 1}, "lanteri must be true or false, got 1"),
        ({"borders": [{"regions": [0, 1], "exaggeration": 1e300}]},
         "borders[0].exaggeration must be in [0, 10], got 1e+300 (Border Exaggeration slider)"),
        ({"borders": [{"regions": [0, 2**32]}]}, "borders[0].regions[1] must be a region id"),
        ({"regions": [{"region": 0, "planarise": 0.5}]},
         'regions[0]: unknown key "planarise": did you mean "planarize"?'),
        ({"exaggeration": np.float64(7)}, "exaggeration must be in [0, 3), got 7"),
        ({1: 2}, "a look's keys must be strings"),
        ({"exaggeration": object()}, "a look holds numbers"),
    ]
    for look, message in cases:
        with pytest.raises(lanteri.InputError) as error:
            lanteri.load_look(look)
        assert str(error.value).startswith(message), (look, str(error.value))
        assert isinstance(error.value, ValueError)
    with pytest.raises(ValueError, match='did you mean "sculpted"'):
        lanteri.preset("sculpt")
    with pytest.raises(ValueError, match="cannot open"):
        lanteri.load_look(tmp_path / "missing.json")
    (tmp_path / "nan.json").write_text(json.dumps({"exaggeration": math.nan}))
    with pytest.raises(ValueError, match="nan.json': the look is not valid JSON.*NaN"):
        lanteri.load_look(tmp_path / "nan.json")
    with pytest.raises(ValueError, match="a look is a dict or the path"):
        lanteri.load_look(42)
    with pytest.raises(ValueError):
        lanteri.save_look(tmp_path / "bad.json", {"planarize": 2})
    assert not (tmp_path / "bad.json").exists()


def test_set_params_is_checked_by_the_same_table(head):
    V, F, _, labels, _ = head
    s = lanteri.Stylizer(V, F, labels)
    with pytest.raises(ValueError, match=r"vertex must be in \[0.01, 10000\], got -1"):
        s.set_params(vertex=-1)
    with pytest.raises(ValueError, match='did you mean "smoothing"'):
        s.set_params(smoothnig=1)
    with pytest.raises(ValueError, match="unknown control \"borders\""):
        s.set_params(borders=[])
    i, j = a_border(s)
    with pytest.raises(ValueError, match="border exaggeration must be in"):
        s.set_border(i, j, exaggeration=1e300)
    with pytest.raises(ValueError, match="region planarize must be in"):
        s.set_region(0, planarize=-0.5)


def test_presets():
    names = lanteri.preset_names()
    assert {"subtle", "sculpted", "caricature", "planar-study"} <= set(names)
    for name in names:
        look = lanteri.preset(name)
        assert look["description"] and "\n" not in look["description"]
        assert set(GLOBALS) <= set(look)
        assert lanteri.load_look(look) == look


@needs_cli
def test_cli_presets_and_their_errors(tmp_path):
    listed = cli("presets").stdout.splitlines()
    assert [line.split()[0] for line in listed] == lanteri.preset_names()
    for line, name in zip(listed, lanteri.preset_names()):
        assert line.endswith(lanteri.preset(name)["description"])
    assert json.loads(cli("presets", "--json").stdout) == {
        name: lanteri.preset(name) for name in lanteri.preset_names()}
    look = tmp_path / "look.json"
    look.write_text("{}")
    p = cli("stylize", "builtin:head:4", "--preset", "subtle", "--params", look, "-o",
            tmp_path / "x.ply", code=2)
    assert "--preset and --params" in p.stderr
    p = cli("stylize", "builtin:head:4", "--preset", "sculptd", "-o", tmp_path / "x.ply", code=3)
    assert p.stderr.strip() == ('lanteri: unknown preset "sculptd": did you mean "sculpted"? '
                                "(presets: " + ", ".join(lanteri.preset_names()) + ")")
    look.write_text('{"exaggeration": 1, "borders": [{"regions": [0, 1], "exaggeration": -5}]}')
    p = cli("stylize", "builtin:head:4", "--params", look, "-o", tmp_path / "x.ply", code=3)
    assert p.stderr.count("\n") == 1 and "borders[0].exaggeration must be in [0, 10]" in p.stderr
    # A flag wins over the preset; the rest of the preset stays.
    cli("stylize", "builtin:head:4", "--preset", "sculpted", "--exaggeration", 0.5,
        "-o", tmp_path / "x.ply", "--save-params", look)
    saved = lanteri.load_look(look)
    assert saved["exaggeration"] == 0.5
    assert saved["planarize"] == lanteri.preset("sculpted")["planarize"]


def test_readme_table_is_the_control_table():
    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    assert looks.controls_markdown() in readme, (
        "README's Parameters table differs from lanteri.CONTROLS; paste "
        "lanteri.looks.controls_markdown() into it")


def test_sculpted_does_not_box_the_built_in_busts_lip():
    """The main job's look: on the built-in bust's face-template planes, `sculpted` turns the
    eye-socket planes 15 degrees or more but leaves the lips a lip. Refitted on the dense output,
    the philtrum and upper lip opened 16.5 degrees and the two lips 19.6 on the bust whose cheeks
    stood back from the nose (the lip came out as a box); now about 6 and 9."""
    V, F, _ = lanteri.builtin_head(6)
    fit = lanteri.fit_template(V, F)
    names = list(fit.region_names)
    labels = np.asarray(fit.labels)
    s = lanteri.Stylizer(V, F, labels, {lm.name: list(lm.position) for lm in fit.landmarks},
                         region_names=fit.region_names)  # as the CLI's main job does
    assert s.apply_look(lanteri.preset("sculpted")) == 0  # its named borders all apply
    out = np.asarray(s.update(), dtype=np.float64)

    def degrees(u, v):
        return math.degrees(math.acos(float(np.clip(u @ v, -1.0, 1.0))))

    def plane(P, name):  # the area-weighted normal of a plane's faces
        T = P[F[labels == names.index(name)]]
        n = np.cross(T[:, 1] - T[:, 0], T[:, 2] - T[:, 0]).sum(0)
        return n / np.linalg.norm(n)

    for a, b in (("philtrum", "upper_lip"), ("upper_lip", "lower_lip")):
        opened = degrees(plane(out, a), plane(out, b)) - degrees(plane(V, a), plane(V, b))
        assert abs(opened) < 12, (a, b, opened)
    n0, n1 = np.asarray(s.region_normals_rest), np.asarray(s.region_normals_current)
    sockets = [names.index(f"{p}_eye_socket_{side}") for p in ("upper", "lower") for side in "lr"]
    assert min(degrees(n0[r], n1[r]) for r in sockets) > 15


def test_a_look_naming_template_planes_applies_where_the_planes_are(tmp_path):
    """`sculpted` turns the brow and cheekbone planes against the eye-socket planes by name: on
    the built-in bust segmented by the template the eight borders get their scale (they open 18
    degrees against 15 with the global exaggeration alone); on a VSA cut of it they are skipped,
    with no error, and the globals still apply."""
    V, F, _ = lanteri.builtin_head(5)
    fit = lanteri.fit_template(V, F)
    names = list(fit.region_names)
    look = lanteri.preset("sculpted")
    named = [b for b in look["borders"] if isinstance(b["regions"][0], str)]
    assert len(named) == 8
    pairs = np.array([[names.index(p) for p in b["regions"]] for b in named])

    def angles(n):
        return np.degrees(np.arccos(np.clip(np.sum(n[pairs[:, 0]] * n[pairs[:, 1]], 1), -1, 1)))

    opened = {}
    for use_names in (True, False):
        s = lanteri.Stylizer(V, F, fit.labels, region_names=names if use_names else None)
        assert s.apply_look(look) == (0 if use_names else 8)
        s.update()
        opened[use_names] = np.mean(angles(np.asarray(s.region_normals_current))
                                    - angles(np.asarray(s.region_normals_rest)))
    assert opened[True] > 1.15 * opened[False] > 0, opened  # 18.4 against 14.5 degrees
    vsa = lanteri.segment_vsa(V, F, regions=16)
    s = lanteri.Stylizer(V, F, vsa)
    assert s.apply_look(look) == 8
    assert s.params["exaggeration"] == look["exaggeration"]
    # A saved look keeps the names, and a misspelt plane is refused with a suggestion.
    path = tmp_path / "named.json"
    lanteri.save_look(path, look)
    assert lanteri.load_look(path)["borders"][0]["regions"] == ["brow_l", "upper_eye_socket_l"]
    bad = dict(look, borders=[{"regions": ["brow_l", "upper_eye_sockt_l"], "exaggeration": 2}])
    with pytest.raises(ValueError, match='did you mean "upper_eye_socket_l"'):
        lanteri.load_look(bad)


def test_the_cli_carries_plane_names_from_segment_to_stylize(tmp_path):
    """The main job's two steps: `segment --method template --labels-out` writes one plane name
    per region and `stylize --labels` reads them, so `sculpted`'s named borders apply; without
    the names in the labels file they are skipped (another output)."""
    labels = tmp_path / "labels.json"
    cli("segment", "builtin:head:5", "--method", "template", "-o", tmp_path / "seg.ply",
        "--labels-out", labels)
    data = json.loads(labels.read_text())
    assert len(data["region_names"]) == data["regions"] and "brow_l" in data["region_names"]
    unnamed = tmp_path / "unnamed.json"
    unnamed.write_text(json.dumps({"labels": data["labels"]}))
    outputs = {}
    for name, path in (("named", labels), ("unnamed", unnamed)):
        out = tmp_path / f"{name}.ply"
        cli("stylize", "builtin:head:5", "--labels", path, "--preset", "sculpted", "-o", out)
        outputs[name] = np.asarray(lanteri.load_mesh(out)[0])
    V, _, _ = lanteri.builtin_head(5)
    moved = np.linalg.norm(outputs["named"] - outputs["unnamed"], axis=1).max()
    assert moved > 1e-3 * np.linalg.norm(V.max(axis=0) - V.min(axis=0))


def test_a_plane_in_two_patches_takes_its_named_look_in_both():
    """A plane the Stylizer splits into two connected patches keeps its name on both, and a look
    that names it reaches both: here the two brows share one label, `brow_l`, and a look that
    flattens `brow_l` flattens both patches and no other plane."""
    V, F, _ = lanteri.builtin_head(5)
    fit = lanteri.fit_template(V, F)
    names = list(fit.region_names)
    labels = np.asarray(fit.labels).copy()
    labels[labels == names.index("brow_r")] = names.index("brow_l")
    s = lanteri.Stylizer(V, F, labels, region_names=names)
    per_region = list(s.region_names)
    brows = [r for r, name in enumerate(per_region) if name == "brow_l"]
    assert len(brows) == 2 and "brow_r" not in per_region
    look = {"exaggeration": 0.0, "smoothing": 0.0,
            "regions": [{"region": "brow_l", "planarize": 1.0}]}
    assert s.apply_look(look) == 0
    P = np.asarray(s.update(), dtype=np.float64)
    region_of_face = np.asarray(s.abstraction.labels)

    def off_plane(X, r):  # RMS distance of the region's inner vertices to their best-fit plane
        inside = np.setdiff1d(np.unique(F[region_of_face == r]), F[region_of_face != r])
        points = X[inside] - X[inside].mean(axis=0)
        return float(np.linalg.svd(points, compute_uv=False)[-1] / np.sqrt(len(points)))

    for r in brows:
        assert off_plane(P, r) < 0.05 * off_plane(V, r), (r, off_plane(P, r), off_plane(V, r))
    for other in ("forehead", "glabella", "upper_eye_socket_l", "upper_eye_socket_r"):
        r = per_region.index(other)
        assert off_plane(P, r) > 0.9 * off_plane(V, r), other
