"""Index layouts of the flat arrays the compiled model works on.

The model keeps three float64 arrays: the parameters ``P`` (packed once from
:class:`~dil_app.vehicle.params.VehicleParams`), the state ``S`` and one row of
outputs ``O`` per recorded sample. Each layout is an ordered list of names;
this module turns them into module-level integer constants (``P_DT``,
``S_U``, ``O_SPEED``, ...) that numba folds into the compiled code.

Corner order everywhere: 0 FL, 1 FR, 2 RL, 3 RR.
"""

from __future__ import annotations

CORNERS = ("FL", "FR", "RL", "RR")


class Layout:
    """An ordered set of named slots; ``name*n`` reserves a block of n slots."""

    def __init__(self, prefix: str, spec: list[str]):
        self.prefix = prefix
        self.index: dict[str, int] = {}
        self.blocks: dict[str, tuple[int, int]] = {}
        i = 0
        for item in spec:
            if "*" in item:
                name, n = item.split("*")
                self.blocks[name] = (i, int(n))
                self.index[name] = i
                i += int(n)
            else:
                self.index[item] = i
                i += 1
        self.size = i

    def names(self) -> list[str]:
        """One name per slot; a block expands to ``name[k]`` (corner blocks to ``name_FL`` ...)."""
        out = [""] * self.size
        for name, i in self.index.items():
            if name in self.blocks:
                start, n = self.blocks[name]
                for k in range(n):
                    out[start + k] = f"{name}_{CORNERS[k]}" if n == 4 else f"{name}[{k}]"
            else:
                out[i] = name
        return out

    def export(self, namespace: dict) -> None:
        for name, i in self.index.items():
            namespace[f"{self.prefix}_{name}"] = i
        namespace[f"{self.prefix}_SIZE"] = self.size


MAP_N = 32  # points per engine map
VC_N = 8  # points of the viscous coupling curve
GEAR_N = 9  # slot 0 unused (neutral), gears 1..8

PARAMS = Layout("P", [
    "DT", "NSUB", "VLOW", "G",
    "MS", "MH", "I*9", "M6INV*36", "Z0", "RWZ*4",
    "HPX*4", "HPY*4", "KS*4", "CB*4", "CR*4", "F0*4", "MU*4", "GAMMA0*4", "TOE*4",
    "BUMP*4", "REB*4", "KBS*4", "H0*4",
    "CZ", "CT", "R0",
    "ENG_N", f"ENG_RPM*{MAP_N}", f"ENG_FULL*{MAP_N}", f"ENG_ZERO*{MAP_N}",
    "REV_LIMIT", "IDLE", "J_E",
    "CL_MAX", "NGEARS", f"GEAR_RATIO*{GEAR_N}", "J_GBIN", "J_GBOUT", "SHIFT_TIME",
    "IF", "IR", "J_FDIN_F", "J_FDOUT_F", "J_FDIN_R", "J_FDOUT_R", "LSD_F", "LSD_R",
    "CPL_TYPE", "HX_K", "HX_LAW", "HX_CAP", "HX_CMAX", "HX_LAG", "VC_NPTS", f"VC_X*{VC_N}", f"VC_T*{VC_N}",
    "VC_SLOPE", "J_CIN", "J_COUT",
    "JW_F", "JW_R",
    "PB_F", "PB_R", "KB_F", "KB_R",
    "STEER_RATIO", "STEER_MAX", "ACKERMANN", "WHEELBASE", "TRACK_F",
    "CDA", "CLA", "RHO", "CP_X", "CP_Y", "CP_Z",
])

STATE = Layout("S", [
    "X", "Y", "Z", "PHI", "THETA", "PSI", "U", "V", "W", "P", "Q", "R",
    "HW*4", "HWD*4",
    "WE", "WT", "WC", "DF", "DR",
    "ROT*4", "UX*4", "UY*4",
    "CC", "GEAR", "GEAR_TARGET", "SHIFT_T", "TIME", "STEP",
    "E_ENG", "E_TIRE", "E_CLUTCH", "E_CPL", "E_LSD", "E_BRAKE",
    "T_CL", "UDOT", "VDOT", "WDOT", "PDOT", "QDOT", "RDOT",
])

OUTPUTS = Layout("O", [
    "TIME", "X", "Y", "Z", "ROLL", "PITCH", "YAW", "U", "V", "W", "ROLL_RATE", "PITCH_RATE", "YAW_RATE",
    "AX", "AY", "AZ", "YAW_ACC", "SPEED", "BETA", "BETA_RATE",
    "STEER_WHEEL", "DELTA*4", "THROTTLE", "BRAKE", "CLUTCH", "GEAR", "ENGINE_RPM", "ENGINE_TORQUE",
    "OMEGA*4", "FZ*4", "FX*4", "FY*4", "MZ*4", "KAPPA*4", "ALPHA*4", "GAMMA*4", "TRAVEL*4", "MU_ROAD*4",
    "P_BRAKE_F", "P_BRAKE_R", "T_BRAKE*4",
    "CPL_DW", "CPL_TORQUE", "CPL_STIFFNESS", "CPL_COMMAND", "CLUTCH_TORQUE", "LSD_TORQUE_F", "LSD_TORQUE_R",
    "AXLE_TORQUE_F", "AXLE_TORQUE_R",
])

# Driver-input row for one model step: U_* columns.
INPUTS = Layout("U", ["STEER", "THROTTLE", "BRAKE", "CLUTCH", "GEAR", "CC_CMD", "MU*4"])

UNITS = {
    "TIME": "s", "X": "m", "Y": "m", "Z": "m", "ROLL": "rad", "PITCH": "rad", "YAW": "rad",
    "U": "m/s", "V": "m/s", "W": "m/s", "ROLL_RATE": "rad/s", "PITCH_RATE": "rad/s", "YAW_RATE": "rad/s",
    "AX": "m/s^2", "AY": "m/s^2", "AZ": "m/s^2", "YAW_ACC": "rad/s^2", "SPEED": "m/s", "BETA": "rad",
    "BETA_RATE": "rad/s", "STEER_WHEEL": "rad", "DELTA": "rad", "THROTTLE": "-", "BRAKE": "-",
    "CLUTCH": "-", "GEAR": "-", "ENGINE_RPM": "rpm", "ENGINE_TORQUE": "N m", "OMEGA": "rad/s",
    "FZ": "N", "FX": "N", "FY": "N", "MZ": "N m", "KAPPA": "-", "ALPHA": "rad", "GAMMA": "rad",
    "TRAVEL": "m", "MU_ROAD": "-", "P_BRAKE_F": "MPa", "P_BRAKE_R": "MPa", "T_BRAKE": "N m",
    "CPL_DW": "rad/s", "CPL_TORQUE": "N m", "CPL_STIFFNESS": "MBengt", "CPL_COMMAND": "MBengt",
    "CLUTCH_TORQUE": "N m", "LSD_TORQUE_F": "N m", "LSD_TORQUE_R": "N m",
    "AXLE_TORQUE_F": "N m", "AXLE_TORQUE_R": "N m",
}

for _layout in (PARAMS, STATE, OUTPUTS, INPUTS):
    _layout.export(globals())


def output_columns() -> list[tuple[str, str]]:
    """(column name, unit) of each output slot, lower-case names for files."""
    cols = []
    for name in OUTPUTS.names():
        base = name.split("_")[0] if name.rsplit("_", 1)[-1] in CORNERS else name
        key = name.rsplit("_", 1)[0] if name.rsplit("_", 1)[-1] in CORNERS else name
        cols.append((name.lower(), UNITS.get(key, UNITS.get(base, ""))))
    return cols
