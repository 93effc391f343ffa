"""The AWD ECU in the loop (thesis chapter 3): one object that is the car's coupling command.

Each 10 ms tick (:meth:`Ecu.tick`, called with the model's 1 ms output rows of the
tick just run) does what the MPC555 did:

1. the sensors sample the car (ADC channels, toothed wheels, GPS, IMU);
2. the IMU sends its two frames and the coupling its stiffness feedback on CAN;
   the ECU reads its mailboxes (frame ages, values as decoded from the DBC);
3. the estimators make speed, torques, yaw reference and error, yaw acceleration
   and the slip-angle velocity (``net`` or ``oracle``) from the readings;
4. the fault monitor checks ages, ranges and rails;
5. the controller (registry name or ``module:Class``) gives a raw command, the
   fault monitor may replace it with the safe one, the output shaping rate-limits,
   saturates and filters it, and the command goes out on CAN;
6. the coupling receives the frame and applies it after the 25 ms transport delay
   (figure C.2): :meth:`command_profile` gives the command at each 1 ms model step
   of the next tick.

The ECU never reads the simulator's state, with one declared exception: the
``oracle`` slip estimator, kept for comparison with the network. Nor does it read a file:
its calibration (:class:`EcuCalibration`: the sensor, estimator, controller and fault
files of ``vehicles/ecu/``, the DBC's compiled codecs, the network, and where each came
from) is read once by :func:`dil_app.config.ecu_calibration.load_ecu`, which builds the
ECU with it.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any, NamedTuple

import numpy as np

from dil_app.ecu import kernel_host as kernel
from dil_app.ecu.can_link import CanConfig, CanLink, MessageCodec
from dil_app.ecu.contract import ECU_PERIOD, ControllerInput, Estimates, Readings
from dil_app.ecu.controllers import ControllerCalibration, make_controller
from dil_app.ecu.estimators import Estimator
from dil_app.ecu.faults import FaultMonitor, FaultParams, fault_names
from dil_app.ecu.sensors import EstimatorCalibration, SensorParams, Sensors
from dil_app.ecu.shaping import OutputShaping
from dil_app.ecu.slipnet import SlipNet
from dil_app.vehicle import layout as L
from dil_app.vehicle.coupling_source import CouplingSource
from dil_app.vehicle.pack import Car

# ECU signals recorded each tick beside the vehicle's outputs (units in SIGNAL_UNITS)
SIGNALS = ("ecu_time", "speed_est", "yaw_rate_meas", "ax_meas", "ay_meas", "road_wheel_angle", "yaw_ref", "yaw_error", "yaw_acc", "slip_rate_est",
           "engine_torque_est", "axle_torque_front_est", "axle_torque_rear_est", "coupling_dw_est",
           "coupling_torque_est", "cmd_raw", "cmd_shaped", "cmd_delayed", "coupling_feedback", "faults")
SIGNAL_UNITS = {"ecu_time": "s", "speed_est": "m/s", "yaw_rate_meas": "rad/s", "ax_meas": "m/s^2",
                "ay_meas": "m/s^2", "road_wheel_angle": "rad", "yaw_ref": "rad/s",
                "yaw_error": "rad/s", "yaw_acc": "rad/s^2", "slip_rate_est": "rad/s",
                "engine_torque_est": "N m", "axle_torque_front_est": "N m", "axle_torque_rear_est": "N m",
                "coupling_dw_est": "rad/s", "coupling_torque_est": "N m", "cmd_raw": "MBengt",
                "cmd_shaped": "MBengt", "cmd_delayed": "MBengt", "coupling_feedback": "MBengt", "faults": "-"}


@dataclass(frozen=True)
class EcuConfig:
    """How to run the ECU: controller, slip estimator, sensor-noise seed, CAN link and network file."""

    controller: str = "svc"  # registry name or module:Class
    estimator: str = "oracle"  # slip-angle-velocity estimator: net | oracle
    seed: int = 0  # sensor noise
    can: CanConfig | None = None  # None: the fast in-process link
    net_path: str | None = None  # network file for estimator "net" (default vehicles/<car>_slip_net.npz)


@dataclass(frozen=True)
class EcuCalibration:
    """Everything the ECU is calibrated with, read once from its files by
    :func:`dil_app.config.ecu_calibration.load_ecu_calibration`.

    A reset (every lap of a session) must not re-read YAML (measured 40 ms a lap, on the
    paced loop's thread), and a run's recorded file hashes must be what it ran with.
    """

    sensors: SensorParams  # vehicles/ecu/sensors.yaml
    estimators: EstimatorCalibration  # its estimators: section
    controllers: ControllerCalibration  # vehicles/ecu/controllers.yaml
    faults: FaultParams  # vehicles/ecu/faults.yaml
    codecs: Mapping[str, MessageCodec]  # the DBC (vehicles/can/dil_awd.dbc), compiled
    net: SlipNet | None = None  # the slip-velocity network, for estimator "net"
    # where they came from, for the recorder: {"path", "sha256"} of "controllers", "sensors",
    # "faults" and (estimator "net") "network"; a missing key records None
    provenance: Mapping[str, Any] = field(default_factory=dict)


class Decision(NamedTuple):
    """What :meth:`EcuCore.decide` makes of one tick's readings."""

    estimates: Estimates  # the estimators' outputs (the slip network's among them)
    faults: int  # the fault monitor's active bits (dil_app.ecu.faults)
    raw: float  # [MBengt] the controller's command
    shaped: float  # [MBengt] the command sent: the safe one if a fault asks, then shaped


class EcuCore:
    """The ECU's tick from its readings on, in its one order (steps 3 to 5 of the module docstring,
    up to the command going out, which is the caller's).

    The estimators (speed, torques, yaw reference, the slip-angle velocity), the fault monitor on
    the readings' ages, ranges and status bits, the controller, the fault monitor's safe command
    in place of the controller's when a fault asks, the output shaping. :class:`Ecu` has its
    readings from the sensor models and the in-process link, :class:`dil_app.ecu.hil.EcuNode`
    from the frames of a real bus; both are one of these, so the order cannot differ between
    them. The compiled tick (:mod:`dil_app.ecu.kernel`) runs the same order in numba, checked
    bit for bit against this path by tests/ecu/test_ecu_kernel.py.
    """

    _slip = None  # the slip estimator (stateless: a network or the oracle), kept over power-ups

    def power_up(self, P: np.ndarray, calibration: EcuCalibration, controller: str, estimator: str) -> None:
        """Fresh estimators, controller, output shaping and fault monitor (the slip estimator kept).

        Args:
            P: The car's packed parameters (the estimators use its engine maps, wheelbase, ...).
            calibration: The ECU's calibration.
            controller: A controller registry name or ``module:Class``.
            estimator: The slip-angle-velocity estimator, ``net`` or ``oracle`` (at the first power-up).
        """
        cal = calibration
        self.estimator = Estimator(P, cal.estimators, slip=self._slip or estimator, net=cal.net)
        self._slip = self.estimator.slip
        self.controller = make_controller(controller, cal.controllers)
        self.shaping = OutputShaping(cal.controllers.shaping)
        self.faults = FaultMonitor(cal.faults)

    def decide(self, t: float, readings: Readings, row: np.ndarray | None, imu_status: int,
               coupling_status: int) -> Decision:
        """The command for one tick's ``readings`` at ``t`` [s].

        Args:
            t: Time of the tick [s].
            readings: What the ECU's inputs hold this tick.
            row: The model's newest output row, for the ``oracle`` slip estimator only (None: no oracle).
            imu_status: The IMU frames' status bits.
            coupling_status: The coupling's feedback frame's status bits.
        """
        est = self.estimator.update(readings, row)
        faults = self.faults.update_readings(readings, imu_status, coupling_status, speed=est.speed)
        raw = float(self.controller.command(ControllerInput(readings=readings, estimates=est)))
        shaped = self.shaping.step(self.faults.command(raw), t)
        return Decision(est, faults, raw, shaped)


class Ecu(EcuCore, CouplingSource):
    """The ECU for one car: a :class:`~dil_app.vehicle.coupling_source.CouplingSource`.

    A tick runs compiled (:mod:`dil_app.ecu.kernel`, bit for bit the Python objects) whenever
    the kernel runs every part, else on the Python objects: :attr:`path` says which, and
    :meth:`path_reason` why Python. ``compiled=False`` keeps it on the Python objects.
    """

    def __init__(self, car: Car, config: EcuConfig | None = None, compiled: bool = True, *,
                 calibration: EcuCalibration):
        """Power the ECU up for ``car``.

        Args:
            car: The car whose sensors it reads and whose coupling it commands.
            config: Controller, slip estimator, noise seed and CAN link (default :class:`EcuConfig`).
            compiled: Use the compiled tick whenever it runs every part (False: the Python objects).
            calibration: The calibration it runs with (``load_ecu`` reads the shipped files).
        """
        self.config = config or EcuConfig()
        self.compiled = compiled  # use the compiled tick whenever it runs every part
        self.car = car
        self.calibration = calibration
        self.link: CanLink | None = None
        self.reset()

    def reset(self) -> None:
        """Power the ECU up afresh (a new run from t = 0): sensors, filters, shaping, link."""
        cfg = self.config
        car = self.car
        if self.link is not None:
            self.link.close()
        cal = self.calibration
        self.sensors = Sensors(cal.sensors, seed=cfg.seed)
        self.power_up(car.P, cal, cfg.controller, cfg.estimator)
        self.link = CanLink(cfg.can, cal.codecs)
        self._sig = np.zeros(len(SIGNALS))  # the signals of the last tick, SIGNALS order
        self.last = SignalView(self._sig)  # the same by name
        self._kernel = None  # the compiled tick's arrays: packed at the first tick (kernel.select)
        self._kernel_why: str | None = None
        self.t = 0.0

    @property
    def path(self) -> str:
        """``"compiled"`` or ``"python"``: how the next tick runs."""
        return "python" if kernel.why_python(self) else "compiled"

    def path_reason(self) -> str | None:
        """Why the next tick runs on the Python path (None when it runs compiled)."""
        return kernel.why_python(self)

    def sync(self) -> None:
        """Bring the Python objects (sensors, estimator, faults, ...) up to the compiled path's
        state, to look at them; a no-op on the Python path."""
        k = self._kernel
        if k and k.loaded:
            k.store(self)

    # -- the CouplingSource protocol ---------------------------------------------------------
    def command(self, t: float, outputs: np.ndarray) -> float:
        """Tick at ``t`` with the last output row; returns the command sent this tick."""
        self.tick(t, outputs[None, :] if outputs.ndim == 1 else outputs)
        return float(self._sig[_CMD_SHAPED])

    def command_profile(self, times: np.ndarray) -> np.ndarray:
        """Command [MBengt] the coupling applies at each model time of ``times`` (25 ms later)."""
        k = self._kernel
        if k and k.loaded:
            return k.profile(times)
        return np.fromiter((self.shaping.command_at(float(x)) for x in times), float, len(times))

    @property
    def transport_delay(self) -> float:
        """[s] The output shaping's delay to the coupling (figure C.2: 25 ms)."""
        return float(self.shaping.cal.delay)

    def describe(self) -> dict[str, Any]:
        """The recorder's ``coupling`` metadata: controller, estimator, seed, calibration files
        and their hashes, the controller calibration, the CAN link; and the slip network's
        file and hash (``estimator_weights``, estimator ``net`` only; None otherwise)."""
        cfg = self.config
        files = self.calibration.provenance
        can = cfg.can if isinstance(cfg.can, CanConfig) else None
        return {
            "type": "ecu", "controller": cfg.controller, "estimator": cfg.estimator, "seed": int(cfg.seed),
            "net_path": cfg.net_path,
            "calibration_files": {"controllers": files.get("controllers"),
                                  "sensors": files.get("sensors"), "faults": files.get("faults")},
            "controller_calibration": dataclasses.asdict(self.calibration.controllers),
            "can": None if can is None else {"interface": can.interface, "channel": can.channel,
                                             "bitrate": can.bitrate, "log_file": can.log_file},
            "estimator_weights": files.get("network") if cfg.estimator == "net" else None,
        }

    # -- one ECU period ----------------------------------------------------------------------
    def tick(self, t: float, block: np.ndarray) -> SignalView:
        """Run one 10 ms ECU period at ``t`` on the model output rows ``block`` of the tick just run.

        Steps 1 to 6 of the module docstring, compiled when :attr:`path` is ``"compiled"``.

        Args:
            t: Time of the tick [s].
            block: The model's 1 ms output rows since the last tick (the last row is the newest).

        Returns:
            The tick's :data:`SIGNALS` by name (:attr:`last`).
        """
        k = kernel.select(self)
        if k is not None:  # the whole tick below, compiled
            k.tick(t, block, self._sig)
            self.t = t
            return self.last
        row = block[-1]
        self.t = t
        readings = self.sensors.read(t, block)
        # the devices on the bus: IMU frames and the coupling's stiffness feedback
        ax, ay, r = self.sensors.imu_frame[1:]
        self.link.send_imu(t, ax, ay, r)
        self.link.send_feedback(t, float(row[L.O_CPL_STIFFNESS]))
        mb = self.link.receive_ecu(t)
        readings.ax, readings.ay, readings.yaw_rate = mb["ax"], mb["ay"], mb["yaw_rate"]
        readings.imu_age = mb["imu_age"]
        readings.coupling_feedback = mb["coupling_feedback"]
        readings.coupling_age = mb["coupling_age"]
        est, faults, raw, shaped = self.decide(t, readings, row, int(mb["imu_status"]), int(mb["coupling_status"]))
        self.link.send_command(t, shaped)
        self.link.receive_coupling(t)  # the coupling's mailbox (its delay is the shaping's)
        # the signals, in SIGNALS order
        self._sig[:] = (t, est.speed, readings.yaw_rate, readings.ax, readings.ay, est.road_wheel_angle,
                        est.yaw_ref, est.yaw_error, est.yaw_acc, est.slip_rate, est.engine_torque,
                        est.axle_torque_front, est.axle_torque_rear, est.coupling_dw, est.coupling_torque,
                        raw, shaped, self.shaping.command_at(t), readings.coupling_feedback, float(faults))
        return self.last

    def signal_row(self) -> np.ndarray:
        """Return a copy of the last tick's signals, in :data:`SIGNALS` order."""
        return self._sig.copy()

    def live_signals(self) -> dict[str, float]:
        """The last tick's :data:`SIGNALS` by name (the dashboard's ECU panel)."""
        return dict(self.last)

    def fault_names(self) -> tuple[str, ...]:
        """Return the names of the faults active at the last tick."""
        return fault_names(int(self._sig[_FAULTS]))

    def close(self) -> None:
        """Close the CAN link."""
        self.link.close()


_INDEX = {k: i for i, k in enumerate(SIGNALS)}
_CMD_SHAPED = _INDEX["cmd_shaped"]
_FAULTS = _INDEX["faults"]


class SignalView(Mapping):
    """The last tick's signals by name (``ecu.last["cmd_raw"]``), over the ECU's signal array."""

    __slots__ = ("_a",)

    def __init__(self, a: np.ndarray):
        self._a = a

    def __getitem__(self, key: str) -> float:
        return float(self._a[_INDEX[key]])

    def __iter__(self):
        return iter(SIGNALS)

    def __len__(self) -> int:
        return len(SIGNALS)

    def __repr__(self) -> str:
        return repr(dict(self))


def ecu_columns() -> list[tuple[str, str]]:
    """Return the recorder's ECU columns: (signal name, unit) in :data:`SIGNALS` order."""
    return [(k, SIGNAL_UNITS[k]) for k in SIGNALS]


__all__ = ["Decision", "Ecu", "EcuCalibration", "EcuConfig", "EcuCore", "SIGNALS", "ecu_columns", "ECU_PERIOD", "math"]
