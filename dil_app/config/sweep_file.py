"""Read a parameter-sweep file (``tracks/sweeps/*.yaml``, ``dil sweep FILE``) into a :class:`SweepFile`.

The format (what a run is, the distributions, the report) is described in
:mod:`dil_app.analysis.sweep`, which runs the sweep. Here the file is checked by the schema
builder (:func:`dil_app.schema.build`): every field's type and range, the distributions
(``{normal: {mean, sd}}``, ``{uniform: {low, high}}``, ``{list: [...]}``, ``{grid: [...]}``
or ``{grid: {start, stop, num}}``), exactly one kind of run, and the fields that depend on
each other (a parameter given twice, ``samples`` without a grid, ``report.x``). The
vehicle, course and maneuver it names are resolved to files: relative to the sweep file
when one exists there, else by the usual name lookup. Every problem is one
:class:`~dil_app.errors.ConfigError` naming the file and the field
(``parameters.body.mass.normal.sd``).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from dil_app import shipped
from dil_app.config.course_file import resolve_course_path
from dil_app.config.maneuver_file import MANEUVERS_DIR
from dil_app.config.vehicle_file import resolve_vehicle_path
from dil_app.config.text_file import exists
from dil_app.config.yaml_file import read_yaml
from dil_app.errors import ConfigError
from dil_app.schema import build, convert, quantity, shown

SWEEPS_DIR = shipped.folder("tracks/sweeps")
DISTRIBUTIONS = ("normal", "uniform", "list", "grid")
ESTIMATORS = ("net", "oracle")

_UNIT = ""  # the swept parameter's own unit (its vehicle or calibration field's)
# A swept value is checked against its own field's range when a run is built from it; here
# only against nonsense that no field takes (1e300), so that sampling stays finite.
_VALUE = 1.0e9
MAX_RUNS = 1_000_000  # [runs] the shipped study is 600; a million runs is weeks of CPU


# ----------------------------------------------------------------------------- distributions


@dataclass(frozen=True)
class _Normal:
    mean: float = quantity(_UNIT, ge=-_VALUE, le=_VALUE)
    sd: float = quantity(_UNIT, le=_VALUE, doc="standard deviation")

    def validate(self, file: str, path: str) -> None:
        if self.sd < 0:
            raise ConfigError(file, f"{path}.sd", f"a spread must not be negative, got {self.sd:g}")


@dataclass(frozen=True)
class _Uniform:
    low: float = quantity(_UNIT, ge=-_VALUE, le=_VALUE)
    high: float = quantity(_UNIT, ge=-_VALUE, le=_VALUE)

    def validate(self, file: str, path: str) -> None:
        if self.high < self.low:
            raise ConfigError(file, f"{path}.high",
                              f"a spread must not be negative: high {self.high:g} < low {self.low:g}")


@dataclass(frozen=True)
class _Linspace:
    start: float = quantity(_UNIT, ge=-_VALUE, le=_VALUE)
    stop: float = quantity(_UNIT, ge=-_VALUE, le=_VALUE)
    num: int = quantity("values", ge=1, le=MAX_RUNS)


@dataclass(frozen=True)
class GridValues:
    """The values of a list or grid: ``[v0, v1, ...]`` or ``{start, stop, num}`` (evenly spaced)."""

    values: tuple[float, ...]

    @classmethod
    def from_config(cls, value: Any, file: str, path: str) -> GridValues:
        """The values of one list or grid entry (the schema builder's tagged-union hook)."""
        if isinstance(value, Mapping):
            m = build(_Linspace, value, file, path)
            return cls(tuple(float(x) for x in np.linspace(m.start, m.stop, m.num)))
        if not isinstance(value, list) or not value:
            raise ConfigError(file, path, f"must be a non-empty list of numbers, got {shown(value)}")
        if len(value) > MAX_RUNS:
            raise ConfigError(file, path, f"at most {MAX_RUNS} values, got {len(value)}")
        return cls(convert(tuple[float, ...], value, file, path, {"ge": -_VALUE, "le": _VALUE}))


@dataclass(frozen=True)
class Distribution:
    """How one parameter varies: ``dist`` (normal, uniform, list, grid) and its ``args``.

    ``args``: (mean, sd) for normal, (low, high) for uniform, the values for list and grid.
    """

    dist: str
    args: tuple[float, ...]

    @classmethod
    def from_config(cls, value: Any, file: str, path: str) -> Distribution:
        """The distribution of one ``parameters`` entry (the schema builder's tagged-union hook)."""
        if not isinstance(value, Mapping) or len(value) != 1 or next(iter(value)) not in DISTRIBUTIONS:
            raise ConfigError(file, path, "must be one distribution: {normal: {mean, sd}}, "
                                          "{uniform: {low, high}}, {list: [...]} or {grid: [...]}; "
                                          f"got {shown(value)}")
        (dist, a), = value.items()
        sub = f"{path}.{dist}"
        if dist == "normal":
            n = build(_Normal, a, file, sub)
            return cls(dist, (n.mean, n.sd))
        if dist == "uniform":
            u = build(_Uniform, a, file, sub)
            return cls(dist, (u.low, u.high))
        return cls(dist, GridValues.from_config(a, file, sub).values)


# ----------------------------------------------------------------------------- the file


@dataclass(frozen=True)
class SessionRun:
    """``run: {session: {course, laps}}``: an autopilot learning session."""

    course: str  # a course file or shipped name; resolved to a file by load_sweep_file
    laps: int = quantity("laps", ge=1, le=10000, doc="30 in the thesis's study (C.1.2)")


@dataclass(frozen=True)
class SweepRun:
    """What one run is: exactly one of a learning ``session`` or a scripted ``maneuver``."""

    session: SessionRun | None = quantity("", default=None, doc="a mapping with course, laps")
    # a maneuver file or shipped name; resolved to a file by load_sweep_file
    maneuver: str | None = quantity("", default=None, doc="a maneuver name or file")

    def validate(self, file: str, path: str) -> None:
        """Raise :class:`ConfigError` unless exactly one of ``session`` and ``maneuver`` is given.

        Args:
            file: Sweep file named in the error.
            path: Dotted path of this section in the file.
        """
        if (self.session is None) == (self.maneuver is None):
            raise ConfigError(file, path or "run", "must be {session: {course, laps}} or {maneuver: NAME_OR_FILE}")

    @property
    def kind(self) -> str:
        """``session`` or ``maneuver``."""
        return "session" if self.session is not None else "maneuver"


@dataclass(frozen=True)
class MetricNames:
    """``report.y``: one metric name or a list of them."""

    names: tuple[str, ...]

    @classmethod
    def from_config(cls, value: Any, file: str, path: str) -> MetricNames:
        """The names of ``report.y`` (the schema builder's hook: a bare name is a list of one)."""
        return cls(convert(tuple[str, ...], [value] if isinstance(value, str) else value, file, path))


@dataclass(frozen=True)
class Report:
    """``report: {x: PARAMETER, y: [METRIC, ...]}``: the scatter plot and fitted slopes."""

    x: str | None = None  # default: the first parameter
    y: MetricNames | None = None  # default: the run kind's headline metrics


@dataclass(frozen=True)
class SweepFile:
    """A sweep file, checked; ``vehicle``, ``run.session.course`` and ``run.maneuver`` are files."""

    name: str | None = None  # default: the file's stem
    description: str = ""
    vehicle: str = "fs_racecar"
    controller: str | None = quantity("", default=None, doc="a built-in controller name or null; a plug-in needs dil sweep --trust-plugins")
    estimator: str = "oracle"
    coupling: float = quantity("MBengt", ge=0.0, le=1.0e5, default=0.0,
                               doc="the fixed Haldex command without a controller (0..5000 in use)")
    run: SweepRun | None = quantity("", default=None, doc="{session: {course, laps}} or {maneuver: NAME_OR_FILE}")
    parameters: Mapping[str, Distribution] | None = quantity("", default=None, doc="parameter path -> distribution")
    # one full-factorial grid over these parameters
    grid: Mapping[str, GridValues] | None = quantity("", default=None, doc="parameter path -> list of values")
    samples: int | None = quantity("runs", ge=1, le=MAX_RUNS, default=None, doc="default: the grid's size")
    seed: int = quantity("-", ge=0, le=2**63 - 1, default=0, doc="a 64-bit whole number (written in the table)")
    out: str | None = None  # default runs/sweeps/<file stem>.csv
    report: Report = quantity("", default=Report(), doc="{x: PARAMETER, y: [METRIC, ...]}")
    path: str = field(default="", init=False, compare=False)  # the file read (not a YAML field)

    def validate(self, file: str, path: str) -> None:
        """Raise :class:`ConfigError` on an unknown estimator, no run, or parameters missing or given twice.

        Also refuses a sweep without ``samples`` or a grid, and a ``report.x`` that is not swept.

        Args:
            file: Sweep file named in the error.
            path: Dotted path of this section (unused: errors name top-level fields).
        """
        if self.estimator not in ESTIMATORS:
            raise ConfigError(file, "estimator", f"must be net or oracle, got {shown(self.estimator)}")
        if self.run is None:
            raise ConfigError(file, "run", "must be {session: {course, laps}} or {maneuver: NAME_OR_FILE}")
        names = self.parameter_paths
        dup = next((n for n in names if names.count(n) > 1), None)
        if dup:
            raise ConfigError(file, dup, "given twice (parameters and grid)")
        if not names:
            raise ConfigError(file, "parameters", "no parameter to vary")
        if self.samples is None and not self.grid:
            raise ConfigError(file, "samples", "missing (the number of runs)")
        size = 1
        for values in (self.grid or {}).values():
            size *= len(values.values)
        if size > MAX_RUNS:
            raise ConfigError(file, "grid", f"is {size:.3g} runs; at most {MAX_RUNS}")
        if self.report.x is not None and self.report.x not in names:
            raise ConfigError(file, "report.x", f"{shown(self.report.x)} is not a swept parameter ({', '.join(names)})")

    @property
    def parameter_paths(self) -> list[str]:
        """Every varied parameter's path: ``parameters`` first, then ``grid``, as declared."""
        return [*(self.parameters or {}), *(self.grid or {})]


def _resolve(value: str, base: Path, resolver: Callable[[str], Path]) -> str:
    """A path relative to the sweep file if it exists there, else the usual name lookup."""
    p = base / value
    if Path(value).suffix and exists(p):
        return str(p.resolve())
    return str(resolver(value).resolve())


def _maneuver_path(value: str) -> Path:
    return Path(value) if Path(value).suffix else MANEUVERS_DIR / f"{value}.yaml"


def load_sweep_file(path: str | Path) -> SweepFile:
    """Read and check a sweep file; a bare name is looked up in ``tracks/sweeps``.

    Args:
        path: A sweep file, or the name of a shipped one (``mass_sensitivity``).

    Returns:
        The checked file, its vehicle, course and maneuver resolved to absolute paths and
        ``path`` the file read. Whether the parameter paths exist in the vehicle or
        calibration files is checked by :func:`dil_app.analysis.sweep.load_sweep`.

    Raises:
        ConfigError: A missing file or a bad field, naming the file and the field.
    """
    p = Path(path)
    if not p.suffix and not exists(p):
        p = SWEEPS_DIR / f"{p.name}.yaml"
    file = str(p)
    data = read_yaml(p)
    if not isinstance(data, dict):
        raise ConfigError(file, None, "must be a mapping (vehicle, run, parameters, samples, seed, ...)")
    sf: SweepFile = build(SweepFile, data, file)
    base = p.parent
    run = sf.run
    if run.session is not None:
        run = dataclasses.replace(run, session=dataclasses.replace(
            run.session, course=_resolve(run.session.course, base, resolve_course_path)))
    else:
        run = dataclasses.replace(run, maneuver=_resolve(run.maneuver, base, _maneuver_path))
    sf = dataclasses.replace(sf, vehicle=_resolve(sf.vehicle, base, resolve_vehicle_path), run=run)
    object.__setattr__(sf, "path", file)  # frozen; set once here
    return sf


__all__ = ["DISTRIBUTIONS", "SWEEPS_DIR", "Distribution", "GridValues", "MetricNames", "Report", "SessionRun",
           "SweepFile", "SweepRun", "load_sweep_file"]
