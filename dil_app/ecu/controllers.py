"""Coupling stiffness controllers (thesis 3.7, 2.2.3, 6.7.3) and their calibration.

A controller reads a :class:`~dil_app.ecu.contract.ControllerInput` each 10 ms
tick and returns a raw command [MBengt] before output shaping
(:mod:`dil_app.ecu.shaping`). Controllers are picked by name from
:data:`CONTROLLERS`, or a user's ``module:Class`` given on the command line (see
:func:`make_controller` and :mod:`dil_app.config.controller_plugin`).

Sign conventions (the coupling only adds stiffness, 0-5000 MBengt, and a stiffer
coupling makes this car understeer, 2.2.3): every controller's command grows
with the need for stability, and left and right turns give the same command.

* ``ytc``   ``K_ytc * yaw_error`` (3.7.1, K = 5000 MBengt per rad/s). ``yaw_error``
  comes sign-corrected by the estimator (3.6.5); YTC takes it as is, so a
  positive error must mean the car needs the coupling (table 6.1 gives High for
  positive errors); negative commands are cut to 0 by the saturation.
  The estimator defines ``e = (r_ref - r) sgn(ay)`` (target minus measured, figure 3.9):
  positive when the car yaws less than the neutral-steer reference (estimators.py
  explains why the thesis's results need this sign).
* ``ydc``   ``K_ydc * sgn(ay) * yaw_acc`` (3.7.2, K = 400 MBengt per rad/s^2) --
  the measured yaw acceleration turned into the direction of the turn
  ("PositiveYawAcceleration" / ``YawAccelPos`` in fig. C.2, made the same way as
  ``YawRatePosErr``): positive when the car yaws faster into the turn. This makes
  YTDC the "proportional-derivative control of measured yaw rate" of 3.7.3, and
  3.7.2, unlike 3.7.4, says no absolute value. ``ydc.mode: abs`` gives
  ``K_ydc * |yaw_acc|`` instead (the ``|YawAccelPos|`` port label in fig. C.2).
* ``ytdc``  ``ytc + ydc`` (3.7.3).
* ``svc``   ``K_svc * |slip_rate|`` (3.7.4, K = 2500 MBengt per rad/s).
* ``legacy-map`` the 2004 feed-forward map (2.2.3, fig. 2.5) over ``|ax|`` and
  ``|ay|``, bilinear, clamped at the table edges; locked at full throttle.
  The thesis gives the map only as a figure without numbers: the table in
  ``controllers.yaml`` is an estimate of its shape.
* ``fuzzy`` Mamdani (6.7.3): inputs ``yaw_error`` and ``|slip_rate|``, rules of
  table 6.1, triangular/trapezoidal sets (appendix C.4, breakpoints estimated),
  min for AND, min implication, max aggregation, centroid on a grid.
* ``open`` 0; ``locked`` the maximum stiffness.
"""

from __future__ import annotations

import difflib
import math
from dataclasses import dataclass, field
from typing import Any, Protocol, runtime_checkable

import numpy as np

from dil_app.ecu.contract import ControllerInput
from dil_app.ecu.shaping import ShapingCalibration
from dil_app.errors import ConfigError
from dil_app.schema import quantity

# --------------------------------------------------------------------------- calibration

# plausible ranges: the shipped gains are 400-5000 and the Haldex saturates at 5000 MBengt (3.7)
GAIN_MAX = 1.0e6  # [MBengt per input unit] 200x the largest shipped gain
STIFFNESS_MAX = 1.0e5  # [MBengt] 20x the Haldex's saturation


@dataclass(frozen=True)
class GainCalibration:
    """A proportional gain [MBengt per unit of the controller's input] (YTC, SVC)."""

    gain: float = quantity("MBengt per input unit", ge=0.0, le=GAIN_MAX)


@dataclass(frozen=True)
class YdcCalibration:
    """YDC gain [MBengt/(rad/s^2)] and ``mode``: ``signed`` (sgn(ay) * yaw_acc) or ``abs`` (|yaw_acc|)."""

    gain: float = quantity("MBengt/(rad/s^2)", ge=0.0, le=GAIN_MAX)
    mode: str = quantity("", default="signed", doc="signed: sgn(ay) * yaw_acc | abs: |yaw_acc|")

    def validate(self, file: str, path: str) -> None:
        """Raise :class:`ConfigError` unless ``mode`` is ``signed`` or ``abs``.

        Args:
            file: Calibration file named in the error.
            path: Dotted path of this section in the file.
        """
        if self.mode not in ("signed", "abs"):
            raise ConfigError(file, f"{path}.mode", f"must be 'signed' or 'abs', got {self.mode!r}")


