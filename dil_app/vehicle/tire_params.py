"""Typed tyre parameters of the PAC2002 / MF-Tyre 5.2 model: field names, defaults, checks.

What :mod:`dil_app.vehicle.tire` computes with: :class:`TireParams` holds every number the
tyre model uses in ``TIR_FIELDS`` order (``array``, what the njit functions take) and by
name (``fields``). The ``.tir`` file reader that fills it is :mod:`dil_app.config.tir`.

Fields and defaults
-------------------
``TIR_FIELDS`` lists, in array order, every number the tyre model uses (its index constants
``I_<NAME>``, e.g. ``I_PKY1``, are generated into :mod:`dil_app.vehicle.indices` by
:mod:`dil_app.vehicle.layout`). Absent fields take these defaults:

* scaling factors ``L*``: 1.0 (no scaling);
* ``BREFF = 8.4``, ``DREFF = 0.27``, ``FREFF = 0.07`` (the usual MF-Tyre
  effective-rolling-radius values for a radial tyre), ``VERTICAL_DAMPING = 0``,
  ``LONGVL = 16.7`` m/s (ADAMS default reference speed), ``VXLOW = 1.0`` m/s;
* every other coefficient: 0.0 (the term is switched off: no shift, no camber
  effect, no combined-slip reduction when RB*/RC* are 0, ...);
* REQUIRED (no default): FNOMIN, UNLOADED_RADIUS, VERTICAL_STIFFNESS, PCX1,
  PDX1, PKX1, PCY1, PDY1, PKY1, PKY2.

Checks (:func:`params_from_mapping`): FNOMIN, UNLOADED_RADIUS, VERTICAL_STIFFNESS > 0;
PCX1, PCY1 > 0 (Magic Formula shape factors); PKY2 != 0; scaling factors 0..10; every
value finite; the physical fields within their plausible :data:`RANGES` (peak friction
PDX1, PDY1 0.1..5), any other coefficient within +-1e4.
"""

from __future__ import annotations

import difflib
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from types import MappingProxyType

import numpy as np

from dil_app.errors import ConfigError

__all__ = [
    "DEFAULTS",
    "KNOWN_UNUSED",
    "RANGES",
    "REQUIRED_FIELDS",
    "SCALING_FIELDS",
    "TIR_FIELDS",
    "TireParams",
    "params_from_mapping",
    "suggest_field",
    "with_scaling",
]

_GENERAL = ("FNOMIN", "UNLOADED_RADIUS", "VERTICAL_STIFFNESS", "VERTICAL_DAMPING",
            "BREFF", "DREFF", "FREFF", "LONGVL", "VXLOW")

SCALING_FIELDS: tuple[str, ...] = (
    "LFZO", "LCX", "LMUX", "LEX", "LKX", "LHX", "LVX", "LGAX",
    "LCY", "LMUY", "LEY", "LKY", "LHY", "LVY", "LGAY",
    "LTR", "LRES", "LGAZ", "LXAL", "LYKA", "LVYKA", "LS",
    "LSGKP", "LSGAL", "LGYR", "LMX", "LVMX", "LMY",
)

_LONGITUDINAL = ("PCX1", "PDX1", "PDX2", "PDX3", "PEX1", "PEX2", "PEX3", "PEX4",
                 "PKX1", "PKX2", "PKX3", "PHX1", "PHX2", "PVX1", "PVX2",
                 "PTX1", "PTX2", "PTX3",
                 "RBX1", "RBX2", "RCX1", "REX1", "REX2", "RHX1")
_OVERTURNING = ("QSX1", "QSX2", "QSX3")
_LATERAL = ("PCY1", "PDY1", "PDY2", "PDY3", "PEY1", "PEY2", "PEY3", "PEY4",
            "PKY1", "PKY2", "PKY3", "PHY1", "PHY2", "PHY3",
            "PVY1", "PVY2", "PVY3", "PVY4", "PTY1", "PTY2",
            "RBY1", "RBY2", "RBY3", "RCY1", "REY1", "REY2", "RHY1", "RHY2",
            "RVY1", "RVY2", "RVY3", "RVY4", "RVY5", "RVY6")
