"""The straight-and-arc fitter on shapes with known answers, and the centreline of a cone map."""

from __future__ import annotations

import math

import numpy as np
import pytest

from dil_app.track.course import Course, Segment
from dil_app.track.fit import FitError, centreline_from_cones, fit_arcs, order_cones


def sampled(course, ds=1.0):
    s = np.arange(0.0, course.length, ds)
    x, y, _ = course.pose(s)
    return np.column_stack([x, y])


def test_a_circle_of_points_is_one_arc_of_its_radius():
    t = np.linspace(0.0, 2 * np.pi, 120, endpoint=False)
    pts = np.column_stack([12.5 * np.sin(t), 12.5 - 12.5 * np.cos(t)])  # from the origin, heading +x, to the left
    fit = fit_arcs(pts, closed=True, tolerance=0.05)
    assert len(fit.segments) == 1
    (arc,) = fit.segments
    assert arc.kind == "turn_left"
    assert arc.radius == pytest.approx(12.5, abs=0.05)
    assert arc.angle == pytest.approx(360.0, abs=0.5)
    assert fit.max_deviation <= 0.05
    assert fit.start[:2] == pytest.approx((0.0, 0.0), abs=0.05)
    # the other way round: a right turn
    fit = fit_arcs(pts * [1, -1], closed=True, tolerance=0.05)
    assert [s.kind for s in fit.segments] == ["turn_right"] and fit.segments[0].radius == pytest.approx(12.5, abs=0.05)


def test_a_straight_and_a_hairpin_come_back_as_such():
    truth = Course([Segment("straight", 40.0), Segment("turn_right", math.pi * 8.0, 8.0, 180.0),
                    Segment("straight", 30.0)], cone_spacing=0.0)
    pts = sampled(truth)
    pts = np.vstack([pts, truth.pose(truth.length)[:2]])  # to the very end
    fit = fit_arcs(pts, closed=False, tolerance=0.10)
    assert [s.kind for s in fit.segments] == ["straight", "turn_right", "straight"]
    st1, arc, st2 = fit.segments
    assert st1.length == pytest.approx(40.0, abs=0.1)
    assert arc.radius == pytest.approx(8.0, abs=0.05) and arc.angle == pytest.approx(180.0, abs=0.5)
    assert st2.length == pytest.approx(30.0, abs=0.1)
    assert fit.max_deviation <= 0.10


def test_a_closed_stadium_with_noise_holds_the_tolerance_and_closes():
    truth = Course([Segment("straight", 50.0), Segment("turn_left", math.pi * 10, 10.0, 180.0),
                    Segment("straight", 50.0), Segment("turn_left", math.pi * 10, 10.0, 180.0)],
                   closed=True, cone_spacing=0.0)
    pts = sampled(truth) + np.random.default_rng(1).normal(0.0, 0.01, (int(math.ceil(truth.length)), 2))
    fit = fit_arcs(pts, closed=True, tolerance=0.10)
    assert [s.kind for s in fit.segments] == ["straight", "turn_left", "straight", "turn_left"]
    assert [s.radius for s in fit.segments if s.radius] == pytest.approx([10.0, 10.0], abs=0.05)
    assert fit.max_deviation <= 0.10
    # the chain closes: a course built from it is accepted as closed
    segs = [Segment(s.kind, s.length, s.radius, s.angle) for s in fit.segments]
    c = Course(segs, closed=True, start_pose=fit.start, cone_spacing=0.0)
    _, d = c.project(pts[:, 0], pts[:, 1])
    assert np.abs(d).max() <= 0.10 + 1e-6


def test_a_tolerance_below_the_noise_is_refused():
    t = np.linspace(0.0, np.pi, 40)
    pts = np.column_stack([20 * np.sin(t), 20 - 20 * np.cos(t)])
    pts += np.random.default_rng(0).normal(0.0, 0.3, pts.shape)  # GPS-like scatter
    with pytest.raises(FitError, match="tolerance 0.01"):
        fit_arcs(pts, closed=False, tolerance=0.01, merge=False)
    with pytest.raises(FitError, match="at least 4"):
        fit_arcs(pts[:3], closed=False)


