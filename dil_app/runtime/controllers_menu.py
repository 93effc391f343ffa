"""The controllers a driver can switch between live in ``dil drive`` (a registry of coupling sources).

Each entry makes a fresh :class:`~dil_app.vehicle.coupling_source.CouplingSource` for the car
and lists its live-tunable gains (name, value, range). The ECU's controllers keep their
calibration in a frozen :class:`~dil_app.ecu.controllers.ControllerCalibration` that they
read at every tick (``self.cal``); a gain change builds a new calibration with
``dataclasses.replace`` and swaps it into the running controller, so nothing restarts. The
menu keeps the tuned calibration, so a controller picked again (or the ECU powered up again
at a new lap) keeps its gains.

Entries (names as the driver sees them):

* ``open (RWD-like)`` -- Haldex command 0: no torque to the front (3.8.2, the car drives like
  the RWD car but keeps the AWD car's mass);
* ``locked`` -- the maximum stiffness (``locked.stiffness`` of controllers.yaml, 5000 MBengt, 3.7);
* ``passive-like`` -- the viscous coupling of the passive car (3.8.1,
  ``vehicles/fs_racecar_passive.yaml``: 75 N m at 15 rad/s, 125 N m at 30 rad/s, 10 N m s/rad
  beyond) emulated through the Haldex: each 10 ms the command is the stiffness at which the
  Haldex law ``tau = k Cc dw |dw|`` (:mod:`dil_app.vehicle.coupling`) gives the viscous curve's
  torque at the coupling's present speed difference, ``Cc = T_vc(|dw|) / (k |dw|^e)`` (e = 2 or 1, the reading of eq. 3.1). Below
  ``dw_floor`` (0.5 rad/s, estimated) the command is held at its value there: the law would
  ask for an unbounded stiffness as dw -> 0 (a viscous coupling's torque is linear in dw,
  the Haldex's quadratic), which would lock the centre on every straight. A fixed mid
  command was the other option; it passes torque like a Haldex, not like a viscous coupling
  (it grows with dw^2), so the emulation was chosen. Like the viscous unit it needs no ECU:
  it reads the coupling's own speed difference (the model's ``O_CPL_DW``; a declared read of
  the simulator, as the oracle estimator is) and has no transport delay; the Haldex's
  hydraulic lag stays. Gain ``passive.scale`` scales the curve.
* ``ytc`` ``ydc`` ``ytdc`` ``svc (net)`` ``svc (oracle)`` ``fuzzy`` ``legacy-map`` -- the ECU
  (:class:`dil_app.ecu.ecu.Ecu`) with that controller and slip estimator (3.7, 6.7.3, 2.2.3).

Gain ranges are 0 .. 3x the calibration (from switched off to three times the thesis value;
an estimate of a useful slider range, not a thesis number), except where the quantity has a
natural limit (the locked stiffness at the shaping's maximum, throttle fractions in 0.5..1).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from dil_app.config.ecu_calibration import load_controller_calibration
from dil_app.ecu.controllers import ControllerCalibration
from dil_app.errors import DilError
from dil_app.vehicle import layout as L
from dil_app.vehicle.coupling_source import CouplingSource, fixed_description
from dil_app.vehicle.pack import Car

DW_FLOOR = 0.5  # [rad/s] passive-like: below this the command holds (estimated, see the module doc)


@dataclass(frozen=True)
class Gain:
    """A live-tunable number: ``section.field`` of the calibration, its value and slider range."""

    name: str
    value: float
    lo: float
    hi: float
    unit: str = ""


@dataclass(frozen=True)
class MenuEntry:
    """One entry of the controller menu: how to build its coupling source and which gains it exposes."""

    name: str
    kind: str  # "fixed" | "passive" | "ecu"
    controller: str = ""  # ECU controller registry name
    estimator: str = "oracle"  # ECU slip estimator
    gains: tuple[str, ...] = ()  # calibration paths "section.field" (or "passive.scale")
    doc: str = ""


# the registry: name -> what it is (order = the order the driver sees)
ENTRIES: dict[str, MenuEntry] = {e.name: e for e in (
    MenuEntry("open (RWD-like)", "fixed", doc="Haldex command 0 (3.8.2)"),
    MenuEntry("passive-like", "passive", gains=("passive.scale",), doc="viscous curve through the Haldex (3.8.1)"),
    MenuEntry("locked", "fixed", gains=("locked.stiffness",), doc="maximum stiffness (3.7)"),
    MenuEntry("ytc", "ecu", "ytc", gains=("ytc.gain",), doc="yaw target control (3.7.1)"),
    MenuEntry("ydc", "ecu", "ydc", gains=("ydc.gain",), doc="yaw damping control (3.7.2)"),
    MenuEntry("ytdc", "ecu", "ytdc", gains=("ytc.gain", "ydc.gain"), doc="YTC + YDC (3.7.3)"),
    MenuEntry("svc (net)", "ecu", "svc", "net", gains=("svc.gain",), doc="slip velocity control, network (3.7.4)"),
    MenuEntry("svc (oracle)", "ecu", "svc", "oracle", gains=("svc.gain",), doc="slip velocity control, true slip rate"),
    MenuEntry("fuzzy", "ecu", "fuzzy", doc="Mamdani fuzzy control (6.7.3)"),
    MenuEntry("legacy-map", "ecu", "legacy-map", gains=("legacy_map.full_throttle", "legacy_map.locked_stiffness"),
              doc="the 2004 map (2.2.3)"),
)}

# what a short name on the command line means
ALIASES = {"open": "open (RWD-like)", "rwd": "open (RWD-like)", "passive": "passive-like", "svc": "svc (net)",
           "svc-net": "svc (net)", "svc-oracle": "svc (oracle)"}

_UNITS = {"ytc.gain": "MBengt/(rad/s)", "ydc.gain": "MBengt/(rad/s^2)", "svc.gain": "MBengt/(rad/s)",
          "locked.stiffness": "MBengt", "legacy_map.full_throttle": "-", "legacy_map.locked_stiffness": "MBengt",
          "passive.scale": "-"}


def resolve(name: str) -> str:
    """The menu name for ``name`` (exact, alias or case-insensitive); DilError listing the names."""
    if name in ENTRIES:
        return name
    low = name.strip().lower()
    if low in ALIASES:
        return ALIASES[low]
    for n in ENTRIES:
        if n.lower() == low:
            return n
    raise DilError(f"--controller: unknown controller {name!r}; known: {', '.join(ENTRIES)} "
                   f"(or {', '.join(ALIASES)})")


class TunableCommand(CouplingSource):
    """A fixed command [MBengt] the menu can change live (open, locked)."""

    def __init__(self, value: float):
        self.value = float(value)

    def command(self, t: float, outputs: np.ndarray) -> float:
        """The value [MBengt] set now."""
        return self.value

    def describe(self) -> dict[str, Any]:
        """A fixed command: ``{"type": "fixed", "command": value}``."""
        return fixed_description(self.value)


class PassiveLike(CouplingSource):
    """The viscous coupling's torque-vs-slip curve through the Haldex (see the module doc)."""

    def __init__(self, car: Car, curve: tuple[tuple[float, float], ...], drag: float, scale: float = 1.0,
                 dw_floor: float = DW_FLOOR):
        self.k = float(car.P[L.P_HX_K])  # [N m / (MBengt (rad/s)^e)] Haldex law constant
        self.law = float(car.P[L.P_HX_LAW])  # e: the exponent of the speed difference (eq. 3.1 reading)
        self.cmax = float(car.P[L.P_HX_CMAX])  # [MBengt] the Haldex's command limit
        self.x = np.array([p[0] for p in curve], float)  # [rad/s]
        self.y = np.array([p[1] for p in curve], float)  # [N m]
        self.drag = float(drag)  # [N m s/rad] slope beyond the last point
        self.scale = float(scale)
        self.dw_floor = float(dw_floor)
        self.value = 0.0

    def torque(self, dw: float) -> float:
        """[N m] the viscous coupling's torque magnitude at |dw| [rad/s] (3.8.1)."""
        a = abs(dw)
        if a >= self.x[-1]:
            return float(self.y[-1] + self.drag * (a - self.x[-1]))
        return float(np.interp(a, self.x, self.y))

    def stiffness_for(self, dw: float) -> float:
        """[MBengt] the command at which the Haldex passes the viscous torque at ``dw``."""
        a = max(abs(dw), self.dw_floor)
        if self.k <= 0.0:
            return 0.0
        return min(max(self.scale * self.torque(a) / (self.k * a ** self.law), 0.0), self.cmax)

    def command(self, t: float, outputs: np.ndarray) -> float:
        """The stiffness [MBengt] that passes the viscous torque at the coupling's speed difference now."""
        row = outputs[-1] if outputs.ndim == 2 else outputs
        self.value = self.stiffness_for(float(row[L.O_CPL_DW]))
        return self.value

    def reset(self) -> None:
        """A new run: the command starts at 0."""
        self.value = 0.0

    def describe(self) -> dict[str, Any]:
        """Recorded as it always was: a fixed command, at its value now."""
        return fixed_description(self.value)


