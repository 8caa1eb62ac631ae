"""Menu entries, so every operator is in a menu and F3 finds it: Object > Lanteri,
Add > Mesh > Lanteri Head, and Help > Lanteri."""

import bpy


class LANTERI_MT_object(bpy.types.Menu):
    bl_label = "Lanteri"
    bl_idname = "LANTERI_MT_object"

    def draw(self, context):
        layout = self.layout
        layout.operator("lanteri.segment", icon="MOD_EXPLODE")
        layout.operator("lanteri.stylize_live", icon="PLAY")
        layout.operator("lanteri.update", icon="FILE_REFRESH")
        layout.operator("lanteri.before_after", icon="HIDE_OFF")
        layout.operator("lanteri.pick", icon="EYEDROPPER")
        layout.separator()
        layout.operator("lanteri.save_look", text="Save Look …", icon="EXPORT")
        layout.operator("lanteri.apply_look", text="Apply Look …", icon="IMPORT")
        layout.separator()
        layout.operator("lanteri.turntable", text="Render Turntable …", icon="RENDER_ANIMATION")
        layout.separator()
        LANTERI_MT_help.draw(self, context)


class LANTERI_MT_help(bpy.types.Menu):
    bl_label = "Lanteri"
    bl_idname = "LANTERI_MT_help"

    def draw(self, context):
        self.layout.operator("lanteri.manual", icon="HELP")
        self.layout.operator("lanteri.bug_report", icon="URL")


def _object_menu(self, context):
    self.layout.menu(LANTERI_MT_object.bl_idname)


def _add_menu(self, context):
    self.layout.operator("lanteri.add_head", text="Lanteri Head", icon="USER")


def _help_menu(self, context):
    self.layout.separator()
    self.layout.menu(LANTERI_MT_help.bl_idname)


CLASSES = (LANTERI_MT_object, LANTERI_MT_help)


def register():
    bpy.types.VIEW3D_MT_object.append(_object_menu)
    bpy.types.VIEW3D_MT_mesh_add.append(_add_menu)
    bpy.types.TOPBAR_MT_help.append(_help_menu)


def unregister():
    bpy.types.TOPBAR_MT_help.remove(_help_menu)
    bpy.types.VIEW3D_MT_mesh_add.remove(_add_menu)
    bpy.types.VIEW3D_MT_object.remove(_object_menu)
