"""The add-on's state, stored on the Object (``obj.lanteri``) so it is saved in the .blend.

Properties are declared in an explicit ``__annotations__`` dict (what Blender reads) rather than
as ``name: IntProperty(...)`` annotations, which pyflakes misreads as string type hints.

The region of each face is not a property: it lives on the mesh as the int face attribute
``lanteri_region`` (attributes API), so it follows the mesh data and survives save and reload.
"""

import bpy
from bpy.props import (
    BoolProperty,
    CollectionProperty,
    EnumProperty,
    FloatProperty,
    IntProperty,
    PointerProperty,
    StringProperty,
)

from . import compat, core

LABEL_ATTRIBUTE = "lanteri_region"

# Parameter ranges of the core (api.Stylizer.set_params): exaggeration lambda_d in [0, 3),
# planarize mu in [0, 1], smoothing s in [0, 2.5] (blend width across borders, 1 = default; a
# 375k-vertex scan tops out near 1.3).
EXAGGERATION_MAX = 2.99
SMOOTHING_MAX = 2.5


def _redraw(self, context):
    compat.redraw_3d_views(context)


# The global controls' names (api.Stylizer.set_params), in the order the panel shows them;
# "lanteri" (on/off) besides.
GLOBAL_KEYS = ("exaggeration", "planarize", "smoothing", "lanteri_weight", "vertex",
               "planarity", "area", "edge", "normal")

# What the panel adds to the core's table of global controls (core/look.h, the one home of
# their defaults, ranges, labels and tooltips): slider ends, and how a slider behaves.
SLIDER_LIMITS = {  # soft_max: where dragging a slider stops (typing goes on to the core's max)
    "lanteri_weight": 400.0,
    "vertex": 240.0,
    "planarity": 10.0,
    "area": 100.0,
    "edge": 100.0,
    "normal": 100.0,
}
SLIDER_OPTIONS = {
    "exaggeration": {"update": _redraw},
    "planarize": {"subtype": "FACTOR"},
}


def _global_control(c):
    """The property of one of the core's global controls (``lanteri.CONTROLS``)."""
    if c.kind == "bool":
        return BoolProperty(name=c.label, description=c.tooltip, default=bool(c.default))
    top = {"exaggeration": EXAGGERATION_MAX, "smoothing": SMOOTHING_MAX}.get(c.name, c.max)
    options = dict(SLIDER_OPTIONS.get(c.name, {}))
    if c.name in SLIDER_LIMITS:
        options["soft_max"] = min(top, SLIDER_LIMITS[c.name])
    return FloatProperty(name=c.label, description=c.tooltip, default=float(c.default),
                         min=c.min, max=top, **options)


def _global_controls():
    """{name: property} for the core's global controls. Without the core (it failed to load:
    the panel says why and nothing runs) the names still exist, so a .blend keeps its values."""
    if core.api is None:
        return {**{name: FloatProperty(name=name) for name in GLOBAL_KEYS},
                "lanteri": BoolProperty(name="lanteri", default=True)}
    return {c.name: _global_control(c) for c in core.package().CONTROLS}


class LanteriBorderSettings(bpy.types.PropertyGroup):
    """Controls of one border {i, j} between regions (paper Sec. 4.4): s_ij and smoothing."""

    __annotations__ = {
        "region": IntProperty(
            name="Region", description="First region of the border", default=0
        ),
        "other": IntProperty(
            name="Other Region",
            description="Second region of the border; -1 = the faces outside the stylized area",
            default=-1,
        ),
        "exaggeration": FloatProperty(
            name="Exaggeration Scale",
            description="How much more (above 1) or less (below 1) this border's fold is "
            "sharpened than the others (s_ij)",
            default=1.0,
            min=0.0,
            soft_max=3.0,
            max=10.0,
        ),
        "use_smoothing": BoolProperty(
            name="Own Smoothing",
            description="Give this border its own smoothing instead of following the global value",
            default=False,
        ),
        "smoothing": FloatProperty(
            name="Smoothing",
            description="How soft the edge between the two planes is: 0 crisp, 1 as usual, "
            "2 twice as wide (s)",
            default=1.0,
            min=0.0,
            max=SMOOTHING_MAX,
        ),
    }


