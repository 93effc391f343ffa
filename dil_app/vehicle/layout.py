"""Index layouts of the flat arrays the compiled model works on (their generator: index_generator).

The model keeps float64 arrays: the parameters ``P`` (packed once from
:class:`~dil_app.vehicle.params.VehicleParams`), the state ``S``, one row of
outputs ``O`` per recorded sample, one row of driver inputs ``U`` per step, the
tire's ``.tir`` coefficients ``T`` and the step's scratch space ``Wk``. Each
layout below is an ordered list of slots, each with its unit and meaning; the
index constants (``P_DT``, ``S_U``, ``O_SPEED``, ``I_PKY1``, ``W_J``, ...) are
written from them into the checked-in module :mod:`dil_app.vehicle.indices`,
one commented line per slot, by::

    python -m dil_app.vehicle.layout --write     # after editing a layout
    python -m dil_app.vehicle.layout --check     # exit 1 when indices.py is stale

``--write`` also rewrites the import block below, so ``L.P_DT`` (``layout as L``)
keeps working everywhere; numba folds these plain module-level ints into the
compiled code as constants. Importing this module checks that indices.py matches
the layouts.

Corner order everywhere: 0 FL, 1 FR, 2 RL, 3 RR.
"""

from __future__ import annotations

from pathlib import Path

from dil_app.vehicle.index_generator import IndexGenerator
from dil_app.vehicle.tire_params import TIR_FIELDS

# isort: off
# BEGIN generated imports (python -m dil_app.vehicle.layout --write)
from dil_app.vehicle.indices import (  # noqa: F401  (re-exported: code reads them as L.<NAME>)
    CF_A_K, CF_COS_HEAD, CF_FK, CF_FX, CF_FY, CF_HW, CF_HX, CF_HY, CF_MZ, CF_RCZ, CF_RE, CF_SIN_HEAD, CF_SIZE,
    CF_UX_LIM, CF_VX, F_BRAKE, F_CLUTCH, F_LSD_F, F_LSD_R, F_SIZE, O_ALPHA, O_AX, O_AXLE_TORQUE_F,
    O_AXLE_TORQUE_R, O_AY, O_AZ, O_BETA, O_BETA_RATE, O_BRAKE, O_CLUTCH, O_CLUTCH_TORQUE, O_CPL_COMMAND,
    O_CPL_DW, O_CPL_STIFFNESS, O_CPL_TORQUE, O_DELTA, O_ENGINE_RPM, O_ENGINE_TORQUE, O_FX, O_FY, O_FZ,
    O_GAMMA, O_GEAR, O_KAPPA, O_LSD_TORQUE_F, O_LSD_TORQUE_R, O_MU_ROAD, O_MZ, O_OMEGA, O_PITCH, O_PITCH_RATE,
    O_P_BRAKE_F, O_P_BRAKE_R, O_ROLL, O_ROLL_RATE, O_SIZE, O_SPEED, O_STEER_WHEEL, O_THROTTLE, O_TIME,
    O_TRAVEL, O_T_BRAKE, O_U, O_V, O_W, O_X, O_Y, O_YAW, O_YAW_ACC, O_YAW_RATE, O_Z, P_ACKERMANN, P_BUMP,
    P_CB, P_CDA, P_CLA, P_CL_MAX, P_CPL_TYPE, P_CP_X, P_CP_Y, P_CP_Z, P_CR, P_CT, P_CZ, P_DT, P_ENG_FULL,
    P_ENG_N, P_ENG_RPM, P_ENG_ZERO, P_F0, P_G, P_GAMMA0, P_GEAR_RATIO, P_H0, P_HPX, P_HPY, P_HX_CAP,
    P_HX_CMAX, P_HX_K, P_HX_LAG, P_HX_LAW, P_I, P_IDLE, P_IF, P_IR, P_JW_F, P_JW_R, P_J_CIN, P_J_COUT, P_J_E,
    P_J_FDIN_F, P_J_FDIN_R, P_J_FDOUT_F, P_J_FDOUT_R, P_J_GBIN, P_J_GBOUT, P_KBS, P_KB_F, P_KB_R, P_KS,
    P_LSD_F, P_LSD_R, P_M6INV, P_MH, P_MS, P_MU, P_NGEARS, P_NSUB, P_PB_F, P_PB_R, P_R0, P_REB, P_REV_LIMIT,
    P_RHO, P_RWZ, P_SHIFT_TIME, P_SIZE, P_STEER_MAX, P_STEER_RATIO, P_TOE, P_TRACK_F, P_VC_NPTS, P_VC_SLOPE,
    P_VC_T, P_VC_X, P_VLOW, P_WHEELBASE, P_Z0, Q_DF, Q_DR, Q_SIZE, Q_WC, Q_WE, Q_WT, S_CC, S_DF, S_DR,
    S_E_BRAKE, S_E_CLUTCH, S_E_CPL, S_E_ENG, S_E_LSD, S_E_TIRE, S_GEAR, S_GEAR_TARGET, S_HW, S_HWD, S_P,
    S_PDOT, S_PHI, S_PSI, S_Q, S_QDOT, S_R, S_RDOT, S_ROT, S_SHIFT_T, S_SIZE, S_STEP, S_THETA, S_TIME, S_T_CL,
    S_U, S_UDOT, S_UX, S_UY, S_V, S_VDOT, S_W, S_WC, S_WDOT, S_WE, S_WT, S_X, S_Y, S_Z, U_BRAKE, U_CC_CMD,
    U_CLUTCH, U_GEAR, U_MU, U_SIZE, U_STEER, U_THROTTLE, W_A, W_ACC, W_AI, W_BOUND, W_CF, W_C_W, W_J, W_LAM,
    W_M, W_MINV, W_QF, W_QM, W_QV, W_SIZE, W_T_TIRE, W_VN, W_WC,
)
# END generated imports
# isort: on

