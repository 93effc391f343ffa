"""The full-vehicle model: one compiled step of (state, driver inputs, coupling command, params).

Degrees of freedom (ISO 8855: x forward, y left, z up)
-----------------------------------------------------
* sprung body (sprung mass + driver trim load): world position X, Y, Z of its CG,
  Euler angles roll phi, pitch theta, yaw psi (Z-Y-X), body-frame velocities
  u, v, w and rates p, q, r: six freedoms;
* four wheel carriers sliding along the body z axis (thesis 4.2.6, "tz = 1"):
  wheel-centre height and vertical speed; spring and asymmetric damper as wheel
  rates, bump and rebound stops; the spring cannot pull (a wheel can lift);
* tires: vertical spring-damper on flat ground; MF 5.2 forces from transient slip
  states (longitudinal and lateral carcass deflections with the relaxation
  lengths of the .tir, MF-Tyre's first-order model), low-speed damping below
  ``numerics.low_speed`` so the car stands still without creep or chatter;
* drivetrain as five generalised speeds q = [w_e, w_t, w_c, d_f, d_r]: engine
  (+ clutch in), gearbox output (= coupling in = rear final-drive in), coupling
  out (= front final-drive in), and the half speed differences of each axle.
  Wheel speeds: w_FL,FR = w_c / i_f +- d_f, w_RL,RR = w_t / i_r +- d_r.
  With this choice the mass matrix is diagonal (table 4.3 inertias reflected
  through the ratios). The clutch, the two cam-and-pawl LSDs and the four brakes
  are friction elements solved as velocity-level constraints with bounded
  impulses (projected Gauss-Seidel), which gives exact stick/slip, locked wheels
  and a locked clutch at any step size. The coupling torque is a smooth
  function of its speed difference (``vehicle.coupling``).

Load transfer is not a formula: tire forces act on the body at the contact
points (roll centre at the ground, as the sliding-pillar kinematics imply), the
body rolls and pitches on the springs, and the tire loads follow from the
wheel-carrier dynamics.

Integration: semi-implicit (symplectic) Euler at ``numerics.dt`` with
``numerics.substeps`` sub-steps; tire deflections use the exact exponential
update of their linear ODE, so short relaxation times at speed stay stable.
Every quantity is counted time: no clock is read.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from dil_app.vehicle import layout as L
from dil_app.vehicle.coupling import HALDEX, NONE, coupling_torque
from dil_app.vehicle.indices import I_FNOMIN, I_LFZO, I_LMUX, I_LMUY, I_PDX1, I_PDX2, I_PDY1, I_PDY2
from dil_app.vehicle.tire import mf_forces, relaxation_lengths, rolling_radius

RPM = 60.0 / (2.0 * math.pi)
N_PGS_ITER = 8
# [s] time constant of the tire's low-speed damper (damping = stiffness * this): estimated as
# ~0.8 of critical damping of the standstill carcass spring (Kx / sigma ~ 0.5 MN/m) carrying a
# quarter of the car, so a hard stop or a slide ends without rebound
LOW_SPEED_DAMPING = 0.02
NQ = L.Q_SIZE  # drivetrain generalised speeds q = [w_e, w_t, w_c, d_f, d_r] (the Q_ layout)
NF = L.F_SIZE  # friction constraints: clutch, two LSDs, four brakes (the F_ layout)
WORK_SIZE = L.W_SIZE  # floats of scratch a step needs (the W_ layout)

_JIT = {"cache": True, "error_model": "numpy"}
# The parts of a sub-step: numba inlines them into _substep (in its IR, before LLVM), so the split
# costs no calls and leaves every floating-point operation as it was. _substep itself compiles
# without numba's runtime (_nrt=False, as numba's own allocation-free helpers do): it allocates
# nothing, and without it every array a part takes would be reference-counted on each call (atomic
# increments in the corner loops, ~10 % of a step); a part that allocated would fail to compile.
_PART = {"inline": "always", **_JIT}


@njit(**_JIT)
def _interp(P: np.ndarray, x0: int, y0: int, n: int, x: float) -> float:
    """Linear interpolation in a packed table, held constant outside its range."""
    if x <= P[x0]:
        return P[y0]
    for i in range(n - 1):
        xb = P[x0 + i + 1]
        if x <= xb:
            xa = P[x0 + i]
            return P[y0 + i] + (P[y0 + i + 1] - P[y0 + i]) * (x - xa) / (xb - xa)
    return P[y0 + n - 1]


@njit(**_JIT)
def engine_torque(P: np.ndarray, w_e: float, throttle: float) -> float:
    """Crank torque [N m]: linear interpolation between zero- and full-throttle maps (4.2.1)."""
    n = int(P[L.P_ENG_N])
    rpm = w_e * RPM
    t0 = _interp(P, L.P_ENG_RPM, L.P_ENG_ZERO, n, rpm)
    t1 = _interp(P, L.P_ENG_RPM, L.P_ENG_FULL, n, rpm)
    return t0 + throttle * (t1 - t0)


@njit(**_JIT)
def wheel_speeds(S: np.ndarray, P: np.ndarray, out: np.ndarray) -> None:
    """Wheel spin speeds [rad/s] from the drivetrain generalised speeds."""
    mf = S[L.S_WC] / P[L.P_IF]
    mr = S[L.S_WT] / P[L.P_IR]
    out[0] = mf + S[L.S_DF]
    out[1] = mf - S[L.S_DF]
    out[2] = mr + S[L.S_DR]
    out[3] = mr - S[L.S_DR]


@njit(**_JIT)
def drivetrain_masses(P: np.ndarray, gear: int, M: np.ndarray) -> None:
    """Diagonal mass matrix of q = [w_e, w_t, w_c, d_f, d_r] in the given gear (0 = neutral)."""
    jw_f = P[L.P_JW_F]
    jw_r = P[L.P_JW_R]
    i_f = P[L.P_IF]
    i_r = P[L.P_IR]
    M[L.Q_WE] = P[L.P_J_E]
    M[L.Q_WT] = (P[L.P_J_GBOUT] + P[L.P_J_CIN] + P[L.P_J_FDIN_R]
                 + (P[L.P_J_FDOUT_R] + 2.0 * jw_r) / (i_r * i_r))
    if gear > 0:
        g = P[L.P_GEAR_RATIO + gear]
        M[L.Q_WT] += P[L.P_J_GBIN] * g * g
    else:  # neutral: the clutch-out and gearbox-in shafts run with the engine
        M[L.Q_WE] += P[L.P_J_GBIN]
    M[L.Q_WC] = P[L.P_J_COUT] + P[L.P_J_FDIN_F] + (P[L.P_J_FDOUT_F] + 2.0 * jw_f) / (i_f * i_f)
    M[L.Q_DF] = 2.0 * jw_f
    M[L.Q_DR] = 2.0 * jw_r


@njit(**_JIT)
def drivetrain_energy(S: np.ndarray, P: np.ndarray) -> float:
    """Kinetic energy [J] of the rotating drivetrain (engine to wheels)."""
    M = np.empty(NQ)
    drivetrain_masses(P, int(S[L.S_GEAR]), M)
    q = (S[L.S_WE], S[L.S_WT], S[L.S_WC], S[L.S_DF], S[L.S_DR])
    e = 0.0
    for k in range(NQ):
        e += 0.5 * M[k] * q[k] * q[k]
    return e


@njit(**_JIT)
def _inv_spd(A: np.ndarray, Ai: np.ndarray) -> None:
    """Inverse of a small symmetric positive-definite matrix (Gauss-Jordan, no pivoting)."""
    n = A.shape[0]
    for i in range(n):
        for j in range(n):
            Ai[i, j] = 1.0 if i == j else 0.0
    for c in range(n):
        d = 1.0 / A[c, c]
        for j in range(n):
            A[c, j] *= d
            Ai[c, j] *= d
        for r_ in range(n):
            if r_ != c:
                f = A[r_, c]
                if f != 0.0:
                    for j in range(n):
                        A[r_, j] -= f * A[c, j]
                        Ai[r_, j] -= f * Ai[c, j]


# ================================================================================ scratch views

@njit(**_PART)
def _vec(Wk, start, n):
    """The n floats of the scratch block at ``start`` (a W_ offset)."""
    return Wk[start:start + n]


@njit(**_PART)
def _mat(Wk, start, rows, cols):
    """The scratch block at ``start`` (a W_ offset) as a rows x cols matrix."""
    return Wk[start:start + rows * cols].reshape((rows, cols))


@njit(**_PART)
def _wheels(w_t, w_c, d_f, d_r, i_f, i_r):
    """Wheel spin speeds FL, FR, RL, RR [rad/s] from the drivetrain speeds."""
    return (w_c / i_f + d_f, w_c / i_f - d_f, w_t / i_r + d_r, w_t / i_r - d_r)


# ================================================================================ body pose, steering

@njit(**_PART)
def _orientation(S):
    """Body -> world rotation R = Rz(psi) Ry(theta) Rx(phi), row-major, and (cos, sin) of roll and pitch."""
    phi = S[L.S_PHI]
    th = S[L.S_THETA]
    psi = S[L.S_PSI]
    cph = math.cos(phi)
    sph = math.sin(phi)
    cth = math.cos(th)
    sth = math.sin(th)
    cps = math.cos(psi)
    sps = math.sin(psi)
    r00 = cps * cth
    r01 = cps * sth * sph - sps * cph
    r02 = cps * sth * cph + sps * sph
    r10 = sps * cth
    r11 = sps * sth * sph + cps * cph
    r12 = sps * sth * cph - cps * sph
    r20 = -sth
    r21 = cth * sph
    r22 = cth * cph
    return (r00, r01, r02, r10, r11, r12, r20, r21, r22), (cph, sph, cth, sth)


@njit(**_PART)
def _steering(U, P):
    """Steering-wheel angle held at its stop, and the road-wheel angles FL FR RL RR with
    Ackermann and toe (4.2.7)."""
    smax = P[L.P_STEER_MAX]
    sw = U[L.U_STEER]
    if sw > smax:
        sw = smax
    elif sw < -smax:
        sw = -smax
    delta = sw / P[L.P_STEER_RATIO]
    d_fl = delta
    d_fr = delta
    ack = P[L.P_ACKERMANN]
    if ack > 0.0 and abs(delta) > 1e-6:
        wb = P[L.P_WHEELBASE]
        tf = P[L.P_TRACK_F]
        rt = wb / math.tan(abs(delta))  # turn radius of the axle centre
        inner = math.atan(wb / (rt - 0.5 * tf))
        outer = math.atan(wb / (rt + 0.5 * tf))
        sg = 1.0 if delta > 0.0 else -1.0
        if delta > 0.0:  # left turn: FL inside
            d_fl = delta + ack * (sg * inner - delta)
            d_fr = delta + ack * (sg * outer - delta)
        else:
            d_fr = delta + ack * (sg * inner - delta)
            d_fl = delta + ack * (sg * outer - delta)
    return sw, (d_fl + P[L.P_TOE + 0], d_fr + P[L.P_TOE + 1], P[L.P_TOE + 2], P[L.P_TOE + 3])


# ================================================================================ corners

@njit(**_PART)
def _suspension(P, i, Z, R, vel, hx, hy, hw, hwd):
    """Compression of corner i [m] (positive = bump) and the force of its spring, stops and
    damper on the body [N] (the spring cannot pull: the wheel lifts)."""
    _, _, _, _, _, _, r20, r21, r22 = R
    u, v, w, p, q, r = vel
    # hardpoint: world height and vertical velocity
    z_hp = Z + r20 * hx + r21 * hy
    vhx = u - r * hy
    vhy = v + r * hx
    vhz = w + p * hy - q * hx
    zd_hp = r20 * vhx + r21 * vhy + r22 * vhz
    comp = (hw - P[L.P_H0 + i]) - (z_hp - P[L.P_Z0])
    compd = hwd - zd_hp
    fs = P[L.P_F0 + i] + P[L.P_KS + i] * comp
    if fs < 0.0:
        fs = 0.0  # a coil spring does not pull: the wheel lifts
    if comp > P[L.P_BUMP + i]:
        fs += P[L.P_KBS + i] * (comp - P[L.P_BUMP + i])
    elif comp < -P[L.P_REB + i]:
        fs += P[L.P_KBS + i] * (comp + P[L.P_REB + i])
    if compd > 0.0:
        fs += P[L.P_CB + i] * compd
    else:
        fs += P[L.P_CR + i] * compd
    return fs, comp


@njit(**_PART)
def _tire_load(P, hw, hwd):
    """Tire vertical force [N] on flat ground (z = 0): spring and damper, never pulling."""
    pen = P[L.P_R0] - hw
    fz = 0.0
    if pen > 0.0:
        fz = P[L.P_CZ] * pen - P[L.P_CT] * hwd
        if fz < 0.0:
            fz = 0.0
    return fz


@njit(**_PART)
def _contact(Z, R, vel, hx, hy, head):
    """Velocity of the contact point (on the ground below the wheel centre) along and across the
    wheel heading [m/s], cos and sin of the heading, and the contact point's body z [m]."""
    r00, r01, r02, r10, r11, r12, _, _, _ = R
    u, v, w, p, q, r = vel
    rcz = -Z
    vcx = u + q * rcz - r * hy
    vcy = v + r * hx - p * rcz
    vcz = w + p * hy - q * hx
    vwx = r00 * vcx + r01 * vcy + r02 * vcz
    vwy = r10 * vcx + r11 * vcy + r12 * vcz
    ch = math.cos(head)
    sh = math.sin(head)
    vx = ch * vwx + sh * vwy
    vy = -sh * vwx + ch * vwy
    return vx, vy, ch, sh, rcz


