"""Help that works offline: the manual (the README, shipped in the package) opened in Blender's
Text Editor, and a bug report filled in with what a developer needs, copied to the clipboard.
Both are in Help › Lanteri and Object › Lanteri (menus.py)."""

import os
import platform

import bpy

from . import core, live

MANUAL_TEXT = "Lanteri Manual"
REPORT_TEXT = "Lanteri Bug Report"


def package_info():
    from .. import bl_info

    return bl_info


def manual_path():
    """The README: in the package (the release zip puts it there) or, from a source checkout,
    two folders up."""
    here = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    for path in (os.path.join(here, "README.md"),
                 os.path.join(os.path.dirname(os.path.dirname(here)), "README.md")):
        if os.path.isfile(path):
            return path
    return None


def _show_in(area, text):
    space = area.spaces.active
    space.text = text
    space.top = 0  # from its first line
    space.show_word_wrap = True
    area.tag_redraw()


def show_text(context, text):
    """Shows ``text`` in a Text Editor: one already open, else a new window (none headless)."""
    for window in context.window_manager.windows:
        for area in window.screen.areas:
            if area.type == "TEXT_EDITOR":
                _show_in(area, text)
                return True
    if bpy.app.background or context.window is None:
        return False
    before = set(context.window_manager.windows)
    try:
        bpy.ops.wm.window_new()
    except RuntimeError:
        return False
    for window in context.window_manager.windows:
        if window not in before:
            area = window.screen.areas[0]
            area.type = "TEXT_EDITOR"
            _show_in(area, text)
            return True
    return False


def _fill_text(name, body):
    text = bpy.data.texts.get(name) or bpy.data.texts.new(name)
    text.clear()
    text.write(body)
    text.cursor_set(0)
    return text


def bug_report(context):
    """The report's text: versions, the machine, and the active object's Lanteri state."""
    info = package_info()
    lines = [
        "## What happened (steps, what you expected, what you got)",
        "",
        "",
        "## About this machine (filled in by Lanteri)",
        f"- Lanteri {'.'.join(map(str, info['version']))}",
        f"- Blender {bpy.app.version_string} ({'background' if bpy.app.background else 'UI'})",
        f"- Python {platform.python_version()} on {platform.platform()}",
        f"- native core: {'loaded' if core.available() else f'not loaded ({core.error()})'}",
    ]
    obj = context.active_object
    if obj is not None and obj.type == "MESH":
        mesh, settings = obj.data, obj.lanteri
        keys = mesh.shape_keys.key_blocks if mesh.shape_keys else ()
        lines += [
            f"- object '{obj.name}': {len(mesh.vertices)} vertices, {len(mesh.polygons)} faces, "
            f"mode {obj.mode}, shape keys [{', '.join(k.name for k in keys)}]",
            f"- planes: method {settings.method}, {len(settings.regions)} planes, "
            f"{len(settings.borders)} borders",
            f"- live: {'running' if live.live_session() is not None else 'off'}",
        ]
        for label, message in (("status", settings.status), ("warning", settings.warning),
                               ("error", settings.error)):
            if message:
                lines.append(f"- last {label}: {message}")
    lines.append(f"- tracker: {info.get('tracker_url', '')}")
    return "\n".join(lines) + "\n"


class LANTERI_OT_manual(bpy.types.Operator):
    """Read the Lanteri manual in Blender's Text Editor (works offline)"""

    bl_idname = "lanteri.manual"
    bl_label = "Lanteri Manual"

    def execute(self, context):
        path = manual_path()
        if path is None:
            self.report({"ERROR"}, "The manual (README.md) is not in this installation: see "
                        f"{package_info()['doc_url']}")
            return {"CANCELLED"}
        with open(path, encoding="utf-8") as f:
            text = _fill_text(MANUAL_TEXT, f.read())
        if not show_text(context, text):
            self.report({"INFO"}, f"The manual is in the Text Editor as '{MANUAL_TEXT}'")
        return {"FINISHED"}


class LANTERI_OT_bug_report(bpy.types.Operator):
    """Write a bug report with this machine's details and the object's Lanteri state, and copy
    it to the clipboard to paste into the tracker"""

    bl_idname = "lanteri.bug_report"
    bl_label = "Report a Bug …"

    def execute(self, context):
        body = bug_report(context)
        text = _fill_text(REPORT_TEXT, body)
        context.window_manager.clipboard = body
        show_text(context, text)
        self.report({"INFO"}, f"Bug report copied to the clipboard (also in the Text Editor as "
                    f"'{REPORT_TEXT}'): paste it at {package_info()['tracker_url']}")
        return {"FINISHED"}


CLASSES = (LANTERI_OT_manual, LANTERI_OT_bug_report)