CORNERS = ("FL", "FR", "RL", "RR")
MAP_N = 32  # points per engine map
VC_N = 8  # points of the viscous coupling curve
GEAR_N = 9  # slot 0 unused (neutral), gears 1..8


class Layout:
    """An ordered set of named slots, each ``(name, unit, meaning)``; ``name*n`` reserves a
    block of n slots. A fourth item names the block's slots (``("AX", "AY", "YAW")``); without
    it a block of 4 is one per corner, FL FR RL RR (``corner_blocks=False``: no names)."""

    def __init__(self, prefix: str, title: str, spec: list[tuple], corner_blocks: bool = True):
        self.prefix = prefix
        self.title = title
        self.index: dict[str, int] = {}
        self.blocks: dict[str, tuple[int, int]] = {}
        self.units: dict[str, str] = {}
        self.meanings: dict[str, str] = {}
        self.parts: dict[str, tuple[str, ...]] = {}
        i = 0
        for item, unit, meaning, *parts in spec:
            name, _, n = item.partition("*")
            if name in self.index:
                raise ValueError(f"layout {prefix}: slot {name} twice")
            self.index[name] = i
            self.units[name] = unit
            self.meanings[name] = meaning
            if n:
                self.blocks[name] = (i, int(n))
                if parts:
                    if len(parts[0]) != int(n):
                        raise ValueError(f"layout {prefix}: block {name} has {n} slots, {len(parts[0])} names")
                    self.parts[name] = tuple(parts[0])
                elif corner_blocks and int(n) == 4:
                    self.parts[name] = CORNERS
                i += int(n)
            else:
                i += 1
        self.size = i

    def names(self) -> list[str]:
        """One name per slot; a block expands to ``name[k]`` (named slots to ``name_FL`` ...)."""
        out = [""] * self.size
        for name, i in self.index.items():
            if name in self.blocks:
                start, n = self.blocks[name]
                parts = self.parts.get(name)
                for k in range(n):
                    out[start + k] = f"{name}_{parts[k]}" if parts else f"{name}[{k}]"
            else:
                out[i] = name
        return out

    def constants(self) -> dict[str, int]:
        """``{PREFIX_NAME: index}`` of every slot (a block's first slot), and ``PREFIX_SIZE``."""
        out = {f"{self.prefix}_{name}": i for name, i in self.index.items()}
        out[f"{self.prefix}_SIZE"] = self.size
        return out


