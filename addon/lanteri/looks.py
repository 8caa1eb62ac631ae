"""Looks: every control of the stylization as one value, shared with the CLI and the add-on.

The controls' names, defaults, ranges, labels and tooltips come from the native core's one table
(``core/look.h``); so do the checks. A look as Python data is the JSON format of
``lanteri stylize --save-params``::

    {"exaggeration": 1.0, ..., "lanteri": True,
     "borders": [{"regions": [i, j], "exaggeration": s_ij, "smoothing": s}],
     "regions": [{"region": r, "planarize": mu_r}]}

Bad values raise ``InputError`` (a ``ValueError``) with one sentence naming the control.
"""

from __future__ import annotations

import json
import os
from typing import Mapping, NamedTuple, Union

from . import _core


class Control(NamedTuple):
    """One control: ``name`` as looks spell it, the paper's ``symbol``, the add-on's ``label``
    and ``tooltip``, ``kind`` ("float" or "bool"), ``default`` and the range [min, max]
    (or [min, max) when ``max_open``)."""

    name: str
    symbol: str
    label: str
    tooltip: str
    kind: str
    default: Union[float, bool]
    min: float
    max: float
    max_open: bool

    def allows(self, x: float) -> bool:
        return self.min <= x and (x < self.max if self.max_open else x <= self.max)

    @property
    def range_text(self) -> str:
        return f"[{self.min:g}, {self.max:g}{')' if self.max_open else ']'}"


CONTROLS: tuple = tuple(Control(**c) for c in _core.CONTROLS)
BORDER_CONTROLS: tuple = tuple(Control(**c) for c in _core.BORDER_CONTROLS)
REGION_CONTROLS: tuple = tuple(Control(**c) for c in _core.REGION_CONTROLS)

LookSource = Union[str, os.PathLike, Mapping]


def _native(look: LookSource):
    """A validated native look from a dict or the path of a look file."""
    if isinstance(look, _core.Look):
        return look
    if isinstance(look, (str, os.PathLike)):
        return _core.load_look_file(os.fspath(look))
    if isinstance(look, Mapping):
        return _core.look_from_object(dict(look))
    raise _core.InputError(
        f"a look is a dict or the path of a look file, got a {type(look).__name__}"
    )


def _as_dict(native) -> dict:
    return json.loads(_core.look_to_json(native))


def load_look(source: LookSource) -> dict:
    """A look from a file path or a dict, validated and normalized: every global control present
    (defaults filled in), ``borders`` and ``regions`` lists, unset per-border values left out."""
    return _as_dict(_native(source))


def save_look(path: Union[str, os.PathLike], look: LookSource) -> None:
    """Validates ``look`` and writes it with every control, as the CLI's ``--save-params`` does."""
    text = _core.look_to_json(_native(look))
    with open(os.fspath(path), "w", encoding="utf-8") as f:
        f.write(text)


def preset_names() -> list:
    """The built-in looks' names, in display order."""
    return list(_core.preset_names())


def preset(name: str) -> dict:
    """A built-in look (with its one-line ``description``), normalized like ``load_look``."""
    return _as_dict(_core.preset(str(name)))


def controls_markdown() -> str:
    """The README's table of controls, made from the one table."""
    rows = ["| control | Blender label | paper | default | range | what it does |",
            "|---|---|---|---|---|---|"]

    def row(prefix, c):
        default = ("on" if c.default else "off") if c.kind == "bool" else f"{c.default:g}"
        if prefix and c.name != "exaggeration":  # unset per-border/region values follow the global
            default = "global"
        span = "on / off" if c.kind == "bool" else c.range_text
        rows.append(f"| {prefix}{c.name} | {c.label} | {c.symbol} | {default} | {span} "
                    f"| {c.tooltip} |")

    for c in CONTROLS:
        row("", c)
    for c in BORDER_CONTROLS:
        row("borders[].", c)
    for c in REGION_CONTROLS:
        row("regions[].", c)
    return "\n".join(rows) + "\n"
