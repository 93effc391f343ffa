"""Index constants of the compiled ECU tick's arrays: GENERATED, do not edit.

Written by ``python -m dil_app.ecu.kernel_layout --write`` from the layouts in
dil_app/ecu/kernel_layout.py (edit the name, unit and meaning there). One line per
slot, or per block: a block's constant is its first slot, the comment gives its
range and what its slots are (matrices are row-major). Code reads them as
``kernel_layout.K_IMU_PERIOD`` ...; numba folds them into the compiled tick as constants.
"""

# fmt: off

# ------ K_: ECU calibration C, packed by kernel_host.EcuKernel._pack
K_IMU_PERIOD = 0            # [s] IMU frame period (imu.period)
K_IMU_RES = 1               # [m/s^2, m/s^2, rad/s] IMU quantisation step (accel_resolution twice,
                            #   yaw_rate_resolution) (1..3: AX AY YAW)
K_IMU_RANGE = 4             # [m/s^2, m/s^2, rad/s] IMU full scale each way, readings saturate there
                            #   (accel_range, yaw_rate_range) (4..6: AX AY YAW)
K_IMU_NOISE = 7             # [m/s^2, m/s^2, rad/s] IMU noise standard deviation (noise_ax, noise_ay,
                            #   noise_yaw_rate) (7..9: AX AY YAW)
K_IMU_BIAS = 10             # [m/s^2, m/s^2, rad/s] IMU bias added to the truth (bias_ax, bias_ay,
                            #   bias_yaw_rate) (10..12: AX AY YAW)
K_TW_PITCH = 13             # [rad] toothed wheel: angle between two edges, 2 pi /
                            #   teeth (13..17: FL FR RL RR ENGINE)
K_TW_TIMEOUT = 18           # [s] toothed wheel: no edge (or a period) longer than this reads 0
                            #   speed (18..22: FL FR RL RR ENGINE)
K_TW_RES = 23               # [s] toothed wheel: edge timer resolution (0: exact edge
                            #   times) (23..27: FL FR RL RR ENGINE)
K_TW_DIV = 28               # [rpm/(rad/s)] divisor of the model column read: 1 for a wheel (O_OMEGA,
                            #   rad/s), RPM = 60 / (2 pi) for the engine
                            #   (O_ENGINE_RPM) (28..32: FL FR RL RR ENGINE)
K_GPS_PERIOD = 33           # [s] GPS fix period (gps.period)
K_GPS_RES = 34              # [m/s] GPS speed quantisation step (0: none)
K_GPS_NOISE = 35            # [m/s] GPS speed noise standard deviation
K_ADC_LSB = 36              # [V] one ADC step: reference / 2^bits
K_ADC_CODE_MAX = 37         # [-] highest ADC code: 2^bits - 1
K_CH_VALUE_LO = 38          # [deg, psi, psi, %] analog channel: physical value at volts_lo
                            #   (value_lo) (38..41: STEERING BRAKE_FRONT BRAKE_REAR THROTTLE)
K_CH_VALUE_HI = 42          # [deg, psi, psi, %] analog channel: physical value at volts_hi
                            #   (value_hi) (42..45: STEERING BRAKE_FRONT BRAKE_REAR THROTTLE)
K_CH_VOLTS_LO = 46          # [V] analog channel: sensor output at
                            #   value_lo (46..49: STEERING BRAKE_FRONT BRAKE_REAR THROTTLE)
K_CH_VOLTS_HI = 50          # [V] analog channel: sensor output at
                            #   value_hi (50..53: STEERING BRAKE_FRONT BRAKE_REAR THROTTLE)
K_CH_VALID_LO = 54          # [V] analog channel: lowest valid converted voltage (below: adc
                            #   fault) (54..57: STEERING BRAKE_FRONT BRAKE_REAR THROTTLE)
K_CH_VALID_HI = 58          # [V] analog channel: highest valid converted voltage (above: adc
                            #   fault) (58..61: STEERING BRAKE_FRONT BRAKE_REAR THROTTLE)
K_CH_NOISE = 62             # [V] analog channel: noise standard deviation on the sensor
                            #   voltage (62..65: STEERING BRAKE_FRONT BRAKE_REAR THROTTLE)
K_CH_SAT_LO = 66            # [deg, psi, psi, %] analog channel: reading saturates here, min(value_lo,
                            #   value_hi) (66..69: STEERING BRAKE_FRONT BRAKE_REAR THROTTLE)
