"""Index layouts of the compiled ECU tick's arrays (:mod:`dil_app.ecu.kernel`).

The kernel works on three float64 arrays and one int64 array, like the vehicle model
(:mod:`dil_app.vehicle.layout`): every slot has a name, exported here as a module-level
integer constant that numba folds into the compiled code (no bare offsets):

* ``C`` (``K_*``): the calibration, packed once from the ECU's Python objects
  (sensor, estimator, fault, controller and shaping calibrations, the CAN signals of the
  DBC); the slip network's flat weight vector follows at ``K_SIZE`` (its own format,
  :func:`dil_app.ecu.slipnet._forward`);
* ``CI``: the slip network's integer header (the same function's ``ints``);
* ``S`` (``F_*``): the ECU's whole state: toothed-wheel edges, IMU / GPS schedules, gear
  drum and sensor debounce, CAN counters and mailboxes, estimator memory and the yaw
  reference's delay line, fault latches and counters, output shaping and the 25 ms
  transport delay, and the pre-drawn sensor noise (``F_NOISE``, refilled from Python);
  integers and flags are stored as floats (exact below 2**53);
* ``sig`` (``G_*``): the 20 recorded ECU signals, in :data:`dil_app.ecu.ecu.SIGNALS` order.

Units are those of the Python objects each slot mirrors (SI, MBengt for stiffness, counts
and flags "-"). Each layout below is an ordered list of slots, each with its unit and meaning;
the index constants (``K_IMU_PERIOD``, ``F_NOISE``, ``G_CMD_SHAPED``, ...) are written from
them into the checked-in module :mod:`dil_app.ecu.kernel_indices`, one commented line per
slot or block, by::

    python -m dil_app.ecu.kernel_layout --write     # after editing a layout
    python -m dil_app.ecu.kernel_layout --check     # exit 1 when kernel_indices.py is stale

(:mod:`dil_app.vehicle.index_generator`, shared with the car). ``--write`` also rewrites the import block
below, so ``K.K_IMU_PERIOD`` (``kernel_layout as K``) keeps working; numba folds these plain
module-level ints into the compiled tick as constants. Importing this module checks that
kernel_indices.py matches the layouts.
"""

from __future__ import annotations

from pathlib import Path

from dil_app.vehicle.index_generator import IndexGenerator
from dil_app.vehicle.layout import Layout

