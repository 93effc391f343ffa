"""The ECU's references and estimators (thesis 3.6), updated once per tick from ``Readings``.

:class:`Estimator` ``(P, calibration).update(readings, truth_row) -> Estimates``:

* speed (3.6.1, figure 3.4): the last GPS fix plus the IMU ax integrated since
  it (trapezoid between IMU frames), the integral reset to zero at every fix;
  never below 0 (GPS gives a ground-speed magnitude). Before the first fix it
  integrates from 0.
* engine torque (3.6.2): the vehicle's own full/zero-throttle maps
  (``model.engine_torque`` on ``P``) at the measured engine speed and throttle.
  Clutch slip and the shift cut are not seen (3.6.2 ignores the clutch too).
* brake torque per axle (3.6.4): line pressure x torque per MPa per wheel x 2.
* coupling speed difference: ``mean(rear) * i_r - mean(front) * i_f`` from the
  wheel-speed readings (= gearbox output - front final-drive input, the sign of
  ``O_CPL_DW``); coupling torque (3.6.3, eq. 3.1-3.2) from the stiffness the
  coupling reports and that difference, through ``coupling.coupling_torque`` on
  ``P``: tau = k Cc dw |dw| capped at the relief torque for the Haldex car (the
  viscous curve or 0 for the other cars).
* axle torques: gearbox output torque = engine torque x gear ratio (0 in
  neutral); front = i_f * tau_c, rear = i_r * (T_gearbox - tau_c); each less
  its brake torque ("drive minus brake", brakes taken to oppose forward motion).
* yaw-rate reference (3.6.5, eq. 3.3): r_ref(t) = delta(t - 0.048) v(t - 0.048) / L,
  delta = steering-wheel angle / overall steering ratio, v = the speed estimate
  above, L = wheelbase. The product delta * v / L goes into a delay line of past
  ticks; 48 ms falls between ticks (4.8 ticks at 10 ms), so the value at
  t - 0.048 is interpolated linearly between the two neighbouring ticks
  (0.8 x tick k-5 + 0.2 x tick k-4): exact for inputs linear in time. Until the
  line reaches back that far it holds its oldest value.
* yaw error: e = (r_ref - r) * s, s = sign(ay) with a Schmitt dead band: s
  becomes +1 above +ay_deadband, -1 below -ay_deadband, and keeps its last value
  inside (0 until the first excursion). Mirror-symmetric: a right turn gives the
  same e as the left one. e > 0: the car yaws less than the neutral-steer
  reference, as the Simulink signal target - measured of figure 3.9. At the limit
  the car always falls behind a kinematic reference, so YTC (5000 per rad/s)
  stiffens the centre through a turn and most when power pushes the car wide;
  the thesis's YTDC results (it completes the three maneuvers, 5.1) need this sign:
  with e = r - r_ref YTDC lost control in all six runs here, with this one it
  completes them all (see the closing note of issue 4).
* yaw acceleration: the IMU yaw rate differenced over consecutive IMU frames
  (time from ``imu_age``; held while no new frame arrives), then a first-order
  low-pass of time constant ``yaw_acc_tau`` (0 = off): differencing over 10 ms
  turns the IMU's 0.002 rad/s noise into ~0.28 rad/s^2 (one resolution step,
  0.005 deg/s, into 0.009 rad/s^2); tau = 20 ms cuts that ~2.2x and lags ~tau.
* slip-angle velocity (3.6.6) by name from :data:`SLIP_ESTIMATORS`: ``oracle``
  reads the simulator's true ``O_BETA_RATE`` from ``truth_row`` -- the only
  estimate that peeks at the truth, kept to compare against; ``net`` is the
  thesis's 7-20-20-1 tansig network (a :class:`~dil_app.ecu.slipnet.SlipNet`, read from
  ``vehicles/<car>_slip_net.npz`` by :mod:`dil_app.config.network_file`).
"""

from __future__ import annotations

import math
from collections import deque

import numpy as np

from dil_app.ecu.contract import Estimates, Readings
from dil_app.ecu.sensors import EstimatorCalibration
from dil_app.ecu.slipnet import NET_INPUTS, SlipNet  # noqa: F401 (NET_INPUTS re-exported)
from dil_app.errors import ConfigError
from dil_app.vehicle import coupling as C
from dil_app.vehicle import layout as L
from dil_app.vehicle import model

# ------------------------------------------------------------------------ slip-velocity estimators

# NET_INPUTS: the network's 7 inputs in order (road-wheel angle, axle torques front/rear, ax, ay,
# yaw rate, speed), defined beside the network code


