"""Who drives in ``dil drive``: the person at the wheel, the browser's keys, or the autopilot.

:class:`LiveDriver` is the loop's :class:`~dil_app.driver.base.Driver` for a live session; it
chooses every block who has the car (see its doc) and hands over without a jump (the
autopilot takes the car back where it is, in its gear).
"""

from __future__ import annotations

import dataclasses
import math
from typing import TYPE_CHECKING

import numpy as np

from dil_app.driver.base import Driver
from dil_app.driver.controls import DriverCommand, HumanControls, KeyDrive, Shift
from dil_app.vehicle import layout as L

if TYPE_CHECKING:
    from dil_app.driver.autopilot import Autopilot
    from dil_app.driver.human import HumanDriver
    from dil_app.vehicle.pack import Car


class LiveDriver(Driver):
    """Who drives in ``dil drive``: a person at the wheel, the browser's keys, or the autopilot.

    * wheel connected and someone at it (``HumanControls.active``), or active within
      ``idle_s``: the person drives (:class:`~dil_app.driver.human.HumanDriver`);
    * the browser's keyboard/mouse driving (:class:`~dil_app.driver.controls.KeyDrive` active,
      or within ``idle_s``): the same human driver on the keys' controls;
    * a wheel unplugged while the person drove: the human driver's controlled stop (throttle
      off, steady brake to standstill) until it is plugged in again -- nobody else takes the
      car away from the driver;
    * otherwise the autopilot drives, so a fresh machine shows a car lapping the course.

    Args:
        car: The compiled car (its steering travel).
        course: The course (the person's distance along it).
        autopilot: The :class:`~dil_app.driver.autopilot.Autopilot` that drives when nobody does.
        wheel: The wheel's input adapter (``poll()`` gives ``HumanControls``), or None.
        human: The :class:`~dil_app.driver.human.HumanDriver` on the wheel's or keys' controls;
            None: only the autopilot drives.
        idle_s: [s] After the controls were let go for this long the autopilot takes over.
        key_steer_rate: [rad/s] How fast the keyboard's steering moves.
    """

    def __init__(self, car: Car, course, autopilot: Autopilot, *, wheel=None, human: HumanDriver | None = None,
                 idle_s: float = 8.0, key_steer_rate: float = 6.0):
        self.car = car
        self.course = course
        self.autopilot = autopilot
        self.wheel = wheel
        self.human = human  # HumanDriver or None (then only the autopilot drives)
        self.idle_s = float(idle_s)  # [s] after the controls were let go the autopilot takes over
        self.steer_max = float(car.P[L.P_STEER_MAX])  # [rad] steering-wheel travel (+-100 deg)
        self.key_steer_rate = float(key_steer_rate)  # [rad/s] of the keyboard's steering
        self.key = KeyDrive(active=False)
        self.key_steer = 0.0
        self.actions: list[str] = []  # shifts for the human driver
        self.ui_actions: list[str] = []  # the wheel's other buttons: controller_next, reset, pause
        self.t = 0.0  # [s] time at the controls, counted by the calls' dt
        self.last_human = -math.inf
        self.last_key = -math.inf
        self.stopping = False  # the wheel vanished while a person drove
        self.hc = None
        self.mode = "autopilot"
        self.name = "autopilot"
        self.message = ""
        self.s = 0.0
        self.d = 0.0
        self.learn_lap = True  # the autopilot drove the whole lap (it learns from it)

    def reset(self) -> None:
        """A new run: the autopilot and the human driver start afresh; the lap counts for learning."""
        self.autopilot.reset()
        if self.human is not None:
            self.human.reset()
        self.s = self.d = 0.0
        self.key_steer = 0.0
        self.learn_lap = True

    def command(self, cmd: DriverCommand) -> None:
        """The browser's keyboard driving (:class:`KeyDrive`) or a shift (:class:`Shift`)."""
        if isinstance(cmd, KeyDrive):
            self.key = cmd
            if cmd.active:
                self.last_key = self.t
        elif isinstance(cmd, Shift):
            self.actions.append("shift_up" if cmd.direction > 0 else "shift_down")

    def poll(self):
        """Read the wheel (every block): what the person at it does now."""
        hc = self.wheel.poll() if self.wheel is not None else None
        self.hc = hc
        if hc is not None and hc.actions:
            self.ui_actions.extend(a for a in hc.actions if a in ("controller_next", "reset", "pause"))
        if hc is not None:
            if hc.connected and hc.active:
                self.last_human = self.t
                self.stopping = False
            if not hc.connected and self.mode == "wheel":
                self.stopping = True
            if hc.connected and self.stopping:
                self.stopping = False
                self.last_human = self.t  # re-plugged: back to the person
        return hc

    def _choose(self, hc) -> str:
        if self.human is None:
            return "autopilot"
        if self.stopping:
            return "wheel"
        if hc is not None and hc.connected and self.t - self.last_human < self.idle_s:
            return "wheel"
        if self.t - self.last_key < self.idle_s and (self.key.active or self.mode == "keyboard"):
            return "keyboard"
        return "autopilot"

    def line_offset(self, s: float) -> float | None:
        """The autopilot's racing line (a reset to the track puts the car on it)."""
        return self.autopilot.line_offset(s)

    def note_off_road(self) -> None:
        """A wheel off or a cone hit: the autopilot learns from it while it drives (a person's
        excursions are not the autopilot's to learn from)."""
        if self.mode == "autopilot":
            self.autopilot.note_off_road()

    def lap_done(self, finished: bool) -> None:
        """The autopilot learns from a lap it drove whole."""
        if self.learn_lap:
            self.autopilot.learn(finished=finished)

    def control(self, out: np.ndarray, dt: float) -> tuple[float, float, float, float, int]:
        """Whoever drives now (see the class doc) gives the controls."""
        self.t += dt
        hc = self.hc if self.hc is not None else self.poll()
        self.hc = None
        mode = self._choose(hc)
        if mode != self.mode:
            if mode == "autopilot":  # take the car back where it is, in its gear
                self.autopilot.reset()
                self.autopilot.s = self.s
            elif self.human is not None and self.mode == "autopilot":
                self.human.reset()
                self.human.gear = max(int(out[L.O_GEAR]), 1)  # take over in the gear the car is in
            self.mode = mode
        if mode != "autopilot":
            self.learn_lap = False
        if mode == "autopilot":
            c = self.autopilot.control(out, dt)
            self.s, self.d = self.autopilot.s, self.autopilot.d
            self.name = "autopilot"
            self.message = ""
            return c
        s, d = self.course.project(out[L.O_X], out[L.O_Y], self.s)
        if self.course.closed:
            s %= self.course.length
        self.s, self.d = float(s), float(d)
        if mode == "keyboard":
            hc = self._key_controls(dt)
            if self.key.active:
                self.last_key = self.t
        elif self.actions and hc is not None:
            hc = _with_actions(hc, tuple(self.actions))
        self.actions.clear()
        self.name = "keyboard" if mode == "keyboard" else f"wheel: {hc.device}" if hc is not None else "wheel"
        self.message = "wheel unplugged: stopping" if self.stopping else ""
        return self.human.control(hc, out, dt)

    def _key_controls(self, dt: float):
        k = self.key
        want = min(max(k.steer, -1.0), 1.0) * self.steer_max if k.active else 0.0
        step = self.key_steer_rate * dt
        self.key_steer += min(max(want - self.key_steer, -step), step)
        return HumanControls(connected=True, active=k.active, steer=self.key_steer,
                             throttle=k.throttle if k.active else 0.0, brake=k.brake if k.active else 0.0,
                             clutch=0.0, has_clutch=False, actions=tuple(self.actions), device="keyboard")


def _with_actions(hc, actions: tuple[str, ...]):
    return dataclasses.replace(hc, actions=tuple(hc.actions) + actions)


__all__ = ["LiveDriver"]
