"""Every Blender-version difference the add-on depends on, in one place.

Developed on Blender 3.4.1 (Debian, system Python 3.11); users also run 4.2+ where the package may
load as ``bl_ext.<repo>.lanteri``. Nothing outside this module looks at ``bpy.app.version``.
"""

import bpy
import numpy as np

VERSION = bpy.app.version

# Sculpt mode reads face sets from the generic int face attribute ".sculpt_face_set" from 3.5 on.
# Blender 3.4 keeps them in a private layer Python cannot reach: there the attribute is still
# written (harmless, saved in the .blend, and picked up as the face sets once the file is opened
# in 3.5+), but 3.4's sculpt mode does not show it.
FACE_SET_ATTRIBUTE = ".sculpt_face_set"
FACE_SETS_SHOWN_IN_SCULPT = VERSION >= (3, 5, 0)

# Blender before 4.2 evaluates a shape key on a big mesh slowly (about 100 ms after each write at
# 375k vertices in 3.4; 4.5 takes a third of that): there Live draws a drag through the gpu module
# (preview.py) and writes the key when the sliders rest.
SLOW_SHAPE_KEYS = VERSION < (4, 2, 0)

# gpu.shader.from_builtin names: 3.x prefixes "3D_"; 4.0 dropped the prefixed names.
_SHADER_NAMES = {
    "UNIFORM_COLOR": ("UNIFORM_COLOR", "3D_UNIFORM_COLOR"),
    "FLAT_COLOR": ("FLAT_COLOR", "3D_FLAT_COLOR"),
    "POLYLINE_UNIFORM_COLOR": ("POLYLINE_UNIFORM_COLOR", "3D_POLYLINE_UNIFORM_COLOR"),
    # 4.x draws round, sized points with its own shader; 3.x sizes plain uniform-colour points.
    "POINT_UNIFORM_COLOR": ("POINT_UNIFORM_COLOR", "3D_UNIFORM_COLOR"),
}
_shader_cache = {}


def builtin_shader(name):
    """``gpu.shader.from_builtin`` under this version's spelling of ``name`` (a 4.x name)."""
    import gpu  # not importable from every background build: import at draw time only

    if name in _shader_cache:
        return _shader_cache[name]
    modern, legacy = _SHADER_NAMES[name]
    candidates = (modern, legacy) if VERSION >= (4, 0, 0) else (legacy, modern)
    error = None
    for candidate in candidates:
        try:
            shader = gpu.shader.from_builtin(candidate)
        except (ValueError, TypeError) as e:  # unknown name in this version
            error = e
            continue
        _shader_cache[name] = shader
        return shader
    raise error


# The live preview's shader: flat faces (normals from the screen-space derivatives of the
# position, so no normals are uploaded per update) lit by a headlight, as Solid shading does.
_LIT_VERTEX = """
uniform mat4 ModelViewProjectionMatrix;
uniform mat4 ModelMatrix;
in vec3 pos;
out vec3 world;
void main()
{
  world = (ModelMatrix * vec4(pos, 1.0)).xyz;
  gl_Position = ModelViewProjectionMatrix * vec4(pos, 1.0);
}
"""
_LIT_FRAGMENT = """
uniform vec3 light;
uniform vec3 color;
in vec3 world;
out vec4 fragColor;
void main()
{
  vec3 n = normalize(cross(dFdx(world), dFdy(world)));
  fragColor = vec4(color * (0.15 + 0.6 * abs(dot(n, light))), 1.0);
}
"""


def lit_shader():
    """The live preview's shader (used before 4.2 only, where ``gpu.types.GPUShader`` still
    takes GLSL sources)."""
    import gpu

    if "lit" not in _shader_cache:
        _shader_cache["lit"] = gpu.types.GPUShader(_LIT_VERTEX, _LIT_FRAGMENT)
    return _shader_cache["lit"]


def clear_shader_cache():
    _shader_cache.clear()


def vertex_normals(mesh):
    """#V by 3 float32 vertex normals of ``mesh`` (``Mesh.vertex_normals`` from 3.4 on; older
    builds and some 4.x ones still offer ``MeshVertex.normal``)."""
    normals = np.empty(len(mesh.vertices) * 3, dtype=np.float32)
    if hasattr(mesh, "vertex_normals"):
        mesh.vertex_normals.foreach_get("vector", normals)
    else:
        mesh.vertices.foreach_get("normal", normals)
    return normals.reshape(-1, 3)


