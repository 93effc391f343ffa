"""Reader of ADAMS / MF-Tyre ``.tir`` tyre property files (PAC2002 = MF-Tyre 5.2 only).

File syntax
-----------
* ``[SECTION]`` headers; ``NAME = value`` lines; ``$`` and ``!`` start a comment
  (whole line or trailing); values are numbers (``1.0``, ``-2.5e-3``, Fortran
  ``1.0D+00``) or quoted strings (``'PAC2002'``).  Names are case-insensitive.
* Lines without ``=`` are ignored outside the coefficient sections (tables such
  as ``[SHAPE]``), and are an error inside them.

Accepted formats (anything else is rejected with a ConfigError)
---------------------------------------------------------------
* ``PROPERTY_FILE_FORMAT = 'PAC2002'`` (ADAMS name of the Magic Formula 2002 /
  MF-Tyre 5.2 equations) or ``'MF_05'`` (ADAMS name of TNO MF-Tyre 5.x files,
  same coefficient set).
* ``FITTYP = 6`` or ``FITTYP = 21``: the MF-Tyre "Magic Formula version number".
  6 is the MF 2002 / PAC2002 fit, 21 the TNO MF-Tyre 5.2 fit; both use the
  same equations and the same coefficient names (this is also how the public
  MFeval evaluator treats them).  FITTYP 61/62 (MF 6.1/6.2, with pressure terms
  and different Ky/Mz/My equations) and the older 5 (MF-Tyre 5.0/5.1) are
  rejected.  ``PROPERTY_FILE_FORMAT = 'USER'`` (MF-Tyre/MF-Swift files) is
  accepted only together with a FITTYP of 6 or 21.
* A file with both headers must agree; a file with neither is rejected.
* ``[UNITS]``, when present, must be SI (meter, newton, radian(s), kg, second):
  the reader does not convert units.

Fields and defaults
-------------------
The fields, their defaults and checks are those of :mod:`dil_app.vehicle.tire_params`
(``TIR_FIELDS``, ``DEFAULTS``, ``REQUIRED_FIELDS``), which this reader fills.
Inside the coefficient
sections (``*_COEFFICIENTS``) an unknown name is an error that suggests the
closest known name; elsewhere unknown names (``WIDTH``, ``Q_RE0``, ...) are
ignored unless they are a near-miss of a model field (then also an error).
``TYRESIDE`` ('LEFT'/'RIGHT', default 'LEFT') is kept but never used to mirror.
"""
from __future__ import annotations

import difflib
import re
from pathlib import Path

import numpy as np

from dil_app.config.text_file import read_bytes
from dil_app.errors import ConfigError
from dil_app.schema import shown
from dil_app.vehicle.tire_params import (
    KNOWN_UNUSED,
    REQUIRED_FIELDS,
    TIR_FIELDS,
    TireParams,
    params_from_mapping,
    suggest_field,
)

__all__ = ["load_tir"]

_COEFF_SECTIONS = frozenset({"SCALING_COEFFICIENTS", "LONGITUDINAL_COEFFICIENTS",
                             "OVERTURNING_COEFFICIENTS", "LATERAL_COEFFICIENTS",
                             "ROLLING_COEFFICIENTS", "ALIGNING_COEFFICIENTS"})
_ACCEPTED_FORMATS = frozenset({"PAC2002", "MF_05"})
_ACCEPTED_FITTYP = frozenset({6, 21})
_SI_UNITS = {
    "LENGTH": {"METER", "METRE", "M"},
    "FORCE": {"NEWTON", "N"},
    "ANGLE": {"RADIAN", "RADIANS", "RAD"},
    "MASS": {"KG", "KILOGRAM"},
    "TIME": {"SECOND", "SEC", "S"},
}
_STRING_KEYS = frozenset({"PROPERTY_FILE_FORMAT", "FITTYP", "TYRESIDE"})

_SECTION_RE = re.compile(r"^\[\s*([A-Za-z0-9_]+)\s*\]")
_NAME_RE = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*$")


def _fail(path, fieldname, msg):
    raise ConfigError(str(path), fieldname, msg)


def _strip_comment(value: str) -> tuple[str, bool]:
    """Return (value text, was_quoted)."""
    v = value.strip()
    if v[:1] in ("'", '"'):
        q = v[0]
        end = v.find(q, 1)
        if end < 0:
            raise ValueError("unterminated quoted string")
        return v[1:end], True
    for mark in ("$", "!"):
        k = v.find(mark)
        if k >= 0:
            v = v[:k]
    return v.strip(), False


def _to_float(text: str) -> float:
    t = text.strip().replace("D", "E").replace("d", "e")
    x = float(t)
    if not np.isfinite(x):
        raise ValueError("not finite")
    return x