@njit(**_PART)
def _tire(S, U, P, T, h, i, fz, gam, vx, vy, hw, omega_i, Ttire, Cw, cf):
    """Tire forces of corner i from its slip states, the lateral slip state stepped, and what the
    implicit wheel update and phase 2 need: the road torque ``Ttire[i]`` and its slope ``Cw[i]``
    and the corner's row of ``cf`` (CF_ columns). Returns (fy, mz, kappa, alpha) for the outputs."""
    vlow = P[L.P_VLOW]
    mu_road = U[L.U_MU + i]
    sig_k, sig_a = relaxation_lengths(T, fz, gam)
    ux = S[L.S_UX + i]
    uy = S[L.S_UY + i]
    kap = ux / sig_k
    if kap > 1.5:
        kap = 1.5
    elif kap < -1.5:
        kap = -1.5
    sa = uy / sig_a  # steady state: sin of the slip angle (relaxed with the contact speed)
    alp = math.asin(1.0 if sa > 1.0 else (-1.0 if sa < -1.0 else sa))
    re = rolling_radius(T, fz)
    fx, fy, mz, my, kx, ky = mf_forces(T, fz, kap, alp, gam, vx, mu_road)
    vc = math.sqrt(vx * vx + vy * vy)
    wl = 0.0
    # peak forces of the MF at this load (no camber), the most the road can take [N]
    fz0 = T[I_FNOMIN] * T[I_LFZO]
    dfz = (fz - fz0) / fz0
    dx_max = mu_road * T[I_LMUX] * abs(T[I_PDX1] + T[I_PDX2] * dfz) * fz
    dy_max = mu_road * T[I_LMUY] * abs(T[I_PDY1] + T[I_PDY2] * dfz) * fz
    if vc < vlow:  # low-speed damping of the carcass spring, fading out at vlow
        wl = 0.5 * (1.0 + math.cos(math.pi * vc / vlow))
        fx -= wl * LOW_SPEED_DAMPING * kx / sig_k * (vx - omega_i * re)
        fy += wl * LOW_SPEED_DAMPING * ky / sig_a * vy  # ky < 0: opposes vy
        # at rest the tire is a spring that sticks up to the friction force, then slides
        fx = min(max(fx, -dx_max), dx_max)
        fy = min(max(fy, -dy_max), dy_max)
    # lateral slip state: sigma_a dv/dt + |V| v = vy with the contact speed |V| (MF-Tyre's
    # first-order model uses |vx|; |V| keeps a sideways slide from winding the state up)
    a = vc * h / sig_a
    fa = h * (1.0 - 0.5 * a) if a < 1e-4 else -math.expm1(-a) * sig_a / vc
    uy_n = uy * math.exp(-a) + vy * fa
    lim = sig_a * (1.0 - wl + wl * min(1.0, dy_max / max(abs(ky), 1.0)))
    S[L.S_UY + i] = min(max(uy_n, -lim), lim)
    # longitudinal: relaxed with the faster of road and tread speed, so a spinning or a
    # locked wheel settles at a slip of +-1; its step factor and slope in wheel speed
    vr = max(abs(vx), abs(omega_i * re))
    a = vr * h / sig_k
    fk = h * (1.0 - 0.5 * a) if a < 1e-4 else -math.expm1(-a) * sig_k / vr
    rho = 1.0
    if abs(kap) > 1e-6 and kx > 0.0:
        rho = min(1.0, abs(fx / (kx * kap)))  # secant >= tangent past the peak: stays stable
    Ttire[i] = -hw * fx + my
    # backward-Euler slope: the road torque at the end of the step falls as the wheel
    # speeds up, through the slip state (fk) and the low-speed damper
    Cw[i] = hw * re * kx / sig_k * (rho * fk + wl * LOW_SPEED_DAMPING)
    cf[i, L.CF_FX] = fx
    cf[i, L.CF_FY] = fy
    cf[i, L.CF_MZ] = mz
    cf[i, L.CF_VX] = vx
    cf[i, L.CF_RE] = re
    cf[i, L.CF_FK] = fk
    cf[i, L.CF_A_K] = a
    cf[i, L.CF_UX_LIM] = sig_k * (2.0 * (1.0 - wl) + wl * min(2.0, dx_max / max(kx, 1.0)))
    return fy, mz, kap, alp


