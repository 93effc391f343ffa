"""The balance table of `dil maneuver --balance`: moments by hand, and a steady corner that closes."""

from __future__ import annotations

import math

import numpy as np
import pytest

from dil_app.analysis.balance import balance, format_balance
from dil_app.cli import main
from dil_app.vehicle import layout as L

X = np.array([0.9, 0.9, -0.7, -0.7])  # [m] wheel positions from the CG
Y = np.array([0.6, -0.6, 0.6, -0.6])


def _rows(n: int, ay: float, delta: float, fy, fx, fz, mz=(0.0, 0.0, 0.0, 0.0)) -> np.ndarray:
    R = np.zeros((n, L.OUTPUTS.size))
    R[:, L.O_TIME] = np.arange(n) * 0.01
    R[:, L.O_AY] = ay
    R[:, L.O_SPEED] = 10.0
    R[:, L.O_DELTA:L.O_DELTA + 2] = delta
    R[:, L.O_FY:L.O_FY + 4] = fy
    R[:, L.O_FX:L.O_FX + 4] = fx
    R[:, L.O_FZ:L.O_FZ + 4] = fz
    R[:, L.O_MZ:L.O_MZ + 4] = mz
    return R


def test_moments_by_hand_and_folded_to_the_turn():
    d = 0.2
    fy, fx, fz = (500.0, 1500.0, 400.0, 1400.0), (0.0, 0.0, 200.0, 100.0), (400.0, 1200.0, 500.0, 1300.0)
    b = balance(_rows(20, 12.0, d, fy, fx, fz, (-1.0, -2.0, -3.0, -4.0)), X, Y, 100.0)
    # a steered wheel's side force acts at (x cos d + y sin d); a rear one at x; drive forces at -y
    assert b.m_side[0] == pytest.approx(500 * (0.9 * math.cos(d) + 0.6 * math.sin(d)))
    assert b.m_side[1] == pytest.approx(1500 * (0.9 * math.cos(d) - 0.6 * math.sin(d)))
    assert b.m_side[2] == pytest.approx(400 * -0.7) and b.m_side[3] == pytest.approx(1400 * -0.7)
    assert b.m_drive[2] == pytest.approx(-200 * 0.6) and b.m_drive[3] == pytest.approx(100 * 0.6)
    assert b.m_align == (-1.0, -2.0, -3.0, -4.0) and b.direction == 1
    assert b.use[1] == pytest.approx(1.25) and b.axle_use(True) == pytest.approx(2000 / 1600)
    assert b.total == pytest.approx(sum(b.m_side) + sum(b.m_drive) + sum(b.m_align))
    # the mirror image (a right-hand turn) reads the same once folded: columns by place in the turn
    m = balance(_rows(20, -12.0, -d, [-v for v in (1500.0, 500.0, 1400.0, 400.0)], (0.0, 0.0, 100.0, 200.0),
                      (1200.0, 400.0, 1300.0, 500.0), (2.0, 1.0, 4.0, 3.0)), X, Y, 100.0)
    assert m.direction == -1 and b.direction == 1
    for a, c in ((m.m_side, b.m_side), (m.m_drive, b.m_drive), (m.m_align, b.m_align), (m.fy, b.fy), (m.fz, b.fz)):
        assert a == pytest.approx(c)
    # a lane change turns both ways: each sample is folded to its own turn
    both = np.vstack([_rows(10, 12.0, d, fy, fx, fz),
                      _rows(10, -12.0, -d, (-1500.0, -500.0, -1400.0, -400.0), (0.0, 0.0, 100.0, 200.0),
                            (1200.0, 400.0, 1300.0, 500.0))])
    both[:, L.O_TIME] = np.arange(20) * 0.01
    w = balance(both, X, Y, 100.0)
    assert w.direction == 0 and w.fy == pytest.approx(b.fy) and w.m_side == pytest.approx(b.m_side)
    assert "front inner" in format_balance(w) and "both ways" in format_balance(w)
    with pytest.raises(ValueError, match="no samples"):
        balance(_rows(20, 12.0, d, fy, fx, fz), X, Y, 100.0, 5.0, 6.0)


def test_a_steady_corner_closes_its_yaw_moment_budget(capsys):
    """On the corner exit's steady circle (0.5 s after turn-in to the throttle at 4 s) the yaw
    moments of all tire forces sum to the body's yaw acceleration times its inertia, within a
    few per cent of the side forces' moments: the table accounts for every tire force."""
    assert main(["maneuver", "corner_exit_left", "--no-record", "--balance", "2:4"]) == 0
    out = capsys.readouterr().out
    line = next(x for x in out.splitlines() if x.strip().startswith("axles:"))
    nums = {k: float(v) for k, v in (
        ("front", line.split("side forces front ")[1].split(",")[0]),
        ("sum", line.split("sum ")[1].split(" ")[0]),
        ("iz", line.split("yaw acceleration ")[1].rstrip(")")))}
    assert nums["front"] > 1000.0  # [N m] the front's side forces turn the car
    assert abs(nums["sum"] - nums["iz"]) < 0.05 * nums["front"]
    assert main(["maneuver", "corner_exit_left", "--no-record", "--balance", "x"]) == 2
    assert "--balance: expected T0:T1" in capsys.readouterr().err