K_CH_SAT_HI = 70            # [deg, psi, psi, %] analog channel: reading saturates here, max(value_lo,
                            #   value_hi) (70..73: STEERING BRAKE_FRONT BRAKE_REAR THROTTLE)
K_PSI_PER_MPA = 74          # [psi/MPa] brake pressure conversion (sensors.PSI_PER_MPA)
K_RAD_TO_DEG = 75           # [deg/rad] 180 / pi, as math.degrees multiplies
K_DEG_TO_RAD = 76           # [rad/deg] pi / 180, as math.radians multiplies
K_GEAR_N = 77               # [-] gear-position bands in use: N + the gears (len(gear.volts), <= GEAR_CAP)
K_GEAR_VOLTS = 78           # [V] gear position sensor: nominal voltage of N, 1st, 2nd, ... (GEAR_N
                            #   used) (78..93: 16 slots)
K_GEAR_EDGES = 94           # [V] gear bands' limits: valid_lo, midpoints, valid_hi (GEAR_N + 1
                            #   used) (94..110: 17 slots)
K_GEAR_VALID_LO = 111       # [V] lowest valid gear sensor voltage
K_GEAR_VALID_HI = 112       # [V] highest valid gear sensor voltage
K_GEAR_DRIFT = 113          # [V] offset added to the gear ladder voltage
K_GEAR_NOISE = 114          # [V] noise standard deviation on the gear sensor voltage
K_GEAR_TAU = 115            # [s] gear sensor low-pass time constant (filter_tau; 0: none)
K_GEAR_DEBOUNCE = 116       # [-] ticks a new band must hold before the gear reading changes
                            #   (debounce_ticks)
K_GEAR_NEUTRAL_HOLD = 117   # [s] the drum shows neutral once the model's gear has been 0 this long
K_EST_YAW_DELAY = 118       # [s] delay of the yaw reference (the delay line's delay: yaw_delay)
K_EST_DL_DEPTH = 119        # [-] yaw reference delay line depth in samples (its maxlen, <= DL_CAP)
K_EST_AY_DEADBAND = 120     # [m/s^2] |ay| within it keeps the last turn sign (ay_deadband)
K_EST_YAW_ACC_TAU = 121     # [s] yaw acceleration low-pass time constant (yaw_acc_tau; 0: none)
K_EST_YAW_ERROR_SIGN = 122  # [-] +1: yaw error (r_ref - r) sgn(ay) (target - measured), -1: (r - r_ref)
                            #   sgn(ay)
K_EST_SLIP = 123            # [-] slip estimator: SLIP_ORACLE 0 (the model's beta rate), SLIP_NET 1 (the
                            #   network)
K_NET_BUF_N = 124           # [-] slip network scratch in use (its _buf.size, <= NET_BUF_CAP)
K_CAN_G = 125               # [m/s^2] standard gravity: the IMU's accelerations are in g on the bus
                            #   (can_link.G)
K_CAN_RAD2DEG = 126         # [deg/rad] the IMU's yaw rate is in deg/s on the bus (can_link.RAD2DEG)
K_CAN_SCALE = 127           # [deg/s, g, g, MBengt] DBC signal: physical value per raw
                            #   count (127..130: YAW_RATE AY AX STIFFNESS)
K_CAN_OFFSET = 131          # [deg/s, g, g, MBengt] DBC signal: physical value = raw * scale +
                            #   offset (131..134: YAW_RATE AY AX STIFFNESS)
K_CAN_LO = 135              # [-] DBC signal: lowest raw value (its bits cut to the DBC
                            #   minimum) (135..138: YAW_RATE AY AX STIFFNESS)
K_CAN_HI = 139              # [-] DBC signal: highest raw value (its bits cut to the DBC
                            #   maximum) (139..142: YAW_RATE AY AX STIFFNESS)
K_FLT_IMU_TIMEOUT = 143     # [s] IMU frames older than this: imu_timeout (imu_timeout + 1 us)
K_FLT_CPL_TIMEOUT = 144     # [s] coupling feedback older than this: coupling_silent (coupling_timeout + 1
                            #   us)
K_FLT_RECOVER = 145         # [-] good ticks before a latched fault clears (recover_ticks)
K_FLT_DEBOUNCE = 146        # [-] bad ticks in a row before an analog channel counts as bad
                            #   (analog_debounce)