@dataclass(frozen=True)
class LockedCalibration:
    """The stiffness [MBengt] of the ``locked`` controller."""

    stiffness: float = quantity("MBengt", ge=0.0, le=STIFFNESS_MAX)


@dataclass(frozen=True)
class LegacyMapCalibration:
    """The 2004 map: stiffness[i][j] at |ay| = ay_breakpoints[i], |ax| = ax_breakpoints[j]."""

    ax_breakpoints: tuple[float, ...] = quantity("m/s^2", ge=0.0, le=1000.0, doc="0-8 shipped")
    ay_breakpoints: tuple[float, ...] = quantity("m/s^2", ge=0.0, le=1000.0, doc="0-14 shipped")
    stiffness: tuple[tuple[float, ...], ...] = quantity("MBengt", ge=0.0, le=STIFFNESS_MAX)
    full_throttle: float = quantity("-", gt=0.0, le=1.0, doc="throttle at and above which the coupling locks")
    locked_stiffness: float = quantity("MBengt", ge=0.0, le=STIFFNESS_MAX)

    def validate(self, file: str, path: str) -> None:
        """Raise :class:`ConfigError` unless the breakpoints rise strictly and the table fits them.

        The table needs one row per |ay| breakpoint and one column per |ax| breakpoint.

        Args:
            file: Calibration file named in the error.
            path: Dotted path of this section in the file.
        """
        for name in ("ax_breakpoints", "ay_breakpoints"):
            bp = getattr(self, name)
            if len(bp) < 2 or any(b <= a for a, b in zip(bp, bp[1:])):
                raise ConfigError(file, f"{path}.{name}", "needs at least two strictly increasing values")
        if len(self.stiffness) != len(self.ay_breakpoints):
            n, got = len(self.ay_breakpoints), len(self.stiffness)
            raise ConfigError(file, f"{path}.stiffness", f"needs one row per ay breakpoint ({n}), got {got}")
        for i, row in enumerate(self.stiffness):
            if len(row) != len(self.ax_breakpoints):
                msg = f"needs one value per ax breakpoint ({len(self.ax_breakpoints)}), got {len(row)}"
                raise ConfigError(file, f"{path}.stiffness[{i}]", msg)


@dataclass(frozen=True)
class MembershipFunction:
    """A fuzzy set: ``tri`` [a, b, c] or ``trap`` [a, b, c, d] (a <= b <= c <= d; a == b is a shoulder)."""

    name: str
    shape: str
    points: tuple[float, ...] = quantity("input unit", ge=-1.0e6, le=1.0e6)

    def validate(self, file: str, path: str) -> None:
        """Raise :class:`ConfigError` on an unknown shape or a wrong, decreasing or all-equal point list.

        Args:
            file: Calibration file named in the error.
            path: Dotted path of this set in the file.
        """
        n = {"tri": 3, "trap": 4}.get(self.shape)
        if n is None:
            raise ConfigError(file, f"{path}.shape", f"must be 'tri' or 'trap', got {self.shape!r}")
        if len(self.points) != n:
            got = len(self.points)
            raise ConfigError(file, f"{path}.points", f"a {self.shape} set needs {n} points, got {got}")
        if any(b < a for a, b in zip(self.points, self.points[1:])):
            raise ConfigError(file, f"{path}.points", "must not decrease")
        if self.points[0] == self.points[-1]:
            raise ConfigError(file, f"{path}.points", "must not all be equal")

    @property
    def corners(self) -> tuple[float, float, float, float]:
        """The set as a trapezoid (a, b, c, d); a triangle has b == c."""
        p = self.points
        return (p[0], p[1], p[1], p[2]) if self.shape == "tri" else (p[0], p[1], p[2], p[3])

    @property
    def centre(self) -> float:
        """Middle of the set's core (membership 1): the peak of a triangle."""
        _, b, c, _ = self.corners
        return 0.5 * (b + c)

    def mu(self, x: float) -> float:
        """Membership of one value (plain float arithmetic: the fuzzy controller's hot path)."""
        a, b, c, d = self.corners
        if x < a or x > d:
            return 0.0
        if x < b:
            return (x - a) / (b - a)
        if x > c:
            return (d - x) / (d - c)
        return 1.0

    def membership(self, x: np.ndarray | float) -> np.ndarray:
        """Membership of an array of values (same as :meth:`mu` element by element)."""
        a, b, c, d = self.corners
        x = np.asarray(x, dtype=float)
        rise = np.ones_like(x) if b == a else np.clip((x - a) / (b - a), 0.0, 1.0)
        fall = np.ones_like(x) if d == c else np.clip((d - x) / (d - c), 0.0, 1.0)
        mu = np.minimum(rise, fall)
        # a shoulder (a == b or c == d) is 1 from its vertical edge on, 0 beyond the support
        return np.where((x < a) | (x > d), 0.0, mu)


