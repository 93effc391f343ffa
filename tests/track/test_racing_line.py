"""The minimum-curvature racing line: shapes with known answers, bounds, and the QP solver."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest

from dil_app.track.course import Course, Segment
from dil_app.track.racing_line import (
    Banded,
    _primal_active_set,
    box_qp,
    centre_line,
    min_curvature_line,
    polyline_curvature,
)


def turn(kind: str, radius: float, angle: float) -> Segment:
    return Segment(kind, math.radians(angle) * radius, radius, angle)


def course(*segments: Segment, width: float = 8.0, closed: bool = False) -> Course:
    return Course(list(segments), road_width=width, cone_spacing=0.0, closed=closed)


def test_a_constant_radius_corner_uses_the_full_width_outside_inside_outside():
    c = course(Segment("straight", 80.0), turn("turn_left", 30.0, 90.0), Segment("straight", 80.0))
    line = min_curvature_line(c, margin=1.0, ds=1.0)
    half = 3.0
    assert line.converged
    apex = np.argmin(np.abs(line.s - (80.0 + 15.0 * math.pi / 2)))
    assert line.offset[apex] == pytest.approx(half, abs=0.02)  # the inside (left) at the apex
    entry = (line.s > 30.0) & (line.s < 80.0)
    exit_ = (line.s > 80.0 + 15.0 * math.pi) & (line.s < c.length - 20.0)
    assert np.min(line.offset[entry]) == pytest.approx(-half, abs=0.02)  # the outside before ...
    assert np.min(line.offset[exit_]) == pytest.approx(-half, abs=0.02)  # ... and after
    # straighter than the centreline, and within the road less the margin everywhere
    assert np.max(np.abs(line.curvature)) < 0.85 / 30.0
    assert np.all(np.abs(line.offset) <= half + 1e-12)


def test_a_chicanes_line_is_straighter_than_the_centreline():
    c = course(Segment("straight", 40.0), turn("turn_left", 15.0, 40.0), turn("turn_right", 15.0, 40.0),
               Segment("straight", 40.0), width=6.0)
    line = min_curvature_line(c, margin=0.9, ds=0.5)
    centre = centre_line(c, 0.5)
    assert np.max(np.abs(line.curvature)) < 0.7 * np.max(np.abs(centre.curvature))
    assert np.all(np.abs(line.offset) <= 3.0 - 0.9 + 1e-12)
    assert line.offset[0] == 0.0  # an open course's line starts where the car stands


def test_a_straights_line_is_the_centreline():
    line = min_curvature_line(course(Segment("straight", 120.0)), margin=1.0, ds=1.0)
    assert np.all(line.offset == 0.0)
    assert np.all(line.curvature == 0.0)


def test_a_closed_circles_line_runs_round_its_outer_bound():
    c = course(turn("turn_left", 20.0, 360.0), closed=True)
    line = min_curvature_line(c, margin=1.0, ds=1.0)
    assert np.allclose(line.offset, -3.0, atol=1e-9)  # the largest radius the road allows
    assert np.allclose(line.curvature, 1.0 / 23.0, rtol=1e-3)


def test_the_autocross_line_keeps_its_bounds_and_is_shorter_and_straighter(autocross):
    line = min_curvature_line(autocross, margin=0.9, ds=1.0)
    centre = centre_line(autocross, 1.0)
    assert line.converged
    assert np.all(np.abs(line.offset) <= autocross.road_width / 2 - 0.9 + 1e-12)
    assert line.length < centre.length
    def squared(ln):  # the programme's objective: sum of h kappa^2
        return float(np.sum(ln.curvature[1:-1] ** 2 * 0.5 * (ln.step[1:] + ln.step[:-1])))

    assert squared(line) < 0.8 * squared(centre)


def test_a_margin_that_leaves_no_road_is_refused():
    with pytest.raises(ValueError, match="leaves no road"):
        min_curvature_line(course(Segment("straight", 50.0), width=2.0), margin=1.0)


def test_a_margin_per_station_narrows_the_line_there_only_and_a_constant_one_is_the_scalar_line():
    c = course(Segment("straight", 80.0), turn("turn_left", 30.0, 90.0), Segment("straight", 80.0))
    wide = min_curvature_line(c, margin=1.0, ds=1.0)
    same = min_curvature_line(c, margin=np.full(len(wide.s), 1.0), ds=1.0)
    assert np.array_equal(same.offset, wide.offset)  # the same arithmetic, bit for bit
    apex = np.argmin(np.abs(wide.s - (80.0 + 15.0 * math.pi / 2)))
    margin = np.full(len(wide.s), 1.0)
    margin[apex - 10:apex + 11] = 1.6  # the driver wants 0.6 m more room at the apex
    narrow = min_curvature_line(c, margin=margin, ds=1.0, max_outer=60)
    assert narrow.converged
    assert np.all(np.abs(narrow.offset) <= 4.0 - margin + 1e-12)
    assert narrow.offset[apex] == pytest.approx(4.0 - 1.6, abs=0.02)  # still at its (new) inside bound
    assert abs(narrow.offset[apex]) < abs(wide.offset[apex]) - 0.5
    # started from the wide line, a few linearisations reach a line as good within the new bounds
    warm = min_curvature_line(c, margin=margin, ds=1.0, start=wide.offset)
    assert warm.converged and warm.iterations < narrow.iterations
    assert np.all(np.abs(warm.offset) <= 4.0 - margin + 1e-12)
    assert np.max(np.abs(warm.offset - narrow.offset)) < 0.05


@pytest.mark.parametrize("kwargs, words", [
    ({"margin": np.full(3, 1.0)}, "3 margins for the"),
    ({"margin": 1.0, "start": np.zeros(4)}, "4 start offsets for the"),
    ({"margin": np.array([1.0] * 120 + [3.0] * 1)}, "leaves no road"),
])
def test_margins_or_start_of_the_wrong_length_or_no_road_are_refused(kwargs, words):
    c = course(Segment("straight", 120.0), width=6.0)
    with pytest.raises(ValueError, match=words):
        min_curvature_line(c, ds=1.0, **kwargs)


def test_polyline_curvature_of_a_circle():
    th = np.linspace(0.0, 2 * math.pi, 400, endpoint=False)
    step, k = polyline_curvature(7.0 * np.cos(th), 7.0 * np.sin(th), closed=True)
    assert np.allclose(k, 1.0 / 7.0, rtol=1e-4)
    assert step.sum() == pytest.approx(2 * math.pi * 7.0, rel=1e-4)
    _, k = polyline_curvature(7.0 * np.cos(-th), 7.0 * np.sin(-th), closed=False)
    assert np.allclose(k, -1.0 / 7.0, rtol=1e-4)  # clockwise: negative


def _banded(M: np.ndarray) -> Banded:
    n = len(M)
    H = Banded(n, closed=False)
    i = np.concatenate([np.arange(n), np.arange(n - 1), np.arange(n - 2)])
    j = np.concatenate([np.arange(n), np.arange(1, n), np.arange(2, n)])
    H.add(i, j, M[i, j])
    return H


def _brute_force(M, f, lo, hi):
    """Every pattern of lower / free / upper: the feasible KKT point (the unique minimiser)."""
    n = len(f)
    best, best_val = None, math.inf
    for pattern in itertools.product((-1, 0, 1), repeat=n):
        pat = np.array(pattern)
        x = np.where(pat == -1, lo, np.where(pat == 1, hi, 0.0))
        free = pat == 0
        if free.any():
            x[free] = np.linalg.solve(M[np.ix_(free, free)], -(f + M @ np.where(free, 0.0, x))[free])
        if np.all(x >= lo - 1e-12) and np.all(x <= hi + 1e-12):
            val = 0.5 * x @ M @ x + f @ x
            if val < best_val:
                best, best_val = x, val
    return best


@pytest.mark.parametrize("seed", range(6))
def test_the_box_qp_solvers_find_the_brute_force_minimum(seed):
    rng = np.random.default_rng(seed)
    n = 7
    B = np.zeros((n, n))
    for k in range(3):  # a pentadiagonal SPD matrix, not an M-matrix
        d = rng.normal(size=n - k)
        B += np.diag(d, k)
    M = B @ B.T
    M = np.triu(np.tril(M, 2), -2) + 3.0 * np.eye(n)
    f = rng.normal(0.0, 4.0, n)
    lo, hi = -np.ones(n), np.ones(n)
    lo[seed % n] = hi[seed % n] = 0.25  # one fixed variable
    want = _brute_force(M, f, lo, hi)
    H = _banded(M)
    x, ok = box_qp(H, f, lo, hi)
    assert ok and np.allclose(x, want, atol=1e-9)
    x, ok = _primal_active_set(H, f, lo, hi, np.clip(np.zeros(n), lo, hi), 50)
    assert ok and np.allclose(x, want, atol=1e-9)


@pytest.mark.parametrize("closed", [False, True])
def test_the_curvatures_derivatives_match_finite_differences(closed):
    from dil_app.track.racing_line import _curvature_and_jacobian

    rng = np.random.default_rng(3)
    n = 40
    th = np.linspace(0.0, 2 * math.pi, n, endpoint=False)
    px, py = 10 * np.cos(th) + rng.normal(0, 0.2, n), 6 * np.sin(th) + rng.normal(0, 0.2, n)
    ang = rng.uniform(0, 2 * math.pi, n)
    nx, ny = np.cos(ang), np.sin(ang)
    kappa, jac, idx, _ = _curvature_and_jacobian(px, py, nx, ny, closed)
    eps = 1e-6
    for j, cols in zip(jac, idx):
        for row in (0, 5, len(cols) - 1):
            k = cols[row]
            qx, qy = px.copy(), py.copy()
            qx[k] += eps * nx[k]
            qy[k] += eps * ny[k]
            k2, *_ = _curvature_and_jacobian(qx, qy, nx, ny, closed)
            qx[k] -= 2 * eps * nx[k]
            qy[k] -= 2 * eps * ny[k]
            k1, *_ = _curvature_and_jacobian(qx, qy, nx, ny, closed)
            assert j[row] == pytest.approx((k2[row] - k1[row]) / (2 * eps), rel=1e-5, abs=1e-8)


@pytest.mark.parametrize("n", [9, 40, 301])
def test_the_closed_lines_free_solve_is_the_dense_solve(n):
    """The wrapped pentadiagonal system of a closed line, solved as its band and a rank-4 correction
    for the corners, against numpy's dense solve: every free pattern (all free, the seam's stations
    fixed, random), to round-off."""
    rng = np.random.default_rng(n)
    H = Banded(n, True)
    i = np.arange(n)
    H.add(i, i, rng.uniform(6.0, 8.0, n))
    for k in (1, 2):
        H.add(i, (i + k) % n, rng.uniform(-1.0, 1.0, n))
    patterns = [np.ones(n, bool), rng.uniform(size=n) > 0.3, np.r_[np.zeros(2, bool), np.ones(n - 2, bool)]]
    for free in patterns:
        b = rng.normal(size=int(free.sum()))
        ref = np.linalg.solve(H.dense[np.ix_(free, free)], b)
        assert np.allclose(H.solve_free(free, b), ref, rtol=0.0, atol=1e-12)
