"""Lanteri: sculptural stylization of 3D head scans.

Outside Blender this is a plain Python package (``import lanteri``); inside Blender the same
package is the add-on, and ``register()`` loads the ``blender`` subpackage, the only place that
imports ``bpy``.
"""

bl_info = {
    "name": "Lanteri",
    "author": "Lanteri developers",
    "version": (0, 1, 0),
    "blender": (3, 4, 0),
    "location": "View3D > Sidebar > Lanteri",
    "description": "Sculptural stylization: exaggerate the planes of the head",
    "category": "Mesh",
    "doc_url": "https://github.com/lanteri/lanteri#readme",
    "tracker_url": "https://github.com/lanteri/lanteri/issues",
}

__all__ = [
    "LANDMARK_NAMES",
    "Abstraction",
    "Cancelled",
    "FitResult",
    "InputError",
    "Stylizer",
    "abstract",
    "builtin_head",
    "check_mesh",
    "face_template",
    "fit_template",
    "load_mesh",
    "measure",
    "save_mesh",
    "segment_vsa",
    "BORDER_CONTROLS",
    "CONTROLS",
    "REGION_CONTROLS",
    "load_look",
    "preset",
    "preset_names",
    "save_look",
]

try:
    from .api import (  # noqa: F401
        LANDMARK_NAMES,
        Abstraction,
        Cancelled,
        FitResult,
        InputError,
        Stylizer,
        abstract,
        builtin_head,
        check_mesh,
        face_template,
        fit_template,
        load_mesh,
        measure,
        save_mesh,
        segment_vsa,
    )
    from .looks import (  # noqa: F401
        BORDER_CONTROLS,
        CONTROLS,
        REGION_CONTROLS,
        load_look,
        preset,
        preset_names,
        save_look,
    )

    CORE_ERROR = None
except ImportError as error:  # the native core is missing or built for another Python
    CORE_ERROR = error

    def __getattr__(name):
        """Outside Blender, what the core's absence means, at the first use of the API."""
        if name not in __all__:
            raise AttributeError(f"module 'lanteri' has no attribute {name!r}")
        raise ImportError(f"lanteri.{name} needs the native core, which did not load: "
                          f"{CORE_ERROR}") from CORE_ERROR


def register():
    from . import blender

    blender.register()


def unregister():
    from . import blender

    blender.unregister()
