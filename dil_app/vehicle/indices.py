"""Index constants of the model's flat arrays: GENERATED, do not edit.

Written by ``python -m dil_app.vehicle.layout --write`` from the layouts in
dil_app/vehicle/layout.py (edit the name, unit and meaning there). One line per
slot, or per block: a block's constant is its first slot, the comment gives its
range (blocks of 4 run over the corners FL FR RL RR; matrices are row-major). Code
reads them as ``layout.P_DT`` ... (the tire's I_ from here); numba folds them into
the compiled model as constants.
"""

# fmt: off

# ------ P_: parameters, packed once by vehicle.pack from the vehicle and .tir files
P_DT = 0             # [s] model step: one call of model.step (numerics.dt)
P_NSUB = 1           # [-] sub-steps per model step (numerics.substeps)
P_VLOW = 2           # [m/s] tire low-speed damping fades in below this contact speed (numerics.low_speed)
P_G = 3              # [m/s^2] gravity
P_MS = 4             # [kg] sprung body mass: body + driver - removed parts
P_MH = 5             # [kg] whole car: sprung mass + the four wheels and carriers
P_I = 6              # [kg m^2] sprung inertia tensor about the CG (+ wheel, carrier Izz) (6..14: 9 slots)
P_M6INV = 15         # [-] inverse body mass matrix, 6x6, with the carriers' inertia (15..50: 36 slots)
P_Z0 = 51            # [m] sprung CG height at design ride height
P_RWZ = 52           # [m] wheel-centre z from the sprung CG, design ride height (< 0) (52..55: FL FR RL RR)
P_HPX = 56           # [m] wheel-centre (hardpoint) x from the sprung CG (56..59: FL FR RL RR)
P_HPY = 60           # [m] wheel-centre (hardpoint) y from the sprung CG (60..63: FL FR RL RR)
P_KS = 64            # [N/m] spring wheel rate (64..67: FL FR RL RR)
P_CB = 68            # [N s/m] damper rate in bump, at the wheel (68..71: FL FR RL RR)
P_CR = 72            # [N s/m] damper rate in rebound, at the wheel (72..75: FL FR RL RR)
P_F0 = 76            # [N] spring preload: the corner's share of the sprung weight (76..79: FL FR RL RR)
P_MU = 80            # [kg] unsprung mass of the corner: wheel + carrier (80..83: FL FR RL RR)
P_GAMMA0 = 84        # [rad] static inclination, + = top toward -y (camber mirrored) (84..87: FL FR RL RR)
P_TOE = 88           # [rad] static toe on the road-wheel angle (toe-in: inward) (88..91: FL FR RL RR)
P_BUMP = 92          # [m] bump travel from design ride height to the bump stop (92..95: FL FR RL RR)
P_REB = 96           # [m] rebound travel from design ride height to the rebound stop (96..99: FL FR RL RR)
P_KBS = 100          # [N/m] bump and rebound stop rate (100..103: FL FR RL RR)
P_H0 = 104           # [m] wheel-centre height at design ride height (104..107: FL FR RL RR)
P_CZ = 108           # [N/m] tire vertical stiffness (.tir VERTICAL_STIFFNESS)
P_CT = 109           # [N s/m] tire vertical damping (tires.vertical_damping)
P_R0 = 110           # [m] tire unloaded radius (.tir UNLOADED_RADIUS)
P_ENG_N = 111        # [-] points of the engine maps in use
P_ENG_RPM = 112      # [rpm] engine map speeds (the full-throttle curve's grid) (112..143: 32 slots)
P_ENG_FULL = 144     # [N m] full-throttle crank torque at ENG_RPM (144..175: 32 slots)
P_ENG_ZERO = 176     # [N m] zero-throttle (drag) crank torque at ENG_RPM (176..207: 32 slots)
P_REV_LIMIT = 208    # [rad/s] rev limiter: fuel off above it
P_IDLE = 209         # [rad/s] idle speed (engine speed of a standing start)
P_J_E = 210          # [kg m^2] engine + clutch input inertia
P_CL_MAX = 211       # [N m] clutch torque capacity, pedal released
P_NGEARS = 212       # [-] forward gears
P_GEAR_RATIO = 213   # [-] gearbox ratio of gear k (slot 0, neutral, unused) (213..221: 9 slots)
P_J_GBIN = 222       # [kg m^2] clutch output + gearbox input inertia
P_J_GBOUT = 223      # [kg m^2] gearbox output inertia
P_SHIFT_TIME = 224   # [s] flat shift: ignition cut and neutral while the dogs change over
P_IF = 225           # [-] front final-drive ratio
P_IR = 226           # [-] rear final-drive ratio
P_J_FDIN_F = 227     # [kg m^2] front final-drive input inertia (0 without a front drive)
P_J_FDOUT_F = 228    # [kg m^2] front final-drive output (differential) inertia (0 without a front drive)
P_J_FDIN_R = 229     # [kg m^2] rear final-drive input inertia
P_J_FDOUT_R = 230    # [kg m^2] rear final-drive output (differential) inertia
P_LSD_F = 231        # [-] front cam-and-pawl LSD locking factor (bias - 1) / (bias + 1)
P_LSD_R = 232        # [-] rear cam-and-pawl LSD locking factor (bias - 1) / (bias + 1)
P_CPL_TYPE = 233     # [-] centre coupling: 0 none (RWD), 1 Haldex, 2 viscous (vehicle.coupling)
P_HX_K = 234         # [N m/MBengt] Haldex torque per stiffness and (rad/s)^HX_LAW of speed difference
P_HX_LAW = 235       # [-] Haldex pressure law: eq. 3.1's exponent of the speed difference (2 or 1)
P_HX_CAP = 236       # [N m] Haldex torque cap (relief valve)
P_HX_CMAX = 237      # [MBengt] highest stiffness command
P_HX_LAG = 238       # [s] time constant of the hydraulic lag from command to stiffness
P_VC_NPTS = 239      # [-] points of the viscous-coupling curve in use
P_VC_X = 240         # [rad/s] viscous-coupling curve: speed difference (240..247: 8 slots)
P_VC_T = 248         # [N m] viscous-coupling curve: torque at VC_X (248..255: 8 slots)
P_VC_SLOPE = 256     # [N m s/rad] viscous-coupling slope beyond the curve's last point (drag)
P_J_CIN = 257        # [kg m^2] coupling input inertia (0 without a coupling)
P_J_COUT = 258       # [kg m^2] coupling output inertia (0 without a coupling)
P_JW_F = 259         # [kg m^2] spin inertia of a front wheel (rim, tire, hub, rotor, CV joint)
P_JW_R = 260         # [kg m^2] spin inertia of a rear wheel
P_PB_F = 261         # [MPa] front brake line pressure at full pedal
P_PB_R = 262         # [MPa] rear brake line pressure at full pedal
P_KB_F = 263         # [N m/MPa] front brake torque per line pressure
P_KB_R = 264         # [N m/MPa] rear brake torque per line pressure
P_STEER_RATIO = 265  # [-] steering-wheel angle per road-wheel angle
P_STEER_MAX = 266    # [rad] steering-wheel stop, each way
P_ACKERMANN = 267    # [-] Ackermann fraction: 0 parallel steer, 1 full Ackermann
P_WHEELBASE = 268    # [m] wheelbase
P_TRACK_F = 269      # [m] front track
P_CDA = 270          # [m^2] drag area Cd A
P_CLA = 271          # [m^2] lift area Cl A (positive: downforce)
P_RHO = 272          # [kg/m^3] air density
P_CP_X = 273         # [m] centre of pressure x from the sprung CG
P_CP_Y = 274         # [m] centre of pressure y from the sprung CG
P_CP_Z = 275         # [m] centre of pressure z from the sprung CG
P_SIZE = 276

