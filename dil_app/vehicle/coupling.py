"""Centre-coupling torque models (thesis 3.4, 3.8.1, 3.8.2), selected by the vehicle file.

Speed difference across the coupling: ``dw = w_in - w_out`` [rad/s], input =
gearbox output side (rear drive), output = front final-drive input. Positive
torque flows from the input (rear) to the output (front).

Haldex LSC (3.4). Text extraction garbled equations 3.1-3.2; the reading used
here, chosen to be physically consistent and to give the figures 3.4 states:

    Pc  = Cc * dn^2 / Kc                   [MPa]  (3.1), dn = speed difference in rpm
                                                  (``pressure_law: square``, shipped)
    tau = n_faces * mu_c * R_c * A_s * Pc   [N m]  (3.2), with sign(dn), |tau| <= 300 N m

The annular pump driven by the speed difference delivers a flow proportional to
it; the control valve that sets the "stiffness" Cc acts as an orifice, across
which pressure rises with the square of the flow, hence ``dn^2`` (the "2" the
extraction left above the fraction), and the speed difference in rpm as Haldex
states slip speeds. With Kc = 7.89e5 from Haldex and the estimated clutch
geometry of the vehicle file (8 faces, mu 0.12, R 55 mm, A 2.5e-3 m^2: 132 N m
per MPa), Cc = 5000 MBengt reaches the 300 N m relief cap at 1.98 rad/s
(19 rpm) across the coupling, 0.53 rad/s between the axles through the 3.76
final drive: the commanded maximum is a nearly locked centre, Cc = 1000 passes
140 N m at 3 rad/s, so the controllers' gains of 3.7 (5000 per rad/s of yaw
error) have real authority, and no torque passes at zero speed difference. The
"stiffness" torque/speed-difference ratio therefore grows with slip. The command
reaches the clutch through a first-order hydraulic lag; the lagged stiffness is
the "feedback coupling stiffness" the coupling reports on CAN.

The other reading (``pressure_law: linear``): Pc = Cc * dn / Kc, so that torque / speed
difference is the "stiffness" as 3.4 defines the word ("valves bled hydraulic pressure to
maintain a coupling torque to delta speed ratio called stiffness"); the "2" the extraction
left above eq. 3.1 is then not an exponent of dn. With the same constants Cc = 5000 passes
8.0 N m per rad/s and reaches the 300 N m cap only at 37.5 rad/s across the coupling (10 rad/s
between the axles): the whole command range changes the car, where the square law locks the
centre from ~300 MBengt up. ``dil validate --tornado`` measures both.

Viscous coupling (3.8.1): torque from a curve over |dw| (75 N m at 15 rad/s,
125 N m at 30 rad/s), continued beyond its last point at the drag slope.

None (3.8.2, RWD): no torque.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from dil_app.vehicle import layout as L

NONE, HALDEX, VISCOUS = 0, 1, 2


@njit(cache=True, error_model="numpy")
def haldex_torque(stiffness: float, dw: float, k: float, cap: float, law: float = 2.0) -> tuple[float, float]:
    """Haldex torque [N m] and its slope [N m s/rad] for stiffness [MBengt], dw [rad/s].

    ``law`` 2 (square reading of eq. 3.1): ``k`` = n_faces mu_c R_c A_s 1e6 / Kc (60 / 2 pi)^2 and
    tau = k Cc dw |dw|; ``law`` 1 (linear): ``k`` = ... / Kc (60 / 2 pi) and tau = k Cc dw.
    """
    if law == 1.0:
        t = k * stiffness * dw
        slope = k * stiffness
    else:
        t = k * stiffness * dw * abs(dw)
        slope = 2.0 * k * stiffness * abs(dw)
    if t > cap:
        return cap, 0.0
    if t < -cap:
        return -cap, 0.0
    return t, slope


@njit(cache=True, error_model="numpy")
def viscous_torque(dw: float, P: np.ndarray) -> tuple[float, float]:
    """Viscous-coupling torque [N m] and slope [N m s/rad] from the curve packed in ``P``."""
    a = abs(dw)
    n = int(P[L.P_VC_NPTS])
    x0 = L.P_VC_X
    t0 = L.P_VC_T
    slope = P[L.P_VC_SLOPE]
    if a >= P[x0 + n - 1]:
        t = P[t0 + n - 1] + slope * (a - P[x0 + n - 1])
    else:
        t = 0.0
        for i in range(n - 1):
            xa = P[x0 + i]
            xb = P[x0 + i + 1]
            if a <= xb:
                slope = (P[t0 + i + 1] - P[t0 + i]) / (xb - xa)
                t = P[t0 + i] + slope * (a - xa)
                break
    return math.copysign(t, dw), slope


@njit(cache=True, error_model="numpy")
def coupling_torque(P: np.ndarray, stiffness: float, dw: float) -> tuple[float, float]:
    """Torque [N m] and slope d(torque)/d(dw) [N m s/rad] of whichever coupling the car has."""
    kind = int(P[L.P_CPL_TYPE])
    if kind == HALDEX:
        return haldex_torque(stiffness, dw, P[L.P_HX_K], P[L.P_HX_CAP], P[L.P_HX_LAW])
    if kind == VISCOUS:
        return viscous_torque(dw, P)
    return 0.0, 0.0
