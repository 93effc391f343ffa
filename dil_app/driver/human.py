"""A person at the wheel: sequential gears, a launch clutch for pedal sets without one, and a
controlled stop when the device goes away.

Pure: it reads a :class:`~dil_app.driver.controls.HumanControls` snapshot (any object with
those fields; the wheel adapter, :mod:`dil_app.adapters.wheel`, polls one from a device, the
live driver makes one from the browser's keys) and the car's last output row, and returns
the car's inputs like :meth:`Autopilot.control`. Time is the ``dt`` the caller counts.

* Gears: ``shift_up`` / ``shift_down`` actions step through N(0), 1 .. n. A shift asked for
  while the gearbox is still changing (the model's flat shift holds neutral for
  ``P_SHIFT_TIME``) is ignored, as a sequential barrel cannot take a second pull mid-shift.
* Clutch: the pedal if the device has one and the driver has used it since the last reset;
  otherwise the launch logic of :mod:`dil_app.driver.longitudinal` (bite by engine speed,
  release when the drive line is in sync, press when nearly stopped so the engine does not
  stall, and during shifts from neutral into gear at a standstill).
* Disconnected: throttle off, clutch pressed (no engine braking, so the stop is the same in
  every gear), the brake ramps in (``brake_ramp`` per second) to the pedal that gives
  ``stop_decel`` (feed-forward from the longitudinal driver's pedal-to-deceleration estimate,
  corrected by the measured deceleration) and holds the car at standstill, in first; the
  steering keeps its last angle and decays to centre with ``steer_decay``. On re-plug the
  driver's inputs apply again at once.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from dil_app.driver.longitudinal import longitudinal_for
from dil_app.vehicle import layout as L
from dil_app.vehicle import model


@dataclass(frozen=True)
class HumanDriverParams:
    """Tuning of the human-driver helpers (estimated, with the reason)."""

    stop_decel: float = 4.9  # [m/s^2] 0.5 g: a firm, controlled stop that keeps the tires far from locking
    brake_ramp: float = 1.5  # [1/s] pedal rise rate of the stop: ~0.25 s to the stop pedal, no lurch
    brake_gain: float = 0.1  # [1/(m/s^2)] pedal per unit of deceleration error (trims the estimate)
    brake_integral: float = 0.2  # [1/(m/s^2 s)] integral of that error: removes the estimate's offset
    steer_decay: float = 1.0  # [s] time constant of the steering's return to centre while stopping
    stopped_speed: float = 0.3  # [m/s] below this the car counts as stopped (brake held)
    clutch_used: float = 0.5  # [-] a clutch pedal pressed past this once hands the clutch to the driver
    shift_guard: float = 0.02  # [s] after a shift's neutral phase ends, before the next is accepted
    start_gear: int = 1  # a run starts in first, as the autopilot's does (session.drive_lap)


class HumanDriver:
    """Turns the driver's controls into the car's inputs (steer, throttle, brake, clutch, gear)."""

    def __init__(self, car: Any, params: HumanDriverParams | None = None) -> None:
        self.car = car
        self.params = params or HumanDriverParams()
        P = car.P
        self.n_gears = int(P[L.P_NGEARS])
        self.shift_time = float(P[L.P_SHIFT_TIME])  # [s] neutral phase of the flat shift (model)
        self.steer_max = float(P[L.P_STEER_MAX])
        self.idle_rpm = float(P[L.P_IDLE]) * model.RPM  # [rpm]
        long = longitudinal_for(car)
        self.table = long.table
        self.launch_rpm = long.launch_rpm  # [rpm] the virtual driver's clutch bite window
        # full-pedal deceleration on the road, the longitudinal driver's estimate [m/s^2]
        self.brake_decel = long.brake_decel
        self.reset()

    def reset(self) -> None:
        """A new run: ``start_gear``, automatic clutch, no stop in progress."""
        self.gear: int | None = None
        self.shift_wait = 0.0  # [s] until a new shift is accepted
        self.launched = False
        self.manual_clutch = False
        self.stopping = False
        self.stop_brake = 0.0
        self.stop_integ = 0.0
        self.stop_t = 0.0  # [s] since the stop began
        self.steer = 0.0
        self.state = "driving"  # "driving" | "stopping" | "stopped"

    # ------------------------------------------------------------------ helpers
    def _shift(self, actions: tuple[str, ...], out_gear: int, dt: float) -> None:
        self.shift_wait = max(self.shift_wait - dt, 0.0)
        for a in actions:
            if a not in ("shift_up", "shift_down"):
                continue
            in_shift = self.gear > 0 and out_gear != self.gear  # the box is still in its neutral phase
            if in_shift or self.shift_wait > 0.0:
                continue  # a pull mid-shift is lost, as on the real barrel
            new = self.gear + (1 if a == "shift_up" else -1)
            new = min(max(new, 0), self.n_gears)
            if new != self.gear:
                if self.gear == 0 or new == 0:
                    self.launched = False  # into or out of neutral: the launch clutch starts over
                self.gear = new
                self.shift_wait = (self.shift_time if new > 0 else 0.0) + self.params.shift_guard

    def _auto_clutch(self, v: float, rpm: float, out_gear: int, throttle: float, brake: float) -> float:
        """The launch clutch of the longitudinal driver (1 = pressed), for pedal sets without one."""
        if self.gear == 0:
            self.launched = False
            return 0.0  # neutral: nothing to slip
        if v < 1.0 and (brake > 0.0 or throttle < 0.02):
            self.launched = False
            return 1.0  # rolling to a stop in gear: keep the engine alive
        if self.launched:
            if rpm < 1.05 * self.idle_rpm:  # lugged below idle in too high a gear: slip it
                self.launched = False
            else:
                return 0.0
        lo, hi = self.launch_rpm
        clutch = min(max(1.0 - (rpm - lo) / (hi - lo), 0.0), 1.0)
        w_box = v / self.table.rolling_radius * self.table.total_ratio[self.gear]
        if out_gear == self.gear and abs(rpm / model.RPM - w_box) < 0.05 * w_box + 10.0 and v > 2.0:
            self.launched = True
        return clutch

    # ------------------------------------------------------------------ the step
    def control(self, hc: Any, out: np.ndarray, dt: float) -> tuple[float, float, float, float, int]:
        """Steering-wheel angle [rad], throttle, brake, clutch [0..1], gear for the next ``dt``."""
        p = self.params
        out_gear = int(out[L.O_GEAR])
        if self.gear is None:
            self.gear = min(max(self.params.start_gear, 0), self.n_gears)
        v = float(out[L.O_SPEED])
        rpm = float(out[L.O_ENGINE_RPM])
        if not hc.connected:
            return self._stop(out, v, rpm, out_gear, dt)
        if self.state != "driving":
            self.state = "driving"  # re-plugged: the driver has the car again
            self.stop_brake = 0.0
            self.launched = False
        self._shift(hc.actions, out_gear, dt)
        steer = min(max(float(hc.steer), -self.steer_max), self.steer_max)
        self.steer = steer
        throttle = min(max(float(hc.throttle), 0.0), 1.0)
        brake = min(max(float(hc.brake), 0.0), 1.0)
        if hc.has_clutch and hc.clutch > p.clutch_used:
            self.manual_clutch = True
        if hc.has_clutch and self.manual_clutch:
            clutch = min(max(float(hc.clutch), 0.0), 1.0)
        else:
            clutch = self._auto_clutch(v, rpm, out_gear, throttle, brake)
        return steer, throttle, brake, clutch, self.gear

    def _stop(self, out: np.ndarray, v: float, rpm: float, out_gear: int, dt: float
              ) -> tuple[float, float, float, float, int]:
        """Throttle off, brake ramped to a steady ``stop_decel``, steering decaying to centre."""
        p = self.params
        if self.state == "driving":
            self.state = "stopping"
            self.stop_brake = 0.0
            self.stop_integ = 0.0
            self.stop_t = 0.0
        ff = p.stop_decel / self.brake_decel  # pedal the deceleration needs, by the estimate
        if v > p.stopped_speed:
            err = p.stop_decel + float(out[L.O_AX])  # [m/s^2] wanted minus measured deceleration (ISO: ax < 0)
            self.stop_t += dt
            if self.stop_t > ff / p.brake_ramp:  # integrate once the ramp is in
                self.stop_integ = min(max(self.stop_integ + p.brake_integral * err * dt, -0.3), 0.3)
            want = min(max(ff + p.brake_gain * err + self.stop_integ, 0.0), 1.0)
        else:
            self.state = "stopped"
            want = ff  # hold the car; select first (clutch pressed) so a re-plug drives off cleanly
            self.gear = min(max(p.start_gear, 0), self.n_gears)
        rate = p.brake_ramp * dt
        self.stop_brake += min(max(want - self.stop_brake, -rate), rate)
        self.steer *= math.exp(-dt / p.steer_decay)
        clutch = 1.0 if self.gear > 0 else 0.0  # declutched: the brakes alone, whatever the gear
        self.launched = False
        return self.steer, 0.0, self.stop_brake, clutch, self.gear
