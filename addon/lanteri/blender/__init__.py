"""Everything of Lanteri that imports ``bpy`` (the glTF add-on's ``blender/`` side of the split).

    properties  state on the Object (saved in the .blend)
    session     Blender meshes in and out of the core; the live session behind the modal operator
    operators   segment, stylize live, select border, looks
    overlay     region borders and anchors drawn in the viewport (gpu module)
    panels      the sidebar tab "Lanteri"
    compat      every Blender-version difference
"""

import bpy

from . import operators, overlay, panels, properties, session

CLASSES = properties.CLASSES + operators.CLASSES + panels.CLASSES


def _end_live_session():
    """Cancels a live session (restoring its shape key) and drops every cached Stylizer."""
    live = session.live_session()
    if live is not None:
        live.request = "cancel"
        live.cancel()
        session.set_live_session(None)
    session.forget()


@bpy.app.handlers.persistent
def _on_load_pre(*_args):
    """A new file: end a live session and drop Stylizers cached for the old file's objects."""
    _end_live_session()


def register():
    for cls in CLASSES:
        bpy.utils.register_class(cls)
    properties.register()
    overlay.register()
    bpy.app.handlers.load_pre.append(_on_load_pre)


def unregister():
    if _on_load_pre in bpy.app.handlers.load_pre:
        bpy.app.handlers.load_pre.remove(_on_load_pre)
    _end_live_session()
    overlay.unregister()
    properties.unregister()
    for cls in reversed(CLASSES):
        bpy.utils.unregister_class(cls)