# ----------------------------------------------------------------------------- P: parameters
# Filled by vehicle.pack.pack from the vehicle file; positions are body axes from the sprung CG.
PARAMS = Layout("P", "parameters, packed once by vehicle.pack from the vehicle and .tir files", [
    ("DT", "s", "model step: one call of model.step (numerics.dt)"),
    ("NSUB", "-", "sub-steps per model step (numerics.substeps)"),
    ("VLOW", "m/s", "tire low-speed damping fades in below this contact speed (numerics.low_speed)"),
    ("G", "m/s^2", "gravity"),
    ("MS", "kg", "sprung body mass: body + driver - removed parts"),
    ("MH", "kg", "whole car: sprung mass + the four wheels and carriers"),
    ("I*9", "kg m^2", "sprung inertia tensor about the CG (+ wheel, carrier Izz)"),
    ("M6INV*36", "-", "inverse body mass matrix, 6x6, with the carriers' inertia"),
    ("Z0", "m", "sprung CG height at design ride height"),
    ("RWZ*4", "m", "wheel-centre z from the sprung CG, design ride height (< 0)"),
    ("HPX*4", "m", "wheel-centre (hardpoint) x from the sprung CG"),
    ("HPY*4", "m", "wheel-centre (hardpoint) y from the sprung CG"),
    ("KS*4", "N/m", "spring wheel rate"),
    ("CB*4", "N s/m", "damper rate in bump, at the wheel"),
    ("CR*4", "N s/m", "damper rate in rebound, at the wheel"),
    ("F0*4", "N", "spring preload: the corner's share of the sprung weight"),
    ("MU*4", "kg", "unsprung mass of the corner: wheel + carrier"),
    ("GAMMA0*4", "rad", "static inclination, + = top toward -y (camber mirrored)"),
    ("TOE*4", "rad", "static toe on the road-wheel angle (toe-in: inward)"),
    ("BUMP*4", "m", "bump travel from design ride height to the bump stop"),
    ("REB*4", "m", "rebound travel from design ride height to the rebound stop"),
    ("KBS*4", "N/m", "bump and rebound stop rate"),
    ("H0*4", "m", "wheel-centre height at design ride height"),
    ("CZ", "N/m", "tire vertical stiffness (.tir VERTICAL_STIFFNESS)"),
    ("CT", "N s/m", "tire vertical damping (tires.vertical_damping)"),
    ("R0", "m", "tire unloaded radius (.tir UNLOADED_RADIUS)"),
    ("ENG_N", "-", "points of the engine maps in use"),
    (f"ENG_RPM*{MAP_N}", "rpm", "engine map speeds (the full-throttle curve's grid)"),
    (f"ENG_FULL*{MAP_N}", "N m", "full-throttle crank torque at ENG_RPM"),
    (f"ENG_ZERO*{MAP_N}", "N m", "zero-throttle (drag) crank torque at ENG_RPM"),
    ("REV_LIMIT", "rad/s", "rev limiter: fuel off above it"),
    ("IDLE", "rad/s", "idle speed (engine speed of a standing start)"),
    ("J_E", "kg m^2", "engine + clutch input inertia"),
    ("CL_MAX", "N m", "clutch torque capacity, pedal released"),
    ("NGEARS", "-", "forward gears"),
    (f"GEAR_RATIO*{GEAR_N}", "-", "gearbox ratio of gear k (slot 0, neutral, unused)"),
    ("J_GBIN", "kg m^2", "clutch output + gearbox input inertia"),
    ("J_GBOUT", "kg m^2", "gearbox output inertia"),
    ("SHIFT_TIME", "s", "flat shift: ignition cut and neutral while the dogs change over"),
    ("IF", "-", "front final-drive ratio"),
    ("IR", "-", "rear final-drive ratio"),
    ("J_FDIN_F", "kg m^2", "front final-drive input inertia (0 without a front drive)"),
    ("J_FDOUT_F", "kg m^2", "front final-drive output (differential) inertia (0 without a front drive)"),
    ("J_FDIN_R", "kg m^2", "rear final-drive input inertia"),
    ("J_FDOUT_R", "kg m^2", "rear final-drive output (differential) inertia"),
    ("LSD_F", "-", "front cam-and-pawl LSD locking factor (bias - 1) / (bias + 1)"),
    ("LSD_R", "-", "rear cam-and-pawl LSD locking factor (bias - 1) / (bias + 1)"),
    ("CPL_TYPE", "-", "centre coupling: 0 none (RWD), 1 Haldex, 2 viscous (vehicle.coupling)"),
    ("HX_K", "N m/MBengt", "Haldex torque per stiffness and (rad/s)^HX_LAW of speed difference"),
    ("HX_LAW", "-", "Haldex pressure law: eq. 3.1's exponent of the speed difference (2 or 1)"),
    ("HX_CAP", "N m", "Haldex torque cap (relief valve)"),
    ("HX_CMAX", "MBengt", "highest stiffness command"),
    ("HX_LAG", "s", "time constant of the hydraulic lag from command to stiffness"),
    ("VC_NPTS", "-", "points of the viscous-coupling curve in use"),
    (f"VC_X*{VC_N}", "rad/s", "viscous-coupling curve: speed difference"),
    (f"VC_T*{VC_N}", "N m", "viscous-coupling curve: torque at VC_X"),
    ("VC_SLOPE", "N m s/rad", "viscous-coupling slope beyond the curve's last point (drag)"),
    ("J_CIN", "kg m^2", "coupling input inertia (0 without a coupling)"),
    ("J_COUT", "kg m^2", "coupling output inertia (0 without a coupling)"),
    ("JW_F", "kg m^2", "spin inertia of a front wheel (rim, tire, hub, rotor, CV joint)"),
    ("JW_R", "kg m^2", "spin inertia of a rear wheel"),
    ("PB_F", "MPa", "front brake line pressure at full pedal"),
    ("PB_R", "MPa", "rear brake line pressure at full pedal"),
    ("KB_F", "N m/MPa", "front brake torque per line pressure"),
    ("KB_R", "N m/MPa", "rear brake torque per line pressure"),
    ("STEER_RATIO", "-", "steering-wheel angle per road-wheel angle"),
    ("STEER_MAX", "rad", "steering-wheel stop, each way"),
    ("ACKERMANN", "-", "Ackermann fraction: 0 parallel steer, 1 full Ackermann"),
    ("WHEELBASE", "m", "wheelbase"),
    ("TRACK_F", "m", "front track"),
    ("CDA", "m^2", "drag area Cd A"),
    ("CLA", "m^2", "lift area Cl A (positive: downforce)"),
    ("RHO", "kg/m^3", "air density"),
    ("CP_X", "m", "centre of pressure x from the sprung CG"),
    ("CP_Y", "m", "centre of pressure y from the sprung CG"),
    ("CP_Z", "m", "centre of pressure z from the sprung CG"),
])