class MenuSource(CouplingSource):
    """A menu entry's live coupling source: delegates to the fixed command or the ECU.

    ``reset`` (a new lap) powers the ECU up and puts the menu's tuned calibration back into
    its controller (the ECU itself restores the file's, read when it was made). Everything
    else is the inner source's: the period's commands, its delay, signals and description.
    """

    def __init__(self, name: str, inner: CouplingSource, apply: Callable[[CouplingSource], None]):
        self.name = name
        self.inner = inner
        self._apply = apply

    def command(self, t: float, outputs: np.ndarray) -> float:
        """The inner source's command."""
        return self.inner.command(t, outputs)

    def command_column(self, t: float, block: np.ndarray, times: np.ndarray) -> np.ndarray:
        """The inner source's period, whole (it keeps its own last command)."""
        return self.inner.command_column(t, block, times)

    def command_profile(self, times: np.ndarray) -> np.ndarray:
        """The inner source's commands in flight."""
        return self.inner.command_profile(times)

    @property
    def transport_delay(self) -> float:
        """[s] The inner source's."""
        return self.inner.transport_delay

    def signal_row(self) -> np.ndarray | None:
        """The inner source's signals (the ECU's; None for a fixed command)."""
        return self.inner.signal_row()

    def live_signals(self) -> dict[str, float]:
        """The inner source's."""
        return self.inner.live_signals()

    def reset(self) -> None:
        """Power the inner source up and put the menu's calibration into it."""
        self.inner.reset()
        self._apply(self.inner)

    def close(self) -> None:
        """Release the inner source."""
        self.inner.close()

    def describe(self) -> dict[str, Any]:
        """The inner source's description."""
        return self.inner.describe()