@njit(**_PART)
def _corners_phase1(S, U, P, T, h, O, write, R, Z, vel, psi, phi, steer, omega, Ttire, Cw, cf):
    """Suspension and tire forces of the four corners from the state (the slip states wait for the
    new wheel speeds), the carriers' heave stepped. Returns the suspension's force and moment on
    the body (Fx, Fy, Fz, Mx, My, Mz), body axes about the CG."""
    _, _, _, _, _, _, r20, r21, r22 = R
    g = P[L.P_G]
    Fbx = 0.0
    Fby = 0.0
    Fbz = 0.0
    Mbx = 0.0
    Mby = 0.0
    Mbz = 0.0
    for i in range(4):
        hx = P[L.P_HPX + i]
        hy = P[L.P_HPY + i]
        hw = S[L.S_HW + i]
        hwd = S[L.S_HWD + i]
        fs, comp = _suspension(P, i, Z, R, vel, hx, hy, hw, hwd)
        # the carrier slides in the world vertical: the spring and damper push the body up along
        # world z, and the guide carries all horizontal force (no spurious thrust from roll/pitch)
        Fbx += fs * r20
        Fby += fs * r21
        Fbz += fs * r22
        Mbx += hy * fs * r22
        Mby -= hx * fs * r22
        Mbz += fs * (hx * r21 - hy * r20)
        fz = _tire_load(P, hw, hwd)
        vx, vy, ch, sh, rcz = _contact(Z, R, vel, hx, hy, psi + steer[i])
        gam = P[L.P_GAMMA0 + i] + phi  # static camber (mirrored left/right) plus body roll
        fy, mz, kap, alp = _tire(S, U, P, T, h, i, fz, gam, vx, vy, hw, omega[i], Ttire, Cw, cf)
        cf[i, L.CF_COS_HEAD] = ch
        cf[i, L.CF_SIN_HEAD] = sh
        cf[i, L.CF_HW] = hw
        cf[i, L.CF_HX] = hx
        cf[i, L.CF_HY] = hy
        cf[i, L.CF_RCZ] = rcz
        mu_ = P[L.P_MU + i]
        S[L.S_HWD + i] = hwd + h * (fz - fs - mu_ * g) / mu_  # wheel-carrier heave (world z)
        if write:
            O[L.O_DELTA + i] = steer[i]
            O[L.O_FZ + i] = fz
            O[L.O_FY + i] = fy
            O[L.O_MZ + i] = mz
            O[L.O_KAPPA + i] = kap
            O[L.O_ALPHA + i] = alp
            O[L.O_GAMMA + i] = gam
            O[L.O_TRAVEL + i] = comp
            O[L.O_MU_ROAD + i] = U[L.U_MU + i]
    return Fbx, Fby, Fbz, Mbx, Mby, Mbz


