"""Looks: every stylization control of an object as one dict, in the CLI's ``--params`` format.

A look is {global name: value, "lanteri": bool, "borders": [{"regions": [i, j],
"exaggeration", "smoothing"}], "regions": [{"region": r, "planarize"}]}; i, j and r may be face
template plane names instead ("brow_l"), which apply on a mesh the template segmented. When the package offers
``lanteri.load_look`` / ``save_look`` / ``preset`` (the format's one definition, shared with the
CLI), they validate and normalize; until then the checks below stand in. Applying a look is
all-or-nothing: it is validated whole before a single property changes.
"""

import json
import math

from . import core
from .meshio import LanteriError
from .properties import GLOBAL_KEYS, find_border


def shared_format():
    """True when the package defines the look format itself (``lanteri.load_look``)."""
    return hasattr(core.package(), "load_look")


def preset_names():
    package = core.package()
    return list(package.preset_names()) if hasattr(package, "preset_names") else []


def preset(name):
    return dict(core.package().preset(name))


def from_settings(settings, everything=False, by_plane=False):
    """The look of ``settings`` (``obj.lanteri``). Border and region entries at their defaults are
    left out unless ``everything`` (then every border and region is listed). ``by_plane``: name
    the regions by their face-template plane where they have one, so that the look carries over
    to other scans the template segmented."""
    # Only names that stand for one region: a plane split in patches keeps its ids, so a saved
    # look gives each patch its own value back.
    count = {}
    for r in settings.regions:
        count[r.plane] = count.get(r.plane, 0) + 1
    plane = {r.region: r.plane for r in settings.regions
             if r.plane and count[r.plane] == 1} if by_plane else {}

    def pair(b):
        names = [plane.get(b.region), plane.get(b.other)]
        return names if all(names) else [b.region, b.other]

    look = {name: float(getattr(settings, name)) for name in GLOBAL_KEYS}
    look["lanteri"] = bool(settings.lanteri)
    look["borders"] = [
        {"regions": pair(b), "exaggeration": float(b.exaggeration),
         **({"smoothing": float(b.smoothing)} if b.use_smoothing else {})}
        for b in settings.borders
        if everything or b.exaggeration != 1.0 or b.use_smoothing
    ]
    look["regions"] = [
        {"region": plane.get(r.region, r.region), "planarize": float(r.planarize)}
        for r in settings.regions if r.use_planarize
    ]
    return look


def _number(where, value, low=None, high=None):
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise LanteriError(f"{where} must be a number, not {json.dumps(value)}.")
    value = float(value)
    if not math.isfinite(value):
        raise LanteriError(f"{where} must be a finite number, not {value}.")
    if (low is not None and value < low) or (high is not None and value > high):
        raise LanteriError(f"{where} must be between {low:g} and {high:g}, not {value:g}.")
    return value


def _ranges(settings):
    """(min, max) of each global control, read from the properties themselves."""
    ranges = {}
    for name in GLOBAL_KEYS:
        prop = settings.bl_rna.properties[name]
        ranges[name] = (prop.hard_min, prop.hard_max)
    return ranges


def validate(look, settings):
    """A normalized copy of ``look`` that fits ``settings``'s ranges; raises LanteriError naming
    the first bad entry. Unknown keys are refused (a typo would otherwise be ignored)."""
    if isinstance(look, dict):
        look = {k: v for k, v in look.items() if k != "description"}  # presets carry one
    if not isinstance(look, dict) or not any(k in look for k in GLOBAL_KEYS + ("borders",)):
        raise LanteriError("This file is not a Lanteri look (as written by Save Look or "
                           "`lanteri stylize --save-params`).")
    known = set(GLOBAL_KEYS) | {"lanteri", "borders", "regions"}
    unknown = sorted(set(look) - known)
    if unknown:
        raise LanteriError(f"The look has an unknown control '{unknown[0]}'.")
    if shared_format():
        try:
            look = core.package().load_look(look)
        except ValueError as error:  # InputError: one sentence naming the control
            raise LanteriError(f"This look cannot be used: {error}") from None
        look = {k: v for k, v in look.items() if k in known}
    ranges = _ranges(settings)
    clean = {}
    for name in GLOBAL_KEYS:
        if name in look:
            clean[name] = _number(f"'{name}'", look[name], *ranges[name])
    if "lanteri" in look:
        if not isinstance(look["lanteri"], bool):
            raise LanteriError("'lanteri' must be true or false.")
        clean["lanteri"] = look["lanteri"]
    borders = look.get("borders", [])
    if not isinstance(borders, list):
        raise LanteriError("'borders' must be a list.")
    clean["borders"] = []
    for k, entry in enumerate(borders):
        where = f"border {k + 1}"
        pair = entry.get("regions") if isinstance(entry, dict) else None
        named = isinstance(pair, list) and len(pair) == 2 and all(
            isinstance(x, str) and x for x in pair)
        if not named and (not isinstance(pair, list) or len(pair) != 2
                          or not all(isinstance(x, int) and not isinstance(x, bool) for x in pair)):
            raise LanteriError(f"The look's {where} needs \"regions\": [i, j] (two integers, "
                               "or two plane names of the face template).")
        item = {"regions": list(pair) if named else [int(pair[0]), int(pair[1])],
                "exaggeration": _number(f"The look's {where} exaggeration",
                                        entry.get("exaggeration", 1.0), 0.0, 10.0)}
        if entry.get("smoothing") is not None:
            item["smoothing"] = _number(f"The look's {where} smoothing", entry["smoothing"],
                                        0.0, settings.bl_rna.properties["smoothing"].hard_max)
        clean["borders"].append(item)
    regions = look.get("regions", [])
    if not isinstance(regions, list):
        raise LanteriError("'regions' must be a list.")
    clean["regions"] = []
    for k, entry in enumerate(regions):
        region = entry.get("region") if isinstance(entry, dict) else None
        if region == "" or not isinstance(region, str) and (
                not isinstance(region, int) or isinstance(region, bool) or region < 0):
            raise LanteriError(f"The look's region entry {k + 1} needs \"region\": an index "
                               "(or a plane name of the face template).")
        if entry.get("planarize") is None:
            continue
        clean["regions"].append({"region": region, "planarize": _number(
            f"The look's region {region} planarize", entry["planarize"], 0.0, 1.0)})
    return clean