@dataclass(frozen=True)
class FuzzyVariable:
    """A fuzzy variable: its ``range`` [input unit] and named membership ``sets``."""

    range: tuple[float, float] = quantity("input unit", ge=-1.0e6, le=1.0e6, doc="+-3 rad/s shipped")
    sets: tuple[MembershipFunction, ...] = ()

    def validate(self, file: str, path: str) -> None:
        """Raise :class:`ConfigError` on an empty range, no sets, or repeated set names.

        Args:
            file: Calibration file named in the error.
            path: Dotted path of this variable in the file.
        """
        if not self.range[1] > self.range[0]:
            raise ConfigError(file, f"{path}.range", "needs [low, high] with high > low")
        if not self.sets:
            raise ConfigError(file, f"{path}.sets", "needs at least one set")
        names = [s.name for s in self.sets]
        dup = sorted({n for n in names if names.count(n) > 1})
        if dup:
            raise ConfigError(file, f"{path}.sets", f"set names repeat: {', '.join(dup)}")

    def get(self, name: str) -> MembershipFunction | None:
        """Return the set called ``name``, or None."""
        return next((s for s in self.sets if s.name == name), None)


@dataclass(frozen=True)
class FuzzyRule:
    """IF yaw_error is A AND slip_rate is B THEN stiffness is C (table 6.1)."""

    yaw_error: str
    slip_rate: str
    stiffness: str


@dataclass(frozen=True)
class FuzzyCalibration:
    """Fuzzy controller calibration (6.7.3, appendix C.4): its three variables, the rules, the grid."""

    yaw_error: FuzzyVariable  # [rad/s]
    slip_rate: FuzzyVariable  # [rad/s], magnitude
    stiffness: FuzzyVariable  # [MBengt]
    rules: tuple[FuzzyRule, ...]
    grid_points: int = quantity("-", ge=11, le=100001, default=901)

    def validate(self, file: str, path: str) -> None:
        """Raise :class:`ConfigError` on no rules, an unknown set, or two rules for one input pair.

        Args:
            file: Calibration file named in the error.
            path: Dotted path of this section in the file.
        """
        if not self.rules:
            raise ConfigError(file, f"{path}.rules", "needs at least one rule")
        seen: set[tuple[str, str]] = set()
        for i, r in enumerate(self.rules):
            for var in ("yaw_error", "slip_rate", "stiffness"):
                v: FuzzyVariable = getattr(self, var)
                name = getattr(r, var)
                if v.get(name) is None:
                    known = ", ".join(s.name for s in v.sets)
                    where = f"{path}.rules[{i}].{var}"
                    raise ConfigError(file, where, f"unknown set {name!r}; known: {known}")
            key = (r.yaw_error, r.slip_rate)
            if key in seen:
                raise ConfigError(file, f"{path}.rules[{i}]", f"second rule for {key[0]} AND {key[1]}")
            seen.add(key)


@dataclass(frozen=True)
class ControllerCalibration:
    """Everything in ``vehicles/ecu/controllers.yaml`` (read by
    :func:`dil_app.config.ecu_calibration.load_controller_calibration`)."""

    ytc: GainCalibration  # [MBengt/(rad/s)]
    ydc: YdcCalibration
    svc: GainCalibration  # [MBengt/(rad/s)]
    locked: LockedCalibration
    legacy_map: LegacyMapCalibration
    fuzzy: FuzzyCalibration
    shaping: ShapingCalibration = field(default_factory=ShapingCalibration)
    path: str = field(default="", init=False, compare=False)  # where it was loaded from (not a YAML field)


