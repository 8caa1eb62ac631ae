"""Renders a mesh file from fixed views with Blender headless, one PNG per view.

    blender -b --factory-startup --python scripts/render_mesh.py -- MESH OUT_DIR \
        [--views front,three_quarter,side] [--size 600] [--prefix NAME] [--flat] [--sheet]
        [--zoom 1.0] [--centre X,Y,Z]

MESH is an OBJ or PLY in the project's convention (Z up, the face looking along -Y); any units.
Writes OUT_DIR/PREFIX_VIEW.png (PREFIX defaults to the mesh's file name without extension), and
with `--sheet` also OUT_DIR/PREFIX_sheet.png, the views side by side in the order given.
Views: front, three_quarter (from the subject's right, 40 degrees round), side (the subject's
right profile), back, left (the left profile), top, below. The Workbench engine with a studio
light and smooth shading (`--flat` for flat shading, to see the triangles); the camera is
orthographic and frames the mesh's bounding sphere, so views of one mesh share a scale; `--zoom 3`
frames a third of it round `--centre` (mesh coordinates; default the bounding box's centre).
"""

import argparse
import math
import os
import sys

import bpy
from mathutils import Vector

# Camera directions (from the object towards the camera), Z up, the face looking along -Y.
VIEWS = {
    "front": (0.0, -1.0, 0.0),
    "three_quarter": (-math.sin(math.radians(40)), -math.cos(math.radians(40)), 0.0),
    "side": (-1.0, 0.0, 0.0),
    "left": (1.0, 0.0, 0.0),
    "back": (0.0, 1.0, 0.0),
    "top": (0.0, -0.02, 1.0),
    "below": (0.0, -0.02, -1.0),
}


def parse_args():
    argv = sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else []
    p = argparse.ArgumentParser(prog="render_mesh.py")
    p.add_argument("mesh")
    p.add_argument("out_dir")
    p.add_argument("--views", default="front,three_quarter,side")
    p.add_argument("--size", type=int, default=600)
    p.add_argument("--prefix", default=None)
    p.add_argument("--flat", action="store_true")
    p.add_argument("--sheet", action="store_true")
    p.add_argument("--zoom", type=float, default=1.0)
    p.add_argument("--centre", default=None)
    return p.parse_args(argv)


def import_mesh(path):
    """The mesh as one object, coordinates kept as written."""
    ext = os.path.splitext(path)[1].lower()
    before = set(bpy.data.objects)
    if ext == ".obj":
        bpy.ops.wm.obj_import(filepath=path, forward_axis="Y", up_axis="Z")
    elif ext == ".ply":
        bpy.ops.import_mesh.ply(filepath=path)
    else:
        raise SystemExit(f"render_mesh.py: {path}: only OBJ and PLY are read")
    new = [o for o in bpy.data.objects if o not in before and o.type == "MESH"]
    if len(new) != 1:
        raise SystemExit(f"render_mesh.py: {path}: expected one mesh object, got {len(new)}")
    return new[0]


def setup_scene(size):
    scene = bpy.context.scene
    for o in list(bpy.data.objects):
        bpy.data.objects.remove(o)
    scene.render.engine = "BLENDER_WORKBENCH"
    scene.render.resolution_x = scene.render.resolution_y = size
    scene.render.film_transparent = False
    shading = scene.display.shading
    shading.light = "STUDIO"
    shading.studio_light = "Default"
    shading.color_type = "SINGLE"
    shading.single_color = (0.8, 0.78, 0.74)
    shading.show_cavity = True
    shading.cavity_type = "WORLD"
    shading.background_type = "VIEWPORT"
    shading.background_color = (0.16, 0.17, 0.19)
    scene.display.render_aa = "8"
    return scene


def bounding_sphere(obj):
    corners = [obj.matrix_world @ Vector(c) for c in obj.bound_box]
    centre = sum(corners, Vector()) / 8.0
    radius = max((c - centre).length for c in corners)
    return centre, radius


def add_camera(scene, centre, radius):
    cam_data = bpy.data.cameras.new("camera")
    cam_data.type = "ORTHO"
    cam_data.ortho_scale = 2.0 * radius * 0.92
    cam_data.clip_start = radius * 0.01
    cam_data.clip_end = radius * 10.0
    cam = bpy.data.objects.new("camera", cam_data)
    scene.collection.objects.link(cam)
    scene.camera = cam
    return cam


def aim(cam, centre, radius, direction):
    d = Vector(direction).normalized()
    cam.location = centre + d * (radius * 4.0)
    up = Vector((0.0, 1.0, 0.0)) if abs(d.z) > 0.9 else Vector((0.0, 0.0, 1.0))
    if abs(d.z) > 0.9:
        up = Vector((0.0, 1.0 if d.z > 0 else -1.0, 0.0)) * -1.0
    cam.rotation_euler = (-d).to_track_quat("-Z", "Y" if up.z > 0.5 else "Y").to_euler()
    if abs(d.z) > 0.9:
        # Looking straight up or down: keep the face at the bottom of the picture.
        cam.rotation_euler = (-d).to_track_quat("-Z", "Y").to_euler()


def write_sheet(paths, out_path):
    """The PNGs at `paths` (one size) side by side in one PNG."""
    import numpy as np

    images = [bpy.data.images.load(p) for p in paths]
    w, h = images[0].size
    pixels = [np.array(im.pixels[:], dtype=np.float32).reshape(h, w, 4) for im in images]
    sheet = bpy.data.images.new("sheet", width=w * len(images), height=h, alpha=True)
    sheet.pixels[:] = np.concatenate(pixels, axis=1).ravel()
    sheet.filepath_raw = out_path
    sheet.file_format = "PNG"
    sheet.save()
    print(f"render_mesh.py: wrote {out_path}")


def main():
    args = parse_args()
    scene = setup_scene(args.size)
    obj = import_mesh(os.path.abspath(args.mesh))
    for poly in obj.data.polygons:
        poly.use_smooth = not args.flat
    centre, radius = bounding_sphere(obj)
    cam = add_camera(scene, centre, radius)
    cam.data.ortho_scale /= args.zoom
    if args.centre:
        centre = Vector(tuple(float(c) for c in args.centre.split(",")))
    prefix = args.prefix or os.path.splitext(os.path.basename(args.mesh))[0]
    os.makedirs(args.out_dir, exist_ok=True)
    written = []
    for view in args.views.split(","):
        if view not in VIEWS:
            raise SystemExit(f"render_mesh.py: unknown view '{view}' (one of {', '.join(VIEWS)})")
        aim(cam, centre, radius, VIEWS[view])
        scene.render.filepath = os.path.join(args.out_dir, f"{prefix}_{view}.png")
        bpy.ops.render.render(write_still=True)
        print(f"render_mesh.py: wrote {scene.render.filepath}")
        written.append(scene.render.filepath)
    if args.sheet:
        write_sheet(written, os.path.join(args.out_dir, f"{prefix}_sheet.png"))


main()