class OracleSlip:
    """Reads the simulator's true slip-angle velocity (O_BETA_RATE). Peeks at the truth: comparison only."""

    name = "oracle"

    def estimate(self, x: np.ndarray, truth_row: np.ndarray | None) -> float:
        """Return the true slip-angle velocity [rad/s] from ``truth_row`` (``x`` is unused).

        Raises:
            ValueError: ``truth_row`` is None.
        """
        if truth_row is None:
            raise ValueError("the oracle slip estimator needs the simulator's output row (truth_row)")
        return float(truth_row[L.O_BETA_RATE])


class NetSlip:
    """Slip-angle velocity from the thesis's network (3.6.6.1, eq. 3.4).

    ``net`` is a loaded :class:`dil_app.ecu.slipnet.SlipNet` (the file
    ``vehicles/<car>_slip_net.npz`` is read by :func:`dil_app.config.network_file.load_slip_net`);
    hidden layers tansig (tanh), the output neuron linear. A network over fewer inputs (e.g.
    without ``ax``) picks its columns from :data:`NET_INPUTS`.
    """

    name = "net"

    def __init__(self, net: SlipNet):
        self.net = net
        self.path = net.path  # where it was read from (None: made in memory)

    def estimate(self, x: np.ndarray, truth_row: np.ndarray | None) -> float:
        """Return the network's slip-angle velocity [rad/s] for the inputs ``x`` (``truth_row`` is unused)."""
        return self.net(x)


SLIP_ESTIMATORS: dict[str, type] = {"oracle": OracleSlip, "net": NetSlip}


def make_slip_estimator(name: str, net: SlipNet | None = None) -> OracleSlip | NetSlip:
    """A slip-velocity estimator by name (``oracle`` / ``net``).

    Args:
        name: ``oracle`` or ``net``.
        net: The network ``net`` evaluates (unused by ``oracle``).

    Returns:
        The estimator.

    Raises:
        ConfigError: An unknown name, or ``net`` without a network.
    """
    if name not in SLIP_ESTIMATORS:
        raise ConfigError("estimators", "slip_estimator",
                          f"unknown slip estimator {name!r}; known: {', '.join(SLIP_ESTIMATORS)}")
    if name == "net":
        if net is None:
            raise ConfigError("estimators", "slip_estimator",
                              "the net estimator needs a slip-velocity network (none was loaded)")
        return NetSlip(net)
    return OracleSlip()


# ------------------------------------------------------------------------ the estimator

class DelayLine:
    """Value of a sampled signal ``delay`` seconds ago, linear between samples."""

    def __init__(self, delay: float, depth: int = 64):
        self.delay = delay
        self.t: deque[float] = deque(maxlen=depth)
        self.x: deque[float] = deque(maxlen=depth)

    def push(self, t: float, x: float) -> float:
        """Record sample ``x`` at time ``t`` [s] and return the signal's value ``delay`` seconds before ``t``.

        Before the line reaches back that far it returns its oldest sample.
        """
        self.t.append(t)
        self.x.append(x)
        tq = t - self.delay
        ts = self.t
        if tq <= ts[0]:
            return self.x[0]
        # newest first: the pair of samples around tq
        for k in range(len(ts) - 1, 0, -1):
            if ts[k - 1] <= tq:
                t0, t1 = ts[k - 1], ts[k]
                x0, x1 = self.x[k - 1], self.x[k]
                return x0 + (x1 - x0) * (tq - t0) / (t1 - t0) if t1 > t0 else x1
        return self.x[0]