# --------------------------------------------------------------------------- controllers


@runtime_checkable
class Controller(Protocol):
    """What the ECU asks of a coupling controller (see the module docstring for the conventions)."""

    def reset(self) -> None:
        """Clear the controller's state and signals."""
        ...

    def command(self, inp: ControllerInput) -> float:
        """Raw coupling command [MBengt], before output shaping."""
        ...

    def signals(self) -> dict[str, float]:
        """The controller's internal terms of the last tick, for recording."""
        ...


class _Base:
    name = ""

    def __init__(self, cal: ControllerCalibration):
        self.cal = cal
        self._sig: dict[str, float] = {}
        self.reset()

    def reset(self) -> None:
        self._sig = dict.fromkeys(self._sig or self._keys(), 0.0)

    def _keys(self) -> tuple[str, ...]:
        return (self.name,)

    def signals(self) -> dict[str, float]:
        return dict(self._sig)


def _ytc(cal: ControllerCalibration, inp: ControllerInput) -> float:
    return cal.ytc.gain * inp.estimates.yaw_error


def _ydc(cal: ControllerCalibration, inp: ControllerInput) -> float:
    acc = inp.estimates.yaw_acc
    if cal.ydc.mode == "abs":
        return cal.ydc.gain * abs(acc)
    turn = math.copysign(1.0, inp.readings.ay) if inp.readings.ay != 0.0 else 0.0
    return cal.ydc.gain * turn * acc


class YawTargetControl(_Base):
    """YTC (3.7.1): K_ytc * yaw_error."""

    name = "ytc"

    def command(self, inp: ControllerInput) -> float:
        """Return the YTC command [MBengt] for this tick."""
        u = _ytc(self.cal, inp)
        self._sig = {"ytc": u}
        return u


class YawDampingControl(_Base):
    """YDC (3.7.2): K_ydc * sgn(ay) * yaw_acc (mode signed) or K_ydc * |yaw_acc| (mode abs)."""

    name = "ydc"

    def command(self, inp: ControllerInput) -> float:
        """Return the YDC command [MBengt] for this tick."""
        u = _ydc(self.cal, inp)
        self._sig = {"ydc": u}
        return u


class YawTargetDampingControl(_Base):
    """YTDC (3.7.3): YTC + YDC."""

    name = "ytdc"

    def _keys(self) -> tuple[str, ...]:
        return ("ytc", "ydc")

    def command(self, inp: ControllerInput) -> float:
        """Return the YTDC command [MBengt] for this tick (its YTC and YDC terms go to :meth:`signals`)."""
        a, b = _ytc(self.cal, inp), _ydc(self.cal, inp)
        self._sig = {"ytc": a, "ydc": b}
        return a + b


class SlipVelocityControl(_Base):
    """SVC (3.7.4): K_svc * |slip angle velocity|."""

    name = "svc"

    def command(self, inp: ControllerInput) -> float:
        """Return the SVC command [MBengt] for this tick."""
        u = self.cal.svc.gain * abs(inp.estimates.slip_rate)
        self._sig = {"svc": u}
        return u


