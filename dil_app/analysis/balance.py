"""The car's balance at the limit from a run's rows: which axle carries the turn, and why.

Over a window of a maneuver (by default where the lateral acceleration is within 10 % of
its peak), per wheel: load, drive/brake and side force, the side force per unit load (how
much of its grip the tire uses), slip angle and slip ratio; and the yaw moment about the
centre of gravity split by source: each wheel's side force, each wheel's drive/brake force
(a steered wheel's forces resolved into the body frame) and the tires' aligning moments.
Each sample is folded to its own turn (a lane change turns both ways): the columns are the
front and rear wheels inside and outside the turn, and moments count positive when they turn
the car into it (toward oversteer), negative out of it (toward understeer). In a steady corner they sum to about
zero, so an axle that must balance a moment against the turn carries more side force than
its share of the weight: that axle reaches its limit first.

Pure: arrays in, numbers out; the wheel positions come from the caller (``P_HPX``/``P_HPY``
of the packed parameters, relative to the centre of gravity).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from dil_app.vehicle import layout as L  # output column indices only

# columns: the wheels by their place in the turn, sample by sample (a lane change turns both ways)
WHEELS = ("front inner", "front outer", "rear inner", "rear outer")


@dataclass(frozen=True)
class Balance:
    """The car's balance over a window: per-wheel forces and slips and the yaw moments by source."""

    t0: float  # [s] window
    t1: float
    samples: int
    direction: int  # +1 mostly left-hand (ay > 0), -1 mostly right-hand, 0 both alike
    ay: float  # [m/s^2] mean |lateral acceleration|
    speed: float  # [m/s] mean
    beta: float  # [rad] largest |body slip angle|
    fz: tuple[float, ...]  # [N] per wheel (front inner, front outer, rear inner, rear outer), means
    fx: tuple[float, ...]  # [N] wheel frame
    fy: tuple[float, ...]  # [N] wheel frame, folded (+ into the turn)
    use: tuple[float, ...]  # [-] |Fy| / Fz
    alpha: tuple[float, ...]  # [rad] |slip angle|
    kappa: tuple[float, ...]  # [-] slip ratio
    m_side: tuple[float, ...]  # [N m] yaw moment of each wheel's side force, folded
    m_drive: tuple[float, ...]  # [N m] ... of each wheel's drive/brake force
    m_align: tuple[float, ...]  # [N m] ... of each tire's aligning moment
    yaw_acc_moment: float  # [N m] Iz times the mean yaw acceleration, folded (what the sum must give)

    def axle(self, values: tuple[float, ...], front: bool) -> float:
        """Return the sum over the front (``front``) or rear wheels of per-wheel ``values``."""
        return float(values[0] + values[1]) if front else float(values[2] + values[3])

    def axle_use(self, front: bool) -> float:
        """|Fy| / Fz of the axle (its side force over its load)."""
        i = (0, 1) if front else (2, 3)
        return float(sum(abs(self.fy[k]) for k in i) / max(sum(self.fz[k] for k in i), 1e-9))

    @property
    def total(self) -> float:
        """Sum [N m] of every wheel's yaw moments (side, drive/brake and aligning), folded."""
        return float(sum(self.m_side) + sum(self.m_drive) + sum(self.m_align))