_ROLLING = ("QSY1", "QSY2", "QSY3", "QSY4")
_ALIGNING = ("QBZ1", "QBZ2", "QBZ3", "QBZ4", "QBZ5", "QBZ9", "QBZ10", "QCZ1",
             "QDZ1", "QDZ2", "QDZ3", "QDZ4", "QDZ6", "QDZ7", "QDZ8", "QDZ9",
             "QEZ1", "QEZ2", "QEZ3", "QEZ4", "QEZ5", "QHZ1", "QHZ2", "QHZ3", "QHZ4",
             "SSZ1", "SSZ2", "SSZ3", "SSZ4")

#: Every number the model uses, in parameter-array order.
TIR_FIELDS: tuple[str, ...] = (_GENERAL + SCALING_FIELDS + _LONGITUDINAL + _OVERTURNING
                               + _LATERAL + _ROLLING + _ALIGNING)

REQUIRED_FIELDS: tuple[str, ...] = ("FNOMIN", "UNLOADED_RADIUS", "VERTICAL_STIFFNESS",
                                    "PCX1", "PDX1", "PKX1", "PCY1", "PDY1", "PKY1", "PKY2")

DEFAULTS: Mapping[str, float] = MappingProxyType({
    **{n: 0.0 for n in TIR_FIELDS},
    **{n: 1.0 for n in SCALING_FIELDS},
    "BREFF": 8.4, "DREFF": 0.27, "FREFF": 0.07,
    "VERTICAL_DAMPING": 0.0, "LONGVL": 16.7, "VXLOW": 1.0,
})

#: Names legitimately found in PAC2002 / MF-Tyre 5.2 coefficient sections that the
#: model does not use (gyroscopic torque QTZ1/MBELT; unused QBZ6/QDZ5 slots).
KNOWN_UNUSED: frozenset[str] = frozenset({"QTZ1", "MBELT", "QBZ6", "QDZ5"})

_POSITIVE = ("FNOMIN", "UNLOADED_RADIUS", "VERTICAL_STIFFNESS", "PCX1", "PCY1")

#: Plausible ranges [low, high] (inclusive) of the physical fields, outside which a file is
#: refused: wide enough for an FSAE slick and a truck tyre, narrow enough that nonsense
#: (a friction of 1e300) is not simulated. Our FSAE fit: FNOMIN 1000 N, radius 0.2525 m,
#: stiffness 1e5 N/m, PDX1 = PDY1 = 2.55 (vehicles/tires/fsae_20x7-13.tir).
RANGES: Mapping[str, tuple[float, float, str]] = MappingProxyType({
    "FNOMIN": (100.0, 1.0e5, "N"),  # nominal load: FSAE ~700-1100, a road tyre ~4000, a truck's ~30000
    "UNLOADED_RADIUS": (0.1, 1.5, "m"),  # a 10 in kart wheel ~0.14, a truck tyre ~0.55
    "VERTICAL_STIFFNESS": (1.0e4, 1.0e7, "N/m"),  # FSAE ~1e5, a road tyre ~2-3e5, a truck's ~1e6
    "VERTICAL_DAMPING": (0.0, 1.0e5, "N s/m"),
    "LONGVL": (1.0, 100.0, "m/s"),  # the fit's reference speed (ADAMS default 16.7)
    "VXLOW": (0.01, 10.0, "m/s"),
    "PCX1": (0.1, 10.0, "-"),  # Magic Formula shape factors: 1.2-1.8 in practice
    "PCY1": (0.1, 10.0, "-"),
    "PDX1": (0.1, 5.0, "-"),  # peak friction: a road tyre ~1, an FSAE slick ~2.5-3 on a rig
    "PDY1": (0.1, 5.0, "-"),
})
#: Scaling factors [-]: 1 = the fit, 0 switches a term off; 10x is no tyre.
SCALING_RANGE = (0.0, 10.0)
#: Any other coefficient [-]: MF 5.2 coefficients are O(1)..O(100) (PKY1 ~ -50, RBY1 ~ 16).
COEFFICIENT_MAX = 1.0e4


