"""Pacejka Magic Formula 5.2 (PAC2002, as in ADAMS / MF-Tyre 5.2) steady-state tyre.

The hot functions are numba ``@njit`` and take the parameter array ``P`` built by
:func:`dil_app.config.tir.load_tir` (float64, ``TIR_FIELDS`` order) plus scalars.

Conventions (ISO 8855 / TNO ISO-W, the axes ADAMS ``.tir`` files are fitted in)
------------------------------------------------------------------------------
* wheel frame: x forward (wheel heading projected on the ground), y left, z up.
* longitudinal slip ``kappa = -(Vx - Omega*Re)/|Vx|``: positive when driving,
  gives positive Fx; -1 is a locked wheel.
* slip angle ``alpha``: ``tan(alpha) = Vsy/|Vx|`` with Vsy the lateral sliding
  velocity of the contact point in the wheel frame.  With the usual negative
  PKY1 a positive alpha gives a negative Fy (the force opposes sliding), and
  the returned Ky = dFy/dalpha is negative.  Files with PDY1 < 0 (and PKY1 < 0)
  give the same pure-slip Fy: By = Ky/(Cy*Dy) absorbs the sign.
* inclination ``gamma`` [rad]: rotation about the wheel x axis (top leaning
  toward -y is positive).
* Mz about +z; a positive alpha gives Mz = -t*Fy > 0 (t > 0 behind the contact
  centre), i.e. the moment turns the wheel toward its velocity.
* My (rolling resistance) opposes rolling: negative for Vx > 0.  Its sign is
  blended linearly over |Vx| < VXLOW so it does not chatter at standstill.

TYRESIDE: the file describes one (left or right) tyre.  We do NOT mirror: one
fit is used for all four wheels, as the thesis did with its single D2692 fit.

Road friction ``mu_road``
-------------------------
``mu_road`` (thesis 4.3.0.5: 0.8 on the course, 0.7 on the margins) multiplies
the friction scaling factors: wherever PAC2002 uses LMUX or LMUY, we use
``LMUX*mu_road`` and ``LMUY*mu_road``.  That is: the peak factors mux, muy; the
vertical shifts SVx, SVy (which are defined as friction-proportional); the
residual-torque peak Dr; the trail and residual-torque stiffness ratios
``LKY/LMUY`` in Bt and Br; and (through muy) the kappa-induced SVyk.  The slip
stiffnesses Kx, Ky are NOT scaled, so on a low-mu road the peak moves to smaller
slip, as a real tyre does.

Equations (PAC2002 / MF-Tyre 5.2; Fz0' = FNOMIN*LFZO, dfz = (Fz-Fz0')/Fz0')
-------------------------------------------------------------------------
MF(B,C,D,E,x) = D sin(C atan(Bx - E(Bx - atan Bx)))
pure Fx0: SHx=(PHX1+PHX2 dfz)LHX, mux=(PDX1+PDX2 dfz)(1-PDX3 gx^2)LMUX,
          Ex=(PEX1+PEX2 dfz+PEX3 dfz^2)(1-PEX4 sgn kx)LEX <= 1,
          Kx=Fz(PKX1+PKX2 dfz)exp(PKX3 dfz)LKX, Bx=Kx/(Cx Dx), SVx=Fz(PVX1+PVX2 dfz)LVX LMUX
pure Fy0: SHy=(PHY1+PHY2 dfz)LHY+PHY3 gy, muy=(PDY1+PDY2 dfz)(1-PDY3 gy^2)LMUY,
          Ey=(PEY1+PEY2 dfz)(1-(PEY3+PEY4 gy)sgn ay)LEY <= 1,
          Ky=PKY1 Fz0' sin(2 atan(Fz/(PKY2 Fz0')))(1-PKY3|gy|)LKY, By=Ky/(Cy Dy),
          SVy=Fz((PVY1+PVY2 dfz)LVY+(PVY3+PVY4 dfz)gy)LMUY
combined: Fx = Gxa Fx0, Gxa = cos(Cxa atan(Bxa a_s - Exa(...)))/same at SHxa,
          Bxa = RBX1 cos(atan(RBX2 kappa))LXAL, Cxa=RCX1, Exa=REX1+REX2 dfz, a_s=alpha+RHX1;
          Fy = Gyk Fy0 + SVyk, Byk = RBY1 cos(atan(RBY2(alpha-RBY3)))LYKA, Cyk=RCY1,
          Eyk=REY1+REY2 dfz, k_s=kappa+RHY1+RHY2 dfz,
          SVyk = muy Fz(RVY1+RVY2 dfz+RVY3 gamma)cos(atan(RVY4 alpha)) sin(RVY5 atan(RVY6 kappa))LVYKA
Mz:       t = Dt cos(Ct atan(Bt at_eq - Et(Bt at_eq - atan(Bt at_eq)))) cos(alpha),
          Mzr = Dr cos(atan(Br ar_eq)) cos(alpha), s = R0(SSZ1+SSZ2 Fy/Fz0'+(SSZ3+SSZ4 dfz)gamma)LS,
          Mz = -t (Fy - SVyk) + Mzr + s Fx,
          a_eq = atan(sqrt(tan^2 a + (Kx/Ky)^2 kappa^2)) sgn a  (a = alpha+SHt or alpha+SHf)
My:       -sgn(Vx) R0 Fz (QSY1 + QSY2 Fx/Fz0 + QSY3|Vx/LONGVL| + QSY4 (Vx/LONGVL)^4) LMY
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from dil_app.vehicle.tire_params import TireParams

# isort: off
# the .tir coefficients' slots in T: one commented line each in indices.py (layout.TIRE)
from dil_app.vehicle.indices import (
    I_BREFF, I_DREFF, I_FNOMIN, I_FREFF, I_LCX, I_LCY, I_LEX, I_LEY, I_LFZO, I_LGAX, I_LGAY, I_LGAZ, I_LHX,
    I_LHY, I_LKX, I_LKY, I_LMUX, I_LMUY, I_LMY, I_LONGVL, I_LRES, I_LS, I_LSGAL, I_LSGKP, I_LTR, I_LVX, I_LVY,
    I_LVYKA, I_LXAL, I_LYKA, I_PCX1, I_PCY1, I_PDX1, I_PDX2, I_PDX3, I_PDY1, I_PDY2, I_PDY3, I_PEX1, I_PEX2,
    I_PEX3, I_PEX4, I_PEY1, I_PEY2, I_PEY3, I_PEY4, I_PHX1, I_PHX2, I_PHY1, I_PHY2, I_PHY3, I_PKX1, I_PKX2,
    I_PKX3, I_PKY1, I_PKY2, I_PKY3, I_PTX1, I_PTX2, I_PTX3, I_PTY1, I_PTY2, I_PVX1, I_PVX2, I_PVY1, I_PVY2,
    I_PVY3, I_PVY4, I_QBZ1, I_QBZ2, I_QBZ3, I_QBZ4, I_QBZ5, I_QBZ9, I_QBZ10, I_QCZ1, I_QDZ1, I_QDZ2, I_QDZ3,
    I_QDZ4, I_QDZ6, I_QDZ7, I_QDZ8, I_QDZ9, I_QEZ1, I_QEZ2, I_QEZ3, I_QEZ4, I_QEZ5, I_QHZ1, I_QHZ2, I_QHZ3,
    I_QHZ4, I_QSY1, I_QSY2, I_QSY3, I_QSY4, I_RBX1, I_RBX2, I_RBY1, I_RBY2, I_RBY3, I_RCX1, I_RCY1, I_REX1,
    I_REX2, I_REY1, I_REY2, I_RHX1, I_RHY1, I_RHY2, I_RVY1, I_RVY2, I_RVY3, I_RVY4, I_RVY5, I_RVY6, I_SSZ1,
    I_SSZ2, I_SSZ3, I_SSZ4, I_UNLOADED_RADIUS, I_VERTICAL_STIFFNESS, I_VXLOW,
)
# isort: on

__all__ = ["mf_forces", "relaxation_lengths", "rolling_radius", "loaded_radius",
           "peak_friction", "peak_slip", "pure_stiffness",
           "hand_mu_x", "hand_mu_y", "hand_Kx", "hand_Ky", "SIGMA_MIN"]

_EPS = 1e-6          # guards the B = K/(C D) divisions (Pacejka's epsilon)
SIGMA_MIN = 0.02     # [m] floor on relaxation lengths
_TWO_OVER_PI = 2.0 / math.pi

_JIT = dict(cache=True, fastmath=False, error_model="numpy", nogil=True)


@njit(inline="always", **_JIT)
def _sgn(x):
    if x > 0.0:
        return 1.0
    if x < 0.0:
        return -1.0
    return 0.0


@njit(inline="always", **_JIT)
def _sgn_nz(x):
    return 1.0 if x >= 0.0 else -1.0


@njit(inline="always", **_JIT)
def _cos_mf(B, C, E, x):
    """cos(C atan(Bx - E(Bx - atan(Bx)))): the combined-slip weighting kernel."""
    bx = B * x
    return math.cos(C * math.atan(bx - E * (bx - math.atan(bx))))


@njit(**_JIT)
def mf_forces(P, Fz, kappa, alpha, gamma, Vx, mu_road):
    """Combined-slip (Fx, Fy, Mz, My, Kx, Ky) in the ISO-W wheel frame.

    Fz [N] (> 0, else all zeros), kappa [-], alpha [rad], gamma [rad], Vx [m/s]
    (only My uses it), mu_road [-] road friction multiplier.  Kx [N], Ky [N/rad]
    are the pure-slip stiffnesses dFx/dkappa and dFy/dalpha at this load.
    """
    if not (Fz > 0.0):
        return 0.0, 0.0, 0.0, 0.0, 0.0, 0.0

    Fnom = P[I_FNOMIN]
    Fz0 = Fnom * P[I_LFZO]                       # Fz0'
    R0 = P[I_UNLOADED_RADIUS]
    dfz = (Fz - Fz0) / Fz0
    dfz2 = dfz * dfz
    LMUX = P[I_LMUX] * mu_road
    LMUY = P[I_LMUY] * mu_road
    LKY = P[I_LKY]
    ky_over_muy = LKY / (LMUY if LMUY > _EPS else _EPS)

    # ---------------- pure longitudinal slip ----------------
    gx = gamma * P[I_LGAX]
    kx = kappa + (P[I_PHX1] + P[I_PHX2] * dfz) * P[I_LHX]
    Cx = P[I_PCX1] * P[I_LCX]
    mux = (P[I_PDX1] + P[I_PDX2] * dfz) * (1.0 - P[I_PDX3] * gx * gx) * LMUX
    Dx = mux * Fz
    Ex = (P[I_PEX1] + P[I_PEX2] * dfz + P[I_PEX3] * dfz2) * (1.0 - P[I_PEX4] * _sgn(kx)) * P[I_LEX]
    if Ex > 1.0:
        Ex = 1.0
    Kx = Fz * (P[I_PKX1] + P[I_PKX2] * dfz) * math.exp(P[I_PKX3] * dfz) * P[I_LKX]
    Bx = Kx / (Cx * Dx + _EPS * _sgn_nz(Dx))
    SVx = Fz * (P[I_PVX1] + P[I_PVX2] * dfz) * P[I_LVX] * LMUX
    bk = Bx * kx
    Fx0 = Dx * math.sin(Cx * math.atan(bk - Ex * (bk - math.atan(bk)))) + SVx

    # ---------------- pure lateral slip ----------------
    gy = gamma * P[I_LGAY]
    SHy = (P[I_PHY1] + P[I_PHY2] * dfz) * P[I_LHY] + P[I_PHY3] * gy
    ay = alpha + SHy
    Cy = P[I_PCY1] * P[I_LCY]
    muy = (P[I_PDY1] + P[I_PDY2] * dfz) * (1.0 - P[I_PDY3] * gy * gy) * LMUY
    Dy = muy * Fz
    Ey = (P[I_PEY1] + P[I_PEY2] * dfz) * (1.0 - (P[I_PEY3] + P[I_PEY4] * gy) * _sgn(ay)) * P[I_LEY]
    if Ey > 1.0:
        Ey = 1.0
    Ky = (P[I_PKY1] * Fz0 * math.sin(2.0 * math.atan(Fz / (P[I_PKY2] * Fz0)))
          * (1.0 - P[I_PKY3] * abs(gy)) * LKY)
    By = Ky / (Cy * Dy + _EPS * _sgn_nz(Dy))
    SVy = Fz * ((P[I_PVY1] + P[I_PVY2] * dfz) * P[I_LVY] + (P[I_PVY3] + P[I_PVY4] * dfz) * gy) * LMUY
    ba = By * ay
    Fy0 = Dy * math.sin(Cy * math.atan(ba - Ey * (ba - math.atan(ba)))) + SVy

    # ---------------- combined slip: Fx ----------------
    rbx2k = P[I_RBX2] * kappa
    Bxa = P[I_RBX1] / math.sqrt(1.0 + rbx2k * rbx2k) * P[I_LXAL]    # RBX1 cos(atan(RBX2 k))
    Cxa = P[I_RCX1]
    Exa = P[I_REX1] + P[I_REX2] * dfz
    if Exa > 1.0:
        Exa = 1.0
    SHxa = P[I_RHX1]
    Gxa = _cos_mf(Bxa, Cxa, Exa, alpha + SHxa)
    if SHxa != 0.0:
        Gxa /= _cos_mf(Bxa, Cxa, Exa, SHxa)
    Fx = Gxa * Fx0

    # ---------------- combined slip: Fy ----------------
    rby2a = P[I_RBY2] * (alpha - P[I_RBY3])
    Byk = P[I_RBY1] / math.sqrt(1.0 + rby2a * rby2a) * P[I_LYKA]    # RBY1 cos(atan(RBY2(a-RBY3)))
    Cyk = P[I_RCY1]
    Eyk = P[I_REY1] + P[I_REY2] * dfz
    if Eyk > 1.0:
        Eyk = 1.0
    SHyk = P[I_RHY1] + P[I_RHY2] * dfz
    Gyk = _cos_mf(Byk, Cyk, Eyk, kappa + SHyk)
    if SHyk != 0.0:
        Gyk /= _cos_mf(Byk, Cyk, Eyk, SHyk)
    SVyk = 0.0
    rvy1 = P[I_RVY1] + P[I_RVY2] * dfz + P[I_RVY3] * gamma
    if rvy1 != 0.0:
        rvy4a = P[I_RVY4] * alpha
        SVyk = (muy * Fz * rvy1 / math.sqrt(1.0 + rvy4a * rvy4a)
                * math.sin(P[I_RVY5] * math.atan(P[I_RVY6] * kappa)) * P[I_LVYKA])
    Fy = Gyk * Fy0 + SVyk

    # ---------------- aligning moment ----------------
    gz = gamma * P[I_LGAZ]
    ca = math.cos(alpha)
    at = alpha + P[I_QHZ1] + P[I_QHZ2] * dfz + (P[I_QHZ3] + P[I_QHZ4] * dfz) * gz
    Bt = ((P[I_QBZ1] + P[I_QBZ2] * dfz + P[I_QBZ3] * dfz2)
          * (1.0 + P[I_QBZ4] * gz + P[I_QBZ5] * abs(gz)) * ky_over_muy)
    Ct = P[I_QCZ1]
    Dt = (Fz * (P[I_QDZ1] + P[I_QDZ2] * dfz) * (1.0 + P[I_QDZ3] * gz + P[I_QDZ4] * gz * gz)
          * (R0 / Fz0) * P[I_LTR])
    Et = ((P[I_QEZ1] + P[I_QEZ2] * dfz + P[I_QEZ3] * dfz2)
          * (1.0 + (P[I_QEZ4] + P[I_QEZ5] * gz) * _TWO_OVER_PI * math.atan(Bt * Ct * at)))
    if Et > 1.0:
        Et = 1.0
    Kyp = Ky + _EPS * _sgn_nz(Ky)
    kk = Kx / Kyp * kappa
    kk2 = kk * kk
    ta = math.tan(at)
    at_eq = math.atan(math.sqrt(ta * ta + kk2)) * _sgn_nz(at)
    bte = Bt * at_eq
    t = Dt * math.cos(Ct * math.atan(bte - Et * (bte - math.atan(bte)))) * ca

    Mzr = 0.0
    Dr = Fz * ((P[I_QDZ6] + P[I_QDZ7] * dfz) * P[I_LRES] + (P[I_QDZ8] + P[I_QDZ9] * dfz) * gz) * R0 * LMUY
    if Dr != 0.0:
        ar = alpha + SHy + SVy / Kyp
        tr = math.tan(ar)
        ar_eq = math.atan(math.sqrt(tr * tr + kk2)) * _sgn_nz(ar)
        Br = P[I_QBZ9] * ky_over_muy + P[I_QBZ10] * By * Cy
        brar = Br * ar_eq
        Mzr = Dr / math.sqrt(1.0 + brar * brar) * ca                 # Dr cos(atan(Br ar_eq)) cos(a)
    s = (P[I_SSZ1] + P[I_SSZ2] * (Fy / Fz0) + (P[I_SSZ3] + P[I_SSZ4] * dfz) * gamma) * R0 * P[I_LS]
    Mz = -t * (Fy - SVyk) + Mzr + s * Fx

    # ---------------- rolling resistance ----------------
    vr = Vx / P[I_LONGVL]
    vr2 = vr * vr
    My_mag = (R0 * Fz * (P[I_QSY1] + P[I_QSY2] * Fx / Fnom + P[I_QSY3] * abs(vr) + P[I_QSY4] * vr2 * vr2)
              * P[I_LMY])
    vlow = P[I_VXLOW]
    if vlow > 0.0:
        sv = Vx / vlow
        if sv > 1.0:
            sv = 1.0
        elif sv < -1.0:
            sv = -1.0
    else:
        sv = _sgn(Vx)
    My = -sv * My_mag

    return Fx, Fy, Mz, My, Kx, Ky


@njit(**_JIT)
def relaxation_lengths(P, Fz, gamma):
    """(sigma_kappa, sigma_alpha) [m], PAC2002, each floored at SIGMA_MIN."""
    if not (Fz > 0.0):
        return SIGMA_MIN, SIGMA_MIN
    Fnom = P[I_FNOMIN]
    LFZO = P[I_LFZO]
    Fz0 = Fnom * LFZO
    R0 = P[I_UNLOADED_RADIUS]
    dfz = (Fz - Fz0) / Fz0
    sk = (P[I_PTX1] + P[I_PTX2] * dfz) * math.exp(-P[I_PTX3] * dfz) * (R0 / Fnom) * Fz * P[I_LSGKP]
    gy = gamma * P[I_LGAY]
    pty2 = P[I_PTY2]
    if pty2 != 0.0:
        sa = (P[I_PTY1] * math.sin(2.0 * math.atan(Fz / (pty2 * Fz0))) * (1.0 - P[I_PKY3] * abs(gy))
              * R0 * LFZO * P[I_LSGAL])
    else:
        sa = 0.0
    if not (sk > SIGMA_MIN):
        sk = SIGMA_MIN
    if not (sa > SIGMA_MIN):
        sa = SIGMA_MIN
    return sk, sa


@njit(**_JIT)
def rolling_radius(P, Fz):
    """Effective rolling radius Re [m] (MF-Tyre 5.2 / PAC2002):
    Re = R0 - (Fz0/Cz) (DREFF atan(BREFF Fz/Fz0) + FREFF Fz/Fz0), Fz0 = FNOMIN."""
    R0 = P[I_UNLOADED_RADIUS]
    if not (Fz > 0.0):
        return R0
    Fnom = P[I_FNOMIN]
    rho = Fz / Fnom
    return R0 - (Fnom / P[I_VERTICAL_STIFFNESS]) * (P[I_DREFF] * math.atan(P[I_BREFF] * rho) + P[I_FREFF] * rho)


@njit(**_JIT)
def loaded_radius(P, Fz):
    """Loaded radius R0 - Fz/Cz [m] (linear vertical stiffness)."""
    R0 = P[I_UNLOADED_RADIUS]
    if not (Fz > 0.0):
        return R0
    return R0 - Fz / P[I_VERTICAL_STIFFNESS]


# ----------------------------------------------------------------------------------------
# Python-level helpers (tests, docs).  Not for the real-time loop.
# ----------------------------------------------------------------------------------------

@njit(**_JIT)
def _sweep(P, Fz, kappas, alphas, gamma, mu_road, out_fx, out_fy):
    for i in range(kappas.shape[0]):
        r = mf_forces(P, Fz, kappas[i], alphas[i], gamma, 15.0, mu_road)
        out_fx[i] = r[0]
        out_fy[i] = r[1]


def _array(params) -> np.ndarray:
    if isinstance(params, TireParams):
        return params.array
    return np.ascontiguousarray(params, dtype=np.float64)


def _fields(params):
    if isinstance(params, TireParams):
        return params.fields
    from dil_app.vehicle.tire_params import TIR_FIELDS
    a = np.asarray(params, dtype=np.float64)
    return dict(zip(TIR_FIELDS, a.tolist()))


def _scan_peak(P, Fz, gamma, mu_road, longitudinal: bool, lo: float, hi: float):
    """Max |F|/Fz over slip in [lo, hi] and the slip where it occurs (grid + refine)."""
    best_val, best_x = -1.0, 0.0
    a, b = lo, hi
    for _ in range(3):
        xs = np.linspace(a, b, 2001)
        zeros = np.zeros_like(xs)
        fx = np.empty_like(xs)
        fy = np.empty_like(xs)
        if longitudinal:
            _sweep(P, float(Fz), xs, zeros, float(gamma), float(mu_road), fx, fy)
            f = np.abs(fx)
        else:
            _sweep(P, float(Fz), zeros, xs, float(gamma), float(mu_road), fx, fy)
            f = np.abs(fy)
        k = int(np.argmax(f))
        if f[k] >= best_val:
            best_val, best_x = float(f[k]), float(xs[k])
        step = xs[1] - xs[0]
        a, b = best_x - 2 * step, best_x + 2 * step
    return best_val / Fz, best_x


def peak_friction(params, Fz, gamma=0.0, mu_road=1.0):
    """(mu_x_peak, mu_y_peak): max |Fx|/Fz over kappa in [-1, 1] (alpha = 0) and max
    |Fy|/Fz over alpha in [-0.7, 0.7] rad (kappa = 0), found by scanning mf_forces."""
    P = _array(params)
    mx, _ = _scan_peak(P, Fz, gamma, mu_road, True, -1.0, 1.0)
    my, _ = _scan_peak(P, Fz, gamma, mu_road, False, -0.7, 0.7)
    return mx, my


def peak_slip(params, Fz, gamma=0.0, mu_road=1.0):
    """(kappa_peak, alpha_peak [rad]) on the positive-slip side (driving, positive alpha)."""
    P = _array(params)
    _, kp = _scan_peak(P, Fz, gamma, mu_road, True, 0.0, 1.0)
    _, ap = _scan_peak(P, Fz, gamma, mu_road, False, 0.0, 0.7)
    return kp, ap


def pure_stiffness(params, Fz, gamma=0.0, h=1e-4):
    """(Kx [N/unit slip], Ky [N/rad]) at zero slip by central differences of mf_forces."""
    P = _array(params)
    fxp = mf_forces(P, Fz, h, 0.0, gamma, 15.0, 1.0)[0]
    fxm = mf_forces(P, Fz, -h, 0.0, gamma, 15.0, 1.0)[0]
    fyp = mf_forces(P, Fz, 0.0, h, gamma, 15.0, 1.0)[1]
    fym = mf_forces(P, Fz, 0.0, -h, gamma, 15.0, 1.0)[1]
    return (fxp - fxm) / (2 * h), (fyp - fym) / (2 * h)


def hand_mu_y(params, Fz, gamma=0.0, mu_road=1.0):
    """|Dy|/Fz straight from the coefficients (peak lateral friction without shifts)."""
    f = _fields(params)
    dfz = (Fz - f["FNOMIN"] * f["LFZO"]) / (f["FNOMIN"] * f["LFZO"])
    g = gamma * f["LGAY"]
    return abs((f["PDY1"] + f["PDY2"] * dfz) * (1 - f["PDY3"] * g ** 2)) * f["LMUY"] * mu_road


def hand_mu_x(params, Fz, gamma=0.0, mu_road=1.0):
    """|Dx|/Fz straight from the coefficients."""
    f = _fields(params)
    dfz = (Fz - f["FNOMIN"] * f["LFZO"]) / (f["FNOMIN"] * f["LFZO"])
    g = gamma * f["LGAX"]
    return abs((f["PDX1"] + f["PDX2"] * dfz) * (1 - f["PDX3"] * g ** 2)) * f["LMUX"] * mu_road


def hand_Ky(params, Fz, gamma=0.0):
    """Cornering stiffness dFy/dalpha [N/rad] (signed; negative for the usual PKY1 < 0)."""
    f = _fields(params)
    fz0 = f["FNOMIN"] * f["LFZO"]
    return (f["PKY1"] * fz0 * np.sin(2 * np.arctan(Fz / (f["PKY2"] * fz0)))
            * (1 - f["PKY3"] * abs(gamma * f["LGAY"])) * f["LKY"])


def hand_Kx(params, Fz):
    """Longitudinal slip stiffness dFx/dkappa [N/unit slip]."""
    f = _fields(params)
    fz0 = f["FNOMIN"] * f["LFZO"]
    dfz = (Fz - fz0) / fz0
    return Fz * (f["PKX1"] + f["PKX2"] * dfz) * np.exp(f["PKX3"] * dfz) * f["LKX"]