def balance(rows: np.ndarray, x: np.ndarray, y: np.ndarray, yaw_inertia: float,
            t0: float | None = None, t1: float | None = None, near_peak: float = 0.9) -> Balance:
    """The balance over ``[t0, t1]`` [s], or (both None) over the samples whose |ay| is within
    ``near_peak`` of its peak. ``x``, ``y`` [m]: the wheels' contact points relative to the
    centre of gravity (FL FR RL RR); ``yaw_inertia`` [kg m^2] for the closing term."""
    t = rows[:, L.O_TIME]
    ay = rows[:, L.O_AY]
    if t0 is None and t1 is None:
        sel = np.abs(ay) >= near_peak * np.abs(ay).max()
    else:
        sel = np.ones(len(t), bool)
        if t0 is not None:
            sel &= t >= t0
        if t1 is not None:
            sel &= t <= t1
    if not sel.any():
        raise ValueError("the window holds no samples")
    R = rows[sel]
    s = np.where(R[:, L.O_AY] >= 0.0, 1.0, -1.0)[:, None]  # fold each sample to its own turn
    d = R[:, L.O_DELTA:L.O_DELTA + 4]
    fx = R[:, L.O_FX:L.O_FX + 4]
    fy = R[:, L.O_FY:L.O_FY + 4]
    fz = R[:, L.O_FZ:L.O_FZ + 4]
    c, sn = np.cos(d), np.sin(d)
    # body-frame force of each part: side force fy -> (-fy sin d, fy cos d); drive fx -> (fx cos d, fx sin d)
    m_side = s * fy * (x * c + y * sn)
    m_drive = s * fx * (x * sn - y * c)
    m_align = s * R[:, L.O_MZ:L.O_MZ + 4]
    # columns by place in the turn: in a left-hand turn (ay > 0) the left wheels are inside
    left = s[:, 0] > 0
    order = np.where(left[:, None], np.array([0, 1, 2, 3]), np.array([1, 0, 3, 2]))
    place = lambda a: np.take_along_axis(a, order, axis=1).mean(0)
    tt = R[:, L.O_TIME]
    # yaw acceleration at each sample (from the whole run, so a window with gaps is fine), folded
    ydot = np.gradient(rows[:, L.O_YAW_RATE], t)[sel] if len(t) > 1 else np.zeros(len(R))
    yaw_acc = float((s[:, 0] * ydot).mean())
    share = float(left.mean())
    tup = lambda a: tuple(float(v) for v in a)
    return Balance(
        t0=float(tt[0]), t1=float(tt[-1]), samples=int(sel.sum()),
        direction=1 if share > 0.75 else -1 if share < 0.25 else 0,
        ay=float(np.abs(R[:, L.O_AY]).mean()), speed=float(R[:, L.O_SPEED].mean()),
        beta=float(np.abs(R[:, L.O_BETA]).max()),
        fz=tup(place(fz)), fx=tup(place(fx)), fy=tup(place(s * fy)),
        use=tup(place(np.abs(fy) / np.maximum(fz, 1.0))),
        alpha=tup(place(np.abs(R[:, L.O_ALPHA:L.O_ALPHA + 4]))), kappa=tup(place(R[:, L.O_KAPPA:L.O_KAPPA + 4])),
        m_side=tup(place(m_side)), m_drive=tup(place(m_drive)), m_align=tup(place(m_align)),
        yaw_acc_moment=float(yaw_inertia * yaw_acc))


def format_balance(b: Balance) -> str:
    """Return a :class:`Balance` as a text table: per-wheel rows, then the axles' figures."""
    turn = {1: "left-hand", -1: "right-hand", 0: "both ways"}[b.direction]
    head = " ".join(f"{w:>12s}" for w in WHEELS)
    rows = [("load Fz [N]", b.fz, "{:12.0f}"), ("drive Fx [N]", b.fx, "{:12.0f}"),
            ("side Fy [N]", b.fy, "{:12.0f}"), ("|Fy| / Fz", b.use, "{:12.2f}"),
            ("|alpha| [deg]", tuple(math.degrees(a) for a in b.alpha), "{:12.1f}"),
            ("kappa", b.kappa, "{:12.3f}"), ("M side [N m]", b.m_side, "{:12.0f}"),
            ("M drive [N m]", b.m_drive, "{:12.0f}"), ("M align [N m]", b.m_align, "{:12.0f}")]
    title = (f"balance over {b.t0:.2f}-{b.t1:.2f} s ({b.samples} samples, {turn}): |ay| {b.ay:.2f} m/s^2, "
             f"{b.speed * 3.6:.1f} km/h, peak |beta| {b.beta:.3f} rad; moments + into the turn")
    out = [title, f"  {'':14s}{head}"]
    out += [f"  {name:14s}" + " ".join(fmt.format(v) for v in vals) for name, vals, fmt in rows]
    f_side, r_side = b.axle(b.m_side, True), b.axle(b.m_side, False)
    out.append(f"  axles: |Fy|/Fz front {b.axle_use(True):.2f}, rear {b.axle_use(False):.2f}; "
               f"yaw moments [N m]: side forces front {f_side:+.0f}, rear {r_side:+.0f}; "
               f"drive forces front {b.axle(b.m_drive, True):+.0f}, rear {b.axle(b.m_drive, False):+.0f}; "
               f"aligning {sum(b.m_align):+.0f}; sum {b.total:+.0f} (Iz x yaw acceleration {b.yaw_acc_moment:+.0f})")
    return "\n".join(out)