# ----------------------------------------------------------------------------- S: state
STATE = Layout("S", "state, stepped in place by model.step", [
    ("X", "m", "world x of the sprung CG"),
    ("Y", "m", "world y of the sprung CG"),
    ("Z", "m", "world z (height above the ground) of the sprung CG"),
    ("PHI", "rad", "roll (Z-Y-X Euler angles)"),
    ("THETA", "rad", "pitch"),
    ("PSI", "rad", "yaw"),
    ("U", "m/s", "velocity along body x"),
    ("V", "m/s", "velocity along body y"),
    ("W", "m/s", "velocity along body z"),
    ("P", "rad/s", "roll rate (body x)"),
    ("Q", "rad/s", "pitch rate (body y)"),
    ("R", "rad/s", "yaw rate (body z)"),
    ("HW*4", "m", "wheel-centre height, world z (the carrier slides vertically)"),
    ("HWD*4", "m/s", "wheel-centre vertical speed"),
    ("WE", "rad/s", "drivetrain q0: engine speed (with the clutch input)"),
    ("WT", "rad/s", "drivetrain q1: gearbox output = coupling input = rear final-drive input"),
    ("WC", "rad/s", "drivetrain q2: coupling output = front final-drive input"),
    ("DF", "rad/s", "drivetrain q3: front half speed difference, w_FL,FR = WC / IF +- DF"),
    ("DR", "rad/s", "drivetrain q4: rear half speed difference, w_RL,RR = WT / IR +- DR"),
    ("ROT*4", "rad", "wheel rotation angle, 0..2 pi"),
    ("UX*4", "m", "longitudinal tire deflection: kappa = UX / sigma_k"),
    ("UY*4", "m", "lateral tire deflection: sin(alpha) = UY / sigma_a"),
    ("CC", "MBengt", "Haldex stiffness after the hydraulic lag"),
    ("GEAR", "-", "engaged gear (0: neutral, also during a shift)"),
    ("GEAR_TARGET", "-", "gear asked for (the engaged one once a shift ends)"),
    ("SHIFT_T", "s", "time left of the shift under way (0: none)"),
    ("TIME", "s", "simulated time"),
    ("STEP", "-", "model steps done"),
    ("E_ENG", "J", "work of the engine torque on the drivetrain"),
    ("E_TIRE", "J", "work of the road torque on the wheels"),
    ("E_CLUTCH", "J", "energy dissipated in the clutch"),
    ("E_CPL", "J", "energy dissipated in the centre coupling"),
    ("E_LSD", "J", "energy dissipated in the two LSDs"),
    ("E_BRAKE", "J", "energy dissipated in the four brakes"),
    ("T_CL", "N m", "clutch torque into the gearbox, last sub-step (positive when driving)"),
    ("UDOT", "m/s^2", "du/dt, last sub-step"),
    ("VDOT", "m/s^2", "dv/dt, last sub-step"),
    ("WDOT", "m/s^2", "dw/dt, last sub-step"),
    ("PDOT", "rad/s^2", "dp/dt, last sub-step"),
    ("QDOT", "rad/s^2", "dq/dt, last sub-step"),
    ("RDOT", "rad/s^2", "dr/dt, last sub-step"),
])