# ------ S_: state, stepped in place by model.step
S_X = 0             # [m] world x of the sprung CG
S_Y = 1             # [m] world y of the sprung CG
S_Z = 2             # [m] world z (height above the ground) of the sprung CG
S_PHI = 3           # [rad] roll (Z-Y-X Euler angles)
S_THETA = 4         # [rad] pitch
S_PSI = 5           # [rad] yaw
S_U = 6             # [m/s] velocity along body x
S_V = 7             # [m/s] velocity along body y
S_W = 8             # [m/s] velocity along body z
S_P = 9             # [rad/s] roll rate (body x)
S_Q = 10            # [rad/s] pitch rate (body y)
S_R = 11            # [rad/s] yaw rate (body z)
S_HW = 12           # [m] wheel-centre height, world z (the carrier slides vertically) (12..15: FL FR RL RR)
S_HWD = 16          # [m/s] wheel-centre vertical speed (16..19: FL FR RL RR)
S_WE = 20           # [rad/s] drivetrain q0: engine speed (with the clutch input)
S_WT = 21           # [rad/s] drivetrain q1: gearbox output = coupling input = rear final-drive input
S_WC = 22           # [rad/s] drivetrain q2: coupling output = front final-drive input
S_DF = 23           # [rad/s] drivetrain q3: front half speed difference, w_FL,FR = WC / IF +- DF
S_DR = 24           # [rad/s] drivetrain q4: rear half speed difference, w_RL,RR = WT / IR +- DR
S_ROT = 25          # [rad] wheel rotation angle, 0..2 pi (25..28: FL FR RL RR)
S_UX = 29           # [m] longitudinal tire deflection: kappa = UX / sigma_k (29..32: FL FR RL RR)
S_UY = 33           # [m] lateral tire deflection: sin(alpha) = UY / sigma_a (33..36: FL FR RL RR)
S_CC = 37           # [MBengt] Haldex stiffness after the hydraulic lag
S_GEAR = 38         # [-] engaged gear (0: neutral, also during a shift)
S_GEAR_TARGET = 39  # [-] gear asked for (the engaged one once a shift ends)
S_SHIFT_T = 40      # [s] time left of the shift under way (0: none)
S_TIME = 41         # [s] simulated time
S_STEP = 42         # [-] model steps done
S_E_ENG = 43        # [J] work of the engine torque on the drivetrain
S_E_TIRE = 44       # [J] work of the road torque on the wheels
S_E_CLUTCH = 45     # [J] energy dissipated in the clutch
S_E_CPL = 46        # [J] energy dissipated in the centre coupling
S_E_LSD = 47        # [J] energy dissipated in the two LSDs
S_E_BRAKE = 48      # [J] energy dissipated in the four brakes
S_T_CL = 49         # [N m] clutch torque into the gearbox, last sub-step (positive when driving)
S_UDOT = 50         # [m/s^2] du/dt, last sub-step
S_VDOT = 51         # [m/s^2] dv/dt, last sub-step
S_WDOT = 52         # [m/s^2] dw/dt, last sub-step
S_PDOT = 53         # [rad/s^2] dp/dt, last sub-step
S_QDOT = 54         # [rad/s^2] dq/dt, last sub-step
S_RDOT = 55         # [rad/s^2] dr/dt, last sub-step
S_SIZE = 56