class ControllerMenu:
    """The live controller menu of one car: make sources, list and change their gains."""

    def __init__(self, car: Car, calibration: ControllerCalibration | None = None, *, seed: int = 0,
                 can=None, net_path: str | None = None, names: list[str] | None = None):
        self.car = car
        self.cal = calibration if calibration is not None else load_controller_calibration()
        self.base = self.cal  # the file's, for the ranges
        self.seed = seed
        self.can = can
        self.net_path = net_path
        self.names = [resolve(n) for n in names] if names else list(ENTRIES)
        self.passive_scale = 1.0
        self._passive_curve = None

    # ------------------------------------------------------------------ sources
    def make(self, name: str) -> MenuSource:
        """A fresh coupling source for menu entry ``name`` (powered up by the loop's reset)."""
        e = ENTRIES[resolve(name)]
        if e.kind == "fixed":
            value = self.cal.locked.stiffness if e.name == "locked" else 0.0
            inner = TunableCommand(value)
        elif e.kind == "passive":
            curve, drag = self._passive()
            inner = PassiveLike(self.car, curve, drag, self.passive_scale)
        else:
            from dil_app.config.ecu_calibration import load_ecu
            from dil_app.ecu.ecu import EcuConfig

            inner = load_ecu(self.car, EcuConfig(controller=e.controller, estimator=e.estimator, seed=self.seed,
                                                 can=self.can, net_path=self.net_path))
        src = MenuSource(e.name, inner, self._apply_to)
        self._apply_to(inner)
        return src

    def _passive(self):
        if self._passive_curve is None:
            from dil_app.config.vehicle_file import load_vehicle

            c = load_vehicle("fs_racecar_passive").params.coupling  # thesis 3.8.1 curve and drag
            self._passive_curve = (tuple(tuple(p) for p in c.curve), float(c.drag))
        return self._passive_curve

    def _apply_to(self, inner) -> None:
        """Put the menu's calibration into a source (ECU controller, fixed command, passive scale)."""
        ctrl = getattr(inner, "controller", None)
        if ctrl is not None and hasattr(ctrl, "cal"):
            ctrl.cal = self.cal
        if isinstance(inner, PassiveLike):
            inner.scale = self.passive_scale
        if isinstance(inner, TunableCommand) and inner.value != 0.0:
            inner.value = self.cal.locked.stiffness

    # ------------------------------------------------------------------ gains
    def gain_value(self, path: str, cal: ControllerCalibration | None = None) -> float:
        """Return the gain at ``path`` (``section.field`` or ``passive.scale``) in ``cal``.

        Without ``cal``: the menu's calibration and live passive scale; with it, ``passive.scale`` is 1.
        """
        if path == "passive.scale":
            return self.passive_scale if cal is None else 1.0
        section, fld = path.split(".")
        return float(getattr(getattr(cal or self.cal, section), fld))

    def gain_range(self, path: str) -> tuple[float, float]:
        """Return the slider range (low, high) of the gain at ``path``, from the calibration file's values."""
        if path == "locked.stiffness" or path == "legacy_map.locked_stiffness":
            return 0.0, float(self.base.shaping.max_stiffness)
        if path == "legacy_map.full_throttle":
            return 0.5, 1.0
        v = self.gain_value(path, self.base)
        return (0.0, 3.0 * v) if v > 0 else (0.0, 1.0)

    def gains(self, name: str) -> list[Gain]:
        """Return the live-tunable gains of menu entry ``name`` with their values and ranges."""
        e = ENTRIES[resolve(name)]
        return [Gain(p, self.gain_value(p), *self.gain_range(p), unit=_UNITS.get(p, "")) for p in e.gains]

    def gain_dict(self, name: str) -> dict[str, float]:
        """Return the live-tunable gains of menu entry ``name`` as ``{path: value}``."""
        return {g.name: g.value for g in self.gains(name)}

    def viewer_gains(self) -> dict[str, dict[str, tuple[float, float, float]]]:
        """For the viewer: controller -> gain -> (value, min, max)."""
        return {n: {g.name: (g.value, g.lo, g.hi) for g in self.gains(n)} for n in self.names}

    def set_gain(self, source: MenuSource | None, gain: str, value: float) -> float:
        """Change a gain live (clamped to its range); returns the value set. DilError if unknown."""
        name = source.name if source is not None else None
        allowed = ENTRIES[name].gains if name is not None else tuple(_UNITS)
        path = gain if gain in allowed else next((p for p in allowed if p.split(".")[0] == gain
                                                  or p.endswith("." + gain)), None)
        if path is None:
            raise DilError(f"gain {gain!r}: not a gain of {name!r} (its gains: {', '.join(allowed) or 'none'})")
        lo, hi = self.gain_range(path)
        v = float(value)
        if not math.isfinite(v):
            raise DilError(f"gain {path}: {value!r} is not a number")
        v = min(max(v, lo), hi)
        if path == "passive.scale":
            self.passive_scale = v
        else:
            section, fld = path.split(".")
            sec = dataclasses.replace(getattr(self.cal, section), **{fld: v})
            cal = dataclasses.replace(self.cal, **{section: sec})
            object.__setattr__(cal, "path", self.cal.path)
            self.cal = cal
        if source is not None:
            self._apply_to(source.inner)
        return v