K_FLT_ACC_MAX = 147         # [m/s^2] |ax| or |ay| above it: imu_range (imu_accel_max)
K_FLT_YAW_MAX = 148         # [rad/s] |yaw rate| above it: imu_range (imu_yaw_rate_max)
K_FLT_IMU_MASK = 149        # [-] IMU status bits that are a fault (imu_status_mask)
K_FLT_CPL_MASK = 150        # [-] coupling status bits that are a fault (coupling_status_mask)
K_FLT_STUCK_TICKS = 151     # [-] ticks of unchanged IMU values while moving: imu_stuck (stuck_time /
                            #   period; 0: off)
K_FLT_STUCK_SPEED = 152     # [m/s] the stuck check counts above this estimated speed (stuck_min_speed)
K_FLT_STUCK_TOL_YAW = 153   # [rad/s] yaw rate within this of the reference is unchanged
                            #   (stuck_tolerance_yaw_rate)
K_FLT_STUCK_TOL_ACC = 154   # [m/s^2] ax, ay within this of the reference are unchanged
                            #   (stuck_tolerance_accel)
K_FLT_PASSIVE = 155         # [MBengt] safe command on an IMU or analog fault (passive_command)
K_FLT_CPL_SAFE = 156        # [MBengt] safe command on a coupling fault (coupling_safe_command)
K_FLT_HAS_BAND = 157        # [-] 1: the channel has an analog band (faults.yaml
                            #   analog:) (157..161: STEERING BRAKE_FRONT BRAKE_REAR THROTTLE GEAR)
K_FLT_BAND_LO = 162         # [V] analog band: lowest valid
                            #   voltage (162..166: STEERING BRAKE_FRONT BRAKE_REAR THROTTLE GEAR)
K_FLT_BAND_HI = 167         # [V] analog band: highest valid
                            #   voltage (167..171: STEERING BRAKE_FRONT BRAKE_REAR THROTTLE GEAR)
K_CTL_KIND = 172            # [-] controller: CTL_YTC 0, CTL_YDC 1, CTL_YTDC 2, CTL_SVC 3, CTL_LEGACY_MAP 4,
                            #   CTL_OPEN 5, CTL_LOCKED 6
K_CTL_YTC_GAIN = 173        # [MBengt/(rad/s)] yaw target control: stiffness per yaw error (ytc.gain)
K_CTL_YDC_GAIN = 174        # [MBengt/(rad/s^2)] yaw damping control: stiffness per yaw acceleration
                            #   (ydc.gain)
K_CTL_YDC_ABS = 175         # [-] 1: ydc.mode abs, on |yaw_acc|; 0: signed, on sgn(ay) yaw_acc
K_CTL_SVC_GAIN = 176        # [MBengt/(rad/s)] slip velocity control: stiffness per |slip rate| (svc.gain)
K_CTL_LOCKED = 177          # [MBengt] the locked coupling's stiffness (locked.stiffness)
K_MAP_NX = 178              # [-] legacy map: |ax| breakpoints in use (<= MAP_CAP)
K_MAP_NY = 179              # [-] legacy map: |ay| breakpoints in use (<= MAP_CAP)
K_MAP_AX = 180              # [m/s^2] legacy map: |ax| breakpoints (MAP_NX used) (180..211: 32 slots)
K_MAP_AY = 212              # [m/s^2] legacy map: |ay| breakpoints (MAP_NY used) (212..243: 32 slots)
K_MAP_Z = 244               # [MBengt] legacy map: stiffness at |ay| i, |ax| j in MAP_Z + i MAP_NX +
                            #   j (244..1267: 1024 slots)
K_MAP_FULL_THROTTLE = 1268  # [-] legacy map: throttle at and above which the coupling locks
K_MAP_LOCKED = 1269         # [MBengt] legacy map: the stiffness at full throttle (locked_stiffness)
K_SH_RISE = 1270            # [MBengt] rate limit: most rise per tick (rise_limit, MBengt/loop)
K_SH_FALL = 1271            # [MBengt] rate limit: most fall per tick (fall_limit, MBengt/loop)
K_SH_MIN = 1272             # [MBengt] saturation: lowest stiffness command (min_stiffness)
K_SH_MAX = 1273             # [MBengt] saturation: highest stiffness command (max_stiffness)
K_SH_WEIGHT = 1274          # [-] lag: weight of the new sample, f_k = w s_k + (1 - w) f_k-1 (input_weight)
K_SH_DELAY = 1275           # [s] transport delay from the shaped command to the coupling
K_SH_KEEP = 1276            # [-] ticks the transport delay keeps: ceil(delay / period) + 8 (<= TD_CAP)
K_SH_INITIAL = 1277         # [MBengt] transport delay: the command before the first delayed one (initial)
K_SIZE = 1278

