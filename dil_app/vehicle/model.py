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


@njit(cache=True, error_model="numpy")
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


@njit(cache=True, error_model="numpy")
def engine_torque(P: np.ndarray, w_e: float, throttle: float) -> float:
    """Crank torque [N m]: linear interpolation between zero- and full-throttle maps (4.2.1)."""
    n = int(P[L.P_ENG_N])
    rpm = w_e * RPM
    t0 = _interp(P, L.P_ENG_RPM, L.P_ENG_ZERO, n, rpm)
    t1 = _interp(P, L.P_ENG_RPM, L.P_ENG_FULL, n, rpm)
    return t0 + throttle * (t1 - t0)


@njit(cache=True, error_model="numpy")
def wheel_speeds(S: np.ndarray, P: np.ndarray, out: np.ndarray) -> None:
    """Wheel spin speeds [rad/s] from the drivetrain generalised speeds."""
    mf = S[L.S_WC] / P[L.P_IF]
    mr = S[L.S_WT] / P[L.P_IR]
    out[0] = mf + S[L.S_DF]
    out[1] = mf - S[L.S_DF]
    out[2] = mr + S[L.S_DR]
    out[3] = mr - S[L.S_DR]


@njit(cache=True, error_model="numpy")
def drivetrain_masses(P: np.ndarray, gear: int, M: np.ndarray) -> None:
    """Diagonal mass matrix of q = [w_e, w_t, w_c, d_f, d_r] in the given gear (0 = neutral)."""
    jw_f = P[L.P_JW_F]
    jw_r = P[L.P_JW_R]
    i_f = P[L.P_IF]
    i_r = P[L.P_IR]
    M[0] = P[L.P_J_E]
    M[1] = (P[L.P_J_GBOUT] + P[L.P_J_CIN] + P[L.P_J_FDIN_R]
            + (P[L.P_J_FDOUT_R] + 2.0 * jw_r) / (i_r * i_r))
    if gear > 0:
        g = P[L.P_GEAR_RATIO + gear]
        M[1] += P[L.P_J_GBIN] * g * g
    else:  # neutral: the clutch-out and gearbox-in shafts run with the engine
        M[0] += P[L.P_J_GBIN]
    M[2] = P[L.P_J_COUT] + P[L.P_J_FDIN_F] + (P[L.P_J_FDOUT_F] + 2.0 * jw_f) / (i_f * i_f)
    M[3] = 2.0 * jw_f
    M[4] = 2.0 * jw_r


@njit(cache=True, error_model="numpy")
def drivetrain_energy(S: np.ndarray, P: np.ndarray) -> float:
    """Kinetic energy [J] of the rotating drivetrain (engine to wheels)."""
    M = np.empty(5)
    drivetrain_masses(P, int(S[L.S_GEAR]), M)
    q = (S[L.S_WE], S[L.S_WT], S[L.S_WC], S[L.S_DF], S[L.S_DR])
    e = 0.0
    for k in range(5):
        e += 0.5 * M[k] * q[k] * q[k]
    return e


@njit(cache=True, error_model="numpy")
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


