"""Names, units and one-line descriptions of every recorded channel.

Three groups go into a recording:

* the vehicle's outputs at the model rate (1 ms), named as in
  :func:`dil_app.vehicle.layout.output_columns` (``speed``, ``beta``, ``mz_fl``, ...), with
  ``time`` as the master channel;
* the driver inputs that produced each output row, one per model step, as ``u_steer``,
  ``u_throttle``, ..., ``u_cc_cmd``, ``u_mu_fl`` ... ``u_mu_rr`` (same time base);
* the ECU's signals at the ECU rate (10 ms), :data:`dil_app.ecu.ecu.SIGNALS`, stored in the
  MDF4 file with an ``ecu_`` prefix (``ecu_yaw_acc``: the ECU's estimate, not the model's
  ``yaw_acc``), with ``ecu_time`` as their master channel.

Axes and signs follow ISO 8855 (x forward, y left, z up; angles and rates + counter-clockwise
seen from above). Corner suffixes: fl fr rl rr.
"""

from __future__ import annotations

from dil_app.vehicle import layout as L

# description per output slot (block names cover their four corners)
_OUTPUT_TEXT = {
    "TIME": "simulation time",
    "X": "CG position x in the course frame (ISO 8855 earth-fixed)",
    "Y": "CG position y in the course frame (+ left of the start heading)",
    "Z": "CG height above the road",
    "ROLL": "body roll angle (+ right side down)",
    "PITCH": "body pitch angle (+ nose down)",
    "YAW": "body yaw angle in the course frame (+ counter-clockwise)",
    "U": "longitudinal velocity of the CG in body axes",
    "V": "lateral velocity of the CG in body axes (+ left)",
    "W": "vertical velocity of the CG in body axes",
    "ROLL_RATE": "roll rate about body x",
    "PITCH_RATE": "pitch rate about body y",
    "YAW_RATE": "yaw rate about body z (+ left turn)",
    "AX": "longitudinal acceleration at the CG (body axes)",
    "AY": "lateral acceleration at the CG (body axes, + left)",
    "AZ": "vertical acceleration at the CG (body axes)",
    "YAW_ACC": "yaw acceleration",
    "SPEED": "CG speed over ground",
    "BETA": "body slip angle atan(v/u) (thesis 3.6.6)",
    "BETA_RATE": "body slip-angle velocity d(beta)/dt (the SVC's controlled variable)",
    "STEER_WHEEL": "steering-wheel angle (+ left)",
    "DELTA": "road-wheel steer angle (+ left)",
    "THROTTLE": "throttle pedal as the sensor sees it, 0..1",
    "BRAKE": "brake pedal, 0..1",
    "CLUTCH": "clutch pedal, 0 engaged .. 1 released",
    "GEAR": "engaged gear (0 neutral)",
    "ENGINE_RPM": "engine speed",
    "ENGINE_TORQUE": "engine torque at the crankshaft",
    "OMEGA": "wheel spin rate",
    "FZ": "tire vertical load",
    "FX": "tire longitudinal force (wheel axes)",
    "FY": "tire lateral force (wheel axes, + left)",
    "MZ": "tire aligning moment",
    "KAPPA": "tire longitudinal slip ratio",
    "ALPHA": "tire slip angle",
    "GAMMA": "tire inclination angle",
    "TRAVEL": "suspension travel (+ bump)",
    "MU_ROAD": "road friction under the tire",
    "P_BRAKE_F": "front brake line pressure",
    "P_BRAKE_R": "rear brake line pressure",
    "T_BRAKE": "brake torque at the wheel",
    "CPL_DW": "centre coupling slip speed (rear minus front shaft)",
    "CPL_TORQUE": "torque through the centre coupling to the front axle",
    "CPL_STIFFNESS": "Haldex stiffness applied (after the hydraulic lag)",
    "CPL_COMMAND": "Haldex stiffness command the coupling received",
    "CLUTCH_TORQUE": "torque through the engine clutch",
    "LSD_TORQUE_F": "front differential locking torque",
    "LSD_TORQUE_R": "rear differential locking torque",
    "AXLE_TORQUE_F": "front axle drive torque",
    "AXLE_TORQUE_R": "rear axle drive torque",
}