# ------ O_: outputs, one row per recorded step (the step's last sub-step)
O_TIME = 0            # [s] simulated time
O_X = 1               # [m] world x of the sprung CG
O_Y = 2               # [m] world y of the sprung CG
O_Z = 3               # [m] height of the sprung CG
O_ROLL = 4            # [rad] roll angle
O_PITCH = 5           # [rad] pitch angle
O_YAW = 6             # [rad] yaw angle (heading)
O_U = 7               # [m/s] velocity along body x
O_V = 8               # [m/s] velocity along body y
O_W = 9               # [m/s] velocity along body z
O_ROLL_RATE = 10      # [rad/s] roll rate p
O_PITCH_RATE = 11     # [rad/s] pitch rate q
O_YAW_RATE = 12       # [rad/s] yaw rate r
O_AX = 13             # [m/s^2] CG acceleration along body x (an ideal accelerometer, less gravity)
O_AY = 14             # [m/s^2] CG acceleration along body y
O_AZ = 15             # [m/s^2] CG acceleration along body z
O_YAW_ACC = 16        # [rad/s^2] yaw acceleration
O_SPEED = 17          # [m/s] speed over ground, sqrt(u^2 + v^2)
O_BETA = 18           # [rad] body slip angle atan2(v, u) (0 below 0.5 m/s)
O_BETA_RATE = 19      # [rad/s] body slip angle rate (0 below 0.5 m/s)
O_STEER_WHEEL = 20    # [rad] steering-wheel angle, held at the stop
O_DELTA = 21          # [rad] road-wheel steer angle with Ackermann and toe (21..24: FL FR RL RR)
O_THROTTLE = 25       # [-] throttle pedal 0..1 (before a rev-limiter or shift cut)
O_BRAKE = 26          # [-] brake pedal 0..1
O_CLUTCH = 27         # [-] clutch pedal as given (1 = pedal down, disengaged)
O_GEAR = 28           # [-] engaged gear (0: neutral or shifting)
O_ENGINE_RPM = 29     # [rpm] engine speed
O_ENGINE_TORQUE = 30  # [N m] crank torque from the engine maps (zero-throttle drag under a cut)
O_OMEGA = 31          # [rad/s] wheel spin speed (31..34: FL FR RL RR)
O_FZ = 35             # [N] tire vertical load (35..38: FL FR RL RR)
O_FX = 39             # [N] tire longitudinal force (wheel frame), new wheel speed (39..42: FL FR RL RR)
O_FY = 43             # [N] tire lateral force (wheel frame) (43..46: FL FR RL RR)
O_MZ = 47             # [N m] tire aligning moment (47..50: FL FR RL RR)
O_KAPPA = 51          # [-] longitudinal slip from the slip state (within +-1.5) (51..54: FL FR RL RR)
O_ALPHA = 55          # [rad] slip angle from the slip state (55..58: FL FR RL RR)
O_GAMMA = 59          # [rad] inclination: static camber + body roll (59..62: FL FR RL RR)
O_TRAVEL = 63         # [m] suspension compression from design ride height (+ = bump) (63..66: FL FR RL RR)
O_MU_ROAD = 67        # [-] road friction under the tire (67..70: FL FR RL RR)
O_P_BRAKE_F = 71      # [MPa] front brake line pressure
O_P_BRAKE_R = 72      # [MPa] rear brake line pressure
O_T_BRAKE = 73        # [N m] brake torque passed (friction impulse / step) (73..76: FL FR RL RR)
O_CPL_DW = 77         # [rad/s] speed difference across the coupling, input - output
O_CPL_TORQUE = 78     # [N m] coupling torque, rear to front (end of step)
O_CPL_STIFFNESS = 79  # [MBengt] Haldex stiffness after the hydraulic lag
O_CPL_COMMAND = 80    # [MBengt] Haldex stiffness commanded
O_CLUTCH_TORQUE = 81  # [N m] clutch torque into the gearbox
O_LSD_TORQUE_F = 82   # [N m] front LSD locking torque
O_LSD_TORQUE_R = 83   # [N m] rear LSD locking torque
O_AXLE_TORQUE_F = 84  # [N m] drive torque of the front axle: coupling torque x IF
O_AXLE_TORQUE_R = 85  # [N m] drive torque of the rear axle: (gearbox out - coupling) x IR
O_SIZE = 86

