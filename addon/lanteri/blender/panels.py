"""The sidebar panels of the 3D view, tab "Lanteri": Segment, Stylize, Border, Plane, Turntable."""

import bpy

from . import compat, core, live, looks, preview, regions
from .properties import active_border, active_region

CATEGORY = "Lanteri"


def panel_object(context):
    """The object the panels show: the active one, or the one hidden while its drag is drawn as
    a preview (a hidden object is not the context's active object; the panel under the slider
    being dragged must not change)."""
    return context.active_object or preview.previewed_object()


def _wrapped(layout, text, icon="NONE", alert=False):
    """Draws ``text`` as several labels, wrapped to the width of the sidebar."""
    context = bpy.context
    scale = context.preferences.system.ui_scale
    region_width = context.region.width if context.region is not None else 300
    width = max(16, int((region_width - 50 * scale) / (6.5 * scale)))
    column = layout.column(align=True)
    column.alert = alert
    line, first = "", True
    for word in text.split():
        if line and len(line) + 1 + len(word) > width:
            column.label(text=line, icon=icon if first else "BLANK1")
            line, first = word, False
        else:
            line = f"{line} {word}" if line else word
    if line:
        column.label(text=line, icon=icon if first else "BLANK1")


class _LanteriPanel:
    bl_space_type = "VIEW_3D"
    bl_region_type = "UI"
    bl_category = CATEGORY

    @classmethod
    def poll(cls, context):
        obj = panel_object(context)
        return core.available() and obj is not None and obj.type == "MESH"


class LANTERI_PT_main(bpy.types.Panel):
    bl_space_type = "VIEW_3D"
    bl_region_type = "UI"
    bl_category = CATEGORY
    bl_label = "Lanteri"
    bl_idname = "LANTERI_PT_main"

    def draw(self, context):
        layout = self.layout
        if not core.available():
            _wrapped(layout, core.explanation(), icon="ERROR", alert=True)
            return
        obj = panel_object(context)
        if obj is None or obj.type != "MESH":
            layout.label(text="Select a mesh object", icon="INFO")
            layout.operator("lanteri.add_head", text="Add Lanteri Head", icon="USER")
            return
        settings = obj.lanteri
        session = live.live_session()
        if session is not None:
            box = layout.box()
            box.label(text=f"Live: {session.object_name}", icon="REC")
            if session.ticks:
                box.label(text=f"{session.last_tick_seconds * 1000:.0f} ms per update",
                          icon="TIME")
            row = box.row(align=True)
            row.operator("lanteri.live_end", text="Keep", icon="CHECKMARK").action = "FINISH"
            row.operator("lanteri.live_end", text="Restore", icon="LOOP_BACK").action = "CANCEL"
        problem = live.settings_problem(obj)
        if problem and problem != live.NOT_SEGMENTED:
            _wrapped(layout, problem, icon="ERROR", alert=True)
        if settings.error:
            _wrapped(layout, settings.error, icon="CANCEL", alert=True)
        if settings.warning:
            _wrapped(layout, settings.warning, icon="ERROR")
        if "non-manifold" in settings.error + settings.warning:
            layout.operator("lanteri.select_non_manifold", icon="RESTRICT_SELECT_OFF")
        if settings.status and session is None:
            _wrapped(layout, settings.status, icon="INFO")
        if obj.mode != "OBJECT":
            layout.label(text="Switch to Object Mode", icon="INFO")


class LANTERI_PT_segment(_LanteriPanel, bpy.types.Panel):
    bl_label = "Planes"
    bl_parent_id = "LANTERI_PT_main"

    def draw(self, context):
        layout = self.layout
        settings = panel_object(context).lanteri
        layout.use_property_split = True
        layout.use_property_decorate = False
        layout.prop(settings, "method")
        if settings.method == "TEMPLATE" and not regions.template_available():
            _wrapped(layout, "The face template is not in this build yet: Geometry is used.",
                     icon="INFO")
        column = layout.column(align=True)
        column.active = regions.effective_method(settings) == "VSA"
        column.prop(settings, "region_count")
        column.prop(settings, "seed")
        layout.operator("lanteri.segment", icon="MOD_EXPLODE")
        if not compat.FACE_SETS_SHOWN_IN_SCULPT and settings.setup_faces >= 0:
            _wrapped(layout, "The planes are also stored as face sets; Blender 3.4 does not show "
                     "face sets made by add-ons (3.5 and later do).", icon="INFO")
        row = layout.row(align=True)
        row.prop(settings, "show_overlay", text="Borders", toggle=True)
        row.prop(settings, "show_regions", text="Colours", toggle=True)
        layout.operator("lanteri.pick", text="Pick Plane or Border", icon="EYEDROPPER")