# ----------------------------------------------------------------------------- O: outputs
# The units are the recordings' (CSV header, MDF channels: output_columns()).
OUTPUTS = Layout("O", "outputs, one row per recorded step (the step's last sub-step)", [
    ("TIME", "s", "simulated time"),
    ("X", "m", "world x of the sprung CG"),
    ("Y", "m", "world y of the sprung CG"),
    ("Z", "m", "height of the sprung CG"),
    ("ROLL", "rad", "roll angle"),
    ("PITCH", "rad", "pitch angle"),
    ("YAW", "rad", "yaw angle (heading)"),
    ("U", "m/s", "velocity along body x"),
    ("V", "m/s", "velocity along body y"),
    ("W", "m/s", "velocity along body z"),
    ("ROLL_RATE", "rad/s", "roll rate p"),
    ("PITCH_RATE", "rad/s", "pitch rate q"),
    ("YAW_RATE", "rad/s", "yaw rate r"),
    ("AX", "m/s^2", "CG acceleration along body x (an ideal accelerometer, less gravity)"),
    ("AY", "m/s^2", "CG acceleration along body y"),
    ("AZ", "m/s^2", "CG acceleration along body z"),
    ("YAW_ACC", "rad/s^2", "yaw acceleration"),
    ("SPEED", "m/s", "speed over ground, sqrt(u^2 + v^2)"),
    ("BETA", "rad", "body slip angle atan2(v, u) (0 below 0.5 m/s)"),
    ("BETA_RATE", "rad/s", "body slip angle rate (0 below 0.5 m/s)"),
    ("STEER_WHEEL", "rad", "steering-wheel angle, held at the stop"),
    ("DELTA*4", "rad", "road-wheel steer angle with Ackermann and toe"),
    ("THROTTLE", "-", "throttle pedal 0..1 (before a rev-limiter or shift cut)"),
    ("BRAKE", "-", "brake pedal 0..1"),
    ("CLUTCH", "-", "clutch pedal as given (1 = pedal down, disengaged)"),
    ("GEAR", "-", "engaged gear (0: neutral or shifting)"),
    ("ENGINE_RPM", "rpm", "engine speed"),
    ("ENGINE_TORQUE", "N m", "crank torque from the engine maps (zero-throttle drag under a cut)"),
    ("OMEGA*4", "rad/s", "wheel spin speed"),
    ("FZ*4", "N", "tire vertical load"),
    ("FX*4", "N", "tire longitudinal force (wheel frame), new wheel speed"),
    ("FY*4", "N", "tire lateral force (wheel frame)"),
    ("MZ*4", "N m", "tire aligning moment"),
    ("KAPPA*4", "-", "longitudinal slip from the slip state (within +-1.5)"),
    ("ALPHA*4", "rad", "slip angle from the slip state"),
    ("GAMMA*4", "rad", "inclination: static camber + body roll"),
    ("TRAVEL*4", "m", "suspension compression from design ride height (+ = bump)"),
    ("MU_ROAD*4", "-", "road friction under the tire"),
    ("P_BRAKE_F", "MPa", "front brake line pressure"),
    ("P_BRAKE_R", "MPa", "rear brake line pressure"),
    ("T_BRAKE*4", "N m", "brake torque passed (friction impulse / step)"),
    ("CPL_DW", "rad/s", "speed difference across the coupling, input - output"),
    ("CPL_TORQUE", "N m", "coupling torque, rear to front (end of step)"),
    ("CPL_STIFFNESS", "MBengt", "Haldex stiffness after the hydraulic lag"),
    ("CPL_COMMAND", "MBengt", "Haldex stiffness commanded"),
    ("CLUTCH_TORQUE", "N m", "clutch torque into the gearbox"),
    ("LSD_TORQUE_F", "N m", "front LSD locking torque"),
    ("LSD_TORQUE_R", "N m", "rear LSD locking torque"),
    ("AXLE_TORQUE_F", "N m", "drive torque of the front axle: coupling torque x IF"),
    ("AXLE_TORQUE_R", "N m", "drive torque of the rear axle: (gearbox out - coupling) x IR"),
])

# ----------------------------------------------------------------------------- U: inputs
INPUTS = Layout("U", "driver inputs, one row per model step", [
    ("STEER", "rad", "steering-wheel angle (+ = left)"),
    ("THROTTLE", "-", "throttle pedal 0..1"),
    ("BRAKE", "-", "brake pedal 0..1"),
    ("CLUTCH", "-", "clutch pedal 0..1 (1 = pedal down, disengaged)"),
    ("GEAR", "-", "gear asked for, 0 (neutral) .. NGEARS"),
    ("CC_CMD", "MBengt", "Haldex stiffness command"),
    ("MU*4", "-", "road friction under each tire"),
])

# ----------------------------------------------------------------------------- model internals
# Not seen outside vehicle.model: the drivetrain's generalised speeds and friction constraints
# (rows and columns of its matrices), the step's scratch array Wk and its per-corner rows.
DRIVE = Layout("Q", "drivetrain generalised speeds q (vector and matrix index in the drivetrain solve)", [
    ("WE", "rad/s", "engine (S_WE)"),
    ("WT", "rad/s", "gearbox output = coupling input = rear final-drive input (S_WT)"),
    ("WC", "rad/s", "coupling output = front final-drive input (S_WC)"),
    ("DF", "rad/s", "front half speed difference (S_DF)"),
    ("DR", "rad/s", "rear half speed difference (S_DR)"),
])

FRICTION = Layout("F", "friction constraints of the drivetrain solve (rows of J, bounded impulses)", [
    ("CLUTCH", "N m s", "clutch: engine against gearbox input"),
    ("LSD_F", "N m s", "front LSD: locks the front speed difference"),
    ("LSD_R", "N m s", "rear LSD: locks the rear speed difference"),
    ("BRAKE*4", "N m s", "brake of each wheel"),
])

CORNER = Layout("CF", "per-corner scratch row: phase 1 (slip, forces) for phase 2 (new wheel speeds)", [
    ("FX", "N", "longitudinal force at the old wheel speed (phase 1)"),
    ("FY", "N", "lateral force"),
    ("MZ", "N m", "aligning moment"),
    ("COS_HEAD", "-", "cos of the wheel heading (yaw + steer)"),
    ("SIN_HEAD", "-", "sin of the wheel heading"),
    ("VX", "m/s", "contact-point velocity along the wheel heading"),
    ("RE", "m", "effective rolling radius"),
    ("FK", "s", "longitudinal slip state's step factor (exact exponential update)"),
    ("A_K", "-", "longitudinal slip state's decay exponent over the step"),
    ("HW", "m", "wheel-centre height (the lever of Fx about the wheel centre)"),
    ("HX", "m", "hardpoint x from the sprung CG"),
    ("HY", "m", "hardpoint y from the sprung CG"),
    ("RCZ", "m", "contact point z from the sprung CG (body axes)"),
    ("UX_LIM", "m", "bound of the longitudinal deflection"),
])

