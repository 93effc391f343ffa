"""Run a scripted maneuver (:mod:`dil_app.track.maneuver`) on a car and report its figures.

The driver works at the ECU rate (10 ms): before each 10-step block of the model it
fires the events whose triggers are met (time, or the speed of the last output row),
then sets the inputs for the block. Steering follows the scripted profile at every
model step (ramps and sines are evaluated per 1 ms step); pedals, clutch and gear come
from the shared speed controller (:mod:`dil_app.driver.longitudinal`) - "using the
driver" in the thesis's tables - or from a direct throttle value; the Haldex command
comes from a :class:`~dil_app.vehicle.coupling_source.CouplingSource` once per block.

A run that goes wrong is a result, not an exception: leaving the test area stops it
(lost control), a diverging model stops it (``status = "diverged"``) with the rows
recorded until then; spins are detected afterwards from the rows.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from dil_app.driver.longitudinal import longitudinal_for, peak_grip
from dil_app.driver.maneuver_metrics import ManeuverFigures, maneuver_figures
from dil_app.errors import SimulationError
from dil_app.track import maneuver as M
from dil_app.vehicle import layout as L
from dil_app.vehicle.coupling_source import CouplingSource, coupling_inputs
from dil_app.vehicle.pack import Car

PERIOD = 0.01  # [s] driver / ECU period
ACCEL_TARGET = 100.0  # [m/s] speed target of "accelerate": far above reach, so the cap (accel_max) binds


@dataclass
class _Steer:
    """Steering-wheel profile [rad]: a ramp from ``a`` to ``b`` over [t0, t0 + T], or a sine."""

    a: float = 0.0
    b: float = 0.0
    t0: float = 0.0
    T: float = 0.0
    amp: float = 0.0  # sine amplitude (0 = ramp)
    period: float = 1.0

    def at(self, t: np.ndarray) -> np.ndarray:
        s = np.clip((t - self.t0) / self.T, 0.0, 1.0) if self.T > 0 else (t >= self.t0).astype(float)
        if self.amp:
            on = (t >= self.t0) & (t <= self.t0 + self.T)
            return self.a + np.where(on, self.amp * np.sin(2 * math.pi * (t - self.t0) / self.period), 0.0)
        return self.a + (self.b - self.a) * s


@dataclass
class ManeuverResult:
    """The outcome of one maneuver run: status, event times, the chapter 5 figures and the recorded rows."""

    maneuver: str
    direction: str
    vehicle: str
    coupling: str  # description of the coupling source
    status: str  # "completed" | "lost control" | "diverged" | "timeout"
    end_time: float  # [s] simulated time reached
    event_times: dict[str, float]  # label (or "#i") -> time it fired [s]
    figures: ManeuverFigures | None
    rows: np.ndarray = field(repr=False)  # output rows at 100 Hz
    message: str = ""
    response_window: tuple[float, float] | None = None  # [s] step response measured over
    deviation_window: tuple[float, float] | None = None  # [s] lateral deviation measured over
    ecu: np.ndarray | None = field(default=None, repr=False)  # ECU signals per tick (ecu.SIGNALS)

    @property
    def completed(self) -> bool:
        """The maneuver ran to its end event, whether or not the car stayed under control."""
        return self.status in ("completed", "lost control") and "end" in self.event_times

    @property
    def lost_control(self) -> bool:
        """Whether the car lost control or the simulation diverged."""
        return self.status in ("lost control", "diverged")


def _describe(coupling: CouplingSource) -> str:
    d = coupling.describe()
    return f"{type(coupling).__name__}({d['command']:g})" if d["type"] == "fixed" else type(coupling).__name__


# the maneuver driver's guessed settings, changeable per run (dil validate --set driver.NAME=...)
DRIVER_DEFAULTS = {
    # [-] "accelerate" within a friction circle of this fraction of the car's grip estimate
    # (IPG Driver knew the car's "maximum traction ... and lateral acceleration", 4.3.0.1);
    # 0 = full demand whatever the lateral acceleration (shipped: 5.1.1 has the throttle
    # itself raise the slip angle at 4 s, which a driver on the circle would not do)
    "grip_fraction": 0.0,
    # [m/s^2] the most acceleration "accelerate" asks for (inf = full demand). Estimated from
    # the thesis's own figures, range 3.5-4.5: figure 5.9's yaw-rate axis tops at 1 rad/s (data
    # in 0.8-1.0) while figure 5.10's lateral acceleration peaks at 12.4-12.8 m/s^2, so the car
    # was at v = ay / r = 12.4-16 m/s (45-58 km/h) when the step came 3.5 s after the start:
    # 3.5-4.6 m/s^2 on average. Full demand puts it at 85 km/h (r 0.53 rad/s) and in the lane
    # change takes the sine from 50 to 87 km/h, where the thesis's 7.8-8.3 m of deviation (a
    # sine of lateral acceleration at the grip, a T^2 / 2 pi = 7.9 m; ours saturated, 13-14 m)
    # cannot be met. The demand moves the car's mass with its rotating drivetrain
    # (driver.longitudinal.equivalent_masses), so 4 m/s^2 asked is ~4 m/s^2 made: the step comes
    # at 14.7 m/s. Measured (issue 13): claims held 5 of 31 at full demand, 8 with 4.
    "accel_max": 4.0,
    # [m/s] a held speed's PI integrates only within this error (anti-wind-up). Without it the
    # integral fills during a standing start and "accelerate to 40 km/h" (table 4.8) overshot to
    # 44.6 km/h; with 1 m/s it arrives at 39.5 km/h by 4.0 s and holds it (measured, lane change)
    "integ_band": 1.0,
}


def run_maneuver(car: Car, maneuver: M.Maneuver, coupling: CouplingSource, recorder=None,
                 driver: dict | None = None) -> ManeuverResult:
    """Drive ``maneuver`` with ``car`` taking the Haldex command from ``coupling``.

    ``driver``: settings of :data:`DRIVER_DEFAULTS` to change for this run.

    ``recorder``: a :class:`~dil_app.record.recorder.Recorder` (metadata from
    :func:`dil_app.runtime.headless.maneuver_metadata`) receives every model step and ECU tick
    as lap 1, ended with the run's status and figures.
    """
    dt = car.dt
    n = max(1, int(round(PERIOD / dt)))
    period = n * dt
    sign = maneuver.steer_sign
    deg = math.pi / 180.0
    n_gears = int(car.P[L.P_NGEARS])
    settings = {**DRIVER_DEFAULTS, **(driver or {})}
    unknown = set(settings) - set(DRIVER_DEFAULTS)
    if unknown:
        raise ValueError(f"unknown maneuver-driver setting {sorted(unknown)[0]!r}; known: {', '.join(DRIVER_DEFAULTS)}")
    lon = longitudinal_for(car, maneuver.road_mu, grip_fraction=float(settings["grip_fraction"]),
                           accel_max=float(settings["accel_max"]), integ_band=float(settings["integ_band"]))
    v0 = maneuver.start.speed * M.KMH
    gear0 = maneuver.start.gear or lon.table.gear_for(v0, 0)
    gear0 = max(1, min(gear0, n_gears))
    lon.gear = gear0
    lon.launched = v0 > 2.0  # rolling start: the clutch is already in
    S = car.initial_state(speed=v0, gear=gear0)
    origin = (float(S[L.S_X]), float(S[L.S_Y]))
    U = car.inputs(n, maneuver.road_mu)
    if recorder is not None:
        recorder.begin_lap(1, initial_state=S.copy())

    steer = _Steer()
    mode: M.Longitudinal = M.Coast()
    fixed_gear = 0
    fired: dict[str, float] = {}
    nxt = 0  # next event to arm
    last_fire = 0.0
    last = np.zeros(L.O_SIZE)
    last[L.O_SPEED] = v0
    last[L.O_ENGINE_RPM] = S[L.S_WE] * 60.0 / (2 * math.pi)
    last[L.O_GEAR] = gear0
    rows: list[np.ndarray] = []
    ecu_rows: list[np.ndarray] = []
    block = last[None, :]
    status, message = "timeout", f"no end event by max_time = {maneuver.max_time:g} s"
    half = maneuver.area_half_size
    k = 0
    while True:
        t = k * period
        # --- events
        ended = False
        while nxt < len(maneuver.events):
            ev = maneuver.events[nxt]
            tr = ev.trigger
            if isinstance(tr, M.At):
                go = t >= tr.t - 1e-9
            elif isinstance(tr, M.After):
                go = t >= last_fire + tr.dt - 1e-9
            else:
                v_kmh = last[L.O_SPEED] / M.KMH
                go = v_kmh > tr.speed_above if tr.speed_above is not None else v_kmh < tr.speed_below
            if not go:
                break
            fired[ev.label or f"#{nxt}"] = t
            last_fire = t
            nxt += 1
            now = float(steer.at(np.array([t]))[0])
            if isinstance(ev.steer, M.SteerRamp):
                steer = _Steer(a=now, b=sign * ev.steer.to * deg, t0=t, T=ev.steer.over)
            elif isinstance(ev.steer, M.SteerSine):
                steer = _Steer(a=now, b=now, t0=t, T=ev.steer.cycles * ev.steer.period,
                               amp=sign * ev.steer.sine * deg, period=ev.steer.period)
            if ev.longitudinal is not None:
                if type(ev.longitudinal) is not type(mode):
                    lon._integ = 0.0  # a new speed task starts the PI integrator afresh
                mode = ev.longitudinal
            if ev.gear is not None:
                fixed_gear = min(ev.gear, n_gears)
            if ev.end:
                fired["end"] = t
                ended = True
                break
        if ended:
            status, message = "completed", ""
            break
        if t >= maneuver.max_time - 1e-9:
            break
        # --- inputs for the next block
        v = float(last[L.O_SPEED])
        if isinstance(mode, M.SpeedHold):
            v_target = mode.hold * M.KMH
        elif isinstance(mode, M.Accelerate):
            v_target = ACCEL_TARGET
        else:
            v_target = v
        # "accelerate using IPG driver": at most the driver's cap, and within its friction circle
        # when it keeps one (DRIVER_DEFAULTS; shipped: 4 m/s^2, no circle)
        a_max = lon.envelope(float(last[L.O_AY])) if isinstance(mode, M.Accelerate) else math.inf
        throttle, brake, clutch, gear = lon.update(period, v, v_target, 0.0, float(last[L.O_ENGINE_RPM]),
                                                   int(last[L.O_GEAR]), fixed_gear,
                                                   slip=float(last[L.O_KAPPA:L.O_KAPPA + 4].max()), a_max=a_max)
        if isinstance(mode, M.Throttle):
            throttle, brake = mode.value, 0.0
        elif isinstance(mode, M.Coast):
            throttle, brake = 0.0, 0.0
        ts = t + (np.arange(n) + 1) * dt
        U[:, L.U_STEER] = steer.at(ts)
        U[:, L.U_THROTTLE] = throttle
        U[:, L.U_BRAKE] = brake
        U[:, L.U_CLUTCH] = clutch
        U[:, L.U_GEAR] = gear
        U[:, L.U_CC_CMD] = coupling_inputs(coupling, t, block, ts)
        try:
            block = car.run(S, U, 1)
        except SimulationError as e:
            status, message = "diverged", str(e)
            if recorder is not None and len(e.outputs):
                recorder.add(e.outputs, U[:len(e.outputs)])
            break
        last = block[-1]
        rows.append(last.copy())
        if recorder is not None:
            recorder.add(block, U)
        row = coupling.signal_row()
        if row is not None:
            ecu_rows.append(row)
            if recorder is not None:
                recorder.add_ecu(row)
        k += 1
        if abs(last[L.O_X] - origin[0]) > half or abs(last[L.O_Y] - origin[1]) > half:
            status = "lost control"
            message = f"left the test area at t = {last[L.O_TIME]:.2f} s"
            break

    R = np.array(rows) if rows else np.zeros((0, L.O_SIZE))
    figures = None
    end = float(R[-1, L.O_TIME]) if len(R) else 0.0

    def window(w: M.Window | None) -> tuple[float, float] | None:
        if w is None or w.start not in fired:
            return None
        return fired[w.start], fired.get(w.end, end)

    w_resp, w_dev = window(maneuver.analysis.response), window(maneuver.analysis.deviation)
    if len(R) >= 2:
        figures = maneuver_figures(R, w_resp, w_dev, float(car.P[L.P_WHEELBASE]), peak_grip(car, maneuver.road_mu),
                                   origin, half)
        if status == "completed" and figures.lost.lost:
            status, message = "lost control", figures.lost.reason
    result = ManeuverResult(maneuver=maneuver.name, direction=maneuver.direction,
                            vehicle=getattr(car.vehicle.params, "name", "") or car.vehicle.path,
                            coupling=_describe(coupling), status=status,
                            end_time=end, event_times=fired, figures=figures, rows=R, message=message,
                            response_window=w_resp, deviation_window=w_dev,
                            ecu=np.array(ecu_rows) if ecu_rows else None)
    if recorder is not None:
        recorder.end_lap({"number": 1, "time": end, "penalty": 0.0, "valid": result.completed,
                          "finished": result.completed, "sectors": [], "cones": 0,
                          "reason": status + (f": {message}" if message else ""),
                          "event_times": fired, "figures": figures,
                          "response_window": w_resp, "deviation_window": w_dev})
    return result


def _f(x: float, fmt: str, unit: str, why: str = "n/a") -> str:
    return f"{x:{fmt}} {unit}" if math.isfinite(x) else why


def format_result(result: ManeuverResult) -> str:
    """The figures of one run as a few aligned lines of text."""
    r = result
    lines = [f"maneuver   {r.maneuver} ({r.direction})  vehicle {r.vehicle}  coupling {r.coupling}",
             f"result     {r.status}" + (f": {r.message}" if r.message else "") + f"  (t = {r.end_time:.2f} s)"]
    f = r.figures
    if f is None:
        lines.append("figures    none (no output rows)")
        return "\n".join(lines)
    events = ", ".join(f"{k} {v:.2f} s" for k, v in r.event_times.items())
    lost = "n/a (lost control)" if f.lost.lost else "n/a"
    na = lost if r.response_window else "n/a"
    nd = lost if r.deviation_window else "n/a"
    lines += [
        f"events     {events}",
        f"peak body slip angle      {_f(f.peak_beta, '.3f', 'rad')}"
        + (f" at {f.t_peak_beta:.2f} s" if math.isfinite(f.t_peak_beta) else ""),
        f"peak slip-angle velocity  {_f(f.peak_beta_rate, '.3f', 'rad/s')}",
        f"yaw rate settled          {_f(f.yaw_rate_settled, '.3f', 'rad/s', na)}",
        f"yaw-rate rise time        {_f(f.yaw_rate_rise_time, '.3f', 's', na)}",
        f"yaw-rate overshoot        {_f(f.yaw_rate_overshoot, '.1f', '%', na)}",
        f"peak lateral accel.       {_f(f.peak_ay, '.2f', 'm/s^2')}"
        + (f" at {f.t_peak_ay:.2f} s" if math.isfinite(f.t_peak_ay) else ""),
        f"settled lateral accel.    {_f(f.settled_ay, '.2f', 'm/s^2', na)}",
        f"lateral deviation         {_f(f.lateral_deviation, '.2f', 'm', nd)}",
        f"final speed               {_f(f.final_speed * 3.6, '.1f', 'km/h')}",
        f"lost control              {'yes: ' + f.lost.reason if f.lost.lost else 'no'}",
    ]
    if r.ecu is not None and len(r.ecu):
        from dil_app.ecu.ecu import SIGNALS
        from dil_app.ecu.faults import fault_names

        e = r.ecu
        cmd = e[:, SIGNALS.index("cmd_shaped")]
        flags = int(np.bitwise_or.reduce(e[:, SIGNALS.index("faults")].astype(int)))
        lines += [
            f"coupling command peak     {cmd.max():.0f} MBengt at {e[cmd.argmax(), 0]:.2f} s "
            f"(raw {e[:, SIGNALS.index('cmd_raw')].max():.0f}), mean {cmd.mean():.0f} MBengt",
            f"peak slip-rate estimate   {np.abs(e[:, SIGNALS.index('slip_rate_est')]).max():.3f} rad/s",
            f"ECU faults                {', '.join(fault_names(flags)) or 'none'}",
        ]
    return "\n".join(lines)