# ------ U_: driver inputs, one row per model step
U_STEER = 0     # [rad] steering-wheel angle (+ = left)
U_THROTTLE = 1  # [-] throttle pedal 0..1
U_BRAKE = 2     # [-] brake pedal 0..1
U_CLUTCH = 3    # [-] clutch pedal 0..1 (1 = pedal down, disengaged)
U_GEAR = 4      # [-] gear asked for, 0 (neutral) .. NGEARS
U_CC_CMD = 5    # [MBengt] Haldex stiffness command
U_MU = 6        # [-] road friction under each tire (6..9: FL FR RL RR)
U_SIZE = 10

# ------ Q_: drivetrain generalised speeds q (vector and matrix index in the drivetrain solve)
Q_WE = 0  # [rad/s] engine (S_WE)
Q_WT = 1  # [rad/s] gearbox output = coupling input = rear final-drive input (S_WT)
Q_WC = 2  # [rad/s] coupling output = front final-drive input (S_WC)
Q_DF = 3  # [rad/s] front half speed difference (S_DF)
Q_DR = 4  # [rad/s] rear half speed difference (S_DR)
Q_SIZE = 5

# ------ F_: friction constraints of the drivetrain solve (rows of J, bounded impulses)
F_CLUTCH = 0  # [N m s] clutch: engine against gearbox input
F_LSD_F = 1   # [N m s] front LSD: locks the front speed difference
F_LSD_R = 2   # [N m s] rear LSD: locks the rear speed difference
F_BRAKE = 3   # [N m s] brake of each wheel (3..6: FL FR RL RR)
F_SIZE = 7