# isort: off
# BEGIN generated imports (python -m dil_app.ecu.kernel_layout --write)
from dil_app.ecu.kernel_indices import (  # noqa: F401  (re-exported: code reads them as K.<NAME>)
    F_CAN_AX, F_CAN_AY, F_CAN_C_CMD, F_CAN_C_FB, F_CAN_C_IMU, F_CAN_LAST_CNT, F_CAN_STIFF, F_CAN_ST_AX,
    F_CAN_ST_FB, F_CAN_ST_RATE, F_CAN_T_AX, F_CAN_T_FB, F_CAN_T_RATE, F_CAN_YAW, F_CTL_TERM, F_DL_N,
    F_DL_START, F_DL_T, F_DL_X, F_DRUM, F_ERR_VALUE, F_EST_AX_PREV, F_EST_AY_SIGN, F_EST_HAVE_AX,
    F_EST_HAVE_R, F_EST_HAVE_T, F_EST_R_PREV, F_EST_T_IMU_PREV, F_EST_T_PREV, F_EST_T_R_PREV, F_EST_V_FIX,
    F_EST_V_INT, F_EST_YAW_ACC, F_EST_YAW_ACC_RAW, F_FLT_ACTIVE, F_FLT_ANALOG_BAD, F_FLT_COUNT, F_FLT_FAULTS,
    F_FLT_FIRST_SEEN, F_FLT_GOOD, F_FLT_HAVE_REF, F_FLT_REF, F_FLT_STUCK_COUNT, F_GPS_NEXT, F_GPS_SPEED,
    F_GS_CANDIDATE, F_GS_COUNT, F_GS_FILTERED, F_GS_GEAR, F_GS_LAST_T, F_IMU_HAVE, F_IMU_NEXT, F_IMU_T,
    F_IMU_VAL, F_NET_BUF, F_NET_X, F_NEUTRAL_SINCE, F_NOISE, F_NOISE_N, F_NOISE_POS, F_SH_DROPPED, F_SH_K,
    F_SH_LAG, F_SH_RAW, F_SH_RL, F_SH_SAT, F_SH_T, F_SIZE, F_TD_N, F_TD_START, F_TD_VALID, F_TD_VALUE,
    F_TICK_FLAG, F_TICK_VALS, F_TICK_VOLTS, F_TW_ANGLE, F_TW_LAST, F_TW_PREV, F_TW_T, F_TW_W,
    G_AXLE_TORQUE_FRONT_EST, G_AXLE_TORQUE_REAR_EST, G_AX_MEAS, G_AY_MEAS, G_CMD_DELAYED, G_CMD_RAW,
    G_CMD_SHAPED, G_COUPLING_DW_EST, G_COUPLING_FEEDBACK, G_COUPLING_TORQUE_EST, G_ECU_TIME,
    G_ENGINE_TORQUE_EST, G_FAULTS, G_ROAD_WHEEL_ANGLE, G_SIZE, G_SLIP_RATE_EST, G_SPEED_EST, G_YAW_ACC,
    G_YAW_ERROR, G_YAW_RATE_MEAS, G_YAW_REF, K_ADC_CODE_MAX, K_ADC_LSB, K_CAN_G, K_CAN_HI, K_CAN_LO,
    K_CAN_OFFSET, K_CAN_RAD2DEG, K_CAN_SCALE, K_CH_NOISE, K_CH_SAT_HI, K_CH_SAT_LO, K_CH_VALID_HI,
    K_CH_VALID_LO, K_CH_VALUE_HI, K_CH_VALUE_LO, K_CH_VOLTS_HI, K_CH_VOLTS_LO, K_CTL_KIND, K_CTL_LOCKED,
    K_CTL_SVC_GAIN, K_CTL_YDC_ABS, K_CTL_YDC_GAIN, K_CTL_YTC_GAIN, K_DEG_TO_RAD, K_EST_AY_DEADBAND,
    K_EST_DL_DEPTH, K_EST_SLIP, K_EST_YAW_ACC_TAU, K_EST_YAW_DELAY, K_EST_YAW_ERROR_SIGN, K_FLT_ACC_MAX,
    K_FLT_BAND_HI, K_FLT_BAND_LO, K_FLT_CPL_MASK, K_FLT_CPL_SAFE, K_FLT_CPL_TIMEOUT, K_FLT_DEBOUNCE,
    K_FLT_HAS_BAND, K_FLT_IMU_MASK, K_FLT_IMU_TIMEOUT, K_FLT_PASSIVE, K_FLT_RECOVER, K_FLT_STUCK_SPEED,
    K_FLT_STUCK_TICKS, K_FLT_STUCK_TOL_ACC, K_FLT_STUCK_TOL_YAW, K_FLT_YAW_MAX, K_GEAR_DEBOUNCE, K_GEAR_DRIFT,
    K_GEAR_EDGES, K_GEAR_N, K_GEAR_NEUTRAL_HOLD, K_GEAR_NOISE, K_GEAR_TAU, K_GEAR_VALID_HI, K_GEAR_VALID_LO,
    K_GEAR_VOLTS, K_GPS_NOISE, K_GPS_PERIOD, K_GPS_RES, K_IMU_BIAS, K_IMU_NOISE, K_IMU_PERIOD, K_IMU_RANGE,
    K_IMU_RES, K_MAP_AX, K_MAP_AY, K_MAP_FULL_THROTTLE, K_MAP_LOCKED, K_MAP_NX, K_MAP_NY, K_MAP_Z,
    K_NET_BUF_N, K_PSI_PER_MPA, K_RAD_TO_DEG, K_SH_DELAY, K_SH_FALL, K_SH_INITIAL, K_SH_KEEP, K_SH_MAX,
    K_SH_MIN, K_SH_RISE, K_SH_WEIGHT, K_SIZE, K_TW_DIV, K_TW_PITCH, K_TW_RES, K_TW_TIMEOUT,
)
# END generated imports
# isort: on

# capacities of the fixed-size blocks (a calibration beyond them runs on the Python path)
GEAR_CAP = 16  # gear-position bands (N + gears); the shipped ladder has 7
MAP_CAP = 32  # legacy-map breakpoints per axis; the shipped map has 5 x 5
DL_CAP = 256  # yaw-reference delay-line samples: depth = ceil(yaw_delay / 1 ms) + 4 = 52 shipped
TD_CAP = 128  # transport-delay ticks kept: ceil(delay / period) + 8 = 11 shipped
NET_BUF_CAP = 512  # slip-network scratch: 2 x the widest layer (7-20-20-1: 40)
NOISE_CAP = 4096  # standard normals pre-drawn from the sensors' Generator; ~8 are used a tick
MAX_DRAWS = 9  # most normals one tick takes: IMU 3 + GPS 1 + 4 analog channels + gear 1

