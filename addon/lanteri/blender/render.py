"""Renders meshes from given views with Blender's Workbench engine, headless; optionally coloured
by a per-face label (the sculptor's planes), and a contact sheet of chosen renders.

Called by `lanteri stylize --report` (cli/report.cpp) for the before/after pictures, and usable on
its own for any mesh:

    blender -b --factory-startup --python render.py -- \
        --mesh before=in.obj --mesh after=out.obj [--labels labels.json] \
        --view front:0,-1,0 --view side:1,0,0 --up 0,0,1 --size 800 --out DIR \
        [--sheet sheet.png --sheet-views front,side]

Writes DIR/<mesh>_<view>.png (plain clay) and, with --labels, DIR/<mesh>_<view>_planes.png.
Directions are in the meshes' own coordinates, from the meshes' centre toward the camera; every
mesh is framed by the same orthographic camera (the union of their bounds), so renders of a mesh
before and after a change line up. Labels: {"labels": [...]} or a list, one int per face in the
file's face order (-1 = outside, drawn in the clay colour). The sheet puts the meshes side by side
(one column each, in --mesh order) and the --sheet-views one under another, plain clay.
Prints one line per file written; exits non-zero on error. This module is the only one here that
a Blender process runs as a script; it uses bpy, mathutils and numpy only.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

import bpy
import numpy as np
from mathutils import Matrix, Vector

CLAY = (0.80, 0.77, 0.72)  # a warm plaster
BACKGROUND = (0.93, 0.93, 0.92)


def parse_args(argv):
    p = argparse.ArgumentParser(prog="render.py", description=__doc__.split("\n\n")[0])
    p.add_argument("--mesh", action="append", required=True, metavar="NAME=PATH",
                   help="a mesh to render (OBJ, PLY or STL), repeatable")
    p.add_argument("--labels", help="per-face labels (JSON) for the plane colours")
    p.add_argument("--view", action="append", required=True, metavar="NAME:X,Y,Z",
                   help="a view: its name and the direction toward the camera, repeatable")
    p.add_argument("--up", default="0,0,1", metavar="X,Y,Z", help="the up direction")
    p.add_argument("--size", type=int, default=800, help="image width and height in pixels")
    p.add_argument("--out", required=True, help="folder for the PNG files")
    p.add_argument("--sheet", help="also write this contact sheet PNG")
    p.add_argument("--sheet-views", help="comma-separated views for the sheet (default: all)")
    return p.parse_args(argv)


def vector(text):
    x = [float(t) for t in text.split(",")]
    if len(x) != 3 or not all(map(math.isfinite, x)) or Vector(x).length == 0:
        raise SystemExit(f"render.py: '{text}' is not a direction x,y,z")
    return Vector(x).normalized()


def reset_scene(size):
    bpy.ops.wm.read_factory_settings(use_empty=True)
    scene = bpy.context.scene
    scene.render.engine = "BLENDER_WORKBENCH"
    scene.render.resolution_x = scene.render.resolution_y = size
    scene.render.resolution_percentage = 100
    scene.render.image_settings.file_format = "PNG"
    scene.render.image_settings.color_mode = "RGB"
    scene.render.film_transparent = False
    scene.display.render_aa = "FXAA"  # one pass: software GL renders each sample in full
    scene.display.shading.light = "STUDIO"
    scene.display.shading.show_cavity = False
    scene.display.shading.show_specular_highlight = False
    scene.display_settings.display_device = "sRGB"
    scene.view_settings.view_transform = "Standard"
    world = bpy.data.worlds.new("background")
    world.color = BACKGROUND
    scene.world = world
    return scene


def import_mesh(name, path):
    """Imports a mesh file unchanged (no axis conversion) as an object called name."""
    path = Path(path)
    before = set(bpy.data.objects)
    suffix = path.suffix.lower()
    if suffix == ".obj":
        bpy.ops.wm.obj_import(filepath=str(path), forward_axis="Y", up_axis="Z")
    elif suffix == ".ply":
        bpy.ops.import_mesh.ply(filepath=str(path))
    elif suffix == ".stl":
        bpy.ops.import_mesh.stl(filepath=str(path))
    else:
        raise SystemExit(f"render.py: cannot read '{path}': use OBJ, PLY or STL")
    new = [o for o in bpy.data.objects if o not in before and o.type == "MESH"]
    if len(new) != 1:
        raise SystemExit(f"render.py: '{path}' holds {len(new)} meshes, expected one")
    obj = new[0]
    obj.name = name
    mesh = obj.data
    mesh.polygons.foreach_set("use_smooth", np.ones(len(mesh.polygons), dtype=bool))
    return obj


# Soft, well-separated colours (after Tableau 10 and ColorBrewer Set3); neighbours never share one.
PALETTE = [(0.47, 0.62, 0.80), (0.95, 0.62, 0.36), (0.55, 0.76, 0.49), (0.89, 0.49, 0.50),
           (0.69, 0.58, 0.80), (0.93, 0.80, 0.42), (0.47, 0.76, 0.76), (0.86, 0.60, 0.75),
           (0.70, 0.60, 0.50), (0.62, 0.80, 0.90), (0.80, 0.85, 0.55), (0.98, 0.75, 0.70)]


def label_neighbours(mesh, labels):
    """label -> set of labels sharing an edge with it."""
    starts = np.empty(len(mesh.polygons), dtype=np.int64)
    totals = np.empty(len(mesh.polygons), dtype=np.int64)
    corners = np.empty(len(mesh.loops), dtype=np.int64)
    mesh.polygons.foreach_get("loop_start", starts)
    mesh.polygons.foreach_get("loop_total", totals)
    mesh.loops.foreach_get("vertex_index", corners)
    nxt = np.arange(len(corners)) + 1
    last = starts + totals - 1
    nxt[last] = starts  # each polygon's last corner closes on its first
    face = np.repeat(np.arange(len(starts)), totals)
    a, b = corners, corners[nxt]
    key = np.minimum(a, b) * (len(mesh.vertices) + 1) + np.maximum(a, b)
    lab = np.asarray(labels)[face]
    order = np.argsort(key, kind="stable")
    key, lab = key[order], lab[order]
    same = key[1:] == key[:-1]
    neighbours = {}
    for x, y in zip(lab[:-1][same], lab[1:][same]):
        if x != y and x >= 0 and y >= 0:
            neighbours.setdefault(int(x), set()).add(int(y))
            neighbours.setdefault(int(y), set()).add(int(x))
    return neighbours


def plane_palette(mesh, labels):
    """One material per label, coloured greedily (most neighbours first) so that no two
    neighbouring planes share a colour while the palette lasts, and all colours get used.
    Slot 0 is the clay."""
    materials = [bpy.data.materials.new("clay")]
    materials[0].diffuse_color = (*CLAY, 1)
    neighbours = label_neighbours(mesh, labels) if len(labels) == len(mesh.polygons) else {}
    ids = sorted(set(int(x) for x in labels if x >= 0))
    colour = {}
    for label in sorted(ids, key=lambda r: (-len(neighbours.get(r, ())), r)):
        taken = {colour[n] for n in neighbours.get(label, ()) if n in colour}
        free = [k for k in range(len(PALETTE)) if k not in taken] or list(range(len(PALETTE)))
        used = [list(colour.values()).count(k) for k in range(len(PALETTE))]
        colour[label] = min(free, key=lambda k: (used[k], k))  # the least used free colour
    index = {}
    for label in ids:
        m = bpy.data.materials.new(f"plane_{label}")
        m.diffuse_color = (*PALETTE[colour[label]], 1)
        materials.append(m)
        index[label] = len(materials) - 1
    return materials, index


def colour_by_labels(obj, labels, materials, index):
    mesh = obj.data
    if len(labels) != len(mesh.polygons):
        print(f"render.py: warning: {len(labels)} labels for {len(mesh.polygons)} faces of "
              f"{obj.name}: no plane colours", file=sys.stderr)
        return False
    for m in materials:
        mesh.materials.append(m)
    slots = np.array([index.get(int(x), 0) for x in labels], dtype=np.int32)
    mesh.polygons.foreach_set("material_index", slots)
    return True


def vertex_sample(objects, limit=50000):
    """World positions of (up to about `limit` of) the objects' vertices, for framing."""
    out = []
    for obj in objects:
        co = np.empty(len(obj.data.vertices) * 3, dtype=np.float64)
        obj.data.vertices.foreach_get("co", co)
        co = co.reshape(-1, 3)[:: max(1, len(obj.data.vertices) * len(objects) // limit)]
        M = np.array(obj.matrix_world)
        out.append(co @ M[:3, :3].T + M[:3, 3])
    return np.concatenate(out)


def place_camera(camera, points, direction, up, margin=1.06):
    """Orthographic camera on `direction`, looking back at `points`, `up` kept upright, framing
    the points' projection with a small margin."""
    z = direction.normalized()
    x = up.cross(z)
    if x.length < 1e-6:  # looking along up: any perpendicular will do
        x = Vector((1, 0, 0)).cross(z) if abs(z.x) < 0.9 else Vector((0, 1, 0)).cross(z)
    x.normalize()
    y = z.cross(x)
    basis = np.array([x, y, z])
    local = points @ basis.T
    lo, hi = local.min(axis=0), local.max(axis=0)
    centre = basis.T @ ((lo + hi) / 2)
    depth = float(hi[2] - lo[2]) + 1e-9
    rotation = Matrix((x, y, z)).transposed().to_4x4()
    camera.matrix_world = Matrix.Translation(Vector(centre) + 2 * depth * z) @ rotation
    camera.data.type = "ORTHO"
    camera.data.ortho_scale = margin * float(max(hi[0] - lo[0], hi[1] - lo[1]))
    camera.data.clip_start = 0.01 * depth
    camera.data.clip_end = 4 * depth


def render(scene, path):
    scene.render.filepath = str(path)
    bpy.ops.render.render(write_still=True)
    print(f"wrote {path}")


def read_png(path):
    image = bpy.data.images.load(str(path))
    w, h = image.size
    pixels = np.empty(w * h * 4, dtype=np.float32)
    image.pixels.foreach_get(pixels)
    bpy.data.images.remove(image)
    return pixels.reshape(h, w, 4)


def write_sheet(path, grid):
    """grid: rows of PNG paths (rows top to bottom) -> one PNG, with a thin gap between cells."""
    rows = [[read_png(p) for p in row] for row in grid]
    h, w = rows[0][0].shape[:2]
    gap = max(2, w // 100)
    H, W = len(rows) * h + (len(rows) - 1) * gap, len(rows[0]) * w + (len(rows[0]) - 1) * gap
    sheet = np.ones((H, W, 4), dtype=np.float32)
    for r, row in enumerate(rows):
        for c, cell in enumerate(row):
            top = H - (r + 1) * h - r * gap  # Blender's pixels start at the bottom row
            sheet[top:top + h, c * (w + gap):c * (w + gap) + w] = cell
    image = bpy.data.images.new("sheet", W, H, alpha=False)
    image.pixels.foreach_set(sheet.ravel())
    image.filepath_raw = str(path)
    image.file_format = "PNG"
    image.save()
    print(f"wrote {path}")


def main(argv):
    args = parse_args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    meshes = []
    for spec in args.mesh:
        name, sep, path = spec.partition("=")
        if not sep or not name:
            raise SystemExit(f"render.py: --mesh takes NAME=PATH, got '{spec}'")
        meshes.append((name, path))
    views = []
    for spec in args.view:
        name, sep, direction = spec.partition(":")
        if not sep or not name:
            raise SystemExit(f"render.py: --view takes NAME:X,Y,Z, got '{spec}'")
        views.append((name, vector(direction)))
    up = vector(args.up)
    labels = None
    if args.labels:
        data = json.loads(Path(args.labels).read_text())
        labels = data["labels"] if isinstance(data, dict) else data

    scene = reset_scene(args.size)
    objects = [import_mesh(name, path) for name, path in meshes]
    camera = bpy.data.objects.new("camera", bpy.data.cameras.new("camera"))
    scene.collection.objects.link(camera)
    scene.camera = camera
    points = vertex_sample(objects)
    coloured = False
    if labels is not None:
        materials, index = plane_palette(objects[0].data, labels)
        coloured = all([colour_by_labels(obj, labels, materials, index) for obj in objects])

    written = {}
    for obj in objects:
        for other in objects:
            other.hide_render = other is not obj
        for view, direction in views:
            place_camera(camera, points, direction, up)
            modes = [("", "SINGLE")] + ([("_planes", "MATERIAL")] if coloured else [])
            for suffix, colour_type in modes:
                scene.display.shading.color_type = colour_type
                scene.display.shading.single_color = CLAY
                path = out / f"{obj.name}_{view}{suffix}.png"
                render(scene, path)
                written[(obj.name, view, suffix)] = path
    if args.sheet:
        chosen = args.sheet_views.split(",") if args.sheet_views else [v for v, _ in views]
        write_sheet(args.sheet, [[written[(name, v, "")] for name, _ in meshes] for v in chosen])


if __name__ == "__main__":
    argv = sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else []
    try:
        main(argv)
    except SystemExit as error:
        if error.code not in (None, 0):
            print(error.code if isinstance(error.code, str) else "render.py failed",
                  file=sys.stderr)
            sys.exit(1)