class Estimator:
    """All of 3.6 for one run: ``update(readings, truth_row) -> Estimates`` once per tick."""

    def __init__(self, P: np.ndarray, calibration: EstimatorCalibration | None = None,
                 slip: str | OracleSlip | NetSlip | None = None, net: SlipNet | None = None):
        """Set up the estimators for one run.

        Args:
            P: The car's packed parameters (``Car.P``).
            calibration: The ``estimators:`` calibration (default: its code defaults).
            slip: The slip-velocity estimator: a name (``oracle``, ``net``; default the
                calibration's ``slip_estimator``) or one already made.
            net: The network for the ``net`` estimator.
        """
        self.P = np.asarray(P, float)
        self.cal = calibration if calibration is not None else EstimatorCalibration()
        # a name, or an estimator already made (the ECU keeps its network across resets)
        self.slip = slip if hasattr(slip, "estimate") else make_slip_estimator(slip or self.cal.slip_estimator, net)
        self.i_f = float(P[L.P_IF])
        self.i_r = float(P[L.P_IR])
        self.L = float(P[L.P_WHEELBASE])
        self.steer_ratio = float(P[L.P_STEER_RATIO])
        self.ngears = int(P[L.P_NGEARS])
        # speed
        self.v_fix = 0.0
        self.v_int = 0.0
        self.ax_prev: float | None = None
        self.t_imu_prev: float | None = None
        # yaw reference / error
        depth = int(math.ceil(self.cal.yaw_delay / 0.001)) + 4  # enough even at a 1 ms tick
        self.delay = DelayLine(self.cal.yaw_delay, depth)
        self.ay_sign = 0.0
        # yaw acceleration
        self.r_prev: float | None = None
        self.t_r_prev: float | None = None
        self.yaw_acc_raw = 0.0
        self.yaw_acc = 0.0
        self.t_prev: float | None = None

    # ---- pieces, usable on their own
    def speed(self, rd: Readings) -> float:
        """Update and return the speed estimate [m/s]: GPS fix plus the IMU ax integrated since (3.6.1)."""
        t_frame = rd.t - rd.imu_age
        new_frame = self.t_imu_prev is None or t_frame > self.t_imu_prev + 1e-12
        if rd.gps_new:
            self.v_fix, self.v_int = rd.gps_speed, 0.0
        elif new_frame and self.ax_prev is not None:
            self.v_int += 0.5 * (self.ax_prev + rd.ax) * (t_frame - self.t_imu_prev)
        if new_frame:
            self.ax_prev, self.t_imu_prev = rd.ax, t_frame
        return max(self.v_fix + self.v_int, 0.0)

    def engine_torque(self, rd: Readings) -> float:
        """Return the engine torque [N m] from the engine maps at measured speed and throttle (3.6.2)."""
        return float(model.engine_torque(self.P, float(rd.engine_speed), float(rd.throttle)))

    def brake_torques(self, rd: Readings) -> tuple[float, float]:
        """Return the front and rear axle brake torques [N m] from the line pressures (3.6.4)."""
        return (2.0 * self.P[L.P_KB_F] * max(rd.brake_pressure_front, 0.0),
                2.0 * self.P[L.P_KB_R] * max(rd.brake_pressure_rear, 0.0))

    def coupling(self, rd: Readings) -> tuple[float, float]:
        """Return the coupling speed difference [rad/s] and torque [N m] from the wheel speeds (3.6.3)."""
        w = np.asarray(rd.wheel_speed, float)
        dw = 0.5 * (w[2] + w[3]) * self.i_r - 0.5 * (w[0] + w[1]) * self.i_f
        tau, _ = C.coupling_torque(self.P, float(rd.coupling_feedback), float(dw))
        return float(dw), float(tau)

    def gear_ratio(self, gear: int) -> float:
        """Return the gear ratio [-] of ``gear`` (0 in neutral or an out-of-range gear)."""
        return float(self.P[L.P_GEAR_RATIO + gear]) if 1 <= gear <= self.ngears else 0.0

    # ---- one tick
    def update(self, rd: Readings, truth_row: np.ndarray | None = None) -> Estimates:
        """Run all of 3.6 for one tick and return the estimates.

        Args:
            rd: This tick's sensor readings.
            truth_row: The simulator's last output row (read only by the ``oracle`` slip estimator).
        """
        v = self.speed(rd)
        te = self.engine_torque(rd)
        tb_f, tb_r = self.brake_torques(rd)
        dw, tc = self.coupling(rd)
        t_gb = te * self.gear_ratio(rd.gear)
        axle_f = self.i_f * tc - tb_f
        axle_r = self.i_r * (t_gb - tc) - tb_r

        delta = rd.steer_angle / self.steer_ratio
        r_ref = self.delay.push(rd.t, delta * v / self.L)
        db = self.cal.ay_deadband
        if rd.ay > db:
            self.ay_sign = 1.0
        elif rd.ay < -db:
            self.ay_sign = -1.0
        e = (r_ref - rd.yaw_rate) * self.ay_sign * self.cal.yaw_error_sign

        t_frame = rd.t - rd.imu_age
        if self.t_r_prev is None:
            self.r_prev, self.t_r_prev = rd.yaw_rate, t_frame
        elif t_frame > self.t_r_prev + 1e-12:
            self.yaw_acc_raw = (rd.yaw_rate - self.r_prev) / (t_frame - self.t_r_prev)
            self.r_prev, self.t_r_prev = rd.yaw_rate, t_frame
        dt = rd.t - self.t_prev if self.t_prev is not None else 0.0
        tau = self.cal.yaw_acc_tau
        a = 1.0 if tau <= 0.0 else dt / (tau + dt)
        self.yaw_acc += a * (self.yaw_acc_raw - self.yaw_acc)
        self.t_prev = rd.t

        x = np.array([delta, axle_f, axle_r, rd.ax, rd.ay, rd.yaw_rate, v])
        slip = self.slip.estimate(x, truth_row)
        return Estimates(
            speed=v, engine_torque=te, brake_torque_front=tb_f, brake_torque_rear=tb_r,
            coupling_dw=dw, coupling_torque=tc, axle_torque_front=axle_f, axle_torque_rear=axle_r,
            road_wheel_angle=delta, yaw_ref=r_ref, yaw_error=e, yaw_acc=self.yaw_acc, slip_rate=slip,
        )