# toothed wheels: the four wheels (corner order FL FR RL RR) then the engine
TW_N = 5
TW_ENGINE = 4
# analog channels in dil_app.ecu.sensors.ANALOG_CHANNELS order, then the gear channel (CHANNELS)
CH_STEERING, CH_BRAKE_FRONT, CH_BRAKE_REAR, CH_THROTTLE, CH_GEAR = 0, 1, 2, 3, 4
N_ANALOG = 4
N_CHANNELS = 5
# IMU axes in Sensors.imu order
AX_X, AX_Y, AX_YAW = 0, 1, 2
# the four CAN signals the ECU decodes (vehicles/can/dil_awd.dbc)
CAN_YAW_RATE, CAN_AY, CAN_AX, CAN_STIFFNESS = 0, 1, 2, 3
# the CAN link's mailboxes (dil_app.ecu.can_link._IDX order)
MB_IMU_RATE, MB_IMU_AX, MB_COMMAND, MB_FEEDBACK = 0, 1, 2, 3
# fault latches in dil_app.ecu.faults.FAULT_NAMES order (bit = 1 << index)
N_FAULTS = 6
# slip estimators and controllers the kernel runs
SLIP_ORACLE, SLIP_NET = 0, 1
CTL_YTC, CTL_YDC, CTL_YTDC, CTL_SVC, CTL_LEGACY_MAP, CTL_OPEN, CTL_LOCKED = range(7)
# kernel return codes (the Python side raises the Python path's error)
OK, ERR_NOT_FINITE, ERR_TIME_ORDER = 0, 1, 2

_WHEELS = ("FL", "FR", "RL", "RR", "ENGINE")  # the toothed wheels, TW_N
_AXES = ("AX", "AY", "YAW")  # IMU axes, AX_X AX_Y AX_YAW
_ANALOG = ("STEERING", "BRAKE_FRONT", "BRAKE_REAR", "THROTTLE")  # ANALOG_CHANNELS
_CHANNELS = (*_ANALOG, "GEAR")  # CHANNELS
_CAN = ("YAW_RATE", "AY", "AX", "STIFFNESS")  # CAN_YAW_RATE ... CAN_STIFFNESS
_MAILBOXES = ("IMU_RATE", "IMU_AX", "COMMAND", "FEEDBACK")  # MB_*
_FAULTS = ("IMU_TIMEOUT", "IMU_RANGE", "IMU_STUCK", "COUPLING_SILENT", "COUPLING_FAULT", "ANALOG_RANGE")
_CH_UNIT = "deg, psi, psi, %"  # the analog channels' calibrated units (sensors.yaml unit:)
_IMU_UNIT = "m/s^2, m/s^2, rad/s"