class LegacyMapControl(_Base):
    """The 2004 controller (2.2.3): stiffness map over |ax|, |ay|; locked at full throttle."""

    name = "legacy-map"

    def __init__(self, cal: ControllerCalibration):
        m = cal.legacy_map
        self._ax = np.asarray(m.ax_breakpoints, dtype=float)
        self._ay = np.asarray(m.ay_breakpoints, dtype=float)
        self._z = np.asarray(m.stiffness, dtype=float)
        super().__init__(cal)

    def _keys(self) -> tuple[str, ...]:
        return ("map", "full_throttle")

    def lookup(self, ax: float, ay: float) -> float:
        """Bilinear map value [MBengt] at |ax|, |ay| [m/s^2], clamped at the table edges."""
        x = min(max(abs(ax), self._ax[0]), self._ax[-1])
        y = min(max(abs(ay), self._ay[0]), self._ay[-1])
        j = int(np.clip(np.searchsorted(self._ax, x, side="right") - 1, 0, len(self._ax) - 2))
        i = int(np.clip(np.searchsorted(self._ay, y, side="right") - 1, 0, len(self._ay) - 2))
        fx = (x - self._ax[j]) / (self._ax[j + 1] - self._ax[j])
        fy = (y - self._ay[i]) / (self._ay[i + 1] - self._ay[i])
        z = self._z
        lo = z[i, j] + fx * (z[i, j + 1] - z[i, j])
        hi = z[i + 1, j] + fx * (z[i + 1, j + 1] - z[i + 1, j])
        return float(lo + fy * (hi - lo))

    def command(self, inp: ControllerInput) -> float:
        """Return the map value [MBengt] at the measured ax, ay, or the locked stiffness at full throttle."""
        r = inp.readings
        value = self.lookup(r.ax, r.ay)
        full = r.throttle >= self.cal.legacy_map.full_throttle
        self._sig = {"map": value, "full_throttle": 1.0 if full else 0.0}
        return self.cal.legacy_map.locked_stiffness if full else value


class FuzzyControl(_Base):
    """Mamdani fuzzy control of yaw error and |slip angle velocity| (6.7.3, table 6.1, C.4).

    Inputs are clamped to their variables' ranges. Rule strength = min of the two
    memberships; each rule clips its consequent set (min), the clipped sets are
    combined with max, and the output is the centroid of that area on a uniform
    grid of ``grid_points`` over the stiffness range (0 if no rule fires).
    """

    name = "fuzzy"

    def __init__(self, cal: ControllerCalibration):
        f = cal.fuzzy
        self._grid = np.linspace(f.stiffness.range[0], f.stiffness.range[1], f.grid_points)
        self._out_names = [s.name for s in f.stiffness.sets]
        self._out_mu = {s.name: s.membership(self._grid) for s in f.stiffness.sets}
        self._rules = [(f.yaw_error.get(r.yaw_error), f.slip_rate.get(r.slip_rate), r.stiffness)
                       for r in f.rules]
        super().__init__(cal)

    def _keys(self) -> tuple[str, ...]:
        return ("fuzzy", "fuzzy_yaw_error", "fuzzy_slip_rate", *(f"fuzzy_{n}" for n in self._out_names))

    def evaluate(self, yaw_error: float, slip_rate: float) -> tuple[float, dict[str, float]]:
        """Crisp output [MBengt] and each output set's activation at these inputs."""
        f = self.cal.fuzzy
        e = min(max(yaw_error, f.yaw_error.range[0]), f.yaw_error.range[1])
        b = min(max(abs(slip_rate), f.slip_rate.range[0]), f.slip_rate.range[1])
        act = dict.fromkeys(self._out_names, 0.0)
        for mf_e, mf_b, out in self._rules:
            w = min(mf_e.mu(e), mf_b.mu(b))
            if w > act[out]:
                act[out] = w
        agg = None
        for name, w in act.items():
            if w > 0.0:
                clipped = np.minimum(self._out_mu[name], w)
                agg = clipped if agg is None else np.maximum(agg, clipped, out=agg)
        if agg is None:
            return 0.0, act
        area = float(agg.sum())
        u = float(agg.dot(self._grid) / area) if area > 0.0 else 0.0
        return u, act

    def command(self, inp: ControllerInput) -> float:
        """Return the fuzzy command [MBengt] for this tick (inputs, set activations: :meth:`signals`)."""
        f = self.cal.fuzzy
        e = inp.estimates.yaw_error
        b = abs(inp.estimates.slip_rate)
        u, act = self.evaluate(e, b)
        self._sig = {
            "fuzzy": u,
            "fuzzy_yaw_error": min(max(e, f.yaw_error.range[0]), f.yaw_error.range[1]),
            "fuzzy_slip_rate": min(max(b, f.slip_rate.range[0]), f.slip_rate.range[1]),
            **{f"fuzzy_{n}": w for n, w in act.items()},
        }
        return u


class OpenCoupling(_Base):
    """No command: 0 MBengt."""

    name = "open"

    def command(self, inp: ControllerInput) -> float:
        """Return 0 MBengt."""
        self._sig = {"open": 0.0}
        return 0.0