@njit(**_PART)
def _corners_phase2(S, h, O, write, R, wn, omega, F, Ttire, Cw, cf):
    """Road forces at the new wheel speeds wn, the longitudinal slip states stepped with them, and
    the tire forces and moments added to the body's ``F`` (returned)."""
    r00, r01, r02, r10, r11, r12, r20, r21, r22 = R
    Fbx, Fby, Fbz, Mbx, Mby, Mbz = F
    for i in range(4):
        dwi = wn[i] - omega[i]
        hw = cf[i, L.CF_HW]
        fx = cf[i, L.CF_FX] + Cw[i] * dwi / hw
        fy = cf[i, L.CF_FY]
        mz = cf[i, L.CF_MZ]
        ch = cf[i, L.CF_COS_HEAD]
        sh = cf[i, L.CF_SIN_HEAD]
        S[L.S_E_TIRE] += h * (Ttire[i] - Cw[i] * dwi) * 0.5 * (wn[i] + omega[i])
        # longitudinal deflection: sigma_k du/dt + |vx| u = -(vx - w re), exact exponential step
        ux_n = (S[L.S_UX + i] * math.exp(-cf[i, L.CF_A_K])
                - (cf[i, L.CF_VX] - wn[i] * cf[i, L.CF_RE]) * cf[i, L.CF_FK])
        lim = cf[i, L.CF_UX_LIM]
        S[L.S_UX + i] = min(max(ux_n, -lim), lim)
        # tire forces into world horizontal, then body axes, applied at the contact point
        fwx = ch * fx - sh * fy
        fwy = sh * fx + ch * fy
        fbx = r00 * fwx + r10 * fwy
        fby = r01 * fwx + r11 * fwy
        fbz = r02 * fwx + r12 * fwy
        hx = cf[i, L.CF_HX]
        hy = cf[i, L.CF_HY]
        rcz = cf[i, L.CF_RCZ]
        Fbx += fbx
        Fby += fby
        Fbz += fbz
        Mbx += hy * fbz - rcz * fby + r20 * mz
        Mby += rcz * fbx - hx * fbz + r21 * mz
        Mbz += hx * fby - hy * fbx + r22 * mz
        if write:
            O[L.O_FX + i] = fx
    return Fbx, Fby, Fbz, Mbx, Mby, Mbz


# ================================================================================ drivetrain

@njit(**_PART)
def _gearbox(S, U, P, h):
    """The gear asked for, the flat shift's neutral time counted down; (engaged gear, its ratio)."""
    req = int(U[L.U_GEAR])
    ng = int(P[L.P_NGEARS])
    if req < 0:
        req = 0
    elif req > ng:
        req = ng
    if req != int(S[L.S_GEAR_TARGET]):
        S[L.S_GEAR_TARGET] = req
        if req == 0 or P[L.P_SHIFT_TIME] <= 0.0:
            S[L.S_GEAR] = req
            S[L.S_SHIFT_T] = 0.0
        else:  # flat shift: ignition cut, neutral while the dogs change over
            S[L.S_GEAR] = 0
            S[L.S_SHIFT_T] = P[L.P_SHIFT_TIME]
    if S[L.S_SHIFT_T] > 0.0:
        S[L.S_SHIFT_T] -= h
        if S[L.S_SHIFT_T] <= 0.0:
            S[L.S_SHIFT_T] = 0.0
            S[L.S_GEAR] = S[L.S_GEAR_TARGET]
    gear = int(S[L.S_GEAR])
    gr = P[L.P_GEAR_RATIO + gear] if gear > 0 else 0.0
    return gear, gr