# ------ F_: ECU state S, loaded from the Python objects by EcuKernel.load (back by .store)
F_TW_ANGLE = 0            # [teeth] toothed wheel: accumulated angle in tooth pitches
                          #   (angle) (0..4: FL FR RL RR ENGINE)
F_TW_T = 5                # [s] toothed wheel: time of the last model row integrated (NaN: none
                          #   yet) (5..9: FL FR RL RR ENGINE)
F_TW_W = 10               # [rad/s] toothed wheel: its speed at that row (10..14: FL FR RL RR ENGINE)
F_TW_LAST = 15            # [s] toothed wheel: time of the last edge (NaN:
                          #   none) (15..19: FL FR RL RR ENGINE)
F_TW_PREV = 20            # [s] toothed wheel: time of the edge before it (NaN:
                          #   none) (20..24: FL FR RL RR ENGINE)
F_IMU_HAVE = 25           # [-] 1: an IMU frame has been made (Sensors.imu_frame is not None)
F_IMU_NEXT = 26           # [s] time of the next IMU frame (Sensors.next_imu)
F_IMU_T = 27              # [s] time of the held IMU frame
F_IMU_VAL = 28            # [m/s^2, m/s^2, rad/s] the held IMU frame: ax, ay, yaw rate,
                          #   quantised (28..30: AX AY YAW)
F_GPS_NEXT = 31           # [s] time of the next GPS fix (Sensors.next_gps)
F_GPS_SPEED = 32          # [m/s] speed of the last GPS fix (Sensors.gps_speed)
F_DRUM = 33               # [-] gear drum position: the model's gear, 0 once neutral for neutral_hold
                          #   (Sensors.drum)
F_NEUTRAL_SINCE = 34      # [s] when the model's gear went to 0 (NaN: in gear)
F_GS_FILTERED = 35        # [V] gear sensor: low-passed voltage (NaN: before its first update)
F_GS_GEAR = 36            # [-] gear sensor: the gear it reads (0: N)
F_GS_CANDIDATE = 37       # [-] gear sensor: band being debounced (-1: None)
F_GS_COUNT = 38           # [-] gear sensor: ticks the candidate has held
F_GS_LAST_T = 39          # [s] gear sensor: time of its last update
F_NOISE_POS = 40          # [-] next unused value of F_NOISE
F_NOISE_N = 41            # [-] valid values in F_NOISE (NOISE_CAP after a refill)
F_CAN_C_IMU = 42          # [-] CAN: counter of the next IMU frames (4 bits)
F_CAN_C_CMD = 43          # [-] CAN: counter of the next command frame (4 bits)
F_CAN_C_FB = 44           # [-] CAN: counter of the next coupling feedback frame (4 bits)
F_CAN_LAST_CNT = 45       # [-] CAN: last counter accepted per mailbox (can_link._IDX
                          #   order) (45..48: IMU_RATE IMU_AX COMMAND FEEDBACK)