# ----------------------------------------------------------------------------- K: calibration
# Filled by kernel_host.EcuKernel._pack from the ECU's parts as built; the slip network's flat
# weights follow at K_SIZE.
CONST = Layout("K", "ECU calibration C, packed by kernel_host.EcuKernel._pack", [
    # sensors (dil_app.ecu.sensors.SensorParams)
    ("IMU_PERIOD", "s", "IMU frame period (imu.period)"),
    ("IMU_RES*3", _IMU_UNIT, "IMU quantisation step (accel_resolution twice, yaw_rate_resolution)", _AXES),
    ("IMU_RANGE*3", _IMU_UNIT, "IMU full scale each way, readings saturate there (accel_range, yaw_rate_range)",
     _AXES),
    ("IMU_NOISE*3", _IMU_UNIT, "IMU noise standard deviation (noise_ax, noise_ay, noise_yaw_rate)", _AXES),
    ("IMU_BIAS*3", _IMU_UNIT, "IMU bias added to the truth (bias_ax, bias_ay, bias_yaw_rate)", _AXES),
    (f"TW_PITCH*{TW_N}", "rad", "toothed wheel: angle between two edges, 2 pi / teeth", _WHEELS),
    (f"TW_TIMEOUT*{TW_N}", "s", "toothed wheel: no edge (or a period) longer than this reads 0 speed", _WHEELS),
    (f"TW_RES*{TW_N}", "s", "toothed wheel: edge timer resolution (0: exact edge times)", _WHEELS),
    (f"TW_DIV*{TW_N}", "rpm/(rad/s)",
     ("divisor of the model column read: 1 for a wheel (O_OMEGA, rad/s), RPM = 60 / (2 pi) for the engine"
     " (O_ENGINE_RPM)"), _WHEELS),
    ("GPS_PERIOD", "s", "GPS fix period (gps.period)"),
    ("GPS_RES", "m/s", "GPS speed quantisation step (0: none)"),
    ("GPS_NOISE", "m/s", "GPS speed noise standard deviation"),
    ("ADC_LSB", "V", "one ADC step: reference / 2^bits"),
    ("ADC_CODE_MAX", "-", "highest ADC code: 2^bits - 1"),
    (f"CH_VALUE_LO*{N_ANALOG}", _CH_UNIT, "analog channel: physical value at volts_lo (value_lo)", _ANALOG),
    (f"CH_VALUE_HI*{N_ANALOG}", _CH_UNIT, "analog channel: physical value at volts_hi (value_hi)", _ANALOG),
    (f"CH_VOLTS_LO*{N_ANALOG}", "V", "analog channel: sensor output at value_lo", _ANALOG),
    (f"CH_VOLTS_HI*{N_ANALOG}", "V", "analog channel: sensor output at value_hi", _ANALOG),
    (f"CH_VALID_LO*{N_ANALOG}", "V", "analog channel: lowest valid converted voltage (below: adc fault)", _ANALOG),
    (f"CH_VALID_HI*{N_ANALOG}", "V", "analog channel: highest valid converted voltage (above: adc fault)", _ANALOG),
    (f"CH_NOISE*{N_ANALOG}", "V", "analog channel: noise standard deviation on the sensor voltage", _ANALOG),
    (f"CH_SAT_LO*{N_ANALOG}", _CH_UNIT, "analog channel: reading saturates here, min(value_lo, value_hi)",
     _ANALOG),
    (f"CH_SAT_HI*{N_ANALOG}", _CH_UNIT, "analog channel: reading saturates here, max(value_lo, value_hi)",
     _ANALOG),
    ("PSI_PER_MPA", "psi/MPa", "brake pressure conversion (sensors.PSI_PER_MPA)"),
    ("RAD_TO_DEG", "deg/rad", "180 / pi, as math.degrees multiplies"),
    ("DEG_TO_RAD", "rad/deg", "pi / 180, as math.radians multiplies"),
    ("GEAR_N", "-", "gear-position bands in use: N + the gears (len(gear.volts), <= GEAR_CAP)"),
    (f"GEAR_VOLTS*{GEAR_CAP}", "V", "gear position sensor: nominal voltage of N, 1st, 2nd, ... (GEAR_N used)"),
    (f"GEAR_EDGES*{GEAR_CAP + 1}", "V", "gear bands' limits: valid_lo, midpoints, valid_hi (GEAR_N + 1 used)"),
    ("GEAR_VALID_LO", "V", "lowest valid gear sensor voltage"),
    ("GEAR_VALID_HI", "V", "highest valid gear sensor voltage"),
    ("GEAR_DRIFT", "V", "offset added to the gear ladder voltage"),
    ("GEAR_NOISE", "V", "noise standard deviation on the gear sensor voltage"),
    ("GEAR_TAU", "s", "gear sensor low-pass time constant (filter_tau; 0: none)"),
    ("GEAR_DEBOUNCE", "-", "ticks a new band must hold before the gear reading changes (debounce_ticks)"),
    ("GEAR_NEUTRAL_HOLD", "s", "the drum shows neutral once the model's gear has been 0 this long"),
    # estimators (EstimatorCalibration, the delay line as built, the slip estimator)
    ("EST_YAW_DELAY", "s", "delay of the yaw reference (the delay line's delay: yaw_delay)"),
    ("EST_DL_DEPTH", "-", "yaw reference delay line depth in samples (its maxlen, <= DL_CAP)"),
    ("EST_AY_DEADBAND", "m/s^2", "|ay| within it keeps the last turn sign (ay_deadband)"),
    ("EST_YAW_ACC_TAU", "s", "yaw acceleration low-pass time constant (yaw_acc_tau; 0: none)"),
    ("EST_YAW_ERROR_SIGN", "-", "+1: yaw error (r_ref - r) sgn(ay) (target - measured), -1: (r - r_ref) sgn(ay)"),
    ("EST_SLIP", "-", "slip estimator: SLIP_ORACLE 0 (the model's beta rate), SLIP_NET 1 (the network)"),
    ("NET_BUF_N", "-", "slip network scratch in use (its _buf.size, <= NET_BUF_CAP)"),
    # CAN link (the DBC's signals: raw = round((value - offset) / scale) in lo..hi)
    ("CAN_G", "m/s^2", "standard gravity: the IMU's accelerations are in g on the bus (can_link.G)"),
    ("CAN_RAD2DEG", "deg/rad", "the IMU's yaw rate is in deg/s on the bus (can_link.RAD2DEG)"),
    ("CAN_SCALE*4", "deg/s, g, g, MBengt", "DBC signal: physical value per raw count", _CAN),
    ("CAN_OFFSET*4", "deg/s, g, g, MBengt", "DBC signal: physical value = raw * scale + offset", _CAN),
    ("CAN_LO*4", "-", "DBC signal: lowest raw value (its bits cut to the DBC minimum)", _CAN),
    ("CAN_HI*4", "-", "DBC signal: highest raw value (its bits cut to the DBC maximum)", _CAN),
    # fault monitor (FaultParams, as FaultMonitor holds them)
    ("FLT_IMU_TIMEOUT", "s", "IMU frames older than this: imu_timeout (imu_timeout + 1 us)"),
    ("FLT_CPL_TIMEOUT", "s", "coupling feedback older than this: coupling_silent (coupling_timeout + 1 us)"),
    ("FLT_RECOVER", "-", "good ticks before a latched fault clears (recover_ticks)"),
    ("FLT_DEBOUNCE", "-", "bad ticks in a row before an analog channel counts as bad (analog_debounce)"),
    ("FLT_ACC_MAX", "m/s^2", "|ax| or |ay| above it: imu_range (imu_accel_max)"),
    ("FLT_YAW_MAX", "rad/s", "|yaw rate| above it: imu_range (imu_yaw_rate_max)"),
    ("FLT_IMU_MASK", "-", "IMU status bits that are a fault (imu_status_mask)"),
    ("FLT_CPL_MASK", "-", "coupling status bits that are a fault (coupling_status_mask)"),
    ("FLT_STUCK_TICKS", "-", "ticks of unchanged IMU values while moving: imu_stuck (stuck_time / period; 0: off)"),
    ("FLT_STUCK_SPEED", "m/s", "the stuck check counts above this estimated speed (stuck_min_speed)"),
    ("FLT_STUCK_TOL_YAW", "rad/s", "yaw rate within this of the reference is unchanged (stuck_tolerance_yaw_rate)"),
    ("FLT_STUCK_TOL_ACC", "m/s^2", "ax, ay within this of the reference are unchanged (stuck_tolerance_accel)"),
    ("FLT_PASSIVE", "MBengt", "safe command on an IMU or analog fault (passive_command)"),
    ("FLT_CPL_SAFE", "MBengt", "safe command on a coupling fault (coupling_safe_command)"),
    (f"FLT_HAS_BAND*{N_CHANNELS}", "-", "1: the channel has an analog band (faults.yaml analog:)", _CHANNELS),
    (f"FLT_BAND_LO*{N_CHANNELS}", "V", "analog band: lowest valid voltage", _CHANNELS),
    (f"FLT_BAND_HI*{N_CHANNELS}", "V", "analog band: highest valid voltage", _CHANNELS),
    # controller (ControllerCalibration)
    ("CTL_KIND", "-", ("controller: CTL_YTC 0, CTL_YDC 1, CTL_YTDC 2, CTL_SVC 3, CTL_LEGACY_MAP 4, CTL_OPEN 5,"
     " CTL_LOCKED 6")),
    ("CTL_YTC_GAIN", "MBengt/(rad/s)", "yaw target control: stiffness per yaw error (ytc.gain)"),
    ("CTL_YDC_GAIN", "MBengt/(rad/s^2)", "yaw damping control: stiffness per yaw acceleration (ydc.gain)"),
    ("CTL_YDC_ABS", "-", "1: ydc.mode abs, on |yaw_acc|; 0: signed, on sgn(ay) yaw_acc"),
    ("CTL_SVC_GAIN", "MBengt/(rad/s)", "slip velocity control: stiffness per |slip rate| (svc.gain)"),
    ("CTL_LOCKED", "MBengt", "the locked coupling's stiffness (locked.stiffness)"),
    ("MAP_NX", "-", "legacy map: |ax| breakpoints in use (<= MAP_CAP)"),
    ("MAP_NY", "-", "legacy map: |ay| breakpoints in use (<= MAP_CAP)"),
    (f"MAP_AX*{MAP_CAP}", "m/s^2", "legacy map: |ax| breakpoints (MAP_NX used)"),
    (f"MAP_AY*{MAP_CAP}", "m/s^2", "legacy map: |ay| breakpoints (MAP_NY used)"),
    (f"MAP_Z*{MAP_CAP * MAP_CAP}", "MBengt", "legacy map: stiffness at |ay| i, |ax| j in MAP_Z + i MAP_NX + j"),
    ("MAP_FULL_THROTTLE", "-", "legacy map: throttle at and above which the coupling locks"),
    ("MAP_LOCKED", "MBengt", "legacy map: the stiffness at full throttle (locked_stiffness)"),
    # output shaping and transport delay (ShapingCalibration, the delay as built)
    ("SH_RISE", "MBengt", "rate limit: most rise per tick (rise_limit, MBengt/loop)"),
    ("SH_FALL", "MBengt", "rate limit: most fall per tick (fall_limit, MBengt/loop)"),
    ("SH_MIN", "MBengt", "saturation: lowest stiffness command (min_stiffness)"),
    ("SH_MAX", "MBengt", "saturation: highest stiffness command (max_stiffness)"),
    ("SH_WEIGHT", "-", "lag: weight of the new sample, f_k = w s_k + (1 - w) f_k-1 (input_weight)"),
    ("SH_DELAY", "s", "transport delay from the shaped command to the coupling"),
    ("SH_KEEP", "-", "ticks the transport delay keeps: ceil(delay / period) + 8 (<= TD_CAP)"),
    ("SH_INITIAL", "MBengt", "transport delay: the command before the first delayed one (initial)"),
], corner_blocks=False)