@njit(**_PART)
def _engine(S, U, P, w_e):
    """Crank torque [N m] at the throttle, with the rev limiter's and the shift's fuel cut (4.2.1)."""
    thr = U[L.U_THROTTLE]
    thr = 0.0 if thr < 0.0 else (1.0 if thr > 1.0 else thr)
    if w_e > P[L.P_REV_LIMIT] or S[L.S_SHIFT_T] > 0.0:
        thr = 0.0  # rev limiter / shift cut: fuel off
    te = engine_torque(P, w_e, thr)
    if w_e <= 0.0 and te < 0.0:
        te = 0.0
    return te


@njit(**_PART)
def _coupling(S, U, P, h, w_t, w_c):
    """Haldex stiffness through its hydraulic lag; (coupling type, speed difference across it,
    its torque and the torque's slope in the speed difference) (3.4, 3.8)."""
    kind = int(P[L.P_CPL_TYPE])
    if kind == HALDEX:
        cmd = U[L.U_CC_CMD]
        cmax = P[L.P_HX_CMAX]
        cmd = 0.0 if cmd < 0.0 else (cmax if cmd > cmax else cmd)
        S[L.S_CC] += (cmd - S[L.S_CC]) * (1.0 - math.exp(-h / P[L.P_HX_LAG]))
    dw_c = w_t - w_c
    tc, kc = coupling_torque(P, S[L.S_CC], dw_c)
    return kind, dw_c, tc, kc


@njit(**_PART)
def _brakes(U, P):
    """Brake pedal 0..1, line pressures front and rear [MPa], brake capacities [N m] (4.2.8)."""
    brk = U[L.U_BRAKE]
    brk = 0.0 if brk < 0.0 else (1.0 if brk > 1.0 else brk)
    pb_f = brk * P[L.P_PB_F]
    pb_r = brk * P[L.P_PB_R]
    tb_f = pb_f * P[L.P_KB_F]
    tb_r = pb_r * P[L.P_KB_R]
    return brk, pb_f, pb_r, tb_f, tb_r


@njit(**_PART)
def _free_speeds(P, h, gear, te, tc, kc, Ttire, Cw, M, qv, Q, A, Ai, vn):
    """The drivetrain's speeds ``vn`` at the end of the step without friction, from ``qv`` and
    (M + h C) dq = h Q: M diagonal (table 4.3 inertias), C the backward-Euler road-torque slopes
    (which couple each axle's mean and difference speeds) and the coupling's; leaves A^-1 in ``Ai``."""
    i_f = P[L.P_IF]
    i_r = P[L.P_IR]
    drivetrain_masses(P, gear, M)
    Q[L.Q_WE] = te
    Q[L.Q_WT] = -tc + (Ttire[2] + Ttire[3]) / i_r
    Q[L.Q_WC] = tc + (Ttire[0] + Ttire[1]) / i_f
    Q[L.Q_DF] = Ttire[0] - Ttire[1]
    Q[L.Q_DR] = Ttire[2] - Ttire[3]
    A[:, :] = 0.0
    for k in range(NQ):
        A[k, k] = M[k]
    # wheel slopes: C += Cw_i J_i^T J_i with J_FL,FR = (WC: 1/i_f, DF: +-1), J_RL,RR = (WT: 1/i_r, DR: +-1)
    for i in range(4):
        if i < 2:
            ja, jb, ra, sb = L.Q_WC, L.Q_DF, 1.0 / i_f, 1.0 if i == 0 else -1.0
        else:
            ja, jb, ra, sb = L.Q_WT, L.Q_DR, 1.0 / i_r, 1.0 if i == 2 else -1.0
        c_ = h * Cw[i]
        A[ja, ja] += c_ * ra * ra
        A[jb, jb] += c_
        A[ja, jb] += c_ * ra * sb
        A[jb, ja] += c_ * ra * sb
    # coupling slope between its input (WT) and output (WC)
    A[L.Q_WT, L.Q_WT] += h * kc
    A[L.Q_WC, L.Q_WC] += h * kc
    A[L.Q_WT, L.Q_WC] -= h * kc
    A[L.Q_WC, L.Q_WT] -= h * kc
    _inv_spd(A, Ai)
    for k in range(NQ):
        s = 0.0
        for j in range(NQ):
            s += Ai[k, j] * Q[j]
        vn[k] = qv[k] + h * s


@njit(**_PART)
def _friction_rows(U, P, h, gear, gr, tb_f, tb_r, Ai, J, bound, lam, minv, Wc):
    """The friction constraints ``J`` (clutch, LSDs, brakes: the F_ rows), the clutch's and brakes'
    impulse bounds, ``Wc`` = A^-1 J^T and each row's inverse effective mass; the impulses zeroed."""
    i_f = P[L.P_IF]
    i_r = P[L.P_IR]
    J[:, :] = 0.0
    bound[:] = 0.0
    lam[:] = 0.0
    cl_cap = P[L.P_CL_MAX] * (1.0 - min(max(U[L.U_CLUTCH], 0.0), 1.0))
    if gear > 0:
        J[L.F_CLUTCH, L.Q_WE] = 1.0
        J[L.F_CLUTCH, L.Q_WT] = -gr
        bound[L.F_CLUTCH] = h * cl_cap
    J[L.F_LSD_F, L.Q_DF] = 1.0
    J[L.F_LSD_R, L.Q_DR] = 1.0
    for i in range(4):
        if i < 2:
            J[L.F_BRAKE + i, L.Q_WC] = 1.0 / i_f
            J[L.F_BRAKE + i, L.Q_DF] = 1.0 if i == 0 else -1.0
            bound[L.F_BRAKE + i] = h * tb_f
        else:
            J[L.F_BRAKE + i, L.Q_WT] = 1.0 / i_r
            J[L.F_BRAKE + i, L.Q_DR] = 1.0 if i == 2 else -1.0
            bound[L.F_BRAKE + i] = h * tb_r
    for c in range(NF):
        s = 0.0
        for k in range(NQ):
            t_ = 0.0
            for j in range(NQ):
                t_ += Ai[k, j] * J[c, j]
            Wc[c, k] = t_
            s += J[c, k] * t_
        minv[c] = 1.0 / s if s > 0.0 else 0.0


