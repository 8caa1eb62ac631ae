"""The native core as the add-on sees it: the one home of "the core could not be loaded".

``api`` is ``lanteri.api`` or None when ``_core`` is missing or built for another Python; the
panel then shows ``error()`` and every operator's poll says ``MISSING``.
"""

try:
    from .. import api
except ImportError:  # the native core is missing or built for another Python
    api = None

MISSING = "The native core of Lanteri is missing (see the Lanteri tab)"


def package():
    """The ``lanteri`` package itself (``lanteri`` or ``bl_ext.<repo>.lanteri``): where the shared
    contracts live (``fit_template``, ``load_look``, ``preset`` ...)."""
    import importlib

    return importlib.import_module(__package__.rpartition(".")[0])


def has(name):
    """True if the package offers ``name`` (and the core loaded)."""
    return api is not None and hasattr(package(), name)


def available():
    return api is not None


def error():
    """The ImportError that kept the core from loading, or None."""
    from .. import CORE_ERROR

    return CORE_ERROR


def explanation():
    """What the panel says when the core is missing, in two sentences."""
    return ("The native core of Lanteri could not be loaded: it is built for Python 3.11 on "
            f"Linux x64. {error()}")