# ------ CF_: per-corner scratch row: phase 1 (slip, forces) for phase 2 (new wheel speeds)
CF_FX = 0        # [N] longitudinal force at the old wheel speed (phase 1)
CF_FY = 1        # [N] lateral force
CF_MZ = 2        # [N m] aligning moment
CF_COS_HEAD = 3  # [-] cos of the wheel heading (yaw + steer)
CF_SIN_HEAD = 4  # [-] sin of the wheel heading
CF_VX = 5        # [m/s] contact-point velocity along the wheel heading
CF_RE = 6        # [m] effective rolling radius
CF_FK = 7        # [s] longitudinal slip state's step factor (exact exponential update)
CF_A_K = 8       # [-] longitudinal slip state's decay exponent over the step
CF_HW = 9        # [m] wheel-centre height (the lever of Fx about the wheel centre)
CF_HX = 10       # [m] hardpoint x from the sprung CG
CF_HY = 11       # [m] hardpoint y from the sprung CG
CF_RCZ = 12      # [m] contact point z from the sprung CG (body axes)
CF_UX_LIM = 13   # [m] bound of the longitudinal deflection
CF_SIZE = 14

# ------ W_: the step's scratch array Wk (model.WORK_SIZE floats, allocated once by model.run)
W_T_TIRE = 0   # [N m] wheel torque from the road, explicit part (phase 1) (0..3: FL FR RL RR)
W_C_W = 4      # [N m s/rad] d(road torque)/d(wheel speed): implicit wheel update (4..7: FL FR RL RR)
W_CF = 8       # [-] per-corner rows FL FR RL RR, CF_SIZE columns each (8..63: 56 slots)
W_M = 64       # [kg m^2] diagonal drivetrain mass matrix (64..68: 5 slots)
W_QV = 69      # [rad/s] drivetrain speeds q at the start of the sub-step (69..73: 5 slots)
W_QF = 74      # [N m] generalised forces on q (engine, coupling, road torques) (74..78: 5 slots)
W_VN = 79      # [rad/s] drivetrain speeds at the end of the sub-step (79..83: 5 slots)
W_QM = 84      # [rad/s] mid-step drivetrain speeds (energy bookkeeping) (84..88: 5 slots)
W_A = 89       # [kg m^2] M + h C: masses with the road and coupling slopes (89..113: 25 slots)
W_AI = 114     # [1/(kg m^2)] inverse of A, row-major (114..138: 25 slots)
W_J = 139      # [-] friction constraint rows J, F_SIZE x Q_SIZE (139..173: 35 slots)
W_WC = 174     # [1/(kg m^2)] A^-1 J^T, F_SIZE x Q_SIZE (one row per constraint) (174..208: 35 slots)
W_BOUND = 209  # [N m s] bound of each friction impulse over the sub-step (209..215: 7 slots)
W_LAM = 216    # [N m s] friction impulses (projected Gauss-Seidel) (216..222: 7 slots)
W_MINV = 223   # [kg m^2] 1 / (J A^-1 J^T) of each constraint (0: inactive) (223..229: 7 slots)
W_ACC = 230    # [-] body accelerations [u', v', w', p', q', r'] (m/s^2, rad/s^2) (230..235: 6 slots)
W_SIZE = 236