NQ = DRIVE.size
NF = FRICTION.size
WORK = Layout("W", "the step's scratch array Wk (model.WORK_SIZE floats, allocated once by model.run)", [
    ("T_TIRE*4", "N m", "wheel torque from the road, explicit part (phase 1)"),
    ("C_W*4", "N m s/rad", "d(road torque)/d(wheel speed): implicit wheel update"),
    (f"CF*{4 * CORNER.size}", "-", "per-corner rows FL FR RL RR, CF_SIZE columns each"),
    (f"M*{NQ}", "kg m^2", "diagonal drivetrain mass matrix"),
    (f"QV*{NQ}", "rad/s", "drivetrain speeds q at the start of the sub-step"),
    (f"QF*{NQ}", "N m", "generalised forces on q (engine, coupling, road torques)"),
    (f"VN*{NQ}", "rad/s", "drivetrain speeds at the end of the sub-step"),
    (f"QM*{NQ}", "rad/s", "mid-step drivetrain speeds (energy bookkeeping)"),
    (f"A*{NQ * NQ}", "kg m^2", "M + h C: masses with the road and coupling slopes"),
    (f"AI*{NQ * NQ}", "1/(kg m^2)", "inverse of A, row-major"),
    (f"J*{NF * NQ}", "-", "friction constraint rows J, F_SIZE x Q_SIZE"),
    (f"WC*{NF * NQ}", "1/(kg m^2)", "A^-1 J^T, F_SIZE x Q_SIZE (one row per constraint)"),
    (f"BOUND*{NF}", "N m s", "bound of each friction impulse over the sub-step"),
    (f"LAM*{NF}", "N m s", "friction impulses (projected Gauss-Seidel)"),
    (f"MINV*{NF}", "kg m^2", "1 / (J A^-1 J^T) of each constraint (0: inactive)"),
    ("ACC*6", "-", "body accelerations [u', v', w', p', q', r'] (m/s^2, rad/s^2)"),
])