@njit(**_PART)
def _friction_impulses(P, h, gr, kind, tc, J, Wc, bound, lam, minv, vn):
    """Projected Gauss-Seidel on the bounded friction impulses ``lam``, moving the speeds ``vn``;
    the LSDs' bounds follow the axle input torques (cam-and-pawl bias ratio, 4.2.2)."""
    i_f = P[L.P_IF]
    i_r = P[L.P_IR]
    lsd_f = P[L.P_LSD_F]
    lsd_r = P[L.P_LSD_R]
    for _ in range(N_PGS_ITER):
        tcl = -lam[L.F_CLUTCH] / h  # clutch torque into the gearbox (positive when driving)
        bound[L.F_LSD_F] = h * lsd_f * abs(i_f * tc) if kind != NONE else 0.0
        bound[L.F_LSD_R] = h * lsd_r * abs(i_r * (gr * tcl - tc))
        for c in range(NF):
            if bound[c] <= 0.0 and lam[c] == 0.0:
                continue
            rel = 0.0
            for k in range(NQ):
                rel += J[c, k] * vn[k]
            old = lam[c]
            new = old - minv[c] * rel
            b = bound[c]
            if new > b:
                new = b
            elif new < -b:
                new = -b
            dl = new - old
            if dl != 0.0:
                lam[c] = new
                for k in range(NQ):
                    vn[k] += Wc[c, k] * dl
    if vn[L.Q_WE] < 0.0:  # the engine does not run backwards
        vn[L.Q_WE] = 0.0


@njit(**_PART)
def _drivetrain_work(S, h, te, tc, kc, dw_c, qv, vn, J, lam, qm):
    """Energy bookkeeping at mid-step speeds ``qm`` (exact: M dq = h Q_eff + J^T lambda); returns
    the coupling torque at the end of the step [N m]."""
    for k in range(NQ):
        qm[k] = 0.5 * (qv[k] + vn[k])
    S[L.S_E_ENG] += h * te * qm[L.Q_WE]
    tc_eff = tc + kc * ((vn[L.Q_WT] - vn[L.Q_WC]) - dw_c)  # coupling torque at the end of the step
    S[L.S_E_CPL] += h * tc_eff * (qm[L.Q_WT] - qm[L.Q_WC])
    for c in range(NF):
        rel = 0.0
        for k in range(NQ):
            rel += J[c, k] * qm[k]
        loss = -lam[c] * rel
        if c == L.F_CLUTCH:
            S[L.S_E_CLUTCH] += loss
        elif c < L.F_BRAKE:
            S[L.S_E_LSD] += loss
        else:
            S[L.S_E_BRAKE] += loss
    return tc_eff


@njit(**_PART)
def _drivetrain(S, U, P, h, Wk, Ttire, Cw, gear, gr, te, kind, dw_c, tc, kc, tb_f, tb_r):
    """One implicit step of the drivetrain speeds q with the clutch, LSDs and brakes as bounded
    friction impulses (their impulses left in W_LAM); S's q updated. Returns the new wheel speeds
    and the coupling torque at the end of the step."""
    M = _vec(Wk, L.W_M, NQ)
    qv = _vec(Wk, L.W_QV, NQ)
    Q = _vec(Wk, L.W_QF, NQ)
    vn = _vec(Wk, L.W_VN, NQ)
    qm = _vec(Wk, L.W_QM, NQ)
    A = _mat(Wk, L.W_A, NQ, NQ)
    Ai = _mat(Wk, L.W_AI, NQ, NQ)
    J = _mat(Wk, L.W_J, NF, NQ)
    Wc = _mat(Wk, L.W_WC, NF, NQ)  # A^-1 J^T
    bound = _vec(Wk, L.W_BOUND, NF)
    lam = _vec(Wk, L.W_LAM, NF)
    minv = _vec(Wk, L.W_MINV, NF)
    qv[L.Q_WE] = S[L.S_WE]
    qv[L.Q_WT] = S[L.S_WT]
    qv[L.Q_WC] = S[L.S_WC]
    qv[L.Q_DF] = S[L.S_DF]
    qv[L.Q_DR] = S[L.S_DR]
    _free_speeds(P, h, gear, te, tc, kc, Ttire, Cw, M, qv, Q, A, Ai, vn)
    _friction_rows(U, P, h, gear, gr, tb_f, tb_r, Ai, J, bound, lam, minv, Wc)
    _friction_impulses(P, h, gr, kind, tc, J, Wc, bound, lam, minv, vn)
    tc_eff = _drivetrain_work(S, h, te, tc, kc, dw_c, qv, vn, J, lam, qm)
    S[L.S_T_CL] = -lam[L.F_CLUTCH] / h
    S[L.S_WE] = vn[L.Q_WE]
    S[L.S_WT] = vn[L.Q_WT]
    S[L.S_WC] = vn[L.Q_WC]
    S[L.S_DF] = vn[L.Q_DF]
    S[L.S_DR] = vn[L.Q_DR]
    wn = _wheels(vn[L.Q_WT], vn[L.Q_WC], vn[L.Q_DF], vn[L.Q_DR], P[L.P_IF], P[L.P_IR])
    return wn, tc_eff


# ================================================================================ aero, body

@njit(**_PART)
def _aero(P, u, F):
    """Drag and lift at the centre of pressure added to the body's ``F`` (off in 4.2.9)."""
    Fbx, Fby, Fbz, Mbx, Mby, Mbz = F
    if P[L.P_CDA] != 0.0 or P[L.P_CLA] != 0.0:
        qdyn = 0.5 * P[L.P_RHO] * u * abs(u)
        fd = -P[L.P_CDA] * qdyn
        fl = -P[L.P_CLA] * abs(qdyn)
        Fbx += fd
        Fbz += fl
        cx = P[L.P_CP_X]
        cy = P[L.P_CP_Y]
        cz_ = P[L.P_CP_Z]
        Mbx += cy * fl
        Mby += cz_ * fd - cx * fl
        Mbz += -cy * fd
    return Fbx, Fby, Fbz, Mbx, Mby, Mbz


