"""The `lanteri` command line: outputs, JSON summaries, errors, help."""

from __future__ import annotations

import json
import os
import subprocess
from pathlib import Path

import numpy as np
import pytest

import lanteri

ROOT = Path(__file__).resolve().parents[2]
CLI = Path(os.environ.get("LANTERI_CLI", ROOT / "build" / "cli" / "lanteri"))
pytestmark = pytest.mark.skipif(not CLI.exists(), reason="build/cli/lanteri is not built")


def run(*args, check=True):
    p = subprocess.run([str(CLI), *map(str, args)], capture_output=True, text=True, timeout=300)
    if check and p.returncode != 0:
        raise AssertionError(f"lanteri {' '.join(map(str, args))} -> {p.returncode}: {p.stderr}")
    return p


def read_ply_regions(path: Path):
    data = path.read_bytes()
    header, body = data.split(b"end_header\n", 1)
    lines = header.decode().splitlines()
    nv = int(next(x for x in lines if x.startswith("element vertex")).split()[-1])
    nf = int(next(x for x in lines if x.startswith("element face")).split()[-1])
    assert "property int region" in lines
    V = np.frombuffer(body[: nv * 12], dtype="<f4").reshape(nv, 3)
    faces = np.frombuffer(body[nv * 12 :], dtype=np.dtype([("n", "u1"), ("v", "<i4", 3), ("r", "<i4")]))
    assert len(faces) == nf and (faces["n"] == 3).all()
    return V, faces["v"], faces["r"]


def test_segment_builtin_head(tmp_path):
    out, labels = tmp_path / "seg.ply", tmp_path / "labels.json"
    p = run("segment", "builtin:head:5", "--regions", 16, "-o", out, "--labels-out", labels, "--json")
    summary = json.loads(p.stdout)
    assert summary["regions"] == 16 and summary["anchors"] > 16
    assert set(summary["seconds"]) >= {"load", "vsa", "abstraction", "total"}
    V, F, regions = read_ply_regions(out)
    assert len(V) == summary["vertices"] and len(F) == summary["faces"]
    j = json.loads(labels.read_text())
    assert j["regions"] == 16 and len(j["labels"]) == len(F)
    assert (np.array(j["labels"]) == regions).all()
    assert set(j["labels"]) == set(range(16))
    A = np.array(j["anchors"])
    T = np.array(j["coarse_triangles"])
    assert A.shape == (summary["anchors"], 3) and T.min() >= 0 and T.max() < len(A)
    adj = np.array(j["adjacency"])
    assert adj.shape[1] == 3 and (adj[:, 2] > 0).all()


def test_segment_file_input_matches_python(tmp_path, bunny):
    V, F = bunny
    src = tmp_path / "bunny.ply"
    lanteri.save_mesh(src, V, F)
    out = tmp_path / "out.ply"
    run("segment", src, "--regions", 24, "-o", out, "--labels-out", tmp_path / "l.json")
    labels = np.array(json.loads((tmp_path / "l.json").read_text())["labels"])
    V32 = V.astype(np.float32).astype(np.float64)  # the PLY stores float32
    assert (labels == lanteri.segment_vsa(V32, F, regions=24)).all()


def test_stylize_keeps_vertices_and_faces(tmp_path):
    seg = tmp_path / "seg.ply"
    run("segment", "builtin:head:5", "-o", seg, "--labels-out", tmp_path / "l.json")
    out = tmp_path / "out.ply"
    p = run("stylize", "builtin:head:5", "--labels", tmp_path / "l.json", "--exaggeration", 1.6, "-o", out, "--json")
    s = json.loads(p.stdout)
    assert s["solver"]["iterations"] >= 1 and s["solver"]["converged"]
    assert set(s["solver"]["terms"]) == {
        "dihedral", "stabilizer", "planarity", "area", "edge", "vertex", "normal", "lanteri",
        "flip_guard",
    }
    assert max(s["lanteri_changes"].values()) < 0.01
    V0, F0, _ = lanteri.builtin_head(5)
    data = out.read_bytes().split(b"end_header\n", 1)[1]
    V1 = np.frombuffer(data[: len(V0) * 12], "<f4").reshape(-1, 3)
    F1 = np.frombuffer(data[len(V0) * 12 :], np.dtype([("n", "u1"), ("v", "<i4", 3)]))["v"]
    assert (F1 == F0).all()
    moved = np.linalg.norm(V1 - V0, axis=1)
    assert 0 < moved.max() < 0.1 * np.linalg.norm(V0.max(0) - V0.min(0))


def test_a_saved_look_reapplies(tmp_path):
    look = tmp_path / "look.json"
    run("stylize", "builtin:head:5", "--exaggeration", 2.0, "--planarize", 0.3, "-o", tmp_path / "a.obj", "--save-params", look)
    saved = json.loads(look.read_text())
    assert saved["exaggeration"] == 2.0 and saved["planarize"] == 0.3
    run("stylize", "builtin:head:5", "--params", look, "-o", tmp_path / "b.obj")
    a = (tmp_path / "a.obj").read_text()
    b = (tmp_path / "b.obj").read_text()
    assert a == b


