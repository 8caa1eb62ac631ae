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
    FloatProperty,
    IntProperty,
    PointerProperty,
    StringProperty,
)

from . import compat

LABEL_ATTRIBUTE = "lanteri_region"

# Parameter ranges of the core (api.Stylizer.set_params): exaggeration lambda_d in [0, 3),
# planarize mu in [0, 1], smoothing s in [0, 2.5] (blend width across borders, 1 = default; a
# 375k-vertex scan tops out near 1.3).
EXAGGERATION_MAX = 2.99
SMOOTHING_MAX = 2.5


def _redraw(self, context):
    compat.redraw_3d_views(context)


class LanteriBorderSettings(bpy.types.PropertyGroup):
    """Controls of one border {i, j} between regions (paper Sec. 4.4): s_ij and smoothing."""

    __annotations__ = {
        "region": IntProperty(
            name="Region", description="First region of the border (i)", default=0
        ),
        "other": IntProperty(
            name="Other Region",
            description="Second region of the border (j); -1 = faces outside the stylized area",
            default=-1,
        ),
        "exaggeration": FloatProperty(
            name="Exaggeration Scale",
            description="Scale s_ij of this border's dihedral weight (1 = as the global setting)",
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
            description="Blend width at this border (0 sharp, 1 default, 2 twice as wide)",
            default=1.0,
            min=0.0,
            max=SMOOTHING_MAX,
        ),
    }


class LanteriRegionSettings(bpy.types.PropertyGroup):
    """Controls of one region (sculptor's plane): its own planarization mu_r."""

    __annotations__ = {
        "region": IntProperty(name="Region", default=0),
        "use_planarize": BoolProperty(
            name="Own Planarize",
            description="Give this region its own planarization instead of the global one",
            default=False,
        ),
        "planarize": FloatProperty(
            name="Planarize",
            description="Planarization mu_r of this region: 0 keeps its relief, 1 flattens it",
            default=0.0,
            min=0.0,
            max=1.0,
            subtype="FACTOR",
        ),
    }


class LanteriObjectSettings(bpy.types.PropertyGroup):
    # Segmentation (VSA)
    __annotations__ = {
        "region_count": IntProperty(
            name="Regions",
            description="Number of regions (sculptor's planes) that VSA finds",
            default=24,
            min=2,
            soft_max=64,
            max=512,
        ),
        "seed": IntProperty(
            name="Seed", description="Seed of the segmentation (same seed, same regions)",
            default=0,
            min=0,
        ),

        # Global stylization controls (paper Sec. 4.2-4.4)
        "exaggeration": FloatProperty(
            name="Exaggeration",
            description="Exaggeration lambda_d of the angles between neighbouring regions",
            default=1.0,
            min=0.0,
            max=EXAGGERATION_MAX,
            update=_redraw,
        ),
        "planarize": FloatProperty(
            name="Planarize",
            description="Planarization mu: 0 keeps each region's relief, 1 flattens it",
            default=0.0,
            min=0.0,
            max=1.0,
            subtype="FACTOR",
        ),
        "smoothing": FloatProperty(
            name="Smoothing",
            description="Blend width across borders (0 sharp, 1 default, 2 twice as wide)",
            default=1.0,
            min=0.0,
            max=SMOOTHING_MAX,
        ),
        "lanteri": BoolProperty(
            name="Lanteri Constraints",
            description="Keep Lanteri's identity measurements (eye spacing, nose, chin ...)",
            default=True,
        ),
        "lanteri_weight": FloatProperty(
            name="Lanteri Weight", description="Weight of the Lanteri constraints (x lambda_v)",
            default=10.0, min=0.0, soft_max=30.0, max=100.0,
        ),
        "vertex": FloatProperty(
            name="Stiffness",
            description="How firmly the planes keep their place (lambda_v, paper default 60): "
            "lower it for stronger exaggeration",
            default=60.0, min=1.0, soft_min=5.0, soft_max=120.0, max=1000.0,
        ),

        # Local controls, filled by Segment (one entry per border / region)
        "borders": CollectionProperty(type=LanteriBorderSettings),
        "active_border_index": IntProperty(name="Active Border", default=0, min=0, update=_redraw),
        "regions": CollectionProperty(type=LanteriRegionSettings),
        "active_region_index": IntProperty(name="Active Region", default=0, min=0, update=_redraw),

        "show_overlay": BoolProperty(
            name="Show Borders",
            description="Draw the region borders and the abstracted mesh's anchors in the viewport",
            default=True,
            update=_redraw,
        ),

        # What the mesh looked like at Segment: the live session refuses a mesh edited since then.
        "setup_vertices": IntProperty(default=-1),
        "setup_faces": IntProperty(default=-1),
        "setup_hash": StringProperty(default=""),

        # Last message for the panel (errors are also reported to the status bar).
        "status": StringProperty(default=""),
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
