"""Build frozen, typed dataclasses from YAML mappings, naming the file and field on error.

A parameter field is declared with :func:`quantity`, which records its unit and
its allowed range in the dataclass metadata. :func:`build` walks a dataclass
type and a mapping together; it rejects unknown keys (suggesting the closest
known name), missing required keys, wrong types and out-of-range values, each
as one :class:`~dil_app.errors.ConfigError` naming ``file`` and the dotted
field path (``suspension.front.wheel_rate``).

It sits at the bottom of the package, beside :mod:`dil_app.errors`: the pure rooms
(``vehicle``, ``ecu``, ``track``, ``audio``) declare their frozen parameter classes with
it, and :mod:`dil_app.config`, which knows the files, builds them.

Field types: ``float``, ``int``, ``str``, ``bool``, nested dataclasses, ``tuple[X, ...]``,
fixed ``tuple[X, Y]``, ``X | None``, ``Mapping[str, X]`` (a mapping of free names to X,
each checked at ``path.name``; built as a read-only mapping) and any class with a
``from_config(value, file, path)`` classmethod (tagged unions). A field's ``doc`` says
what a value of the wrong kind should have been for text, mapping and nested fields
(``must be text (a controller name or null), got 5``).
"""

from __future__ import annotations

import dataclasses
import difflib
import math
import reprlib
import types
import typing
from collections.abc import Mapping
from types import MappingProxyType
from typing import Any

from dil_app.errors import ConfigError

_MISSING = dataclasses.MISSING

_REPR = reprlib.Repr()
_REPR.maxlevel, _REPR.maxlist, _REPR.maxdict, _REPR.maxtuple = 2, 4, 4, 4
_REPR.maxstring = _REPR.maxother = SHOWN_CHARS = 60


def shown(value: Any) -> str:
    """``repr(value)`` cut to about 60 characters, for error messages that echo a file's value.

    Bounded in time and memory whatever the value (reprlib stops at a few levels and items):
    a value from an alias bomb, or a 1 MB string, is never expanded.

    Args:
        value: The value read from a file.

    Returns:
        Its short representation.
    """
    text = _REPR.repr(value)
    return text if len(text) <= SHOWN_CHARS else text[:SHOWN_CHARS - 3] + "..."


def quantity(
    unit: str,
    *,
    gt: float | None = None,
    ge: float | None = None,
    lt: float | None = None,
    le: float | None = None,
    default: Any = _MISSING,
    doc: str = "",
) -> Any:
    """Declare a numeric field with its unit and bounds (checked by :func:`build`).

    Args:
        unit: The field's unit as written in the files (``"m/s^2"``; ``"-"`` for none).
        gt: Exclusive lower bound.
        ge: Inclusive lower bound.
        lt: Exclusive upper bound.
        le: Inclusive upper bound.
        default: The value when the file leaves the field out; none makes it required.
        doc: What the field means, for readers of the class.

    Returns:
        A :func:`dataclasses.field` carrying the unit and bounds in its metadata.
    """
    meta = {"unit": unit, "gt": gt, "ge": ge, "lt": lt, "le": le, "doc": doc}
    if default is _MISSING:
        return dataclasses.field(metadata=meta)
    return dataclasses.field(default=default, metadata=meta)


def _check_range(value: float, meta: Mapping[str, Any], file: str, path: str) -> None:
    unit = meta.get("unit", "")
    u = f" {unit}" if unit and unit != "-" else ""
    if meta.get("gt") is not None and not value > meta["gt"]:
        raise ConfigError(file, path, f"must be > {meta['gt']}{u}, got {value}")
    if meta.get("ge") is not None and not value >= meta["ge"]:
        raise ConfigError(file, path, f"must be >= {meta['ge']}{u}, got {value}")
    if meta.get("lt") is not None and not value < meta["lt"]:
        raise ConfigError(file, path, f"must be < {meta['lt']}{u}, got {value}")
    if meta.get("le") is not None and not value <= meta["le"]:
        raise ConfigError(file, path, f"must be <= {meta['le']}{u}, got {value}")