@njit(**_PART)
def _body_accelerations(P, F, R, vel, Wk):
    """Accelerations [u', v', w', p', q', r'] of the sprung body under the forces ``F``, with the
    wheel carriers riding along in the ground plane.

    The carriers' horizontal inertia acts at the corners, through the constant 6x6 mass matrix
    M6 (pack.py):
      M6 [v', w'] = [F - ms w x v - sum mu P c_i,  M - w x I w - sum mu r_i x P c_i],
      c_i = w x v + w x (w x r_i), P = drop the vertical (the carriers heave on their own).
    """
    _, _, _, _, _, _, r20, r21, r22 = R
    u, v, w, p, q, r = vel
    Fbx, Fby, Fbz, Mbx, Mby, Mbz = F
    g = P[L.P_G]
    ms = P[L.P_MS]
    Fbx += ms * g * (-r20)  # gravity in body frame: R^T (0, 0, -g)
    Fby += ms * g * (-r21)
    Fbz += ms * g * (-r22)
    Fbx -= ms * (q * w - r * v)
    Fby -= ms * (r * u - p * w)
    Fbz -= ms * (p * v - q * u)
    I = P[L.P_I:L.P_I + 9]
    lx = I[0] * p + I[1] * q + I[2] * r
    ly = I[3] * p + I[4] * q + I[5] * r
    lz = I[6] * p + I[7] * q + I[8] * r
    Mbx -= q * lz - r * ly
    Mby -= r * lx - p * lz
    Mbz -= p * ly - q * lx
    wxv_x = q * w - r * v
    wxv_y = r * u - p * w
    for i in range(4):
        rx = P[L.P_HPX + i]
        ry = P[L.P_HPY + i]
        rz = P[L.P_RWZ + i]
        # w x r_i, then w x (w x r_i); keep the horizontal (body x, y) part
        ax_ = q * rz - r * ry
        ay_ = r * rx - p * rz
        az_ = p * ry - q * rx
        cx_ = wxv_x + q * az_ - r * ay_
        cy_ = wxv_y + r * ax_ - p * az_
        mu_ = P[L.P_MU + i]
        Fbx -= mu_ * cx_
        Fby -= mu_ * cy_
        # r_i x (cx, cy, 0)
        Mbx -= mu_ * (-rz * cy_)
        Mby -= mu_ * (rz * cx_)
        Mbz -= mu_ * (rx * cy_ - ry * cx_)
    Mi = P[L.P_M6INV:L.P_M6INV + 36]
    rhs = (Fbx, Fby, Fbz, Mbx, Mby, Mbz)
    acc = _vec(Wk, L.W_ACC, 6)
    for k in range(6):
        a_ = 0.0
        for j in range(6):
            a_ += Mi[6 * k + j] * rhs[j]
        acc[k] = a_
    return acc[0], acc[1], acc[2], acc[3], acc[4], acc[5]


@njit(**_PART)
def _integrate_body(S, h, R, trig, vel, acc, wn):
    """Semi-implicit Euler: velocities with the accelerations, then the pose, the carriers' heights
    and the wheels' angles with the new velocities."""
    r00, r01, r02, r10, r11, r12, r20, r21, r22 = R
    cph, sph, cth, sth = trig
    u, v, w, p, q, r = vel
    udot, vdot, wdot, pdot, qdot, rdot = acc
    u += h * udot
    v += h * vdot
    w += h * wdot
    p += h * pdot
    q += h * qdot
    r += h * rdot
    S[L.S_U] = u
    S[L.S_V] = v
    S[L.S_W] = w
    S[L.S_P] = p
    S[L.S_Q] = q
    S[L.S_R] = r
    S[L.S_UDOT] = udot
    S[L.S_VDOT] = vdot
    S[L.S_WDOT] = wdot
    S[L.S_PDOT] = pdot
    S[L.S_QDOT] = qdot
    S[L.S_RDOT] = rdot
    # positions with the new velocities (semi-implicit Euler)
    S[L.S_X] += h * (r00 * u + r01 * v + r02 * w)
    S[L.S_Y] += h * (r10 * u + r11 * v + r12 * w)
    S[L.S_Z] += h * (r20 * u + r21 * v + r22 * w)
    S[L.S_PHI] += h * (p + (q * sph + r * cph) * sth / cth)
    S[L.S_THETA] += h * (q * cph - r * sph)
    S[L.S_PSI] += h * (q * sph + r * cph) / cth
    for i in range(4):
        S[L.S_HW + i] += h * S[L.S_HWD + i]
        rot = S[L.S_ROT + i] + h * wn[i]
        S[L.S_ROT + i] = rot - 2.0 * math.pi * math.floor(rot / (2.0 * math.pi))
    S[L.S_TIME] += h


@njit(**_PART)
def _drivetrain_outputs(S, U, P, h, O, Wk, sw, brk, gear, gr, te, pb_f, pb_r, tc_eff, wn):
    """The driver's inputs, engine, brakes, coupling, clutch and LSD outputs of the step."""
    lam = _vec(Wk, L.W_LAM, NF)
    vn = _vec(Wk, L.W_VN, NQ)
    i_f = P[L.P_IF]
    i_r = P[L.P_IR]
    O[L.O_STEER_WHEEL] = sw
    O[L.O_THROTTLE] = min(max(U[L.U_THROTTLE], 0.0), 1.0)  # the pedal (the sensor's view)
    O[L.O_BRAKE] = brk
    O[L.O_CLUTCH] = U[L.U_CLUTCH]
    O[L.O_GEAR] = gear
    O[L.O_ENGINE_RPM] = vn[L.Q_WE] * RPM
    O[L.O_ENGINE_TORQUE] = te
    O[L.O_P_BRAKE_F] = pb_f
    O[L.O_P_BRAKE_R] = pb_r
    for c in range(4):
        O[L.O_T_BRAKE + c] = abs(lam[L.F_BRAKE + c]) / h
        O[L.O_OMEGA + c] = wn[c]
    O[L.O_CPL_DW] = vn[L.Q_WT] - vn[L.Q_WC]
    O[L.O_CPL_TORQUE] = tc_eff
    O[L.O_CPL_STIFFNESS] = S[L.S_CC]
    O[L.O_CPL_COMMAND] = U[L.U_CC_CMD]
    O[L.O_CLUTCH_TORQUE] = -lam[L.F_CLUTCH] / h
    O[L.O_LSD_TORQUE_F] = lam[L.F_LSD_F] / h
    O[L.O_LSD_TORQUE_R] = lam[L.F_LSD_R] / h
    O[L.O_AXLE_TORQUE_F] = i_f * tc_eff
    O[L.O_AXLE_TORQUE_R] = i_r * (-gr * lam[L.F_CLUTCH] / h - tc_eff)