def _parse(path: Path, text: str) -> tuple[dict[str, float], dict[str, str], list[str]]:
    numbers: dict[str, float] = {}
    strings: dict[str, str] = {}
    unknown: list[str] = []
    units: dict[str, str] = {}
    section = ""
    for lineno, raw in enumerate(text.splitlines(), start=1):
        line = raw.strip()
        if not line or line[0] in "$!":
            continue
        m = _SECTION_RE.match(line)
        if m:
            section = m.group(1).upper()
            continue
        if "=" not in line:
            if section in _COEFF_SECTIONS:
                _fail(path, None, f"line {lineno} in [{section}] is not 'NAME = value': {shown(line)}")
            continue  # tables ([SHAPE] ...) and free text are ignored
        name, _, value = line.partition("=")
        name = name.strip().upper()
        if not _NAME_RE.match(name):
            _fail(path, None, f"line {lineno}: bad name {shown(name)}")
        try:
            vtext, quoted = _strip_comment(value)
        except ValueError as exc:
            _fail(path, name, f"line {lineno}: {exc}")
        if section == "UNITS":
            units[name] = vtext.upper()
            continue
        is_field = name in TIR_FIELDS
        if section in _COEFF_SECTIONS and not is_field and name not in KNOWN_UNUSED:
            _fail(path, name, f"unknown coefficient in [{section}]{suggest_field(name)}")
        if name in _STRING_KEYS:
            strings[name] = vtext
            continue
        if not is_field and not quoted and section not in _COEFF_SECTIONS:
            # outside coefficient sections: ignore, but catch near-misses of model fields
            close = difflib.get_close_matches(name, TIR_FIELDS, n=1, cutoff=0.85)
            if close:
                _fail(path, name, f"unknown name in [{section}] (did you mean {close[0]}?)")
        if quoted:
            if is_field:
                _fail(path, name, f"line {lineno}: expected a number, got the string {shown(vtext)}")
            strings[name] = vtext
            continue
        if not is_field:
            unknown.append(name)
            continue
        try:
            x = _to_float(vtext)
        except ValueError:
            _fail(path, name, f"line {lineno}: cannot parse number {shown(vtext)}")
        if name in numbers:
            _fail(path, name, f"line {lineno}: given twice")
        numbers[name] = x
    for key, value in units.items():
        allowed = _SI_UNITS.get(key)
        if allowed is not None and value not in allowed:
            _fail(path, key, f"[UNITS] must be SI ({'/'.join(sorted(allowed)).lower()}), got {shown(value)}; "
                             "convert the file")
    return numbers, strings, unknown


def _check_format(path: Path, strings: dict[str, str]) -> None:
    fmt = strings.get("PROPERTY_FILE_FORMAT")
    fit = strings.get("FITTYP")
    fit_ok = None
    if fit is not None:
        try:
            fitnum = int(float(fit))
        except ValueError:
            _fail(path, "FITTYP", f"cannot parse {shown(fit)}")
        if fitnum not in _ACCEPTED_FITTYP:
            _fail(path, "FITTYP", f"FITTYP = {fitnum} is not a PAC2002 / MF-Tyre 5.2 fit "
                                  "(accepted: 6, 21; 61/62 are MF 6.1/6.2)")
        fit_ok = fitnum
    if fmt is not None:
        f = fmt.strip().upper()
        if f == "USER":
            if fit_ok is None:
                _fail(path, "PROPERTY_FILE_FORMAT", "'USER' needs FITTYP = 6 or 21")
        elif f not in _ACCEPTED_FORMATS:
            _fail(path, "PROPERTY_FILE_FORMAT", f"format {shown(fmt)} is not supported "
                                                "(accepted: 'PAC2002', 'MF_05', or FITTYP = 6/21)")
    if fmt is None and fit_ok is None:
        _fail(path, "PROPERTY_FILE_FORMAT", "missing format header: need PROPERTY_FILE_FORMAT = "
                                            "'PAC2002' or FITTYP = 6 (or 21) in [MODEL]")


def _tyreside(path: Path, strings: dict[str, str]) -> str:
    side = strings.get("TYRESIDE", "LEFT").strip().upper()
    side = {"L": "LEFT", "R": "RIGHT"}.get(side, side)
    if side not in ("LEFT", "RIGHT", "SYMMETRIC"):
        _fail(path, "TYRESIDE", f"expected 'LEFT' or 'RIGHT', got {shown(side)}")
    return side


def load_tir(path) -> TireParams:
    """Read a PAC2002 / MF-Tyre 5.2 ``.tir`` file; every problem is a ConfigError."""
    p = Path(path)
    data = read_bytes(p)  # the guarded open: regular files only, size cap, one-line OSErrors
    try:
        text = data.decode("utf-8-sig")
    except UnicodeDecodeError:
        # vendors' .tir files carry Latin-1 in comments (a degree sign); every byte is Latin-1
        # and the reader parses only ASCII names and numbers, so nothing is misread
        text = data.decode("latin-1")
    numbers, strings, unknown = _parse(p, text)
    _check_format(p, strings)
    side = _tyreside(p, strings)
    for name in REQUIRED_FIELDS:
        if name not in numbers:
            close = difflib.get_close_matches(name, unknown, n=1, cutoff=0.75)
            hint = f" (found {close[0]}: misspelled?)" if close else ""
            _fail(p, name, f"required field is missing{hint}")
    return params_from_mapping(numbers, path=str(p), tyreside=side)