def apply(settings, look):
    """Sets the controls from ``look``, all or nothing; returns how many of its border and
    region entries do not match these regions (they are skipped)."""
    look = validate(look, settings)  # raises before anything changed
    for name in GLOBAL_KEYS:
        if name in look:
            setattr(settings, name, look[name])
    if "lanteri" in look:
        settings.lanteri = look["lanteri"]
    skipped = 0
    for border in settings.borders:
        border.exaggeration, border.use_smoothing = 1.0, False
    for entry in look["borders"]:
        matches = _named_borders(settings, *entry["regions"]) \
            if isinstance(entry["regions"][0], str) else [find_border(settings, *entry["regions"])]
        matches = [border for border in matches if border is not None]
        if not matches:
            skipped += 1
            continue
        for border in matches:
            border.exaggeration = entry["exaggeration"]
            border.use_smoothing = "smoothing" in entry
            if "smoothing" in entry:
                border.smoothing = entry["smoothing"]
    for region in settings.regions:
        region.use_planarize = False
    for entry in look["regions"]:
        r = entry["region"]
        matches = [region for region in settings.regions if region.plane == r] \
            if isinstance(r, str) else settings.regions[r:r + 1]
        if not matches:
            skipped += 1
            continue
        for region in matches:
            region.use_planarize = True
            region.planarize = entry["planarize"]
    return skipped


def _named_borders(settings, a, b):
    """The borders between the regions whose template plane is ``a`` and those whose is ``b``."""
    plane = {region.region: region.plane for region in settings.regions if region.plane}
    return [border for border in settings.borders
            if border.other >= 0 and {plane.get(border.region), plane.get(border.other)} == {a, b}
            and a != b]


def save(path, look):
    """Writes ``look`` as JSON (through ``lanteri.save_look`` when the package has it)."""
    package = core.package()
    if hasattr(package, "save_look"):
        package.save_look(path, look)
        return
    import os
    import tempfile

    folder = os.path.dirname(os.path.abspath(path))
    handle, temporary = tempfile.mkstemp(dir=folder, prefix=".lanteri-look-", suffix=".json")
    try:
        with os.fdopen(handle, "w", encoding="utf-8") as f:
            json.dump(look, f, indent=2)
        os.replace(temporary, path)
    except BaseException:
        if os.path.exists(temporary):
            os.remove(temporary)
        raise


def load(path):
    """The look in the JSON file ``path`` (not yet validated against an object)."""
    with open(path, encoding="utf-8") as f:
        return json.load(f)


def stylizer_state(look):
    """The look as {key: comparable value} for pushing only what changed to the core:
    "params" -> dict of globals, ("border", i, j) -> (s_ij or None, smoothing or None),
    ("region", r) -> mu_r or None. ``look`` lists every border (``everything=True``)."""
    params = {name: look[name] for name in GLOBAL_KEYS}
    params["lanteri"] = look["lanteri"]
    state = {"params": tuple(sorted(params.items()))}
    for entry in look["borders"]:
        i, j = entry["regions"]
        state[("border", i, j)] = (entry["exaggeration"] if j >= 0 else None,
                                   entry.get("smoothing"))
    for entry in look["regions"]:
        state[("region", entry["region"])] = entry["planarize"]
    return state


def push(stylizer, state, applied, region_count):
    """Pushes the entries of ``state`` that differ from ``applied`` to ``stylizer`` and records
    them in ``applied``; regions missing from ``state`` follow the global value. True if any."""
    changed = False
    for r in range(region_count):
        state.setdefault(("region", r), None)
    for key, value in state.items():
        if applied.get(key, ()) == value:
            continue
        if key == "params":
            stylizer.set_params(**dict(value))
        elif key[0] == "border":
            stylizer.set_border(key[1], key[2], exaggeration=value[0], smoothing=value[1])
        else:
            stylizer.set_region(key[1], planarize=value)
        applied[key] = value
        changed = True
    return changed

