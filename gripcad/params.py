"""Typed, frozen template parameters: field metadata (unit, bounds, design flag), TOML I/O, validation.

A template declares its parameters as a frozen dataclass whose fields are made with :func:`param`::

    @dataclass(frozen=True)
    class Params:
        palm_width_mm: float = param(25.4, unit="mm", bounds=(0.5, 100.0), design=True,
                                     doc="distance between the two spring-link base pivots")

Everything else (schema tables, params files, design vectors) is derived from that metadata here, so
that no template re-implements it and no dict of loose values travels through the code.
"""

from __future__ import annotations

import dataclasses
import difflib
import math
import tomllib
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from gripcad.errors import ParamsError

_META = "gripcad"


@dataclass(frozen=True)
class ParamInfo:
    """One parameter's schema entry."""

    name: str
    default: Any
    unit: str  # "mm", "rad", "N", "kg", "g/cm^3", "-" (dimensionless), "bool", ...
    bounds: tuple[float, float] | None
    design: bool
    doc: str
    type: type


def param(default, *, unit: str, bounds: tuple[float, float] | None = None, design: bool = False,
          doc: str = ""):
    """A dataclass field carrying gripcad's schema metadata."""
    return dataclasses.field(
        default=default,
        metadata={_META: {"unit": unit, "bounds": bounds, "design": design, "doc": doc}},
    )


def schema(cls_or_obj) -> tuple[ParamInfo, ...]:
    """The schema of a params dataclass (or instance), in declaration order."""
    out = []
    for f in dataclasses.fields(cls_or_obj):
        meta = f.metadata.get(_META)
        if meta is None:
            continue
        typ = type(f.default)
        out.append(ParamInfo(f.name, f.default, meta["unit"], meta["bounds"], meta["design"], meta["doc"], typ))
    return tuple(out)


def info(cls_or_obj, name: str) -> ParamInfo:
    """The schema entry for one field; :class:`ParamsError` naming the closest key if unknown."""
    for p in schema(cls_or_obj):
        if p.name == name:
            return p
    raise ParamsError(_unknown_key_message(name, [p.name for p in schema(cls_or_obj)]))


def _unknown_key_message(key: str, known: list[str]) -> str:
    close = difflib.get_close_matches(key, known, n=1, cutoff=0.0)
    hint = f"; did you mean '{close[0]}'?" if close else ""
    return f"unknown parameter '{key}'{hint}"


def check_bounds(obj) -> None:
    """Raise :class:`ParamsError` (one line) for a value of the wrong type or outside its bounds."""
    for p in schema(obj):
        v = getattr(obj, p.name)
        if p.type is bool:
            if not isinstance(v, bool):
                raise ParamsError(f"parameter '{p.name}' must be true or false, got {v!r}")
            continue
        if p.type in (int, float):
            if isinstance(v, bool) or not isinstance(v, (int, float)):
                raise ParamsError(f"parameter '{p.name}' must be a number [{p.unit}], got {v!r}")
            if not math.isfinite(v):
                raise ParamsError(f"parameter '{p.name}' must be finite, got {v!r}")
            if p.bounds is not None and not (p.bounds[0] <= v <= p.bounds[1]):
                raise ParamsError(
                    f"parameter '{p.name}' = {v:g} {p.unit} is outside its bounds "
                    f"[{p.bounds[0]:g}, {p.bounds[1]:g}] {p.unit}"
                )


def from_mapping(cls, values: dict[str, Any], base=None, *, aliases: dict[str, tuple[str, ...]] | None = None):
    """Build ``cls`` from ``values`` on top of ``base`` (default: the schema defaults).

    ``aliases`` maps a convenience key to the fields it sets (e.g. a symmetric ``proximal_length_mm`` that
    sets both ``proximal_left_mm`` and ``proximal_right_mm``). Unknown keys raise :class:`ParamsError`
    naming the closest known key. Ints are accepted for float fields.
    """
    aliases = aliases or {}
    known = [p.name for p in schema(cls)]
    types = {p.name: p.type for p in schema(cls)}
    changes: dict[str, Any] = {}
    for key, val in values.items():
        targets = aliases.get(key, (key,))
        for t in targets:
            if t not in types:
                raise ParamsError(_unknown_key_message(key, known + list(aliases)))
            if types[t] is float and isinstance(val, int) and not isinstance(val, bool):
                val = float(val)
            changes[t] = val
    obj = dataclasses.replace(base, **changes) if base is not None else cls(**changes)
    check_bounds(obj)
    return obj


def load_toml(cls, path: str | Path, base=None, *, aliases=None):
    """Load a params TOML file (keys at top level) into ``cls``; one-line errors for every problem."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise ParamsError(f"params file not found: {path}") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise ParamsError(f"cannot read params file {path}: {exc}") from None
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ParamsError(f"params file {path} is not valid TOML: {exc}") from None
    for key, val in data.items():
        if isinstance(val, dict):
            raise ParamsError(f"params file {path}: keys must be at top level, found table [{key}]")
    return from_mapping(cls, data, base, aliases=aliases)


def to_toml(obj, *, header: str = "", only: list[str] | None = None) -> str:
    """Serialise params to TOML (every field, or ``only`` these), with units as comments."""
    lines = [f"# {h}" for h in header.splitlines()] if header else []
    for p in schema(obj):
        if only is not None and p.name not in only:
            continue
        v = getattr(obj, p.name)
        if isinstance(v, bool):
            s = "true" if v else "false"
        elif isinstance(v, float):
            s = repr(float(v))
        elif isinstance(v, int):
            s = str(v)
        else:
            s = '"' + str(v).replace("\\", "\\\\").replace('"', '\\"') + '"'
        lines.append(f"{p.name} = {s}  # [{p.unit}] {p.doc}".rstrip())
    return "\n".join(lines) + "\n"


def as_dict(obj) -> dict[str, Any]:
    """Params as a plain JSON-able dict (for reports; never passed back into code)."""
    return {p.name: getattr(obj, p.name) for p in schema(obj)}
