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

Units are those of the Python objects each slot mirrors (SI, MBengt for stiffness).
"""

from __future__ import annotations

from dil_app.vehicle.layout import Layout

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

def _layout_of(prefix: str, title: str, names: list[str]) -> Layout:
    """A layout of bare slot names (their units and meanings are the Python objects' they mirror)."""
    return Layout(prefix, title, [(n, "", "") for n in names])


CONST = _layout_of("K", "ECU calibration", [
    # sensors (dil_app.ecu.sensors.SensorParams)
    "IMU_PERIOD", "IMU_RES*3", "IMU_RANGE*3", "IMU_NOISE*3", "IMU_BIAS*3",
    f"TW_PITCH*{TW_N}", f"TW_TIMEOUT*{TW_N}", f"TW_RES*{TW_N}", f"TW_DIV*{TW_N}",
    "GPS_PERIOD", "GPS_RES", "GPS_NOISE",
    "ADC_LSB", "ADC_CODE_MAX",
    f"CH_VALUE_LO*{N_ANALOG}", f"CH_VALUE_HI*{N_ANALOG}", f"CH_VOLTS_LO*{N_ANALOG}", f"CH_VOLTS_HI*{N_ANALOG}",
    f"CH_VALID_LO*{N_ANALOG}", f"CH_VALID_HI*{N_ANALOG}", f"CH_NOISE*{N_ANALOG}", f"CH_SAT_LO*{N_ANALOG}",
    f"CH_SAT_HI*{N_ANALOG}",
    "PSI_PER_MPA", "RAD_TO_DEG", "DEG_TO_RAD",
    "GEAR_N", f"GEAR_VOLTS*{GEAR_CAP}", f"GEAR_EDGES*{GEAR_CAP + 1}", "GEAR_VALID_LO", "GEAR_VALID_HI",
    "GEAR_DRIFT", "GEAR_NOISE", "GEAR_TAU", "GEAR_DEBOUNCE", "GEAR_NEUTRAL_HOLD",
    # estimators (EstimatorCalibration, the slip estimator)
    "EST_YAW_DELAY", "EST_DL_DEPTH", "EST_AY_DEADBAND", "EST_YAW_ACC_TAU", "EST_YAW_ERROR_SIGN", "EST_SLIP",
    "NET_BUF_N",
    # CAN link (the DBC's signals: raw = round((value - offset) / scale) in lo..hi)
    "CAN_G", "CAN_RAD2DEG", "CAN_SCALE*4", "CAN_OFFSET*4", "CAN_LO*4", "CAN_HI*4",
    # fault monitor (FaultParams)
    "FLT_IMU_TIMEOUT", "FLT_CPL_TIMEOUT", "FLT_RECOVER", "FLT_DEBOUNCE", "FLT_ACC_MAX", "FLT_YAW_MAX",
    "FLT_IMU_MASK", "FLT_CPL_MASK", "FLT_STUCK_TICKS", "FLT_STUCK_SPEED", "FLT_STUCK_TOL_YAW",
    "FLT_STUCK_TOL_ACC", "FLT_PASSIVE", "FLT_CPL_SAFE",
    f"FLT_HAS_BAND*{N_CHANNELS}", f"FLT_BAND_LO*{N_CHANNELS}", f"FLT_BAND_HI*{N_CHANNELS}",
    # controller (ControllerCalibration)
    "CTL_KIND", "CTL_YTC_GAIN", "CTL_YDC_GAIN", "CTL_YDC_ABS", "CTL_SVC_GAIN", "CTL_LOCKED",
    "MAP_NX", "MAP_NY", f"MAP_AX*{MAP_CAP}", f"MAP_AY*{MAP_CAP}", f"MAP_Z*{MAP_CAP * MAP_CAP}",
    "MAP_FULL_THROTTLE", "MAP_LOCKED",
    # output shaping and transport delay (ShapingCalibration)
    "SH_RISE", "SH_FALL", "SH_MIN", "SH_MAX", "SH_WEIGHT", "SH_DELAY", "SH_KEEP", "SH_INITIAL",
])

STATE = _layout_of("F", "ECU state", [
    # toothed wheels (ToothedWheel): angle [teeth], last row time [s] (NaN: none yet), speed [rad/s],
    # last and previous edge times [s] (NaN: none)
    f"TW_ANGLE*{TW_N}", f"TW_T*{TW_N}", f"TW_W*{TW_N}", f"TW_LAST*{TW_N}", f"TW_PREV*{TW_N}",
    # IMU frame schedule and the held frame (Sensors.imu_frame: t [s], ax, ay [m/s^2], r [rad/s])
    "IMU_HAVE", "IMU_NEXT", "IMU_T", "IMU_VAL*3",
    # GPS schedule [s] and the last fix [m/s]
    "GPS_NEXT", "GPS_SPEED",
    # gear drum (Sensors.drum, neutral_since [s]) and GearSensor (filtered [V], gear, candidate (-1: None),
    # count, last_t [s])
    "DRUM", "NEUTRAL_SINCE", "GS_FILTERED", "GS_GEAR", "GS_CANDIDATE", "GS_COUNT", "GS_LAST_T",
    # pre-drawn noise: next index and the number of valid values in F_NOISE
    "NOISE_POS", "NOISE_N",
    # CAN link: next counters, last counters accepted, the ECU's latest values, statuses, arrival times
    "CAN_C_IMU", "CAN_C_CMD", "CAN_C_FB", "CAN_LAST_CNT*4", "CAN_YAW", "CAN_AY", "CAN_AX", "CAN_ST_RATE",
    "CAN_ST_AX", "CAN_T_RATE", "CAN_T_AX", "CAN_T_FB", "CAN_STIFF", "CAN_ST_FB",
    # estimator: speed (GPS fix, integral, previous ax and its frame time), yaw-error sign,
    # yaw acceleration (previous rate and its frame time, raw, filtered, previous tick time)
    "EST_V_FIX", "EST_V_INT", "EST_HAVE_AX", "EST_AX_PREV", "EST_T_IMU_PREV", "EST_AY_SIGN",
    "EST_HAVE_R", "EST_R_PREV", "EST_T_R_PREV", "EST_YAW_ACC_RAW", "EST_YAW_ACC", "EST_HAVE_T", "EST_T_PREV",
    # the yaw reference's delay line (DelayLine): ring start, count, times [s], values [rad/s]
    "DL_START", "DL_N", f"DL_T*{DL_CAP}", f"DL_X*{DL_CAP}",
    # the slip network's input vector (NET_INPUTS order) and scratch
    "NET_X*7", f"NET_BUF*{NET_BUF_CAP}",
    # fault monitor: latches (active, good ticks), analog bad-tick counts, stuck reference and count,
    # the active bits, first time each fault was seen [s] (NaN: never), channels of analog_bad (bits)
    f"FLT_ACTIVE*{N_FAULTS}", f"FLT_GOOD*{N_FAULTS}", f"FLT_COUNT*{N_CHANNELS}", "FLT_HAVE_REF", "FLT_REF*3",
    "FLT_STUCK_COUNT", "FLT_FAULTS", f"FLT_FIRST_SEEN*{N_FAULTS}", "FLT_ANALOG_BAD",
    # the controller's terms of the last tick (its signals(): ytc/ydc, map/full_throttle, ...)
    "CTL_TERM*2",
    # output shaping (OutputShaping) and its transport delay (ring of (valid from [s], value [MBengt]))
    "SH_K", "SH_T", "SH_RAW", "SH_RL", "SH_SAT", "SH_LAG", "SH_DROPPED",
    "TD_START", "TD_N", f"TD_VALID*{TD_CAP}", f"TD_VALUE*{TD_CAP}",
    # the value an error return is about (a non-finite command)
    "ERR_VALUE",
    f"NOISE*{NOISE_CAP}",
])

# the recorded signals, dil_app.ecu.ecu.SIGNALS (tests/test_ecu_kernel.py checks the two agree)
SIGNAL_NAMES = ("ecu_time", "speed_est", "yaw_rate_meas", "ax_meas", "ay_meas", "road_wheel_angle", "yaw_ref",
                "yaw_error", "yaw_acc", "slip_rate_est", "engine_torque_est", "axle_torque_front_est",
                "axle_torque_rear_est", "coupling_dw_est", "coupling_torque_est", "cmd_raw", "cmd_shaped",
                "cmd_delayed", "coupling_feedback", "faults")
SIGNAL = _layout_of("G", "ECU signals", [n.upper() for n in SIGNAL_NAMES])

for _layout in (CONST, STATE, SIGNAL):
    globals().update(_layout.constants())