@njit(cache=True, error_model="numpy")
def _substep(S, U, P, T, h, O, write, Wk):  # noqa: C901 - one physics step, kept in one piece for speed
    g = P[L.P_G]
    # ---------------------------------------------------------------- orientation
    phi = S[L.S_PHI]
    th = S[L.S_THETA]
    psi = S[L.S_PSI]
    cph = math.cos(phi)
    sph = math.sin(phi)
    cth = math.cos(th)
    sth = math.sin(th)
    cps = math.cos(psi)
    sps = math.sin(psi)
    # R = Rz(psi) Ry(theta) Rx(phi): body -> world
    r00 = cps * cth
    r01 = cps * sth * sph - sps * cph
    r02 = cps * sth * cph + sps * sph
    r10 = sps * cth
    r11 = sps * sth * sph + cps * cph
    r12 = sps * sth * cph - cps * sph
    r20 = -sth
    r21 = cth * sph
    r22 = cth * cph

    u = S[L.S_U]
    v = S[L.S_V]
    w = S[L.S_W]
    p = S[L.S_P]
    q = S[L.S_Q]
    r = S[L.S_R]
    Z = S[L.S_Z]

    # ---------------------------------------------------------------- steering (4.2.7)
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
    steer = (d_fl + P[L.P_TOE + 0], d_fr + P[L.P_TOE + 1], P[L.P_TOE + 2], P[L.P_TOE + 3])

    # ---------------------------------------------------------------- drivetrain speeds
    w_e = S[L.S_WE]
    w_t = S[L.S_WT]
    w_c = S[L.S_WC]
    d_f = S[L.S_DF]
    d_r = S[L.S_DR]
    i_f = P[L.P_IF]
    i_r = P[L.P_IR]
    om0 = w_c / i_f + d_f
    om1 = w_c / i_f - d_f
    om2 = w_t / i_r + d_r
    om3 = w_t / i_r - d_r
    omega = (om0, om1, om2, om3)

    # ---------------------------------------------------------------- corners, phase 1
    # tire and suspension forces from the state; slip states wait for the new wheel speeds
    R0 = P[L.P_R0]
    cz = P[L.P_CZ]
    ct = P[L.P_CT]
    vlow = P[L.P_VLOW]
    Ttire = Wk[0:4]  # wheel torque from the road (explicit part) [N m]
    Cw = Wk[96:100]  # d(road torque)/d(wheel speed), for the implicit wheel update [N m s/rad]
    cf = Wk[100:164].reshape((4, 16))  # per-corner scratch, columns below
    Fbx = 0.0
    Fby = 0.0
    Fbz = 0.0
    Mbx = 0.0
    Mby = 0.0
    Mbz = 0.0
    for i in range(4):
        hx = P[L.P_HPX + i]
        hy = P[L.P_HPY + i]
        # hardpoint: world height and vertical velocity
        z_hp = Z + r20 * hx + r21 * hy
        vhx = u - r * hy
        vhy = v + r * hx
        vhz = w + p * hy - q * hx
        zd_hp = r20 * vhx + r21 * vhy + r22 * vhz
        hw = S[L.S_HW + i]
        hwd = S[L.S_HWD + i]
        # suspension compression (positive = bump) and its force on the body (+z body)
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
        # the carrier slides in the world vertical: the spring and damper push the body up along
        # world z, and the guide carries all horizontal force (no spurious thrust from roll/pitch)
        Fbx += fs * r20
        Fby += fs * r21
        Fbz += fs * r22
        Mbx += hy * fs * r22
        Mby -= hx * fs * r22
        Mbz += fs * (hx * r21 - hy * r20)
        # tire vertical force on flat ground (z = 0)
        pen = R0 - hw
        fz = 0.0
        if pen > 0.0:
            fz = cz * pen - ct * hwd
            if fz < 0.0:
                fz = 0.0
        # contact point (on the ground below the wheel centre) velocity, wheel frame
        rcz = -Z
        vcx = u + q * rcz - r * hy
        vcy = v + r * hx - p * rcz
        vcz = w + p * hy - q * hx
        vwx = r00 * vcx + r01 * vcy + r02 * vcz
        vwy = r10 * vcx + r11 * vcy + r12 * vcz
        head = psi + steer[i]
        ch = math.cos(head)
        sh = math.sin(head)
        vx = ch * vwx + sh * vwy
        vy = -sh * vwx + ch * vwy
        gam = P[L.P_GAMMA0 + i] + phi  # static camber (mirrored left/right) plus body roll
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
        fx, fy, mz, my, kx, ky = mf_forces(T, fz, kap, alp, gam, vx, U[L.U_MU + i])
        vc = math.sqrt(vx * vx + vy * vy)
        wl = 0.0
        # peak forces of the MF at this load (no camber), the most the road can take [N]
        fz0 = T[I_FNOMIN] * T[I_LFZO]
        dfz = (fz - fz0) / fz0
        dx_max = U[L.U_MU + i] * T[I_LMUX] * abs(T[I_PDX1] + T[I_PDX2] * dfz) * fz
        dy_max = U[L.U_MU + i] * T[I_LMUY] * abs(T[I_PDY1] + T[I_PDY2] * dfz) * fz
        if vc < vlow:  # low-speed damping of the carcass spring, fading out at vlow
            wl = 0.5 * (1.0 + math.cos(math.pi * vc / vlow))
            fx -= wl * LOW_SPEED_DAMPING * kx / sig_k * (vx - omega[i] * re)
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
        vr = max(abs(vx), abs(omega[i] * re))
        a = vr * h / sig_k
        fk = h * (1.0 - 0.5 * a) if a < 1e-4 else -math.expm1(-a) * sig_k / vr
        rho = 1.0
        if abs(kap) > 1e-6 and kx > 0.0:
            rho = min(1.0, abs(fx / (kx * kap)))  # secant >= tangent past the peak: stays stable
        Ttire[i] = -hw * fx + my
        # backward-Euler slope: the road torque at the end of the step falls as the wheel
        # speeds up, through the slip state (fk) and the low-speed damper
        Cw[i] = hw * re * kx / sig_k * (rho * fk + wl * LOW_SPEED_DAMPING)
        cf[i, 0] = fx
        cf[i, 1] = fy
        cf[i, 2] = mz
        cf[i, 3] = ch
        cf[i, 4] = sh
        cf[i, 5] = vx
        cf[i, 6] = re
        cf[i, 7] = sig_k
        cf[i, 8] = fk
        cf[i, 9] = a
        cf[i, 14] = sig_k * (2.0 * (1.0 - wl) + wl * min(2.0, dx_max / max(kx, 1.0)))
        cf[i, 10] = hw
        cf[i, 11] = hx
        cf[i, 12] = hy
        cf[i, 13] = rcz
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

    # ---------------------------------------------------------------- gear and shift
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

    # ---------------------------------------------------------------- engine (4.2.1)
    thr = U[L.U_THROTTLE]
    thr = 0.0 if thr < 0.0 else (1.0 if thr > 1.0 else thr)
    if w_e > P[L.P_REV_LIMIT] or S[L.S_SHIFT_T] > 0.0:
        thr = 0.0  # rev limiter / shift cut: fuel off
    te = engine_torque(P, w_e, thr)
    if w_e <= 0.0 and te < 0.0:
        te = 0.0

    # ---------------------------------------------------------------- coupling (3.4, 3.8)
    kind = int(P[L.P_CPL_TYPE])
    if kind == HALDEX:
        cmd = U[L.U_CC_CMD]
        cmax = P[L.P_HX_CMAX]
        cmd = 0.0 if cmd < 0.0 else (cmax if cmd > cmax else cmd)
        S[L.S_CC] += (cmd - S[L.S_CC]) * (1.0 - math.exp(-h / P[L.P_HX_LAG]))
    dw_c = w_t - w_c
    tc, kc = coupling_torque(P, S[L.S_CC], dw_c)

    # ---------------------------------------------------------------- brakes (4.2.8)
    brk = U[L.U_BRAKE]
    brk = 0.0 if brk < 0.0 else (1.0 if brk > 1.0 else brk)
    pb_f = brk * P[L.P_PB_F]
    pb_r = brk * P[L.P_PB_R]
    tb_f = pb_f * P[L.P_KB_F]
    tb_r = pb_r * P[L.P_KB_R]

    # ---------------------------------------------------------------- drivetrain solve
    # (M + h C) dq = h Q + J^T lambda: M diagonal (table 4.3 inertias), C the backward-Euler
    # road-torque slopes (couples each axle's mean and difference speeds), lambda the bounded
    # friction impulses of clutch, LSDs and brakes found by projected Gauss-Seidel.
    M = Wk[4:9]
    drivetrain_masses(P, gear, M)
    qv = Wk[9:14]
    qv[0] = w_e
    qv[1] = w_t
    qv[2] = w_c
    qv[3] = d_f
    qv[4] = d_r
    Q = Wk[14:19]
    Q[0] = te
    Q[1] = -tc + (Ttire[2] + Ttire[3]) / i_r
    Q[2] = tc + (Ttire[0] + Ttire[1]) / i_f
    Q[3] = Ttire[0] - Ttire[1]
    Q[4] = Ttire[2] - Ttire[3]
    A = Wk[224:249].reshape((5, 5))
    Ai = Wk[164:189].reshape((5, 5))
    A[:, :] = 0.0
    for k in range(5):
        A[k, k] = M[k]
    # wheel slopes: C += Cw_i J_i^T J_i with J_FL,FR = (q2: 1/i_f, q3: +-1), J_RL,RR = (q1: 1/i_r, q4: +-1)
    for i in range(4):
        if i < 2:
            ja, jb, ra, sb = 2, 3, 1.0 / i_f, 1.0 if i == 0 else -1.0
        else:
            ja, jb, ra, sb = 1, 4, 1.0 / i_r, 1.0 if i == 2 else -1.0
        c_ = h * Cw[i]
        A[ja, ja] += c_ * ra * ra
        A[jb, jb] += c_
        A[ja, jb] += c_ * ra * sb
        A[jb, ja] += c_ * ra * sb
    # coupling slope between q1 (in) and q2 (out)
    A[1, 1] += h * kc
    A[2, 2] += h * kc
    A[1, 2] -= h * kc
    A[2, 1] -= h * kc
    _inv_spd(A, Ai)
    vn = Wk[19:24]
    for k in range(5):
        s = 0.0
        for j in range(5):
            s += Ai[k, j] * Q[j]
        vn[k] = qv[k] + h * s
    # friction constraints (rows of J): 0 clutch, 1 LSD front, 2 LSD rear, 3-6 brakes
    J = Wk[24:59].reshape((7, 5))
    bound = Wk[59:66]
    lam = Wk[66:73]
    minv = Wk[73:80]
    Wc = Wk[189:224].reshape((7, 5))  # A^-1 J^T
    J[:, :] = 0.0
    bound[:] = 0.0
    lam[:] = 0.0
    cl_cap = P[L.P_CL_MAX] * (1.0 - min(max(U[L.U_CLUTCH], 0.0), 1.0))
    if gear > 0:
        J[0, 0] = 1.0
        J[0, 1] = -gr
        bound[0] = h * cl_cap
    J[1, 3] = 1.0
    J[2, 4] = 1.0
    for i in range(4):
        if i < 2:
            J[3 + i, 2] = 1.0 / i_f
            J[3 + i, 3] = 1.0 if i == 0 else -1.0
            bound[3 + i] = h * tb_f
        else:
            J[3 + i, 1] = 1.0 / i_r
            J[3 + i, 4] = 1.0 if i == 2 else -1.0
            bound[3 + i] = h * tb_r
    for c in range(7):
        s = 0.0
        for k in range(5):
            t_ = 0.0
            for j in range(5):
                t_ += Ai[k, j] * J[c, j]
            Wc[c, k] = t_
            s += J[c, k] * t_
        minv[c] = 1.0 / s if s > 0.0 else 0.0
    lsd_f = P[L.P_LSD_F]
    lsd_r = P[L.P_LSD_R]
    for _ in range(N_PGS_ITER):
        # cam-and-pawl LSD capacity follows the axle input torque (bias ratio, 4.2.2)
        tcl = -lam[0] / h  # clutch torque into the gearbox (positive when driving)
        bound[1] = h * lsd_f * abs(i_f * tc) if kind != NONE else 0.0
        bound[2] = h * lsd_r * abs(i_r * (gr * tcl - tc))
        for c in range(7):
            if bound[c] <= 0.0 and lam[c] == 0.0:
                continue
            rel = 0.0
            for k in range(5):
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
                for k in range(5):
                    vn[k] += Wc[c, k] * dl
    if vn[0] < 0.0:  # the engine does not run backwards
        vn[0] = 0.0
    wn = (vn[2] / i_f + vn[3], vn[2] / i_f - vn[3], vn[1] / i_r + vn[4], vn[1] / i_r - vn[4])
    # energy bookkeeping at mid-step speeds (exact: M dq = h Q_eff + J^T lambda)
    qm = Wk[80:85]
    for k in range(5):
        qm[k] = 0.5 * (qv[k] + vn[k])
    S[L.S_E_ENG] += h * te * qm[0]
    tc_eff = tc + kc * ((vn[1] - vn[2]) - dw_c)  # coupling torque at the end of the step
    S[L.S_E_CPL] += h * tc_eff * (qm[1] - qm[2])
    for c in range(7):
        rel = 0.0
        for k in range(5):
            rel += J[c, k] * qm[k]
        loss = -lam[c] * rel
        if c == 0:
            S[L.S_E_CLUTCH] += loss
        elif c < 3:
            S[L.S_E_LSD] += loss
        else:
            S[L.S_E_BRAKE] += loss
    S[L.S_T_CL] = -lam[0] / h
    S[L.S_WE] = vn[0]
    S[L.S_WT] = vn[1]
    S[L.S_WC] = vn[2]
    S[L.S_DF] = vn[3]
    S[L.S_DR] = vn[4]

    # ---------------------------------------------------------------- corners, phase 2
    # road forces at the new wheel speeds, slip states stepped with them, forces on the body
    for i in range(4):
        dwi = wn[i] - omega[i]
        hw = cf[i, 10]
        fx = cf[i, 0] + Cw[i] * dwi / hw
        fy = cf[i, 1]
        mz = cf[i, 2]
        ch = cf[i, 3]
        sh = cf[i, 4]
        S[L.S_E_TIRE] += h * (Ttire[i] - Cw[i] * dwi) * 0.5 * (wn[i] + omega[i])
        # longitudinal deflection: sigma_k du/dt + |vx| u = -(vx - w re), exact exponential step
        ux_n = S[L.S_UX + i] * math.exp(-cf[i, 9]) - (cf[i, 5] - wn[i] * cf[i, 6]) * cf[i, 8]
        lim = cf[i, 14]
        S[L.S_UX + i] = min(max(ux_n, -lim), lim)
        # tire forces into world horizontal, then body axes, applied at the contact point
        fwx = ch * fx - sh * fy
        fwy = sh * fx + ch * fy
        fbx = r00 * fwx + r10 * fwy
        fby = r01 * fwx + r11 * fwy
        fbz = r02 * fwx + r12 * fwy
        hx = cf[i, 11]
        hy = cf[i, 12]
        rcz = cf[i, 13]
        Fbx += fbx
        Fby += fby
        Fbz += fbz
        Mbx += hy * fbz - rcz * fby + r20 * mz
        Mby += rcz * fbx - hx * fbz + r21 * mz
        Mbz += hx * fby - hy * fbx + r22 * mz
        if write:
            O[L.O_FX + i] = fx

    # ---------------------------------------------------------------- aero (off in 4.2.9)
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

    # ---------------------------------------------------------------- body dynamics
    # Sprung body with the wheel carriers riding along in the ground plane: the carriers'
    # horizontal inertia acts at the corners, through the constant 6x6 mass matrix M6 (pack.py):
    #   M6 [v', w'] = [F - ms w x v - sum mu P c_i,  M - w x I w - sum mu r_i x P c_i],
    #   c_i = w x v + w x (w x r_i), P = drop the vertical (the carriers heave on their own).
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
    acc = Wk[250:256]
    for k in range(6):
        a_ = 0.0
        for j in range(6):
            a_ += Mi[6 * k + j] * rhs[j]
        acc[k] = a_
    udot = acc[0]
    vdot = acc[1]
    wdot = acc[2]
    pdot = acc[3]
    qdot = acc[4]
    rdot = acc[5]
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

    if write:
        O[L.O_STEER_WHEEL] = sw
        O[L.O_THROTTLE] = min(max(U[L.U_THROTTLE], 0.0), 1.0)  # the pedal (the sensor's view)
        O[L.O_BRAKE] = brk
        O[L.O_CLUTCH] = U[L.U_CLUTCH]
        O[L.O_GEAR] = gear
        O[L.O_ENGINE_RPM] = vn[0] * RPM
        O[L.O_ENGINE_TORQUE] = te
        O[L.O_P_BRAKE_F] = pb_f
        O[L.O_P_BRAKE_R] = pb_r
        for c in range(4):
            O[L.O_T_BRAKE + c] = abs(lam[3 + c]) / h
            O[L.O_OMEGA + c] = wn[c]
        O[L.O_CPL_DW] = vn[1] - vn[2]
        O[L.O_CPL_TORQUE] = tc_eff
        O[L.O_CPL_STIFFNESS] = S[L.S_CC]
        O[L.O_CPL_COMMAND] = U[L.U_CC_CMD]
        O[L.O_CLUTCH_TORQUE] = -lam[0] / h
        O[L.O_LSD_TORQUE_F] = lam[1] / h
        O[L.O_LSD_TORQUE_R] = lam[2] / h
        O[L.O_AXLE_TORQUE_F] = i_f * tc_eff
        O[L.O_AXLE_TORQUE_R] = i_r * (-gr * lam[0] / h - tc_eff)


@njit(cache=True, error_model="numpy")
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


WORK_SIZE = 264


@njit(cache=True, error_model="numpy")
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


@njit(cache=True, error_model="numpy")
def finite(S: np.ndarray) -> bool:
    s = 0.0
    for k in range(S.size):
        s += S[k]
    return math.isfinite(s)


@njit(cache=True, error_model="numpy")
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