class LANTERI_PT_stylize(_LanteriPanel, bpy.types.Panel):
    bl_label = "Stylize"
    bl_parent_id = "LANTERI_PT_main"

    def draw(self, context):
        layout = self.layout
        obj = panel_object(context)
        settings = obj.lanteri
        # labels inside the sliders: the sidebar is too narrow for split label columns
        column = layout.column(align=True)
        column.prop(settings, "exaggeration", slider=True)
        column.prop(settings, "planarize", slider=True)
        column.prop(settings, "smoothing", slider=True)
        layout.prop(settings, "vertex", slider=True)
        column = layout.column(align=True)
        column.prop(settings, "lanteri", toggle=True, icon="CON_DISTLIMIT")
        sub = column.row(align=True)
        sub.active = settings.lanteri
        sub.prop(settings, "lanteri_weight", text="Strength")  # under Keep Proportions
        session = live.live_session()
        row = layout.row(align=True)
        row.scale_y = 1.4
        if session is None:
            row.operator("lanteri.stylize_live", icon="PLAY")
        else:
            row.enabled = False
            row.operator("lanteri.stylize_live", text="Live …", icon="REC")
        row = layout.row(align=True)
        row.operator("lanteri.update", text="Update", icon="FILE_REFRESH")
        block = live.result_key(obj)
        if block is not None:
            row.operator("lanteri.before_after", text="Before" if block.mute else "After",
                         icon="HIDE_ON" if block.mute else "HIDE_OFF", depress=block.mute)
        row = layout.row(align=True)
        row.operator("lanteri.save_look", icon="EXPORT")
        row.operator("lanteri.apply_look", icon="IMPORT")
        if looks.preset_names():
            layout.menu("LANTERI_MT_presets", icon="PRESET")


class LANTERI_PT_advanced(_LanteriPanel, bpy.types.Panel):
    bl_label = "Advanced"
    bl_parent_id = "LANTERI_PT_stylize"
    bl_options = {"DEFAULT_CLOSED"}

    def draw(self, context):
        layout = self.layout
        settings = panel_object(context).lanteri
        layout.use_property_split = True
        layout.use_property_decorate = False
        column = layout.column(align=True)
        for name in ("planarity", "area", "edge", "normal"):
            column.prop(settings, name)


class LANTERI_MT_presets(bpy.types.Menu):
    bl_label = "Preset Looks"
    bl_idname = "LANTERI_MT_presets"

    def draw(self, context):
        for name in looks.preset_names():
            self.layout.operator("lanteri.apply_preset", text=name.replace("-", " ").title()
                                 ).preset = name


def side_name(settings, region, outside="out"):
    """A border side as the artist reads it: the face template's plane name where the mesh has
    one ("brow l"), else the region's number."""
    if region < 0:
        return outside
    if region < len(settings.regions) and settings.regions[region].plane:
        return settings.regions[region].plane.replace("_", " ")
    return str(region)


class LANTERI_UL_borders(bpy.types.UIList):
    def draw_item(self, context, layout, data, item, icon, active_data, active_property,
                  index=0, flt_flag=0):
        split = layout.split(factor=0.34, align=True)  # names get clipped: the title below has them
        split.label(text=f"{side_name(data, item.region)} | {side_name(data, item.other)}")
        if item.other >= 0:
            split.prop(item, "exaggeration", text="", emboss=False)
        else:
            split.label(text="-")
        split.label(text=f"soft {item.smoothing:.1f}" if item.use_smoothing else "soft -")


class LANTERI_UL_regions(bpy.types.UIList):
    def draw_item(self, context, layout, data, item, icon, active_data, active_property,
                  index=0, flt_flag=0):
        split = layout.split(factor=0.5, align=True)
        split.label(text=item.plane.replace("_", " ") if item.plane else f"Plane {item.region}")
        split.label(text=f"flat {item.planarize:.2f}" if item.use_planarize else "flat -")


class LANTERI_PT_border(_LanteriPanel, bpy.types.Panel):
    bl_label = "Border"
    bl_parent_id = "LANTERI_PT_main"

    def draw(self, context):
        layout = self.layout
        settings = panel_object(context).lanteri
        if not settings.borders:
            layout.label(text="Segment into planes first", icon="INFO")
            return
        row = layout.row()
        row.label(text="Border")
        row.label(text="Scale")
        row.label(text="Softness")
        layout.template_list("LANTERI_UL_borders", "", settings, "borders", settings,
                             "active_border_index", rows=4)
        border = active_border(settings)
        if border is None:
            return
        layout.label(text=f"Border {side_name(settings, border.region)} | "
                          f"{side_name(settings, border.other, 'outside')}")
        column = layout.column(align=True)
        if border.other >= 0:
            column.prop(border, "exaggeration", text="Exaggeration Scale")
        row = column.row(align=True)
        row.prop(border, "use_smoothing", text="", icon="MOD_SMOOTH")
        sub = row.row(align=True)
        sub.active = border.use_smoothing
        sub.prop(border, "smoothing", slider=True)


class LANTERI_PT_region(_LanteriPanel, bpy.types.Panel):
    bl_label = "Plane"
    bl_parent_id = "LANTERI_PT_main"
    bl_options = {"DEFAULT_CLOSED"}

    def draw(self, context):
        layout = self.layout
        settings = panel_object(context).lanteri
        if not settings.regions:
            layout.label(text="Segment into planes first", icon="INFO")
            return
        layout.template_list("LANTERI_UL_regions", "", settings, "regions", settings,
                             "active_region_index", rows=4)
        region = active_region(settings)
        if region is None:
            return
        row = layout.row(align=True)
        row.prop(region, "use_planarize", text="", icon="MOD_SOLIDIFY")
        sub = row.row(align=True)
        sub.active = region.use_planarize
        sub.prop(region, "planarize", slider=True)


CLASSES = (
    LANTERI_UL_borders,
    LANTERI_UL_regions,
    LANTERI_MT_presets,
    LANTERI_PT_main,
    LANTERI_PT_segment,
    LANTERI_PT_stylize,
    LANTERI_PT_advanced,
    LANTERI_PT_border,
    LANTERI_PT_region,
)