# ------ I_: tire coefficients T (config.tir.TIR_FIELDS order), MF-Tyre 5.2 / PAC2002
I_FNOMIN = 0              # [N] nominal (rated) load Fz0
I_UNLOADED_RADIUS = 1     # [m] free tyre radius R0
I_VERTICAL_STIFFNESS = 2  # [N/m] tyre vertical stiffness Cz
I_VERTICAL_DAMPING = 3    # [N s/m] tyre vertical damping (the model takes tires.vertical_damping)
I_BREFF = 4               # [-] low-load stiffness of the effective rolling radius
I_DREFF = 5               # [-] peak value of the effective rolling radius
I_FREFF = 6               # [-] high-load stiffness of the effective rolling radius
I_LONGVL = 7              # [m/s] reference speed (rolling resistance)
I_VXLOW = 8               # [m/s] lower speed limit: My's sign blends over |Vx| < VXLOW
I_LFZO = 9                # [-] scale factor of the nominal (rated) load
I_LCX = 10                # [-] scale factor of the Fx shape factor
I_LMUX = 11               # [-] scale factor of the Fx peak friction coefficient
I_LEX = 12                # [-] scale factor of the Fx curvature factor
I_LKX = 13                # [-] scale factor of the Fx slip stiffness
I_LHX = 14                # [-] scale factor of the Fx horizontal shift
I_LVX = 15                # [-] scale factor of the Fx vertical shift
I_LGAX = 16               # [-] scale factor of camber for Fx
I_LCY = 17                # [-] scale factor of the Fy shape factor
I_LMUY = 18               # [-] scale factor of the Fy peak friction coefficient
I_LEY = 19                # [-] scale factor of the Fy curvature factor
I_LKY = 20                # [-] scale factor of the cornering stiffness
I_LHY = 21                # [-] scale factor of the Fy horizontal shift
I_LVY = 22                # [-] scale factor of the Fy vertical shift
I_LGAY = 23               # [-] scale factor of camber for Fy
I_LTR = 24                # [-] scale factor of the peak of the pneumatic trail
I_LRES = 25               # [-] scale factor of the offset of the residual torque
I_LGAZ = 26               # [-] scale factor of camber for Mz
I_LXAL = 27               # [-] scale factor of the alpha influence on Fx
I_LYKA = 28               # [-] scale factor of the kappa influence on Fy
I_LVYKA = 29              # [-] scale factor of the kappa-induced Fy
I_LS = 30                 # [-] scale factor of the moment arm of Fx
I_LSGKP = 31              # [-] scale factor of the relaxation length of Fx
I_LSGAL = 32              # [-] scale factor of the relaxation length of Fy
I_LGYR = 33               # [-] scale factor of the gyroscopic torque (unused)
I_LMX = 34                # [-] scale factor of the overturning couple (unused)
I_LVMX = 35               # [-] scale factor of the Mx vertical shift (unused)
I_LMY = 36                # [-] scale factor of the rolling resistance torque
I_PCX1 = 37               # [-] shape factor Cfx for the longitudinal force
I_PDX1 = 38               # [-] longitudinal friction Mux at Fznom
I_PDX2 = 39               # [-] variation of friction Mux with load
I_PDX3 = 40               # [-] variation of friction Mux with camber squared
I_PEX1 = 41               # [-] longitudinal curvature Efx at Fznom
I_PEX2 = 42               # [-] variation of curvature Efx with load
I_PEX3 = 43               # [-] variation of curvature Efx with load squared
I_PEX4 = 44               # [-] factor in curvature Efx while driving
I_PKX1 = 45               # [-] longitudinal slip stiffness Kfx/Fz at Fznom
I_PKX2 = 46               # [-] variation of slip stiffness Kfx/Fz with load
I_PKX3 = 47               # [-] exponent in slip stiffness Kfx/Fz with load
I_PHX1 = 48               # [-] horizontal shift Shx at Fznom
I_PHX2 = 49               # [-] variation of shift Shx with load
I_PVX1 = 50               # [-] vertical shift Svx/Fz at Fznom
I_PVX2 = 51               # [-] variation of shift Svx/Fz with load
I_PTX1 = 52               # [-] relaxation length SigKap0/Fz at Fznom
I_PTX2 = 53               # [-] variation of SigKap0/Fz with load
I_PTX3 = 54               # [-] variation of SigKap0/Fz with the exponent of load
I_RBX1 = 55               # [-] slope factor of the combined-slip Fx reduction
I_RBX2 = 56               # [-] variation of the slope of the Fx reduction with kappa
I_RCX1 = 57               # [-] shape factor of the combined-slip Fx reduction
I_REX1 = 58               # [-] curvature factor of combined Fx
I_REX2 = 59               # [-] curvature factor of combined Fx with load
I_RHX1 = 60               # [-] shift factor of the combined-slip Fx reduction
I_QSX1 = 61               # [-] vertical shift of the overturning moment (unused)
I_QSX2 = 62               # [-] camber-induced overturning couple (unused)
I_QSX3 = 63               # [-] Fy-induced overturning couple (unused)
I_PCY1 = 64               # [-] shape factor Cfy for the lateral force
I_PDY1 = 65               # [-] lateral friction Muy at Fznom
I_PDY2 = 66               # [-] variation of friction Muy with load
I_PDY3 = 67               # [-] variation of friction Muy with camber squared
I_PEY1 = 68               # [-] lateral curvature Efy at Fznom
I_PEY2 = 69               # [-] variation of curvature Efy with load
I_PEY3 = 70               # [-] zero-order camber dependency of curvature Efy
I_PEY4 = 71               # [-] variation of curvature Efy with camber
I_PKY1 = 72               # [-] maximum value of the cornering stiffness Kfy/Fznom
I_PKY2 = 73               # [-] load (/ Fznom) at which Kfy reaches its maximum
I_PKY3 = 74               # [-] variation of Kfy/Fznom with camber
I_PHY1 = 75               # [-] horizontal shift Shy at Fznom
I_PHY2 = 76               # [-] variation of shift Shy with load
I_PHY3 = 77               # [-] variation of shift Shy with camber
I_PVY1 = 78               # [-] vertical shift Svy/Fz at Fznom
I_PVY2 = 79               # [-] variation of shift Svy/Fz with load
I_PVY3 = 80               # [-] variation of shift Svy/Fz with camber
I_PVY4 = 81               # [-] variation of shift Svy/Fz with camber and load
I_PTY1 = 82               # [-] peak value of the relaxation length SigAlp0/R0
I_PTY2 = 83               # [-] value of Fz/Fznom where SigAlp0 is extreme
I_RBY1 = 84               # [-] slope factor of the combined Fy reduction
I_RBY2 = 85               # [-] variation of the slope of the Fy reduction with alpha
I_RBY3 = 86               # [rad] shift of alpha in the slope of the Fy reduction
I_RCY1 = 87               # [-] shape factor of the combined Fy reduction
I_REY1 = 88               # [-] curvature factor of combined Fy
I_REY2 = 89               # [-] curvature factor of combined Fy with load
I_RHY1 = 90               # [-] shift factor of the combined Fy reduction
I_RHY2 = 91               # [-] shift factor of the combined Fy reduction with load
I_RVY1 = 92               # [-] kappa-induced side force Svyk/(Muy Fz) at Fznom
I_RVY2 = 93               # [-] variation of Svyk/(Muy Fz) with load
I_RVY3 = 94               # [-] variation of Svyk/(Muy Fz) with camber
I_RVY4 = 95               # [-] variation of Svyk/(Muy Fz) with alpha
I_RVY5 = 96               # [-] variation of Svyk/(Muy Fz) with kappa
I_RVY6 = 97               # [-] variation of Svyk/(Muy Fz) with atan(kappa)
I_QSY1 = 98               # [-] rolling resistance torque coefficient
I_QSY2 = 99               # [-] rolling resistance torque depending on Fx
I_QSY3 = 100              # [-] rolling resistance torque depending on speed
I_QSY4 = 101              # [-] rolling resistance torque depending on speed^4
I_QBZ1 = 102              # [-] trail slope factor Bpt at Fznom
I_QBZ2 = 103              # [-] variation of slope Bpt with load
I_QBZ3 = 104              # [-] variation of slope Bpt with load squared
I_QBZ4 = 105              # [-] variation of slope Bpt with camber
I_QBZ5 = 106              # [-] variation of slope Bpt with absolute camber
I_QBZ9 = 107              # [-] slope factor Br of the residual torque Mzr
I_QBZ10 = 108             # [-] slope factor Br of the residual torque Mzr (times By Cy)
I_QCZ1 = 109              # [-] shape factor Cpt of the pneumatic trail
I_QDZ1 = 110              # [-] peak trail Dpt" = Dpt (Fz/Fznom R0)
I_QDZ2 = 111              # [-] variation of peak Dpt" with load
I_QDZ3 = 112              # [-] variation of peak Dpt" with camber
I_QDZ4 = 113              # [-] variation of peak Dpt" with camber squared
I_QDZ6 = 114              # [-] peak residual torque Dmr" = Dmr / (Fz R0)
I_QDZ7 = 115              # [-] variation of peak factor Dmr" with load
I_QDZ8 = 116              # [-] variation of peak factor Dmr" with camber
I_QDZ9 = 117              # [-] variation of peak factor Dmr" with camber and load
I_QEZ1 = 118              # [-] trail curvature Ept at Fznom
I_QEZ2 = 119              # [-] variation of curvature Ept with load
I_QEZ3 = 120              # [-] variation of curvature Ept with load squared
I_QEZ4 = 121              # [-] variation of curvature Ept with the sign of alpha-t
I_QEZ5 = 122              # [-] variation of Ept with camber and the sign of alpha-t
I_QHZ1 = 123              # [-] trail horizontal shift Sht at Fznom
I_QHZ2 = 124              # [-] variation of shift Sht with load
I_QHZ3 = 125              # [-] variation of shift Sht with camber
I_QHZ4 = 126              # [-] variation of shift Sht with camber and load
I_SSZ1 = 127              # [-] nominal value of s/R0: effect of Fx on Mz
I_SSZ2 = 128              # [-] variation of distance s/R0 with Fy/Fznom
I_SSZ3 = 129              # [-] variation of distance s/R0 with camber
I_SSZ4 = 130              # [-] variation of distance s/R0 with load and camber
I_SIZE = 131