class LockedCoupling(_Base):
    """Maximum stiffness all the time."""

    name = "locked"

    def command(self, inp: ControllerInput) -> float:
        """Return the locked stiffness [MBengt] from the calibration."""
        u = self.cal.locked.stiffness
        self._sig = {"locked": u}
        return u


CONTROLLERS: dict[str, type] = {
    "ytc": YawTargetControl,
    "ydc": YawDampingControl,
    "ytdc": YawTargetDampingControl,
    "svc": SlipVelocityControl,
    "legacy-map": LegacyMapControl,
    "fuzzy": FuzzyControl,
    "open": OpenCoupling,
    "locked": LockedCoupling,
}


# --------------------------------------------------------------------------- plug-ins


class PluginAdapter:
    """Gives a user's controller the ``reset``/``signals`` it may lack."""

    def __init__(self, inner: Any, label: str):
        self.inner = inner
        self.label = label
        self._last = 0.0

    def reset(self) -> None:
        """Reset the user's controller if it can be."""
        if callable(getattr(self.inner, "reset", None)):
            self.inner.reset()
        self._last = 0.0

    def command(self, inp: ControllerInput) -> float:
        """The user's controller's raw command [MBengt]."""
        self._last = float(self.inner.command(inp))
        return self._last

    def signals(self) -> dict[str, float]:
        """The user's controller's signals, else its last command as ``plugin``."""
        if callable(getattr(self.inner, "signals", None)):
            return dict(self.inner.signals())
        return {"plugin": self._last}


class TrustedController(str):
    """A plug-in controller spec (``module:Class``) that the user chose to run.

    A plain string is only ever a built-in name: :func:`make_controller` refuses a plain
    ``module:Class`` before importing anything, so a name read from a data file or a
    recording never runs code. The command line (``--controller``) and a file the user
    marks trusted make :class:`dil_app.config.controller_plugin.PluginController`, the one
    subclass, which does the import; the ECU only calls :meth:`build`. It compares, hashes
    and prints as the spec it holds.
    """

    def build(self, calibration: ControllerCalibration) -> Controller:
        """The controller this spec names, made with ``calibration`` (the subclass imports it)."""
        raise NotImplementedError

    def describe(self) -> dict[str, Any]:
        """What a recording keeps of the plug-in: its spec, file and the file's sha256."""
        return {"spec": str(self)}


def known_controllers() -> str:
    """The built-in names and the plug-in form, for error messages."""
    return ", ".join(CONTROLLERS) + ", or module:Class"


def is_plugin_spec(name: str) -> bool:
    """True for a ``module:Class`` spec (a plug-in), False for a name (built-in or unknown)."""
    return ":" in str(name)


def make_controller(name_or_path: str, calibration: ControllerCalibration) -> Controller:
    """A controller by registry name (``svc``), or a trusted plug-in (:class:`TrustedController`).

    Unknown names raise a one-line ConfigError naming the controller and the known names. A
    plain ``module:Class`` string (from a data file, a recording, a sweep) is refused before
    anything is imported: plug-ins come only from the command line or a file the user marks
    trusted, as a :class:`TrustedController`, which imports and checks the class itself.

    Args:
        name_or_path: A registry name (:data:`CONTROLLERS`) or a :class:`TrustedController`.
        calibration: The controller calibration the controller is made with.

    Returns:
        The controller (a user's class wrapped to give ``reset``/``signals`` when it lacks them).

    Raises:
        ConfigError: An unknown name, an untrusted plug-in, or a plug-in that cannot be made.
    """
    cal = calibration
    if isinstance(name_or_path, TrustedController):
        return name_or_path.build(cal)
    name = str(name_or_path).strip()
    if name in CONTROLLERS:
        return CONTROLLERS[name](cal)
    if is_plugin_spec(name):
        raise ConfigError("controller", name, "a plug-in controller runs its module's code: it is taken only "
                                              "from the command line (--controller) or a file marked trusted, "
                                              "never from a data file or a recording; nothing was imported")
    close = difflib.get_close_matches(name, list(CONTROLLERS), n=1)
    hint = f" (did you mean '{close[0]}'?)" if close else ""
    raise ConfigError("controller", name, f"unknown controller{hint}; known controllers: {known_controllers()}")