# ----------------------------------------------------------------------------- I: tire (.tir)
# The order is config.tir.TIR_FIELDS (the array load_tir builds); meanings as the MF-Tyre 5.2 /
# PAC2002 .tir comments give them. Fz0' = FNOMIN * LFZO; coefficients are dimensionless unless
# a unit is given (angles in rad).
_TIRE_MEANINGS = {
    "FNOMIN": ("N", "nominal (rated) load Fz0"),
    "UNLOADED_RADIUS": ("m", "free tyre radius R0"),
    "VERTICAL_STIFFNESS": ("N/m", "tyre vertical stiffness Cz"),
    "VERTICAL_DAMPING": ("N s/m", "tyre vertical damping (the model takes tires.vertical_damping)"),
    "BREFF": ("-", "low-load stiffness of the effective rolling radius"),
    "DREFF": ("-", "peak value of the effective rolling radius"),
    "FREFF": ("-", "high-load stiffness of the effective rolling radius"),
    "LONGVL": ("m/s", "reference speed (rolling resistance)"),
    "VXLOW": ("m/s", "lower speed limit: My's sign blends over |Vx| < VXLOW"),
    "LFZO": ("-", "scale factor of the nominal (rated) load"),
    "LCX": ("-", "scale factor of the Fx shape factor"),
    "LMUX": ("-", "scale factor of the Fx peak friction coefficient"),
    "LEX": ("-", "scale factor of the Fx curvature factor"),
    "LKX": ("-", "scale factor of the Fx slip stiffness"),
    "LHX": ("-", "scale factor of the Fx horizontal shift"),
    "LVX": ("-", "scale factor of the Fx vertical shift"),
    "LGAX": ("-", "scale factor of camber for Fx"),
    "LCY": ("-", "scale factor of the Fy shape factor"),
    "LMUY": ("-", "scale factor of the Fy peak friction coefficient"),
    "LEY": ("-", "scale factor of the Fy curvature factor"),
    "LKY": ("-", "scale factor of the cornering stiffness"),
    "LHY": ("-", "scale factor of the Fy horizontal shift"),
    "LVY": ("-", "scale factor of the Fy vertical shift"),
    "LGAY": ("-", "scale factor of camber for Fy"),
    "LTR": ("-", "scale factor of the peak of the pneumatic trail"),
    "LRES": ("-", "scale factor of the offset of the residual torque"),
    "LGAZ": ("-", "scale factor of camber for Mz"),
    "LXAL": ("-", "scale factor of the alpha influence on Fx"),
    "LYKA": ("-", "scale factor of the kappa influence on Fy"),
    "LVYKA": ("-", "scale factor of the kappa-induced Fy"),
    "LS": ("-", "scale factor of the moment arm of Fx"),
    "LSGKP": ("-", "scale factor of the relaxation length of Fx"),
    "LSGAL": ("-", "scale factor of the relaxation length of Fy"),
    "LGYR": ("-", "scale factor of the gyroscopic torque (unused)"),
    "LMX": ("-", "scale factor of the overturning couple (unused)"),
    "LVMX": ("-", "scale factor of the Mx vertical shift (unused)"),
    "LMY": ("-", "scale factor of the rolling resistance torque"),
    "PCX1": ("-", "shape factor Cfx for the longitudinal force"),
    "PDX1": ("-", "longitudinal friction Mux at Fznom"),
    "PDX2": ("-", "variation of friction Mux with load"),
    "PDX3": ("-", "variation of friction Mux with camber squared"),
    "PEX1": ("-", "longitudinal curvature Efx at Fznom"),
    "PEX2": ("-", "variation of curvature Efx with load"),
    "PEX3": ("-", "variation of curvature Efx with load squared"),
    "PEX4": ("-", "factor in curvature Efx while driving"),
    "PKX1": ("-", "longitudinal slip stiffness Kfx/Fz at Fznom"),
    "PKX2": ("-", "variation of slip stiffness Kfx/Fz with load"),
    "PKX3": ("-", "exponent in slip stiffness Kfx/Fz with load"),
    "PHX1": ("-", "horizontal shift Shx at Fznom"),
    "PHX2": ("-", "variation of shift Shx with load"),
    "PVX1": ("-", "vertical shift Svx/Fz at Fznom"),
    "PVX2": ("-", "variation of shift Svx/Fz with load"),
    "PTX1": ("-", "relaxation length SigKap0/Fz at Fznom"),
    "PTX2": ("-", "variation of SigKap0/Fz with load"),
    "PTX3": ("-", "variation of SigKap0/Fz with the exponent of load"),
    "RBX1": ("-", "slope factor of the combined-slip Fx reduction"),
    "RBX2": ("-", "variation of the slope of the Fx reduction with kappa"),
    "RCX1": ("-", "shape factor of the combined-slip Fx reduction"),
    "REX1": ("-", "curvature factor of combined Fx"),
    "REX2": ("-", "curvature factor of combined Fx with load"),
    "RHX1": ("-", "shift factor of the combined-slip Fx reduction"),
    "QSX1": ("-", "vertical shift of the overturning moment (unused)"),
    "QSX2": ("-", "camber-induced overturning couple (unused)"),
    "QSX3": ("-", "Fy-induced overturning couple (unused)"),
    "PCY1": ("-", "shape factor Cfy for the lateral force"),
    "PDY1": ("-", "lateral friction Muy at Fznom"),
    "PDY2": ("-", "variation of friction Muy with load"),
    "PDY3": ("-", "variation of friction Muy with camber squared"),
    "PEY1": ("-", "lateral curvature Efy at Fznom"),
    "PEY2": ("-", "variation of curvature Efy with load"),
    "PEY3": ("-", "zero-order camber dependency of curvature Efy"),
    "PEY4": ("-", "variation of curvature Efy with camber"),
    "PKY1": ("-", "maximum value of the cornering stiffness Kfy/Fznom"),
    "PKY2": ("-", "load (/ Fznom) at which Kfy reaches its maximum"),
    "PKY3": ("-", "variation of Kfy/Fznom with camber"),
    "PHY1": ("-", "horizontal shift Shy at Fznom"),
    "PHY2": ("-", "variation of shift Shy with load"),
    "PHY3": ("-", "variation of shift Shy with camber"),
    "PVY1": ("-", "vertical shift Svy/Fz at Fznom"),
    "PVY2": ("-", "variation of shift Svy/Fz with load"),
    "PVY3": ("-", "variation of shift Svy/Fz with camber"),
    "PVY4": ("-", "variation of shift Svy/Fz with camber and load"),
    "PTY1": ("-", "peak value of the relaxation length SigAlp0/R0"),
    "PTY2": ("-", "value of Fz/Fznom where SigAlp0 is extreme"),
    "RBY1": ("-", "slope factor of the combined Fy reduction"),
    "RBY2": ("-", "variation of the slope of the Fy reduction with alpha"),
    "RBY3": ("rad", "shift of alpha in the slope of the Fy reduction"),
    "RCY1": ("-", "shape factor of the combined Fy reduction"),
    "REY1": ("-", "curvature factor of combined Fy"),
    "REY2": ("-", "curvature factor of combined Fy with load"),
    "RHY1": ("-", "shift factor of the combined Fy reduction"),
    "RHY2": ("-", "shift factor of the combined Fy reduction with load"),
    "RVY1": ("-", "kappa-induced side force Svyk/(Muy Fz) at Fznom"),
    "RVY2": ("-", "variation of Svyk/(Muy Fz) with load"),
    "RVY3": ("-", "variation of Svyk/(Muy Fz) with camber"),
    "RVY4": ("-", "variation of Svyk/(Muy Fz) with alpha"),
    "RVY5": ("-", "variation of Svyk/(Muy Fz) with kappa"),
    "RVY6": ("-", "variation of Svyk/(Muy Fz) with atan(kappa)"),
    "QSY1": ("-", "rolling resistance torque coefficient"),
    "QSY2": ("-", "rolling resistance torque depending on Fx"),
    "QSY3": ("-", "rolling resistance torque depending on speed"),
    "QSY4": ("-", "rolling resistance torque depending on speed^4"),
    "QBZ1": ("-", "trail slope factor Bpt at Fznom"),
    "QBZ2": ("-", "variation of slope Bpt with load"),
    "QBZ3": ("-", "variation of slope Bpt with load squared"),
    "QBZ4": ("-", "variation of slope Bpt with camber"),
    "QBZ5": ("-", "variation of slope Bpt with absolute camber"),
    "QBZ9": ("-", "slope factor Br of the residual torque Mzr"),
    "QBZ10": ("-", "slope factor Br of the residual torque Mzr (times By Cy)"),
    "QCZ1": ("-", "shape factor Cpt of the pneumatic trail"),
    "QDZ1": ("-", "peak trail Dpt\" = Dpt (Fz/Fznom R0)"),
    "QDZ2": ("-", "variation of peak Dpt\" with load"),
    "QDZ3": ("-", "variation of peak Dpt\" with camber"),
    "QDZ4": ("-", "variation of peak Dpt\" with camber squared"),
    "QDZ6": ("-", "peak residual torque Dmr\" = Dmr / (Fz R0)"),
    "QDZ7": ("-", "variation of peak factor Dmr\" with load"),
    "QDZ8": ("-", "variation of peak factor Dmr\" with camber"),
    "QDZ9": ("-", "variation of peak factor Dmr\" with camber and load"),
    "QEZ1": ("-", "trail curvature Ept at Fznom"),
    "QEZ2": ("-", "variation of curvature Ept with load"),
    "QEZ3": ("-", "variation of curvature Ept with load squared"),
    "QEZ4": ("-", "variation of curvature Ept with the sign of alpha-t"),
    "QEZ5": ("-", "variation of Ept with camber and the sign of alpha-t"),
    "QHZ1": ("-", "trail horizontal shift Sht at Fznom"),
    "QHZ2": ("-", "variation of shift Sht with load"),
    "QHZ3": ("-", "variation of shift Sht with camber"),
    "QHZ4": ("-", "variation of shift Sht with camber and load"),
    "SSZ1": ("-", "nominal value of s/R0: effect of Fx on Mz"),
    "SSZ2": ("-", "variation of distance s/R0 with Fy/Fznom"),
    "SSZ3": ("-", "variation of distance s/R0 with camber"),
    "SSZ4": ("-", "variation of distance s/R0 with load and camber"),
}
TIRE = Layout("I", "tire coefficients T (config.tir.TIR_FIELDS order), MF-Tyre 5.2 / PAC2002",
              [(name, *_TIRE_MEANINGS[name]) for name in TIR_FIELDS])

