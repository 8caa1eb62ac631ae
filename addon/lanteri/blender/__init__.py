"""Everything of Lanteri that imports ``bpy`` (the glTF add-on's ``blender/`` side of the split).

    properties  state on the Object (saved in the .blend)
    core        the native core, and the one message for when it is missing
    meshio      Blender meshes in and out of the core: arrays, regions, landmarks
    regions     segmentation into planes (prepare / compute in a worker / store)
    live        the live session, the set-up cache, what the overlay draws
    looks       every control as one look dict (the CLI's --params format), validated
    jobs        slow steps in a worker thread, polled by a modal timer
    undo        one undo step per Live session
    operators   add head, segment, stylize (live or once), borders, looks, before/after
    overlay     borders, anchors and plane colours drawn in the viewport (gpu module)
    preview     a drag on a big mesh drawn from the core's output, where shape keys are slow
    turntable   a camera orbit and lights, rendering a before/after turntable (scene level)
    panels      the sidebar tab "Lanteri"; menus: Object > Lanteri, Add > Mesh
    compat      every Blender-version difference
"""

import bpy

from . import (live, menus, operators, overlay, panels, preview, properties, support,
               turntable, undo)

CLASSES = (properties.CLASSES + turntable.PROPERTY_CLASSES + operators.CLASSES + support.CLASSES
           + turntable.CLASSES + menus.CLASSES + panels.CLASSES + turntable.PANEL_CLASSES)


def _end_live_session():
    """Cancels a live session (restoring its shape keys and sliders) and drops every cached
    Stylizer."""
    session = live.live_session()
    if session is not None:
        session.request = "cancel"
        try:
            session.cancel()
        finally:
            live.set_live_session(None)
            session.remove_timer()
    undo.release()
    live.forget()
    overlay.forget()
    preview.forget()


@bpy.app.handlers.persistent
def _on_load_pre(*_args):
    """A new file: end a live session and drop Stylizers cached for the old file's objects."""
    _end_live_session()


@bpy.app.handlers.persistent
def _on_undo_pre(*_args):
    """Undo or redo while live: the session ends without touching the data the undo replaces
    (the undo step already holds the shape keys and sliders as they were)."""
    session = live.live_session()
    if session is not None:
        session.abandon()
        session.request = "cancel"


_HANDLERS = (("load_pre", _on_load_pre), ("undo_pre", _on_undo_pre), ("redo_pre", _on_undo_pre))


def register():
    undo.recover()
    for cls in CLASSES:
        bpy.utils.register_class(cls)
    properties.register()
    turntable.register()
    menus.register()
    preview.register()
    overlay.register()
    for name, handler in _HANDLERS:
        getattr(bpy.app.handlers, name).append(handler)


def unregister():
    for name, handler in _HANDLERS:
        handlers = getattr(bpy.app.handlers, name)
        if handler in handlers:
            handlers.remove(handler)
    _end_live_session()
    overlay.unregister()
    preview.unregister()
    menus.unregister()
    turntable.unregister()
    properties.unregister()
    for cls in reversed(CLASSES):
        bpy.utils.unregister_class(cls)
