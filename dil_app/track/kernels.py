"""Compiled geometry kernels over a course's flat arrays.

A course is a chain of constant-curvature pieces (straights k = 0, arcs k = +-1/R,
positive to the left, ISO 8855). ``arrs`` is the tuple ``(seg, info)``:

* ``seg``: float64 array (n, 6), one row per segment: ``s0, length, x0, y0, h0, k``
  (start distance along the centreline [m], length [m], start point [m], start
  heading [rad], curvature [1/m]).
* ``info``: float64 array (6,): ``total_length, closed (0/1), road_half_width,
  margin_width, runoff, window``. ``runoff`` [m] is how far the road and its
  margins continue straight beyond the ends of an open course; ``window`` [m] is
  the half-width of the local search around ``s_hint``.

``project_kernel(arrs, x, y, s_hint)`` returns ``(s, d)``: distance along the
centreline of the nearest centreline point and the signed lateral offset of
``(x, y)`` from it (+ left). With ``s_hint >= 0`` (or any finite hint on a closed
course) it searches only ``s_hint +- window``, walking segments from the one
holding the hint (O(1) in the number of segments), and re-centres if the best
point lies on the window's edge, so a hint a few metres stale still converges.
``s_hint = nan`` searches the whole course. Beyond the ends of an open course s
extends below 0 / above the length along the end headings.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

TWO_PI = 2.0 * math.pi

ROAD, MARGIN, OUTSIDE = 0, 1, 2


@njit(cache=True)
def _find_segment(seg, s):
    """Index of the segment holding s (clamped to the first / last)."""
    n = seg.shape[0]
    lo, hi = 0, n - 1
    if s <= seg[0, 0]:
        return 0
    if s >= seg[n - 1, 0]:
        return n - 1
    while lo < hi:  # largest i with s0[i] <= s
        mid = (lo + hi + 1) // 2
        if seg[mid, 0] <= s:
            lo = mid
        else:
            hi = mid - 1
    return lo


@njit(cache=True)
def _seg_pose(seg, i, u):
    """Pose at distance u from the start of segment i (u may fall outside [0, length])."""
    x0 = seg[i, 2]
    y0 = seg[i, 3]
    h0 = seg[i, 4]
    k = seg[i, 5]
    if k == 0.0:
        return x0 + u * math.cos(h0), y0 + u * math.sin(h0), h0
    h = h0 + k * u
    return x0 + (math.sin(h) - math.sin(h0)) / k, y0 - (math.cos(h) - math.cos(h0)) / k, h


@njit(cache=True)
def _wrap_s(info, s):
    if info[1] > 0.5:
        L = info[0]
        s = s % L
        if s < 0.0:
            s += L
    return s


@njit(cache=True)
def pose_kernel(arrs, s):
    """(x, y, heading) of the centreline at distance s [m]."""
    seg, info = arrs
    s = _wrap_s(info, s)
    n = seg.shape[0]
    if s < 0.0:  # before the start of an open course: straight back along the start heading
        return _seg_pose_straight(seg[0, 2], seg[0, 3], seg[0, 4], s)
    if s > info[0]:
        xe, ye, he = _seg_pose(seg, n - 1, seg[n - 1, 1])
        return _seg_pose_straight(xe, ye, he, s - info[0])
    i = _find_segment(seg, s)
    return _seg_pose(seg, i, s - seg[i, 0])


@njit(cache=True)
def _seg_pose_straight(x0, y0, h0, u):
    return x0 + u * math.cos(h0), y0 + u * math.sin(h0), h0


@njit(cache=True)
def curvature_kernel(arrs, s):
    """Return the centreline curvature [1/m] at ``s`` [m] (0 beyond the ends of an open course)."""
    seg, info = arrs
    s = _wrap_s(info, s)
    if s < 0.0 or s > info[0]:
        return 0.0
    return seg[_find_segment(seg, s), 5]


@njit(cache=True)
def _closest_on_piece(x0, y0, h0, k, ua, ub, px, py):
    """Closest point to (px, py) on the piece starting at (x0, y0, h0) with curvature k,
    for u in [ua, ub]. Returns (u, squared distance)."""
    if k == 0.0:
        c = math.cos(h0)
        sn = math.sin(h0)
        u = (px - x0) * c + (py - y0) * sn
        if u < ua:
            u = ua
        elif u > ub:
            u = ub
        dx = px - (x0 + u * c)
        dy = py - (y0 + u * sn)
        return u, dx * dx + dy * dy
    cx = x0 - math.sin(h0) / k
    cy = y0 + math.cos(h0) / k
    sg = 1.0 if k > 0.0 else -1.0
    best_u = ua
    best_d2 = 1e300
    rx = px - cx
    ry = py - cy
    if rx * rx + ry * ry > 1e-18:
        hstar = math.atan2(sg * rx, -sg * ry)  # heading of the circle point nearest p
        dh = (hstar - h0) * sg  # turn needed in the direction of travel
        dh = dh % TWO_PI
        period = TWO_PI / abs(k)
        u = dh / abs(k)
        # candidate interior points u, u +- period (arcs may be up to and over 360 deg)
        while u - period >= ua:
            u -= period
        while u < ua:
            u += period
        if u <= ub:
            xq, yq, _ = _arc_pose(cx, cy, h0, k, u)
            d2 = (px - xq) ** 2 + (py - yq) ** 2
            best_u = u
            best_d2 = d2
    for u in (ua, ub):
        xq, yq, _ = _arc_pose(cx, cy, h0, k, u)
        d2 = (px - xq) ** 2 + (py - yq) ** 2
        if d2 < best_d2:
            best_d2 = d2
            best_u = u
    return best_u, best_d2


@njit(cache=True)
def _arc_pose(cx, cy, h0, k, u):
    h = h0 + k * u
    return cx + math.sin(h) / k, cy - math.cos(h) / k, h


@njit(cache=True)
def _walk(seg, px, py, lo_s, hi_s, i, step, best_s, best_d2):
    """Closest point on the segments from ``i`` on, walking by ``step`` (+1 / -1) while they
    overlap [lo_s, hi_s]; returns the better of that and (best_s, best_d2)."""
    n = seg.shape[0]
    while 0 <= i < n and (seg[i, 0] <= hi_s if step > 0 else seg[i, 0] + seg[i, 1] >= lo_s):
        a = max(lo_s, seg[i, 0]) - seg[i, 0]
        b = min(hi_s, seg[i, 0] + seg[i, 1]) - seg[i, 0]
        if b >= a:
            u, d2 = _closest_on_piece(seg[i, 2], seg[i, 3], seg[i, 4], seg[i, 5], a, b, px, py)
            if d2 < best_d2:
                best_d2 = d2
                best_s = seg[i, 0] + u
        i += step
    return best_s, best_d2


@njit(cache=True)
def _search(seg, info, px, py, lo_s, hi_s, i_start):
    """Best (s, d2) over centreline distances [lo_s, hi_s] (no wrapping here).

    Walks segments outward from i_start; the extrapolations before 0 and after
    the length take part for an open course.
    """
    n = seg.shape[0]
    L = info[0]
    best_s = lo_s
    best_d2 = 1e300
    # forward from i_start, then backward
    best_s, best_d2 = _walk(seg, px, py, lo_s, hi_s, i_start, 1, best_s, best_d2)
    best_s, best_d2 = _walk(seg, px, py, lo_s, hi_s, i_start - 1, -1, best_s, best_d2)
    if info[1] < 0.5:
        if lo_s < 0.0:  # straight extension back from the start
            u, d2 = _closest_on_piece(seg[0, 2], seg[0, 3], seg[0, 4], 0.0, lo_s, min(0.0, hi_s), px, py)
            if d2 < best_d2:
                best_d2 = d2
                best_s = u
        if hi_s > L:
            xe, ye, he = _seg_pose(seg, n - 1, seg[n - 1, 1])
            u, d2 = _closest_on_piece(xe, ye, he, 0.0, max(0.0, lo_s - L), hi_s - L, px, py)
            if d2 < best_d2:
                best_d2 = d2
                best_s = L + u
    return best_s, best_d2


@njit(cache=True)
def _lateral(seg, info, px, py, s):
    x, y, h = pose_kernel((seg, info), s)
    return -(px - x) * math.sin(h) + (py - y) * math.cos(h)


@njit(cache=True)
def project_kernel(arrs, x, y, s_hint):
    """(s, d) of point (x, y): distance along the centreline and lateral offset (+ left)."""
    seg, info = arrs
    L = info[0]
    closed = info[1] > 0.5
    runoff = info[4]
    if not math.isfinite(s_hint):
        if closed:
            s, _ = _search(seg, info, x, y, 0.0, L, 0)
        else:
            s, _ = _search(seg, info, x, y, -runoff, L + runoff, 0)
        return s, _lateral(seg, info, x, y, s)
    w = info[5]
    s = s_hint
    for _ in range(32):  # re-centre while the optimum sits on the window's edge
        if closed:
            sh = s % L
            lo = sh - w
            hi = sh + w
            best_s, best_d2 = _search(seg, info, x, y, max(lo, 0.0), min(hi, L), _find_segment(seg, sh))
            if lo < 0.0:
                s2, d2 = _search(seg, info, x, y, lo + L, L, seg.shape[0] - 1)
                if d2 < best_d2:
                    best_s, best_d2 = s2 - L, d2
            if hi > L:
                s2, d2 = _search(seg, info, x, y, 0.0, hi - L, 0)
                if d2 < best_d2:
                    best_s, best_d2 = s2 + L, d2
            on_edge = abs(best_s - lo) < 1e-9 or abs(best_s - hi) < 1e-9
            s = best_s
            if not on_edge or w >= L:
                s = s % L
                break
        else:
            lo = max(s - w, -runoff)
            hi = min(s + w, L + runoff)
            best_s, _ = _search(seg, info, x, y, lo, hi, _find_segment(seg, s))
            on_edge = (abs(best_s - lo) < 1e-9 and lo > -runoff) or (abs(best_s - hi) < 1e-9 and hi < L + runoff)
            s = best_s
            if not on_edge:
                break
    return s, _lateral(seg, info, x, y, s)


@njit(cache=True)
def surface_code(info, s, d):
    """0 road, 1 margin, 2 outside for a point at (s, d)."""
    L = info[0]
    if info[1] < 0.5:
        if s < -info[4] or s > L + info[4]:
            return OUTSIDE
    a = abs(d)
    if a <= info[2]:
        return ROAD
    if a <= info[2] + info[3]:
        return MARGIN
    return OUTSIDE


@njit(cache=True)
def surface_kernel(arrs, x, y, s_hint):
    """Surface code (0 road, 1 margin, 2 outside) under the point (x, y)."""
    seg, info = arrs
    s, d = project_kernel(arrs, x, y, s_hint)
    if info[1] < 0.5:  # beyond the run-off of an open course the nearest point is its end
        lo = -info[4]
        hi = info[0] + info[4]
        if s <= lo + 1e-9 or s >= hi - 1e-9:
            xq, yq, hq = pose_kernel(arrs, s)
            lon = (x - xq) * math.cos(hq) + (y - yq) * math.sin(hq)
            if (s <= lo + 1e-9 and lon < -1e-6) or (s >= hi - 1e-9 and lon > 1e-6):
                return OUTSIDE
    return surface_code(info, s, d)


@njit(cache=True)
def crossings_kernel(px, py, seg_of_pt, min_gap):
    """First pair of polyline pieces (i, j), j > i + 1, that intersect or touch, ignoring
    pairs belonging to segments closer than ``min_gap`` in segment index; (-1, -1) if none."""
    n = px.shape[0] - 1
    for i in range(n):
        ax, ay, bx, by = px[i], py[i], px[i + 1], py[i + 1]
        minx_a, maxx_a = min(ax, bx), max(ax, bx)
        miny_a, maxy_a = min(ay, by), max(ay, by)
        for j in range(i + 2, n):
            if seg_of_pt[j] - seg_of_pt[i] < min_gap:
                continue
            cx, cy, dx, dy = px[j], py[j], px[j + 1], py[j + 1]
            if max(cx, dx) < minx_a or min(cx, dx) > maxx_a or max(cy, dy) < miny_a or min(cy, dy) > maxy_a:
                continue
            o1 = (bx - ax) * (cy - ay) - (by - ay) * (cx - ax)
            o2 = (bx - ax) * (dy - ay) - (by - ay) * (dx - ax)
            o3 = (dx - cx) * (ay - cy) - (dy - cy) * (ax - cx)
            o4 = (dx - cx) * (by - cy) - (dy - cy) * (bx - cx)
            if o1 * o2 <= 0.0 and o3 * o4 <= 0.0:  # touching counts
                return i, j
    return -1, -1


@njit(cache=True)
def project_many(arrs, xs, ys, s_hint):
    """Return (s, d) [m] of each point (xs[i], ys[i]), projected with the same ``s_hint`` (NaN: none)."""
    n = xs.shape[0]
    s = np.empty(n)
    d = np.empty(n)
    for i in range(n):
        s[i], d[i] = project_kernel(arrs, xs[i], ys[i], s_hint)
    return s, d


@njit(cache=True)
def pose_many(arrs, ss):
    """Return the centreline pose (x [m], y [m], heading [rad]) at each distance of ``ss``, one row each."""
    n = ss.shape[0]
    out = np.empty((n, 3))
    for i in range(n):
        x, y, h = pose_kernel(arrs, ss[i])
        out[i, 0] = x
        out[i, 1] = y
        out[i, 2] = h
    return out