LAYOUTS = (PARAMS, STATE, OUTPUTS, INPUTS, DRIVE, FRICTION, CORNER, WORK, TIRE)
EXPORTED = LAYOUTS[:-1]  # re-exported by this module as L.<PREFIX>_<NAME> (the tire's I_ are not)


def output_columns() -> list[tuple[str, str]]:
    """(column name, unit) of each output slot, lower-case names for files."""
    cols = []
    for name in OUTPUTS.names():
        key = name.rsplit("_", 1)[0] if name.rsplit("_", 1)[-1] in CORNERS else name
        cols.append((name.lower(), OUTPUTS.units[key]))
    return cols


# ----------------------------------------------------------------------------- this module's
GENERATOR = IndexGenerator(
    command="dil_app.vehicle.layout",
    source=Path(__file__).resolve(),
    indices=Path(__file__).resolve().with_name("indices.py"),
    indices_module="dil_app.vehicle.indices",
    header='''"""Index constants of the model's flat arrays: GENERATED, do not edit.

Written by ``python -m dil_app.vehicle.layout --write`` from the layouts in
dil_app/vehicle/layout.py (edit the name, unit and meaning there). One line per
slot, or per block: a block's constant is its first slot, the comment gives its
range (blocks of 4 run over the corners FL FR RL RR; matrices are row-major). Code
reads them as ``layout.P_DT`` ... (the tire's I_ from here); numba folds them into
the compiled model as constants.
"""

# fmt: off
''',
    layouts=LAYOUTS,
    exported=EXPORTED,
    alias="L",
)

if __name__ == "__main__":
    raise SystemExit(GENERATOR.main())
else:
    GENERATOR.check_current()