F_CAN_YAW = 49            # [rad/s] CAN: the ECU's latest yaw rate, decoded
F_CAN_AY = 50             # [m/s^2] CAN: the ECU's latest lateral acceleration, decoded
F_CAN_AX = 51             # [m/s^2] CAN: the ECU's latest longitudinal acceleration, decoded
F_CAN_ST_RATE = 52        # [-] CAN: IMU status of the latest IMU_YawRate_Ay frame
F_CAN_ST_AX = 53          # [-] CAN: IMU status of the latest IMU_Ax frame
F_CAN_T_RATE = 54         # [s] CAN: arrival of the latest IMU_YawRate_Ay frame (-inf: none)
F_CAN_T_AX = 55           # [s] CAN: arrival of the latest IMU_Ax frame (-inf: none)
F_CAN_T_FB = 56           # [s] CAN: arrival of the latest LSC_Feedback frame (-inf: none)
F_CAN_STIFF = 57          # [MBengt] CAN: the coupling's stiffness feedback, decoded
F_CAN_ST_FB = 58          # [-] CAN: coupling status of the latest LSC_Feedback frame
F_EST_V_FIX = 59          # [m/s] speed estimate: the last GPS fix
F_EST_V_INT = 60          # [m/s] speed estimate: ax integrated since the fix
F_EST_HAVE_AX = 61        # [-] 1: EST_AX_PREV and EST_T_IMU_PREV hold a frame (ax_prev is not None)
F_EST_AX_PREV = 62        # [m/s^2] ax of the previous IMU frame
F_EST_T_IMU_PREV = 63     # [s] time of the previous IMU frame
F_EST_AY_SIGN = 64        # [-] turn sign from ay, held within the deadband (+1, -1; 0 at start)
F_EST_HAVE_R = 65         # [-] 1: EST_R_PREV and EST_T_R_PREV hold a frame (t_r_prev is not None)
F_EST_R_PREV = 66         # [rad/s] yaw rate of the previous IMU frame
F_EST_T_R_PREV = 67       # [s] time of that frame
F_EST_YAW_ACC_RAW = 68    # [rad/s^2] yaw acceleration: yaw rate difference over the last two frames
F_EST_YAW_ACC = 69        # [rad/s^2] yaw acceleration, low-passed
F_EST_HAVE_T = 70         # [-] 1: EST_T_PREV holds a tick (t_prev is not None)
F_EST_T_PREV = 71         # [s] time of the estimator's previous tick
F_DL_START = 72           # [-] yaw reference delay line: ring index of the oldest sample
F_DL_N = 73               # [-] yaw reference delay line: samples held (<= K_EST_DL_DEPTH)
F_DL_T = 74               # [s] yaw reference delay line: sample times (ring of
                          #   K_EST_DL_DEPTH) (74..329: 256 slots)
F_DL_X = 330              # [rad/s] yaw reference delay line: neutral-steer yaw rate delta v / L at
                          #   DL_T (330..585: 256 slots)
F_NET_X = 586             # [rad, N m, N m, m/s^2, m/s^2, rad/s, m/s] slip network input vector (slipnet
                          #   NET_INPUTS order) (586..592: DELTA AXLE_F AXLE_R AX AY YAW_RATE V)
F_NET_BUF = 593           # [-] slip network layer scratch (K_NET_BUF_N used) (593..1104: 512 slots)
F_FLT_ACTIVE = 1105       # [-] fault latch: 1 active (faults.FAULT_NAMES order) (1105..1110: IMU_TIMEOUT IM
                          #   U_RANGE IMU_STUCK COUPLING_SILENT COUPLING_FAULT ANALOG_RANGE)
F_FLT_GOOD = 1111         # [-] fault latch: good ticks since it was last bad, while active (1111..1116: IMU
                          #   _TIMEOUT IMU_RANGE IMU_STUCK COUPLING_SILENT COUPLING_FAULT ANALOG_RANGE)
F_FLT_COUNT = 1117        # [-] analog channel: bad ticks in a
                          #   row (1117..1121: STEERING BRAKE_FRONT BRAKE_REAR THROTTLE GEAR)
F_FLT_HAVE_REF = 1122     # [-] 1: FLT_REF holds the stuck check's reference (_stuck_ref is not None)
F_FLT_REF = 1123          # [rad/s, m/s^2, m/s^2] stuck check reference: yaw rate, ay,
                          #   ax (1123..1125: YAW AY AX)
F_FLT_STUCK_COUNT = 1126  # [-] stuck check: ticks the IMU values have stayed at the reference
F_FLT_FAULTS = 1127       # [-] active fault bits (1 << latch index)
F_FLT_FIRST_SEEN = 1128   # [s] first time each fault was active (NaN: never) (1128..1133: IMU_TIMEOUT IMU_R
                          #   ANGE IMU_STUCK COUPLING_SILENT COUPLING_FAULT ANALOG_RANGE)
F_FLT_ANALOG_BAD = 1134   # [-] channels of analog_bad, bit 1 << channel index (CHANNELS order)
F_CTL_TERM = 1135         # [MBengt] the controller's terms of the last tick, its signals() in order (ytc,
                          #   ydc; svc; map, full_throttle 0/1 ...) (1135..1136: 2 slots)
