"""`lanteri stylize --report DIR`: report.json's content, the page, and the pictures."""

from __future__ import annotations

import json
import os
import re
import shutil
import struct
import subprocess
import zlib
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
CLI = ROOT / "build" / "cli" / "lanteri"
pytestmark = pytest.mark.skipif(not CLI.exists(), reason="build/cli/lanteri is not built")
SIZE = 160  # small renders keep the test to a few seconds


def stylize_report(out: Path, *extra, env=None):
    args = [str(CLI), "stylize", "builtin:head:4", "--regions", "12", "--exaggeration", "2.3",
            "--report", str(out), "--report-size", str(SIZE), *map(str, extra)]
    return subprocess.run(args, capture_output=True, text=True, timeout=300,
                          env={**os.environ, **(env or {})})


def png_size(path: Path):
    """Width and height from a PNG's header."""
    data = path.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n" and data[12:16] == b"IHDR", f"{path} is not a PNG"
    return struct.unpack(">II", data[16:24])


def png_pixels(path: Path):
    """Width, height and the RGB(A) rows of an 8-bit PNG (filters undone), pure Python."""
    data = path.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n", f"{path} is not a PNG"
    pos, idat, header = 8, b"", None
    while pos < len(data):
        length, kind = struct.unpack(">I4s", data[pos:pos + 8])
        body = data[pos + 8:pos + 8 + length]
        if kind == b"IHDR":
            header = struct.unpack(">IIBBBBB", body)
        elif kind == b"IDAT":
            idat += body
        pos += 12 + length
    w, h, depth, colour = header[:4]
    assert depth == 8 and colour in (2, 6)
    bpp = 3 if colour == 2 else 4
    raw, stride, rows, prev = zlib.decompress(idat), w * bpp, [], bytearray(w * bpp)
    for y in range(h):
        f, line = raw[y * (stride + 1)], bytearray(raw[y * (stride + 1) + 1:(y + 1) * (stride + 1)])
        for i in range(stride):
            a = line[i - bpp] if i >= bpp else 0
            b, c = prev[i], prev[i - bpp] if i >= bpp else 0
            pred = [0, a, b, (a + b) // 2,
                    min((a, b, c), key=lambda p: (abs(a + b - c - p), (a, b, c).index(p)))][f]
            line[i] = (line[i] + pred) & 255
        rows.append(line)
        prev = line
    return w, h, bpp, rows


def foreground_fraction(path: Path) -> float:
    """Share of pixels that differ from the corner pixel (the background)."""
    w, h, bpp, rows = png_pixels(path)
    background = bytes(rows[0][:3])
    differ = sum(bytes(r[x * bpp:x * bpp + 3]) != background for r in rows for x in range(w))
    return differ / (w * h)


def check_json(report: dict):
    assert report["input"] == "builtin:head:4" and "--report" in report["command"]
    assert report["parameters"]["exaggeration"] == 2.3 and report["parameters"]["lanteri"]
    assert {"segment", "setup", "update", "total"} <= set(report["seconds"])
    m = report["measurements"]
    assert set(m["eye_socket"]) == set(m["reference"]["eye_socket"]) == set("ABCD")
    for name in "ABCD":
        before, after = m["reference"]["eye_socket"][name], m["eye_socket"][name]
        assert abs(m["change"]["eye_socket"][name] - (after / before - 1)) < 1e-12
    assert len(m["change"]["lanteri"]) == 9
    assert m["planes"]["regions"] == 12 and m["planes"]["adjacent_pairs"] >= 11
    assert 0 < m["change"]["displacement"]["max"] < 0.1  # something moved, not far


def relative_links(html: str):
    return re.findall(r'(?:src|href)="([^"]+)"', html)


def test_report_without_blender_says_so(tmp_path):
    out = tmp_path / "report"
    p = stylize_report(out, env={"LANTERI_BLENDER": str(tmp_path / "no-blender")})
    assert p.returncode == 0, p.stderr
    assert "warning: report: No pictures" in p.stderr and "LANTERI_BLENDER" in p.stderr
    report = json.loads((out / "report.json").read_text())
    check_json(report)
    assert report["images"] is None and "No pictures" in report["render_note"]
    html = (out / "report.html").read_text()
    assert "No pictures" in html and "Eye-socket depth" in html and relative_links(html) == []
    assert (out / "stylized.ply").stat().st_size > 1000  # no -o: the mesh goes in the folder


def test_report_files_are_written_whole_or_not_at_all(tmp_path):
    out = tmp_path / "report"
    (out / "report.html").mkdir(parents=True)  # in the way: the page cannot be written
    p = stylize_report(out, env={"LANTERI_BLENDER": str(tmp_path / "no-blender")})
    assert p.returncode == 3, p.stderr
    assert "cannot write" in p.stderr and "report.html" in p.stderr
    (out / "report.html").rmdir()
    p = stylize_report(out, env={"LANTERI_BLENDER": str(tmp_path / "no-blender")})
    assert p.returncode == 0, p.stderr
    names = sorted(f.name for f in out.iterdir())
    assert names == ["report.html", "report.json", "stylized.ply"], names  # no temporary left


def test_report_when_blender_fails_points_to_its_log(tmp_path):
    out = tmp_path / "report"
    p = stylize_report(out, env={"LANTERI_BLENDER": "/bin/false"})
    assert p.returncode == 0, p.stderr
    assert "Blender failed (exit status 1)" in p.stderr and "render.log" in p.stderr
    assert "Blender failed" in (out / "report.html").read_text()
    assert (out / "render.log").exists()


@pytest.mark.skipif(shutil.which("blender") is None, reason="Blender is not installed")
def test_report_pictures(tmp_path):
    out = tmp_path / "report"
    p = stylize_report(out, "-o", tmp_path / "stylized.obj")
    assert p.returncode == 0, p.stderr
    report = json.loads((out / "report.json").read_text())
    check_json(report)
    assert report["render_note"] is None and report["seconds"]["render"] > 0
    html = (out / "report.html").read_text()
    links = relative_links(html)
    assert len(links) == 13 and "side_by_side.png" in links  # 3 views x 2 meshes x 2 + sheet
    assert not any(link.startswith(("http", "/", "file:")) for link in links)
    for name, view in report["images"]["views"].items():
        for key in ("before", "after", "before_planes", "after_planes"):
            assert view[key] in links and png_size(out / view[key]) == (SIZE, SIZE)
            if name != "three_quarter" and key in ("after", "after_planes"):
                fraction = foreground_fraction(out / view[key])
                assert 0.15 < fraction < 0.9, view[key]  # a head, framed
    w, h = png_size(out / "side_by_side.png")
    assert 2 * SIZE <= w < 2 * SIZE + 10 and 2 * SIZE <= h < 2 * SIZE + 10
    front = report["images"]["views"]["front"]
    assert (out / front["before"]).read_bytes() != (out / front["before_planes"]).read_bytes()


def test_report_flags_are_documented_and_checked(tmp_path):
    help_text = subprocess.run([str(CLI), "stylize", "--help"], capture_output=True, text=True)
    assert "--report DIR" in help_text.stdout and "--report-size" in help_text.stdout
    p = subprocess.run([str(CLI), "stylize", "builtin:head:4", "--report", str(tmp_path),
                        "--report-size", "10"], capture_output=True, text=True)
    assert p.returncode == 2 and "--report-size" in p.stderr
    p = subprocess.run([str(CLI), "stylize", "builtin:head:4"], capture_output=True, text=True)
    assert p.returncode == 2 and "-o" in p.stderr  # no -o and no --report: nowhere to write