def corner_vertices(mesh):
    """#loops int32 vertex of each corner: 4.x keeps them as the attribute ".corner_vert" (read at
    once); 3.x through ``mesh.loops``."""
    corners = np.empty(len(mesh.loops), dtype=np.int32)
    attribute = mesh.attributes.get(".corner_vert")
    if attribute is not None and attribute.domain == "CORNER" and attribute.data_type == "INT":
        attribute.data.foreach_get("value", corners)
    else:
        mesh.loops.foreach_get("vertex_index", corners)
    return corners


def poll_message(cls, message):
    """``Operator.poll_message_set`` (3.0+) where it exists: the tooltip says why it is greyed."""
    setter = getattr(cls, "poll_message_set", None)
    if setter is not None:
        setter(message)


def new_int_face_attribute(mesh, name):
    """The int face attribute ``name`` of ``mesh``, created (or re-created if its type or domain is
    wrong). Attributes API: ``mesh.attributes`` (3.0+; face maps and legacy layers are gone in
    4.x)."""
    attribute = mesh.attributes.get(name)
    if attribute is not None and (attribute.data_type != "INT" or attribute.domain != "FACE"):
        mesh.attributes.remove(attribute)
        attribute = None
    if attribute is None:
        attribute = mesh.attributes.new(name, "INT", "FACE")
    return attribute


def int_face_attribute(mesh, name):
    """#F int32 values of the int face attribute ``name``, or None if there is none."""
    attribute = mesh.attributes.get(name)
    if attribute is None or attribute.data_type != "INT" or attribute.domain != "FACE":
        return None
    values = np.empty(len(mesh.polygons), dtype=np.int32)
    attribute.data.foreach_get("value", values)
    return values


def tag_shape_changed(obj):
    """Makes the depsgraph re-evaluate ``obj`` after its shape key data changed."""
    obj.data.update_tag()
    if obj.data.shape_keys is not None:
        obj.data.shape_keys.update_tag()
    obj.update_tag(refresh={"DATA"})


def redraw_3d_views(context=None):
    wm = bpy.context.window_manager if context is None else context.window_manager
    for window in wm.windows:
        for area in window.screen.areas:
            if area.type == "VIEW_3D":
                area.tag_redraw()


def shade_smooth(mesh):
    """Smooth shading of every face: ``Mesh.shade_smooth()`` in 4.1+, ``use_smooth`` before."""
    if hasattr(mesh, "shade_smooth"):
        mesh.shade_smooth()
    else:
        mesh.polygons.foreach_set("use_smooth", np.ones(len(mesh.polygons), dtype=bool))


def render_engine(name):
    """The render engine identifier for WORKBENCH / EEVEE / CYCLES: EEVEE is "BLENDER_EEVEE" in
    3.x, "BLENDER_EEVEE_NEXT" in 4.2-4.5 and "BLENDER_EEVEE" again from 5.0."""
    if name == "EEVEE":
        return "BLENDER_EEVEE_NEXT" if (4, 2, 0) <= VERSION < (5, 0, 0) else "BLENDER_EEVEE"
    return {"WORKBENCH": "BLENDER_WORKBENCH", "CYCLES": "CYCLES"}[name]


def sequence_strips(scene):
    """The top-level strips of ``scene``'s sequencer (``strips`` from 4.4, ``sequences`` before;
    5.0 removed ``sequences``)."""
    editor = scene.sequence_editor_create()
    return editor.strips if hasattr(editor, "strips") else editor.sequences


def status_bar_hint(context, text):
    """Shows ``text`` in the status bar (None clears it)."""
    workspace = getattr(context, "workspace", None)
    if workspace is not None:
        workspace.status_text_set(text)


def shape_key_points(block):
    """The points of a shape key for ``foreach_get/set("co")``: ``ShapeKey.points`` (4.1+) is a
    raw array, about 100x faster than ``ShapeKey.data`` (28 ms at 375k vertices in 3.4)."""
    return block.points if hasattr(block, "points") else block.data