class LanteriRegionSettings(bpy.types.PropertyGroup):
    """Controls of one region (sculptor's plane): its own planarization mu_r."""

    __annotations__ = {
        "region": IntProperty(name="Region", default=0),
        "plane": StringProperty(
            name="Plane",
            description="The face template's name for this plane (empty when the mesh was not "
            "segmented by the template); looks may name it",
            default="",
        ),
        "use_planarize": BoolProperty(
            name="Own Flattening",
            description="Give this plane its own flattening instead of the global one",
            default=False,
        ),
        "planarize": FloatProperty(
            name="Flatten",
            description="How flat this plane is carved: 0 keeps its relief, 1 makes it a flat "
            "facet (mu_r)",
            default=0.0,
            min=0.0,
            max=1.0,
            subtype="FACTOR",
        ),
    }


def _segment_methods(self, context):
    from . import core

    template = core.has("fit_template")
    return (
        ("TEMPLATE", "Face Template",
         "Fit a face template: the 32 planes of a sculptor's head, named"
         + ("" if template else " (not available in this build)"), "USER", 0),
        ("VSA", "Geometry",
         "Split the surface where it bends most, into the chosen number of planes (VSA)",
         "MOD_EXPLODE", 1),
        ("FACE_SETS", "Face Sets", "Use the mesh's own face sets as the planes", "FACE_MAPS", 2),
    )


class LanteriObjectSettings(bpy.types.PropertyGroup):
    __annotations__ = {
        # Segmentation
        "method": EnumProperty(
            name="Method",
            description="How the head is split into planes",
            items=_segment_methods,
            default=0,
        ),
        "region_count": IntProperty(
            name="Planes",
            description="How many planes (regions) the geometry method looks for",
            default=24,
            min=2,
            soft_max=64,
            max=512,
        ),
        "seed": IntProperty(
            name="Seed",
            description="Another seed gives another, equally valid split; the same seed gives "
            "the same split",
            default=0,
            min=0,
        ),

        # Global stylization controls (paper Sec. 4.2-4.4), from the core's table
        **_global_controls(),

        # Local controls, filled by Segment (one entry per border / region)
        "borders": CollectionProperty(type=LanteriBorderSettings),
        "active_border_index": IntProperty(name="Active Border", default=0, min=0, update=_redraw),
        "regions": CollectionProperty(type=LanteriRegionSettings),
        "active_region_index": IntProperty(name="Active Region", default=0, min=0, update=_redraw),

        "show_overlay": BoolProperty(
            name="Show Borders",
            description="Draw the borders between planes and the anchor points in the viewport",
            default=True,
            update=_redraw,
        ),
        "show_regions": BoolProperty(
            name="Show Planes",
            description="Tint each plane with its own colour in the viewport (Object Mode too)",
            default=False,
            update=_redraw,
        ),

        # The shape key the result goes to ("Lanteri", or "Lanteri.001" if the basis is named so)
        "shape_key": StringProperty(name="Result Shape Key", default="Lanteri"),
        # What Lanteri last wrote into it: a hash of the positions and the look that made them,
        # so a sculpt on the key is noticed and kept as its own layer instead of overwritten.
        "written_hash": StringProperty(default=""),
        "written_look": StringProperty(default=""),

        # What the mesh looked like at Segment: same topology = same regions (a sculpt keeps
        # them); a topology edit needs Segment again.
        "setup_vertices": IntProperty(default=-1),
        "setup_faces": IntProperty(default=-1),
        "setup_topology": StringProperty(default=""),
        "setup_hash": StringProperty(default=""),  # positions at set-up (before 0.2: all of it)
        # The landmark groups' vertices as last found ({name: vertex}, JSON): checked, not
        # trusted, so reading them after a reload needs no walk over every vertex.
        "landmark_vertices": StringProperty(default=""),

        # Last message for the panel: status (info) and a warning or error.
        "status": StringProperty(default=""),
        "warning": StringProperty(default=""),
        "error": StringProperty(default=""),
    }


CLASSES = (LanteriBorderSettings, LanteriRegionSettings, LanteriObjectSettings)


def register():
    bpy.types.Object.lanteri = PointerProperty(type=LanteriObjectSettings)


def unregister():
    del bpy.types.Object.lanteri


def find_border(settings, i, j):
    """The border entry {i, j} (either order) or None."""
    for border in settings.borders:
        if (border.region, border.other) in ((i, j), (j, i)):
            return border
    return None


def active_border(settings):
    if 0 <= settings.active_border_index < len(settings.borders):
        return settings.borders[settings.active_border_index]
    return None


def active_region(settings):
    if 0 <= settings.active_region_index < len(settings.regions):
        return settings.regions[settings.active_region_index]
    return None