_INPUT_TEXT = {
    "STEER": ("rad", "driver input: steering-wheel angle (+ left)"),
    "THROTTLE": ("-", "driver input: throttle pedal 0..1"),
    "BRAKE": ("-", "driver input: brake pedal 0..1"),
    "CLUTCH": ("-", "driver input: clutch pedal 0 engaged .. 1 released"),
    "GEAR": ("-", "driver input: requested gear"),
    "CC_CMD": ("MBengt", "Haldex stiffness command at this model step (from the ECU or a fixed value)"),
    "MU": ("-", "road friction under the tire at this model step (course surface)"),
}

_ECU_TEXT = {
    "ecu_time": "ECU tick time",
    "speed_est": "ECU vehicle speed estimate (3.6.1)",
    "yaw_rate_meas": "yaw rate as the ECU reads it from the IMU on CAN",
    "ax_meas": "longitudinal acceleration read from the IMU on CAN",
    "ay_meas": "lateral acceleration read from the IMU on CAN",
    "road_wheel_angle": "road-wheel angle from the steering sensor",
    "yaw_ref": "reference yaw rate (3.6.4, 48 ms delay)",
    "yaw_error": "yaw-rate error (reference minus measured)",
    "yaw_acc": "ECU yaw acceleration estimate",
    "slip_rate_est": "slip-angle velocity estimate (network or oracle)",
    "engine_torque_est": "engine torque estimate",
    "axle_torque_front_est": "front axle torque estimate",
    "axle_torque_rear_est": "rear axle torque estimate",
    "coupling_dw_est": "coupling slip-speed estimate",
    "coupling_torque_est": "coupling torque estimate",
    "cmd_raw": "controller output before fault handling and shaping",
    "cmd_shaped": "command after rate limit, saturation and filter, sent on CAN",
    "cmd_delayed": "command the coupling applies now (25 ms transport delay)",
    "coupling_feedback": "coupling stiffness feedback read from CAN",
    "faults": "fault monitor flags (bit field)",
}

ECU_PREFIX = "ecu_"


def _block(name: str) -> str:
    return name.rsplit("_", 1)[0] if name.rsplit("_", 1)[-1] in L.CORNERS else name


def output_channels() -> list[tuple[str, str, str]]:
    """(name, unit, description) of each output slot, in ``layout.OUTPUTS`` order."""
    out = []
    for (name, unit), raw in zip(L.output_columns(), L.OUTPUTS.names(), strict=True):
        text = _OUTPUT_TEXT.get(_block(raw), raw.lower())
        corner = raw.rsplit("_", 1)[-1]
        if corner in L.CORNERS:
            text += f", {corner}"
        out.append((name, unit, text))
    return out


def input_channels() -> list[tuple[str, str, str]]:
    """(name, unit, description) of each driver-input column, in ``layout.INPUTS`` order."""
    out = []
    for raw in L.INPUTS.names():
        unit, text = _INPUT_TEXT[_block(raw)]
        corner = raw.rsplit("_", 1)[-1]
        if corner in L.CORNERS:
            text += f", {corner}"
        out.append((f"u_{raw.lower()}", unit, text))
    return out


def ecu_channels() -> list[tuple[str, str, str]]:
    """(signal name, unit, description) of each ECU signal, in ``ecu.SIGNALS`` order."""
    from dil_app.ecu.ecu import ecu_columns

    return [(name, unit, _ECU_TEXT.get(name, name)) for name, unit in ecu_columns()]


def ecu_mdf_name(signal: str) -> str:
    """The MDF4 channel name of an ECU signal (``yaw_acc`` -> ``ecu_yaw_acc``; ``ecu_time`` stays)."""
    return signal if signal.startswith(ECU_PREFIX) else ECU_PREFIX + signal