def test_cones_are_ordered_along_the_course_and_the_centreline_lies_between_them():
    # an oval's cones given shuffled: 2 m either side of a stadium
    truth = Course([Segment("straight", 30.0), Segment("turn_left", math.pi * 9, 9.0, 180.0),
                    Segment("straight", 30.0), Segment("turn_left", math.pi * 9, 9.0, 180.0)],
                   closed=True, cone_spacing=0.0)
    s = np.arange(0.0, truth.length, 4.0)
    x, y, h = truth.pose(s)
    left = np.column_stack([x - 2.0 * np.sin(h), y + 2.0 * np.cos(h)])
    right = np.column_stack([x + 2.0 * np.sin(h), y - 2.0 * np.cos(h)])
    rng = np.random.default_rng(3)
    shuffled = left[rng.permutation(len(left))]
    order = order_cones(shuffled, np.array([0.0, 0.0]), np.array([1.0, 0.0]))
    back = shuffled[order]
    assert np.allclose(back[0], left[0])
    assert np.allclose(back, left)  # the oval's order, forward
    pts, lc, _ = centreline_from_cones(left, right, True, 1.0)
    _, d = truth.project(pts[:, 0], pts[:, 1])
    assert np.abs(d).max() < 0.10  # the midpoints are the centreline, to the smoothing's ~0.1 m
    # the Catmull-Rom side runs within 0.1 m of the true edge; chords between the 4 m spaced
    # cones of the 7 m inner edge would cut it by 4^2 / (8 x 7) = 0.29 m
    _, dl = truth.project(lc[:, 0], lc[:, 1])
    assert np.abs(dl - 2.0).max() < 0.10


@pytest.mark.parametrize("closed", [False, True])
def test_the_chains_jacobian_is_the_derivative_of_its_residuals(closed):
    """The fitter's exact Jacobian (rigid moves of the later poses) against central differences,
    on a chain far from fitted: noisy points, straights among the arcs, an open chain's points
    beyond its ends."""
    from dil_app.track.fit import _Chain, arc_length

    rng = np.random.default_rng(0)
    segs = [Segment("straight", 40.0), Segment("turn_right", math.pi * 8.0, 8.0, 180.0), Segment("straight", 30.0)]
    if closed:
        segs = [Segment("straight", 50.0), Segment("turn_left", math.pi * 10, 10.0, 180.0),
                Segment("straight", 50.0), Segment("turn_left", math.pi * 10, 10.0, 180.0)]
    truth = Course(segs, closed=closed, cone_spacing=0.0)
    pts = sampled(truth) + rng.normal(0.0, 0.3, (int(math.ceil(truth.length)), 2))
    u = arc_length(np.vstack([pts, pts[:1]]) if closed else pts)[:len(pts)]
    chain = _Chain(pts, u, closed, 2 * math.pi if closed else 0.0)
    m = 15
    straight = np.zeros(m, bool)
    straight[[2, 7]] = True
    owner = np.minimum((u / u[-1] * m).astype(int), m - 1)
    L = truth.length / m * (1.0 + rng.normal(0.0, 0.05, m))
    p = np.concatenate([[pts[0, 0] + 0.5, pts[0, 1] - 0.3, 0.05], L, rng.normal(0.0, 0.05, m)[~straight]])
    r, J = chain.jacobian(p, straight, owner, compact=False)
    np.testing.assert_array_equal(r, chain.residuals(p, straight, owner)[0])
    h = 1e-6
    E = np.eye(len(p)) * h
    fd = (chain.residuals(p + E, straight, owner) - chain.residuals(p - E, straight, owner)).T / (2 * h)
    assert np.abs(J).max() > 100.0  # the lever arms of the start pose and the early segments
    scale = np.abs(fd).max(axis=0)  # each parameter's largest derivative
    assert np.all(scale > 0.0)  # every parameter moves some residual
    err = np.abs(J - fd) / scale
    assert err.max() < 1e-5, f"parameter {np.unravel_index(err.argmax(), err.shape)[1]}: {err.max():.2e}"
    # the compact form leaves out rows that are zero in r and J alike, and only those
    rc, Jc = chain.jacobian(p, straight, owner)
    zero = (r == 0.0) & np.all(J == 0.0, axis=1)
    assert 0 < len(r) - len(rc) == np.count_nonzero(zero)
    np.testing.assert_array_equal(Jc, J[~zero])
    np.testing.assert_array_equal(rc, r[~zero])