F_SH_K = 1137             # [-] output shaping: ticks done
F_SH_T = 1138             # [s] output shaping: time of the last tick
F_SH_RAW = 1139           # [MBengt] output shaping: the last raw command
F_SH_RL = 1140            # [MBengt] output shaping: the last command after the rate limit
F_SH_SAT = 1141           # [MBengt] output shaping: the last command after saturation
F_SH_LAG = 1142           # [MBengt] output shaping: the last command after the lag (the shaped command)
F_SH_DROPPED = 1143       # [-] 1: the transport delay has dropped its oldest entry (_dropped)
F_TD_START = 1144         # [-] transport delay: ring index of the oldest entry
F_TD_N = 1145             # [-] transport delay: entries held (<= K_SH_KEEP)
F_TD_VALID = 1146         # [s] transport delay: model time each command is valid from (tick +
                          #   delay) (1146..1273: 128 slots)
F_TD_VALUE = 1274         # [MBengt] transport delay: the shaped command of each
                          #   entry (1274..1401: 128 slots)
F_TICK_VOLTS = 1402       # [V] this tick's converted channel
                          #   voltages (1402..1406: STEERING BRAKE_FRONT BRAKE_REAR THROTTLE GEAR)
F_TICK_FLAG = 1407        # [-] this tick's adc fault flags: 1 outside the valid
                          #   range (1407..1411: STEERING BRAKE_FRONT BRAKE_REAR THROTTLE GEAR)
F_TICK_VALS = 1412        # [deg, psi, psi, %] this tick's analog readings,
                          #   saturated (1412..1415: STEERING BRAKE_FRONT BRAKE_REAR THROTTLE)
F_ERR_VALUE = 1416        # [MBengt] the non-finite raw command an ERR_NOT_FINITE return is about
F_NOISE = 1417            # [-] standard normals pre-drawn from the sensors' Generator
                          #   (EcuKernel.refill) (1417..5512: 4096 slots)
F_SIZE = 5513

# ------ G_: ECU signals sig, one row per tick (dil_app.ecu.ecu.SIGNALS order)
G_ECU_TIME = 0                # [s] ECU time of the tick
G_SPEED_EST = 1               # [m/s] estimated speed: GPS fix + integrated ax
G_YAW_RATE_MEAS = 2           # [rad/s] yaw rate as the ECU reads it over CAN
G_AX_MEAS = 3                 # [m/s^2] longitudinal acceleration as the ECU reads it over CAN
G_AY_MEAS = 4                 # [m/s^2] lateral acceleration as the ECU reads it over CAN
G_ROAD_WHEEL_ANGLE = 5        # [rad] road-wheel angle: steering channel / steer ratio
G_YAW_REF = 6                 # [rad/s] neutral-steer yaw reference delta v / L, yaw_delay ago
G_YAW_ERROR = 7               # [rad/s] yaw error (r_ref - r) sgn(ay), in the calibrated reading
G_YAW_ACC = 8                 # [rad/s^2] yaw acceleration, low-passed
G_SLIP_RATE_EST = 9           # [rad/s] body slip angle rate: the network's estimate or the oracle's truth
G_ENGINE_TORQUE_EST = 10      # [N m] engine torque from the engine map at the measured speed and throttle
G_AXLE_TORQUE_FRONT_EST = 11  # [N m] front axle torque estimate: coupling torque through IF less the brakes
G_AXLE_TORQUE_REAR_EST = 12   # [N m] rear axle torque estimate: gearbox torque less the coupling, through
                              #   IR
G_COUPLING_DW_EST = 13        # [rad/s] coupling speed difference from the wheel speeds
G_COUPLING_TORQUE_EST = 14    # [N m] coupling torque at the feedback stiffness and that speed difference
G_CMD_RAW = 15                # [MBengt] the command before shaping (the safe command on a fault)
G_CMD_SHAPED = 16             # [MBengt] the command after rate limit, saturation and lag (sent this tick)
G_CMD_DELAYED = 17            # [MBengt] the command the coupling holds now, after the transport delay
G_COUPLING_FEEDBACK = 18      # [MBengt] the coupling's stiffness feedback over CAN
G_FAULTS = 19                 # [-] active fault bits (faults.FAULT_NAMES)
G_SIZE = 20