def _as_float(value: Any, file: str, path: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ConfigError(file, path, f"must be a number, got {shown(value)}")
    v = float(value)
    if not math.isfinite(v):
        raise ConfigError(file, path, f"must be finite, got {shown(value)}")
    return v


def _convert(tp: Any, value: Any, meta: Mapping[str, Any], file: str, path: str) -> Any:
    origin = typing.get_origin(tp)
    if hasattr(tp, "from_config"):  # tagged union, e.g. coupling models looked up by `type`
        return tp.from_config(value, file, path)
    if dataclasses.is_dataclass(tp):
        if meta.get("doc") and not isinstance(value, Mapping):
            raise ConfigError(file, path, f"must be {meta['doc']}, got {shown(value)}")
        return build(tp, value, file, path)
    if tp is float:
        v = _as_float(value, file, path)
        _check_range(v, meta, file, path)
        return v
    if tp is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise ConfigError(file, path, f"must be a whole number, got {shown(value)}")
        _check_range(value, meta, file, path)
        return int(value)
    if tp is str:
        if not isinstance(value, str):
            what = f"text ({meta['doc']})" if meta.get("doc") else "text"
            raise ConfigError(file, path, f"must be {what}, got {shown(value)}")
        return value
    if tp is bool:
        if not isinstance(value, bool):
            raise ConfigError(file, path, f"must be true or false, got {shown(value)}")
        return value
    if origin is tuple:
        args = typing.get_args(tp)
        if not isinstance(value, (list, tuple)):
            raise ConfigError(file, path, f"must be a list, got {shown(value)}")
        if len(args) == 2 and args[1] is Ellipsis:
            return tuple(_convert(args[0], v, meta, file, f"{path}[{i}]") for i, v in enumerate(value))
        if len(value) != len(args):
            raise ConfigError(file, path, f"must be a list of {len(args)} values, got {len(value)}")
        return tuple(_convert(a, v, meta, file, f"{path}[{i}]") for i, (a, v) in enumerate(zip(args, value)))
    if origin in (Mapping, dict):
        key_type, value_type = typing.get_args(tp)
        if key_type is not str:
            raise TypeError(f"schema: mapping keys must be str at {path}")  # programming error
        if not isinstance(value, Mapping):
            raise ConfigError(file, path, f"must be a mapping of {meta.get('doc') or 'names'}, got {shown(value)}")
        return MappingProxyType({str(k): _convert(value_type, v, meta, file, _join(path, str(k)))
                                 for k, v in value.items()})
    if origin in (typing.Union, types.UnionType):
        args = [a for a in typing.get_args(tp) if a is not type(None)]
        if value is None:
            return None
        return _convert(args[0], value, meta, file, path)
    raise TypeError(f"schema: unsupported field type {tp!r} at {path}")  # programming error


def convert(tp: Any, value: Any, file: str, path: str, meta: Mapping[str, Any] | None = None) -> Any:
    """Check and convert one value as :func:`build` does a field of type ``tp``.

    For ``from_config`` hooks (tagged unions) that parse part of a value themselves and hand
    the rest back to the builder.

    Args:
        tp: The field type (``float``, ``tuple[float, ...]``, a dataclass, ...).
        value: The value read from the file.
        file: The file's name, for error messages.
        path: The value's dotted field path.
        meta: Unit and bounds as :func:`quantity` records them (none: no range check).

    Returns:
        The converted value.

    Raises:
        ConfigError: A mistyped or out-of-range value, naming ``file`` and ``path``.
    """
    return _convert(tp, value, meta or {}, file, path)


def build(cls: type, data: Any, file: str, path: str = "") -> Any:
    """Construct dataclass ``cls`` from mapping ``data``; errors name ``file`` and field.

    Args:
        cls: A (frozen) dataclass whose fields are declared with :func:`quantity` or plain types.
        data: The mapping read from the file.
        file: The file's name, for error messages.
        path: The dotted field path of ``data`` inside the file (``""`` at the top).

    Returns:
        The instance, after its ``validate(file, path)`` method ran (when it has one).

    Raises:
        ConfigError: An unknown, missing, mistyped or out-of-range field, one line naming
            ``file`` and the field.
    """
    if not isinstance(data, Mapping):
        raise ConfigError(file, path or None, f"must be a mapping of fields, got {shown(data)}")
    hints = typing.get_type_hints(cls)
    fields = {f.name: f for f in dataclasses.fields(cls) if f.init}
    for key in data:
        if key not in fields:
            name = str(key) if len(str(key)) <= SHOWN_CHARS else str(key)[:SHOWN_CHARS - 3] + "..."
            close = difflib.get_close_matches(name, list(fields), n=1)
            hint = f" (did you mean '{close[0]}'?)" if close else ""
            known = ", ".join(fields)
            raise ConfigError(file, _join(path, name), f"unknown field{hint}; known fields: {known}")
    kwargs = {}
    for name, f in fields.items():
        fpath = _join(path, name)
        if name not in data:
            if f.default is _MISSING and f.default_factory is _MISSING:  # type: ignore[misc]
                unit = f.metadata.get("unit")
                u = f" [{unit}]" if unit else ""
                raise ConfigError(file, fpath, f"missing required field{u}")
            continue
        kwargs[name] = _convert(hints[name], data[name], f.metadata, file, fpath)
    obj = cls(**kwargs)
    check = getattr(obj, "validate", None)
    if check is not None:
        check(file, path)
    return obj


def _join(path: str, name: str) -> str:
    return f"{path}.{name}" if path else name


def deep_merge(base: Mapping[str, Any], over: Mapping[str, Any]) -> dict[str, Any]:
    """Merge ``over`` onto ``base``: mappings merge key by key, anything else replaces.

    A mapping whose ``type`` differs from the base's (a coupling model changed from
    ``haldex`` to ``viscous``) replaces the base mapping instead of merging with it.

    Args:
        base: The mapping merged onto (left unchanged).
        over: The mapping whose values win.

    Returns:
        A new merged mapping.
    """
    out = dict(base)
    for k, v in over.items():
        prev = out.get(k)
        if isinstance(v, Mapping) and isinstance(prev, Mapping) and v.get("type", prev.get("type")) == prev.get("type"):
            out[k] = deep_merge(out[k], v)
        else:
            out[k] = v
    return out