# ================================================================================ the sub-step

@njit(_nrt=False, **_JIT)
def _substep(S, U, P, T, h, O, write, Wk):
    """One sub-step h of the whole car; the outputs written when ``write`` (the last sub-step).

    Corners first from the state (phase 1), then the drivetrain's implicit step with the road
    torques' slopes, then the road forces at the new wheel speeds (phase 2), then the body.
    """
    R, trig = _orientation(S)
    Z = S[L.S_Z]
    vel = (S[L.S_U], S[L.S_V], S[L.S_W], S[L.S_P], S[L.S_Q], S[L.S_R])
    sw, steer = _steering(U, P)
    omega = _wheels(S[L.S_WT], S[L.S_WC], S[L.S_DF], S[L.S_DR], P[L.P_IF], P[L.P_IR])
    Ttire = _vec(Wk, L.W_T_TIRE, 4)
    Cw = _vec(Wk, L.W_C_W, 4)
    cf = _mat(Wk, L.W_CF, 4, L.CF_SIZE)
    F = _corners_phase1(S, U, P, T, h, O, write, R, Z, vel, S[L.S_PSI], S[L.S_PHI], steer, omega,
                        Ttire, Cw, cf)

    gear, gr = _gearbox(S, U, P, h)
    te = _engine(S, U, P, S[L.S_WE])
    kind, dw_c, tc, kc = _coupling(S, U, P, h, S[L.S_WT], S[L.S_WC])
    brk, pb_f, pb_r, tb_f, tb_r = _brakes(U, P)
    wn, tc_eff = _drivetrain(S, U, P, h, Wk, Ttire, Cw, gear, gr, te, kind, dw_c, tc, kc, tb_f, tb_r)

    F = _corners_phase2(S, h, O, write, R, wn, omega, F, Ttire, Cw, cf)
    F = _aero(P, vel[0], F)
    acc = _body_accelerations(P, F, R, vel, Wk)
    _integrate_body(S, h, R, trig, vel, acc, wn)
    if write:
        _drivetrain_outputs(S, U, P, h, O, Wk, sw, brk, gear, gr, te, pb_f, pb_r, tc_eff, wn)


@njit(**_JIT)
def _body_outputs(S: np.ndarray, O: np.ndarray) -> None:
    u = S[L.S_U]
    v = S[L.S_V]
    w = S[L.S_W]
    p = S[L.S_P]
    q = S[L.S_Q]
    r = S[L.S_R]
    O[L.O_TIME] = S[L.S_TIME]
    O[L.O_X] = S[L.S_X]
    O[L.O_Y] = S[L.S_Y]
    O[L.O_Z] = S[L.S_Z]
    O[L.O_ROLL] = S[L.S_PHI]
    O[L.O_PITCH] = S[L.S_THETA]
    O[L.O_YAW] = S[L.S_PSI]
    O[L.O_U] = u
    O[L.O_V] = v
    O[L.O_W] = w
    O[L.O_ROLL_RATE] = p
    O[L.O_PITCH_RATE] = q
    O[L.O_YAW_RATE] = r
    # acceleration of the CG in body axes (what an ideal accelerometer reads, less gravity)
    O[L.O_AX] = S[L.S_UDOT] + q * w - r * v
    O[L.O_AY] = S[L.S_VDOT] + r * u - p * w
    O[L.O_AZ] = S[L.S_WDOT] + p * v - q * u
    O[L.O_YAW_ACC] = S[L.S_RDOT]
    sp2 = u * u + v * v
    O[L.O_SPEED] = math.sqrt(sp2)
    if sp2 > 0.25:
        O[L.O_BETA] = math.atan2(v, u)
        O[L.O_BETA_RATE] = (u * S[L.S_VDOT] - v * S[L.S_UDOT]) / sp2
    else:
        O[L.O_BETA] = 0.0
        O[L.O_BETA_RATE] = 0.0


@njit(**_JIT)
def step(S: np.ndarray, U: np.ndarray, P: np.ndarray, T: np.ndarray, O: np.ndarray,
         Wk: np.ndarray) -> None:
    """Advance the state ``S`` by one model step under inputs ``U``; fill outputs ``O``.

    ``Wk`` is scratch space of ``WORK_SIZE`` floats (allocated once by the caller).
    """
    n = int(P[L.P_NSUB])
    h = P[L.P_DT] / n
    for k in range(n):
        _substep(S, U, P, T, h, O, k == n - 1, Wk)
    _body_outputs(S, O)
    S[L.S_STEP] += 1.0


@njit(**_JIT)
def finite(S: np.ndarray) -> bool:
    """Return whether the state ``S`` is finite: its sum is, so no entry is NaN or inf."""
    s = 0.0
    for k in range(S.size):
        s += S[k]
    return math.isfinite(s)


@njit(**_JIT)
def run(S: np.ndarray, Uall: np.ndarray, P: np.ndarray, T: np.ndarray,
        Oall: np.ndarray, every: int) -> int:
    """Run ``len(Uall)`` steps; write every ``every``-th step's outputs to ``Oall``.

    Returns the number of steps done: fewer than asked when the state became
    non-finite (the caller names the quantity from ``S``).
    """
    O = np.zeros(L.O_SIZE)
    Wk = np.zeros(WORK_SIZE)
    n = Uall.shape[0]
    row = 0
    for k in range(n):
        step(S, Uall[k], P, T, O, Wk)
        if not finite(S):
            return k
        if (k + 1) % every == 0 and row < Oall.shape[0]:
            Oall[row, :] = O
            row += 1
    return n