# ----------------------------------------------------------------------------- F: state
# Loaded from the Python objects by kernel_host.EcuKernel.load, written back by .store;
# integers and flags as floats.
STATE = Layout("F", "ECU state S, loaded from the Python objects by EcuKernel.load (back by .store)", [
    # toothed wheels (ToothedWheel)
    (f"TW_ANGLE*{TW_N}", "teeth", "toothed wheel: accumulated angle in tooth pitches (angle)", _WHEELS),
    (f"TW_T*{TW_N}", "s", "toothed wheel: time of the last model row integrated (NaN: none yet)", _WHEELS),
    (f"TW_W*{TW_N}", "rad/s", "toothed wheel: its speed at that row", _WHEELS),
    (f"TW_LAST*{TW_N}", "s", "toothed wheel: time of the last edge (NaN: none)", _WHEELS),
    (f"TW_PREV*{TW_N}", "s", "toothed wheel: time of the edge before it (NaN: none)", _WHEELS),
    # IMU frame schedule and the held frame (Sensors.imu_frame)
    ("IMU_HAVE", "-", "1: an IMU frame has been made (Sensors.imu_frame is not None)"),
    ("IMU_NEXT", "s", "time of the next IMU frame (Sensors.next_imu)"),
    ("IMU_T", "s", "time of the held IMU frame"),
    ("IMU_VAL*3", _IMU_UNIT, "the held IMU frame: ax, ay, yaw rate, quantised", _AXES),
    # GPS
    ("GPS_NEXT", "s", "time of the next GPS fix (Sensors.next_gps)"),
    ("GPS_SPEED", "m/s", "speed of the last GPS fix (Sensors.gps_speed)"),
    # gear drum and GearSensor
    ("DRUM", "-", "gear drum position: the model's gear, 0 once neutral for neutral_hold (Sensors.drum)"),
    ("NEUTRAL_SINCE", "s", "when the model's gear went to 0 (NaN: in gear)"),
    ("GS_FILTERED", "V", "gear sensor: low-passed voltage (NaN: before its first update)"),
    ("GS_GEAR", "-", "gear sensor: the gear it reads (0: N)"),
    ("GS_CANDIDATE", "-", "gear sensor: band being debounced (-1: None)"),
    ("GS_COUNT", "-", "gear sensor: ticks the candidate has held"),
    ("GS_LAST_T", "s", "gear sensor: time of its last update"),
    # pre-drawn noise
    ("NOISE_POS", "-", "next unused value of F_NOISE"),
    ("NOISE_N", "-", "valid values in F_NOISE (NOISE_CAP after a refill)"),
    # CAN link (CanLink, plain)
    ("CAN_C_IMU", "-", "CAN: counter of the next IMU frames (4 bits)"),
    ("CAN_C_CMD", "-", "CAN: counter of the next command frame (4 bits)"),
    ("CAN_C_FB", "-", "CAN: counter of the next coupling feedback frame (4 bits)"),
    ("CAN_LAST_CNT*4", "-", "CAN: last counter accepted per mailbox (can_link._IDX order)", _MAILBOXES),
    ("CAN_YAW", "rad/s", "CAN: the ECU's latest yaw rate, decoded"),
    ("CAN_AY", "m/s^2", "CAN: the ECU's latest lateral acceleration, decoded"),
    ("CAN_AX", "m/s^2", "CAN: the ECU's latest longitudinal acceleration, decoded"),
    ("CAN_ST_RATE", "-", "CAN: IMU status of the latest IMU_YawRate_Ay frame"),
    ("CAN_ST_AX", "-", "CAN: IMU status of the latest IMU_Ax frame"),
    ("CAN_T_RATE", "s", "CAN: arrival of the latest IMU_YawRate_Ay frame (-inf: none)"),
    ("CAN_T_AX", "s", "CAN: arrival of the latest IMU_Ax frame (-inf: none)"),
    ("CAN_T_FB", "s", "CAN: arrival of the latest LSC_Feedback frame (-inf: none)"),
    ("CAN_STIFF", "MBengt", "CAN: the coupling's stiffness feedback, decoded"),
    ("CAN_ST_FB", "-", "CAN: coupling status of the latest LSC_Feedback frame"),
    # estimator (Estimator)
    ("EST_V_FIX", "m/s", "speed estimate: the last GPS fix"),
    ("EST_V_INT", "m/s", "speed estimate: ax integrated since the fix"),
    ("EST_HAVE_AX", "-", "1: EST_AX_PREV and EST_T_IMU_PREV hold a frame (ax_prev is not None)"),
    ("EST_AX_PREV", "m/s^2", "ax of the previous IMU frame"),
    ("EST_T_IMU_PREV", "s", "time of the previous IMU frame"),
    ("EST_AY_SIGN", "-", "turn sign from ay, held within the deadband (+1, -1; 0 at start)"),
    ("EST_HAVE_R", "-", "1: EST_R_PREV and EST_T_R_PREV hold a frame (t_r_prev is not None)"),
    ("EST_R_PREV", "rad/s", "yaw rate of the previous IMU frame"),
    ("EST_T_R_PREV", "s", "time of that frame"),
    ("EST_YAW_ACC_RAW", "rad/s^2", "yaw acceleration: yaw rate difference over the last two frames"),
    ("EST_YAW_ACC", "rad/s^2", "yaw acceleration, low-passed"),
    ("EST_HAVE_T", "-", "1: EST_T_PREV holds a tick (t_prev is not None)"),
    ("EST_T_PREV", "s", "time of the estimator's previous tick"),
    # the yaw reference's delay line (DelayLine)
    ("DL_START", "-", "yaw reference delay line: ring index of the oldest sample"),
    ("DL_N", "-", "yaw reference delay line: samples held (<= K_EST_DL_DEPTH)"),
    (f"DL_T*{DL_CAP}", "s", "yaw reference delay line: sample times (ring of K_EST_DL_DEPTH)"),
    (f"DL_X*{DL_CAP}", "rad/s", "yaw reference delay line: neutral-steer yaw rate delta v / L at DL_T"),
    # the slip network (NET_INPUTS order) and its scratch
    ("NET_X*7", "rad, N m, N m, m/s^2, m/s^2, rad/s, m/s", "slip network input vector (slipnet NET_INPUTS order)",
     ("DELTA", "AXLE_F", "AXLE_R", "AX", "AY", "YAW_RATE", "V")),
    (f"NET_BUF*{NET_BUF_CAP}", "-", "slip network layer scratch (K_NET_BUF_N used)"),
    # fault monitor (FaultMonitor)
    (f"FLT_ACTIVE*{N_FAULTS}", "-", "fault latch: 1 active (faults.FAULT_NAMES order)", _FAULTS),
    (f"FLT_GOOD*{N_FAULTS}", "-", "fault latch: good ticks since it was last bad, while active", _FAULTS),
    (f"FLT_COUNT*{N_CHANNELS}", "-", "analog channel: bad ticks in a row", _CHANNELS),
    ("FLT_HAVE_REF", "-", "1: FLT_REF holds the stuck check's reference (_stuck_ref is not None)"),
    ("FLT_REF*3", "rad/s, m/s^2, m/s^2", "stuck check reference: yaw rate, ay, ax", ("YAW", "AY", "AX")),
    ("FLT_STUCK_COUNT", "-", "stuck check: ticks the IMU values have stayed at the reference"),
    ("FLT_FAULTS", "-", "active fault bits (1 << latch index)"),
    (f"FLT_FIRST_SEEN*{N_FAULTS}", "s", "first time each fault was active (NaN: never)", _FAULTS),
    ("FLT_ANALOG_BAD", "-", "channels of analog_bad, bit 1 << channel index (CHANNELS order)"),
    # the controller
    ("CTL_TERM*2", "MBengt", ("the controller's terms of the last tick, its signals() in order (ytc, ydc;"
     " svc; map, full_throttle 0/1 ...)")),
    # output shaping (OutputShaping) and its transport delay (TransportDelay)
    ("SH_K", "-", "output shaping: ticks done"),
    ("SH_T", "s", "output shaping: time of the last tick"),
    ("SH_RAW", "MBengt", "output shaping: the last raw command"),
    ("SH_RL", "MBengt", "output shaping: the last command after the rate limit"),
    ("SH_SAT", "MBengt", "output shaping: the last command after saturation"),
    ("SH_LAG", "MBengt", "output shaping: the last command after the lag (the shaped command)"),
    ("SH_DROPPED", "-", "1: the transport delay has dropped its oldest entry (_dropped)"),
    ("TD_START", "-", "transport delay: ring index of the oldest entry"),
    ("TD_N", "-", "transport delay: entries held (<= K_SH_KEEP)"),
    (f"TD_VALID*{TD_CAP}", "s", "transport delay: model time each command is valid from (tick + delay)"),
    (f"TD_VALUE*{TD_CAP}", "MBengt", "transport delay: the shaped command of each entry"),
    # this tick's sensor readings, scratch between the sensors and the fault monitor (no allocation a tick)
    (f"TICK_VOLTS*{N_CHANNELS}", "V", "this tick's converted channel voltages", _CHANNELS),
    (f"TICK_FLAG*{N_CHANNELS}", "-", "this tick's adc fault flags: 1 outside the valid range", _CHANNELS),
    (f"TICK_VALS*{N_ANALOG}", _CH_UNIT, "this tick's analog readings, saturated", _ANALOG),
    ("ERR_VALUE", "MBengt", "the non-finite raw command an ERR_NOT_FINITE return is about"),
    (f"NOISE*{NOISE_CAP}", "-", "standard normals pre-drawn from the sensors' Generator (EcuKernel.refill)"),
], corner_blocks=False)

