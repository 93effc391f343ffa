"""Convert typed vehicle parameters once into the flat arrays the compiled model uses.

Also derives what the model needs but the files do not state directly: the
combined sprung body (sprung mass + driver trim load - removed parts) with its
CG and inertia tensor, hardpoints relative to that CG, and the spring preloads
that hold the car at its design ride height (4.2.5, 4.2.6).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from dil_app.errors import SimulationError
from dil_app.vehicle import layout as L
from dil_app.vehicle import model
from dil_app.vehicle.params import (
    PRESSURE_LAWS,
    HaldexCoupling,
    MassBody,
    NoCoupling,
    Vehicle,
    VehicleParams,
    ViscousCoupling,
)

G = 9.81  # [m/s^2] standard gravity (rounded as CarMaker uses it)


def _tensor(b: MassBody, sign: float, about: np.ndarray) -> np.ndarray:
    d = np.asarray(b.cg, float) - about
    inertia = np.diag(np.asarray(b.inertia, float)) + b.mass * (d @ d * np.eye(3) - np.outer(d, d))
    return sign * inertia


def sprung_body(vp: VehicleParams) -> tuple[float, np.ndarray, np.ndarray]:
    """Mass [kg], CG in Fr1 [m] and inertia tensor about that CG [kg m^2] of the sprung body."""
    parts = [(vp.body, 1.0), (vp.driver, 1.0)]
    if vp.mass_removed is not None:
        parts.append((vp.mass_removed, -1.0))
    m = sum(s * b.mass for b, s in parts)
    cg = sum(s * b.mass * np.asarray(b.cg, float) for b, s in parts) / m
    inertia = sum(_tensor(b, s, cg) for b, s in parts)
    return m, cg, inertia


def corner_positions(vp: VehicleParams) -> np.ndarray:
    """Wheel-centre (x, y) in Fr1 of FL, FR, RL, RR [m]."""
    g = vp.geometry
    xf = g.rear_axle_x + g.wheelbase
    xr = g.rear_axle_x
    return np.array([[xf, g.track_front / 2], [xf, -g.track_front / 2],
                     [xr, g.track_rear / 2], [xr, -g.track_rear / 2]])


def _skew(r: np.ndarray) -> np.ndarray:
    return np.array([[0.0, -r[2], r[1]], [r[2], 0.0, -r[0]], [-r[1], r[0], 0.0]])


def body_mass_matrix(P: np.ndarray, ms: float, inertia: np.ndarray, m_u: np.ndarray) -> np.ndarray:
    """6x6 mass matrix of the sprung body (about its CG) with the carriers' horizontal inertia.

    A carrier at r_i moves with the body in body x and y (P = diag(1, 1, 0)), not in z:
    its acceleration there is P (v' - S(r_i) w' + ...), which adds
    ``mu_i [[P, -P S], [S P, -S P S]]`` to ``[[ms I, 0], [0, I_s]]``.
    """
    proj = np.diag([1.0, 1.0, 0.0])
    M = np.zeros((6, 6))
    M[:3, :3] = ms * np.eye(3)
    M[3:, 3:] = inertia
    for i in range(4):
        Sk = _skew(np.array([P[L.P_HPX + i], P[L.P_HPY + i], P[L.P_RWZ + i]]))
        M[:3, :3] += m_u[i] * proj
        M[:3, 3:] += -m_u[i] * proj @ Sk
        M[3:, :3] += m_u[i] * Sk @ proj
        M[3:, 3:] += -m_u[i] * Sk @ proj @ Sk
    return M


def pack(vehicle: Vehicle) -> np.ndarray:
    """The parameter array ``P`` of :mod:`dil_app.vehicle.layout`."""
    vp = vehicle.params
    tf = vehicle.tire.fields
    P = np.zeros(L.P_SIZE)
    P[L.P_DT] = vp.numerics.dt
    P[L.P_NSUB] = vp.numerics.substeps
    P[L.P_VLOW] = vp.numerics.low_speed
    P[L.P_G] = G

    ms, cg, inertia = sprung_body(vp)
    pos = corner_positions(vp)
    corners = (vp.front_corner, vp.front_corner, vp.rear_corner, vp.rear_corner)
    m_u = np.array([c.wheel_mass + c.carrier_mass for c in corners])
    # the carriers' own yaw inertia turns with the body; their mass enters through M6 below
    inertia = inertia.copy()
    for c in corners:
        inertia[2, 2] += c.wheel_inertia[2] + c.carrier_inertia[2]
    P[L.P_MS] = ms
    P[L.P_MH] = ms + m_u.sum()
    P[L.P_I:L.P_I + 9] = inertia.ravel()
    P[L.P_Z0] = cg[2]

    # static corner loads of the sprung body at design ride height: any split that satisfies
    # the three equilibrium equations holds the body level; take the product split.
    gm = vp.geometry
    f = (cg[0] - gm.rear_axle_x) / gm.wheelbase
    lf = (cg[1] + gm.track_front / 2) / gm.track_front
    lr = (cg[1] + gm.track_rear / 2) / gm.track_rear
    W = ms * G
    w_s = np.array([W * f * lf, W * f * (1 - lf), W * (1 - f) * lr, W * (1 - f) * (1 - lr)])
    cz = tf["VERTICAL_STIFFNESS"]
    r0 = tf["UNLOADED_RADIUS"]
    P[L.P_CZ] = cz
    P[L.P_CT] = vp.tires.vertical_damping
    P[L.P_R0] = r0
    for i, c in enumerate(corners):
        axle = vp.suspension.front if i < 2 else vp.suspension.rear
        left = i % 2 == 0
        P[L.P_HPX + i] = pos[i, 0] - cg[0]
        P[L.P_HPY + i] = pos[i, 1] - cg[1]
        P[L.P_KS + i] = axle.wheel_rate
        P[L.P_CB + i] = axle.damper_bump
        P[L.P_CR + i] = axle.damper_rebound
        P[L.P_F0 + i] = w_s[i]
        P[L.P_MU + i] = m_u[i]
        camber = math.radians(axle.static_camber)
        # tire inclination: + = top toward -y. Negative camber leans the top inward.
        P[L.P_GAMMA0 + i] = -camber if left else camber
        toe = math.radians(axle.static_toe)
        P[L.P_TOE + i] = -toe if left else toe  # toe-in points both wheels toward the centreline
        P[L.P_BUMP + i] = axle.bump_travel
        P[L.P_REB + i] = axle.rebound_travel
        P[L.P_KBS + i] = axle.bump_stop_rate
        P[L.P_H0 + i] = r0 - (w_s[i] + m_u[i] * G) / cz
        P[L.P_RWZ + i] = P[L.P_H0 + i] - cg[2]  # wheel centre below the sprung CG
    P[L.P_M6INV:L.P_M6INV + 36] = np.linalg.inv(body_mass_matrix(P, ms, inertia, m_u)).ravel()

    e = vp.engine
    P[L.P_ENG_N] = len(e.full_throttle)
    # both maps on the full-throttle speed grid
    rpm = np.array([pt[0] for pt in e.full_throttle])
    zx = np.array([pt[0] for pt in e.zero_throttle])
    zy = np.array([pt[1] for pt in e.zero_throttle])
    P[L.P_ENG_RPM:L.P_ENG_RPM + len(rpm)] = rpm
    P[L.P_ENG_FULL:L.P_ENG_FULL + len(rpm)] = [pt[1] for pt in e.full_throttle]
    P[L.P_ENG_ZERO:L.P_ENG_ZERO + len(rpm)] = np.interp(rpm, zx, zy)
    P[L.P_REV_LIMIT] = e.rev_limit / model.RPM
    P[L.P_IDLE] = e.idle_speed / model.RPM
    P[L.P_J_E] = e.inertia + vp.clutch.inertia_in
    P[L.P_CL_MAX] = vp.clutch.max_torque
    gb = vp.gearbox
    P[L.P_NGEARS] = len(gb.ratios)
    P[L.P_GEAR_RATIO + 1:L.P_GEAR_RATIO + 1 + len(gb.ratios)] = gb.ratios
    P[L.P_J_GBIN] = vp.clutch.inertia_out + gb.inertia_in
    P[L.P_J_GBOUT] = gb.inertia_out
    P[L.P_SHIFT_TIME] = gb.shift_time

    fd = vp.final_drive
    awd = not isinstance(vp.coupling, NoCoupling)
    P[L.P_IF] = fd.ratio_front
    P[L.P_IR] = fd.ratio_rear
    P[L.P_J_FDIN_R] = fd.inertia_in
    P[L.P_J_FDOUT_R] = fd.inertia_out
    P[L.P_J_FDIN_F] = fd.inertia_in if awd else 0.0
    P[L.P_J_FDOUT_F] = fd.inertia_out if awd else 0.0
    br = vp.differentials
    P[L.P_LSD_F] = (br.bias_ratio_front - 1) / (br.bias_ratio_front + 1)
    P[L.P_LSD_R] = (br.bias_ratio_rear - 1) / (br.bias_ratio_rear + 1)

    cp = vp.coupling
    P[L.P_CPL_TYPE] = type(cp).code
    if isinstance(cp, HaldexCoupling):
        # tau = n mu R A Pc, Pc [MPa] = Cc dn^e / Kc with dn [rpm] -> tau = k Cc dw |dw|^(e-1)
        e = PRESSURE_LAWS[cp.pressure_law]
        P[L.P_HX_K] = (cp.clutch_faces * cp.friction * cp.effective_radius * cp.piston_area * 1e6
                       / cp.Kc * model.RPM**e)
        P[L.P_HX_LAW] = e
        P[L.P_HX_CAP] = cp.torque_cap
        P[L.P_HX_CMAX] = cp.max_stiffness
        P[L.P_HX_LAG] = cp.hydraulic_lag
    if isinstance(cp, ViscousCoupling):
        P[L.P_VC_NPTS] = len(cp.curve)
        P[L.P_VC_X:L.P_VC_X + len(cp.curve)] = [pt[0] for pt in cp.curve]
        P[L.P_VC_T:L.P_VC_T + len(cp.curve)] = [pt[1] for pt in cp.curve]
        P[L.P_VC_SLOPE] = cp.drag
    if awd:
        P[L.P_J_CIN] = cp.inertia_in
        P[L.P_J_COUT] = cp.inertia_out
    P[L.P_JW_F] = vp.front_corner.spin_inertia
    P[L.P_JW_R] = vp.rear_corner.spin_inertia

    b = vp.brakes
    p_full = b.pedal_force_max * b.pedal_ratio / b.master_cylinder_area / 1e6  # [MPa]
    P[L.P_PB_F] = p_full * b.front_bias
    P[L.P_PB_R] = p_full * (1 - b.front_bias)
    P[L.P_KB_F] = b.torque_per_pressure_front
    P[L.P_KB_R] = b.torque_per_pressure_rear

    s = vp.steering
    P[L.P_STEER_RATIO] = s.overall_ratio
    P[L.P_STEER_MAX] = math.radians(s.max_angle)
    P[L.P_ACKERMANN] = s.ackermann
    P[L.P_WHEELBASE] = gm.wheelbase
    P[L.P_TRACK_F] = gm.track_front

    a = vp.aero
    P[L.P_CDA] = a.drag_area
    P[L.P_CLA] = a.lift_area
    P[L.P_RHO] = a.air_density
    P[L.P_CP_X:L.P_CP_Z + 1] = np.asarray(a.center_of_pressure) - cg
    return P


@dataclass
class Car:
    """A vehicle ready to simulate: its packed parameters and tire arrays."""

    vehicle: Vehicle
    P: np.ndarray
    T: np.ndarray

    @classmethod
    def from_vehicle(cls, vehicle: Vehicle) -> Car:
        """Pack ``vehicle``'s parameters and tire arrays into a :class:`Car`."""
        return cls(vehicle=vehicle, P=pack(vehicle), T=np.array(vehicle.tire.array, dtype=float))

    @property
    def dt(self) -> float:
        """Model time step [s]."""
        return float(self.P[L.P_DT])

    def initial_state(self, speed: float = 0.0, gear: int = 0, x: float = 0.0, y: float = 0.0,
                      yaw: float = 0.0) -> np.ndarray:
        """State at design ride height, rolling straight at ``speed`` [m/s] in ``gear``."""
        P = self.P
        S = np.zeros(L.S_SIZE)
        S[L.S_X] = x
        S[L.S_Y] = y
        S[L.S_PSI] = yaw
        S[L.S_Z] = P[L.P_Z0]
        S[L.S_U] = speed
        for i in range(4):
            S[L.S_HW + i] = P[L.P_H0 + i]
        fz = (P[L.P_R0] - P[L.P_H0]) * P[L.P_CZ]
        re = model.rolling_radius(self.T, fz)
        w_wheel = speed / re
        S[L.S_WT] = w_wheel * P[L.P_IR]
        S[L.S_WC] = w_wheel * P[L.P_IF]
        gear = int(min(max(gear, 0), P[L.P_NGEARS]))
        S[L.S_GEAR] = S[L.S_GEAR_TARGET] = gear
        w_e = P[L.P_IDLE]
        if gear > 0:
            w_e = max(w_e, P[L.P_GEAR_RATIO + gear] * S[L.S_WT])
        S[L.S_WE] = w_e
        return S

    def inputs(self, n: int, mu: float = 0.8) -> np.ndarray:
        """``n`` rows of driver inputs, all zero but the road friction ``mu`` under each tire."""
        U = np.zeros((n, L.U_SIZE))
        U[:, L.U_MU:L.U_MU + 4] = mu
        return U

    def run(self, S: np.ndarray, U: np.ndarray, every: int = 1) -> np.ndarray:
        """Run the rows of ``U`` from state ``S`` (updated in place); outputs every ``every`` steps.

        Raises SimulationError naming the step and the first non-finite state quantity;
        the outputs recorded until then are attached to the error as ``.outputs``.
        """
        n = U.shape[0]
        out = np.zeros((n // every, L.O_SIZE))
        start = int(S[L.S_STEP])
        U = np.ascontiguousarray(U, dtype=float)
        bad_in = ~np.isfinite(U)
        if bad_in.any():  # run up to the bad row, keep what it recorded, then name the input
            row, col = np.argwhere(bad_in)[0]
            done = model.run(S, U[:row], self.P, self.T, out, every) if row else 0
            if done == row:
                err = SimulationError(start + row + 1, (start + row + 1) * self.dt,
                                      f"input {L.INPUTS.names()[col].lower()}")
                err.outputs = out[: row // every]
                raise err
        else:
            done = model.run(S, U, self.P, self.T, out, every)
        if done < n:
            names = L.STATE.names()
            bad = [names[k] for k in range(S.size) if not np.isfinite(S[k])]
            what = ", ".join(bad[:4]) + (f" and {len(bad) - 4} more" if len(bad) > 4 else "")
            err = SimulationError(start + done + 1, (start + done + 1) * self.dt, what or "state")
            err.outputs = out[: done // every]
            raise err
        return out