@dataclass(frozen=True)
class TireParams:
    """A loaded tyre: ``array`` is what the njit tyre functions take."""

    path: str
    fields: Mapping[str, float]
    array: np.ndarray = field(repr=False)
    tyreside: str = "LEFT"

    def __getitem__(self, name: str) -> float:
        return self.fields[name]


def _fail(path, fieldname, msg):
    raise ConfigError(str(path), fieldname, msg)


def suggest_field(name: str) -> str:
    """`` (did you mean X?)`` for the closest tyre field name to ``name``, or ``""``."""
    close = difflib.get_close_matches(name, TIR_FIELDS + tuple(sorted(KNOWN_UNUSED)), n=1, cutoff=0.6)
    return f" (did you mean {close[0]}?)" if close else ""


def params_from_mapping(values: Mapping[str, float], path: str = "<memory>",
                        tyreside: str = "LEFT") -> TireParams:
    """Validate a complete or partial field mapping and build a TireParams.

    Args:
        values: Field name -> value; absent fields take :data:`DEFAULTS`.
        path: Where the values came from, for error messages (the ``.tir`` file).
        tyreside: ``LEFT``, ``RIGHT`` or ``SYMMETRIC`` (kept, never used to mirror).

    Returns:
        The parameters, ``array`` read-only in :data:`TIR_FIELDS` order.

    Raises:
        ConfigError: An unknown or missing field, or a value failing a check.
    """
    p = Path(path)
    unknown = [k for k in values if k not in TIR_FIELDS]
    if unknown:
        _fail(p, unknown[0], f"unknown field{suggest_field(unknown[0])}")
    for name in REQUIRED_FIELDS:
        if name not in values:
            _fail(p, name, "required field is missing")
    full = dict(DEFAULTS)
    full.update({k: float(v) for k, v in values.items()})
    for name in _POSITIVE:
        if not full[name] > 0.0:
            _fail(p, name, f"must be > 0, got {full[name]:g}")
    if full["PKY2"] == 0.0:
        _fail(p, "PKY2", "must be non-zero")
    for name in SCALING_FIELDS:
        if full[name] < 0.0:
            _fail(p, name, f"scaling factor must be >= 0, got {full[name]:g}")
        if full[name] > SCALING_RANGE[1]:
            _fail(p, name, f"scaling factor must be <= {SCALING_RANGE[1]:g}, got {full[name]:g}")
    for name, x in full.items():
        if not np.isfinite(x):
            _fail(p, name, "not finite")
    for name, (lo, hi, unit) in RANGES.items():
        x = full[name]
        if name in ("PDX1", "PDY1"):
            x = abs(x)  # a fit may carry the sign in the coefficient
        if not lo <= x <= hi:
            u = f" {unit}" if unit != "-" else ""
            _fail(p, name, f"must be within {lo:g}..{hi:g}{u}, got {full[name]:g}")
    for name, x in full.items():
        if name not in RANGES and name not in SCALING_FIELDS and not abs(x) <= COEFFICIENT_MAX:
            _fail(p, name, f"must be within +-{COEFFICIENT_MAX:g}, got {x:g} (an MF 5.2 coefficient is O(1)..O(100))")
    arr = np.array([full[n] for n in TIR_FIELDS], dtype=np.float64)
    arr.setflags(write=False)
    return TireParams(path=str(path), fields=MappingProxyType(full), array=arr, tyreside=tyreside)


def with_scaling(params: TireParams, **scaling: float) -> TireParams:
    """Copy of ``params`` with some scaling factors replaced, e.g. ``with_scaling(p, LMUY=0.9)``.

    Args:
        params: The tyre.
        **scaling: Scaling factor name (``L*``) -> new value [-].

    Returns:
        The new parameters.

    Raises:
        ConfigError: A name that is not a scaling factor, or a negative factor.
    """
    for name in scaling:
        if name not in SCALING_FIELDS:
            close = difflib.get_close_matches(name, SCALING_FIELDS, n=1, cutoff=0.6)
            hint = f" (did you mean {close[0]}?)" if close else ""
            raise ConfigError(params.path, name, f"not a scaling factor{hint}")
    values = dict(params.fields)
    values.update({k: float(v) for k, v in scaling.items()})
    return params_from_mapping(values, path=params.path, tyreside=params.tyreside)