# ----------------------------------------------------------------------------- G: signals
# the recorded signals, dil_app.ecu.ecu.SIGNALS and SIGNAL_UNITS (tests/ecu/test_ecu_kernel.py and
# tests/ecu/test_kernel_layout.py check they agree)
_SIGNALS = [
    ("ecu_time", "s", "ECU time of the tick"),
    ("speed_est", "m/s", "estimated speed: GPS fix + integrated ax"),
    ("yaw_rate_meas", "rad/s", "yaw rate as the ECU reads it over CAN"),
    ("ax_meas", "m/s^2", "longitudinal acceleration as the ECU reads it over CAN"),
    ("ay_meas", "m/s^2", "lateral acceleration as the ECU reads it over CAN"),
    ("road_wheel_angle", "rad", "road-wheel angle: steering channel / steer ratio"),
    ("yaw_ref", "rad/s", "neutral-steer yaw reference delta v / L, yaw_delay ago"),
    ("yaw_error", "rad/s", "yaw error (r_ref - r) sgn(ay), in the calibrated reading"),
    ("yaw_acc", "rad/s^2", "yaw acceleration, low-passed"),
    ("slip_rate_est", "rad/s", "body slip angle rate: the network's estimate or the oracle's truth"),
    ("engine_torque_est", "N m", "engine torque from the engine map at the measured speed and throttle"),
    ("axle_torque_front_est", "N m", "front axle torque estimate: coupling torque through IF less the brakes"),
    ("axle_torque_rear_est", "N m", "rear axle torque estimate: gearbox torque less the coupling, through IR"),
    ("coupling_dw_est", "rad/s", "coupling speed difference from the wheel speeds"),
    ("coupling_torque_est", "N m", "coupling torque at the feedback stiffness and that speed difference"),
    ("cmd_raw", "MBengt", "the command before shaping (the safe command on a fault)"),
    ("cmd_shaped", "MBengt", "the command after rate limit, saturation and lag (sent this tick)"),
    ("cmd_delayed", "MBengt", "the command the coupling holds now, after the transport delay"),
    ("coupling_feedback", "MBengt", "the coupling's stiffness feedback over CAN"),
    ("faults", "-", "active fault bits (faults.FAULT_NAMES)"),
]
SIGNAL_NAMES = tuple(n for n, _, _ in _SIGNALS)
SIGNAL = Layout("G", "ECU signals sig, one row per tick (dil_app.ecu.ecu.SIGNALS order)",
                [(n.upper(), unit, meaning) for n, unit, meaning in _SIGNALS], corner_blocks=False)

LAYOUTS = (CONST, STATE, SIGNAL)


# ----------------------------------------------------------------------------- the generator
GENERATOR = IndexGenerator(
    command="dil_app.ecu.kernel_layout",
    source=Path(__file__).resolve(),
    indices=Path(__file__).resolve().with_name("kernel_indices.py"),
    indices_module="dil_app.ecu.kernel_indices",
    header="""\"\"\"Index constants of the compiled ECU tick's arrays: GENERATED, do not edit.

Written by ``python -m dil_app.ecu.kernel_layout --write`` from the layouts in
dil_app/ecu/kernel_layout.py (edit the name, unit and meaning there). One line per
slot, or per block: a block's constant is its first slot, the comment gives its
range and what its slots are (matrices are row-major). Code reads them as
``kernel_layout.K_IMU_PERIOD`` ...; numba folds them into the compiled tick as constants.
\"\"\"

# fmt: off
""",
    layouts=LAYOUTS,
    exported=LAYOUTS,
    alias="K",
)

if __name__ == "__main__":
    raise SystemExit(GENERATOR.main())
else:
    GENERATOR.check_current()