# ------------------------------------------------------------------ how each output is stored (dil-lap/2)
#
# A lap file keeps the driver inputs (``u_*``) and the model-rate time as float64 at every model
# step: they are what ``dil replay`` runs again, bit for bit. The car's outputs are for analysis:
# each is stored as float32 (24-bit mantissa: 6e-8 of the value; positions relative to the lap's
# first position, see RELATIVE_OUTPUTS) at the rate below, as a divisor of the model rate
# (1 = every step, 10 = every 10th step = 100 Hz at the 1 ms model step). The rates were chosen
# on a recorded 75 s autocross lap (``dil drive``, YTDC, the shipped car): a channel is kept at
# 100 Hz when linear interpolation between its 100 Hz samples is within 1 % of its range at the
# 99th percentile (yaw acceleration 0.85 %, coupling and front axle torque 0.98 %, front LSD
# 0.78 %, side forces 0.05-0.1 %, loads 0.3 %); 200 Hz when it needs that for the same (tire slip
# and longitudinal forces, the rear driveline's torques and the accelerations, which carry the
# 10-30 Hz wheel-hop and driveline modes); every step for the echoes of the inputs (pedals, steering, gear, brake pressures and
# torques, the Haldex command): they change in steps at a model step, which no lower rate holds,
# and held values compress to almost nothing. Channels that do not change during a lap are not
# stored as channels at all but once, exactly, in the lap's metadata (``storage.constants``), and
# an output equal bit for bit to an input or to an output before it (``throttle`` and
# ``u_throttle``, ``t_brake_fl`` and ``t_brake_fr``) is stored once and named in
# ``storage.same_as``. The ECU's signals (10 ms) are float32 but ``ecu_time``.
OUTPUT_RATE_DIVISOR = {  # by output block (corners included); absent: DEFAULT_RATE_DIVISOR
    # every model step: step-changing echoes of the driver's and ECU's commands
    "STEER_WHEEL": 1, "THROTTLE": 1, "BRAKE": 1, "CLUTCH": 1, "GEAR": 1,
    "P_BRAKE_F": 1, "P_BRAKE_R": 1, "T_BRAKE": 1, "CPL_COMMAND": 1,
    # 100 Hz like the default, named here as the steering echo: road-wheel angles follow the
    # (smooth) steering-wheel angle, within 0.11 % of their range at the 99th percentile
    "DELTA": 10,
    # 200 Hz: what 100 Hz misses by more than 1 % of its range at the 99th percentile on that lap
    # (ax 1.9 %, az 1.4 %, engine torque 7 %, fx 1.5-1.8 %, kappa 0.7-1.1 %, coupling slip speed
    # 1.0 %, clutch 2.4 %, rear LSD 1.4 %, rear axle 2.1 %: 0.3-1.0 % at 200 Hz), and beta_rate
    # (0.2 %, but its peaks are chapter 5's peak slip-angle velocity: 9 % off at 100 Hz, 4 % at 200)
    "AX": 5, "AZ": 5, "BETA_RATE": 5, "ENGINE_TORQUE": 5, "FX": 5, "KAPPA": 5,
    "CPL_DW": 5, "CLUTCH_TORQUE": 5, "LSD_TORQUE_R": 5, "AXLE_TORQUE_R": 5,
}
DEFAULT_RATE_DIVISOR = 10  # 100 Hz: body motion, wheel speeds, loads, side forces, slip angles, ...
RELATIVE_OUTPUTS = ("x", "y")  # stored as float32 offsets from the lap's first position (metadata)


def output_rate_divisors() -> dict[str, int]:
    """The storage rate of each output channel but ``time``, as a divisor of the model rate, by name."""
    out = {}
    for (name, _unit), raw in zip(L.output_columns(), L.OUTPUTS.names(), strict=True):
        if raw != "TIME":
            out[name] = OUTPUT_RATE_DIVISOR.get(_block(raw), DEFAULT_RATE_DIVISOR)
    return out