def test_per_border_and_region_controls_in_params(tmp_path):
    run("segment", "builtin:head:5", "-o", tmp_path / "s.ply", "--labels-out", tmp_path / "l.json")
    i, j, _ = json.loads((tmp_path / "l.json").read_text())["adjacency"][0]
    params = {"exaggeration": 1.0, "borders": [{"regions": [i, j], "exaggeration": 2.5, "smoothing": 3.0}],
              "regions": [{"region": i, "planarize": 0.8}]}
    (tmp_path / "p.json").write_text(json.dumps(params))
    run("stylize", "builtin:head:5", "--labels", tmp_path / "l.json", "--params", tmp_path / "p.json", "-o", tmp_path / "x.obj")
    run("stylize", "builtin:head:5", "--labels", tmp_path / "l.json", "--exaggeration", 1.0, "-o", tmp_path / "y.obj")
    assert (tmp_path / "x.obj").read_text() != (tmp_path / "y.obj").read_text()


@pytest.mark.parametrize(
    "args, code, text",
    [
        ([], 2, "no command"),
        (["frobnicate"], 2, "unknown command"),
        (["segment", "builtin:head:5"], 2, "-o"),
        (["segment", "/nonexistent/x.obj", "-o", "/tmp/x.ply"], 3, "cannot open"),
        (["segment", "builtin:head:5", "--regions", "zero", "-o", "/tmp/x.ply"], 2, "needs a whole number"),
        (["segment", "builtin:head:5", "--regions", "0", "-o", "/tmp/x.ply"], 3, "regions"),
        (["segment", "builtin:head:5", "--method", "magic", "-o", "/tmp/x.ply"], 2, "vsa"),
        (["stylize", "builtin:head:5", "--exaggeration", "5", "-o", "/tmp/x.ply"], 3, "exaggeration"),
        (["stylize", "builtin:head:5", "--bogus", "-o", "/tmp/x.ply"], 2, "unknown option"),
        (["segment", "builtin:head:5", "-o", "/nonexistent-dir/x.ply"], 3, "cannot write"),
    ],
)
def test_errors_exit_with_one_clear_line(args, code, text):
    p = run(*args, check=False)
    assert p.returncode == code
    lines = p.stderr.strip().splitlines()
    assert len(lines) == 1 and text in lines[0] and lines[0].startswith("lanteri: ")


def test_bad_files(tmp_path):
    bad = tmp_path / "nan.obj"
    bad.write_text("v 0 0 0\nv 1 0 nan\nv 0 1 0\nf 1 2 3\n")
    p = run("segment", bad, "-o", tmp_path / "x.ply", check=False)
    assert p.returncode == 3 and "NaN" in p.stderr and "line 2" in p.stderr
    empty = tmp_path / "empty.obj"
    empty.write_text("# nothing\n")
    p = run("segment", empty, "-o", tmp_path / "x.ply", check=False)
    assert p.returncode == 3 and "empty" in p.stderr
    labels = tmp_path / "l.json"
    labels.write_text(json.dumps({"labels": [0, 1]}))
    p = run("stylize", "builtin:head:5", "--labels", labels, "-o", tmp_path / "x.ply", check=False)
    assert p.returncode == 3 and "labels" in p.stderr


def test_help_documents_every_flag():
    main = run("--help").stdout
    assert "segment" in main and "stylize" in main and "builtin:head" in main
    seg = run("segment", "--help").stdout
    for flag in ("--method", "--regions", "-o", "--labels-out", "--json", "--seed"):
        assert flag in seg
    sty = run("stylize", "--help").stdout
    for flag in ("--labels", "--exaggeration", "--planarize", "--smoothing", "--landmarks",
                 "--no-lanteri", "--params", "--json", "--method", "--regions"):
        assert flag in sty


def test_landmarks_file(tmp_path):
    V, F, lm = lanteri.builtin_head(5)
    (tmp_path / "lm.json").write_text(json.dumps({k: V[v].tolist() for k, v in lm.items()}))
    p = run("stylize", "builtin:head:5", "--landmarks", tmp_path / "lm.json", "--exaggeration", 2.3, "-o", tmp_path / "x.ply", "--json")
    assert len(json.loads(p.stdout)["lanteri_changes"]) == 9
    (tmp_path / "bad.json").write_text(json.dumps({"nose": [0, 0, 0]}))
    p = run("stylize", "builtin:head:5", "--landmarks", tmp_path / "bad.json", "-o", tmp_path / "x.ply", check=False)
    assert p.returncode == 3 and "unknown landmark" in p.stderr
