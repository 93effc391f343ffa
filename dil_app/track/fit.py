"""A centreline fitted with straights and constant-radius arcs, and the centreline of a cone map.

Pure geometry (numpy; threadpoolctl keeps BLAS on one thread): points in, segments out; the files are read by
:mod:`dil_app.config.cone_map` and :mod:`dil_app.config.gpx_file`.

:func:`fit_arcs` fits a tangent-continuous chain of straights and arcs (the segment types of
:mod:`dil_app.track.course`) to an ordered list of centreline points, until the largest lateral
distance of any point from the chain is within a tolerance:

1. the points' arc length is cut into pieces of about ``start_length`` metres, each an arc
   whose curvature is the slope of the points' heading over it;
2. the whole chain (start pose, every length and curvature; a closed course also its closure,
   end pose = start pose, as heavily weighted residuals) is refined by Levenberg-Marquardt on
   the points' signed lateral distances from their pieces' extensions and, for a point beyond
   its piece's ends, its distance beyond them along the piece, with the exact Jacobian (a
   change of one segment moves every later pose rigidly: :meth:`_Chain.jacobian`);
3. every piece whose points lie farther than the tolerance is split in two and 2. repeats;
4. neighbours are merged, and flat arcs made straights, one at a time, each kept only if the
   refitted chain still holds the tolerance: the fewest segments found this way, not a global
   optimum.

:func:`centreline_from_cones` turns the left and right cones of a cone map (ordered along the
course) into centreline points: each side is a centripetal Catmull-Rom curve through its cones
(a straight line between cones would cut a 10 m hairpin's 5 m cone spacing by 0.3 m), and
each centreline point is the midpoint between a point of one side and the nearest point of
the other.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from threadpoolctl import threadpool_limits

#: smallest radius [m] a fitted arc may have (the course file's own limit is 1 m)
RADIUS_MIN = 2.0
#: largest radius [m] before an arc is written as a straight (the course file allows 1e4 m)
RADIUS_MAX = 5000.0
#: shortest segment [m] the fitter makes when it splits (below it, noise is being fitted)
LENGTH_MIN = 1.0
#: weight of the closure residuals (m and rad) against the points' lateral distances
_CLOSE_W = 1.0e3
#: weight of a joint's distance along the course from its segment's first point (m per m)
_JOINT_W = 0.01
#: weight of a point's distance beyond the ends of its piece, along it (m per m): with the
#: lateral distance to the piece's extension alone, a piece could shrink away from its points
#: while they stayed on its extended line or circle (a fit of the route's first 20 points ended
#: with 10 points on a 4 m arc, 7.3 m from it); with it, a point's two residuals are its offset
#: from the piece itself
_OVER_W = 1.0


class FitError(ValueError):
    """The points cannot be fitted (too few, or the tolerance not reached above LENGTH_MIN)."""


@dataclass(frozen=True)
class FittedSegment:
    """One fitted piece: ``kind`` 'straight' | 'turn_left' | 'turn_right', its length [m],
    radius [m] (0 for a straight) and heading change [deg] (0 for a straight)."""

    kind: str
    length: float
    radius: float = 0.0
    angle: float = 0.0


@dataclass(frozen=True)
class ArcFit:
    """A fitted chain: the start pose (x, y [m], heading [rad]), its segments, and the points'
    largest and rms lateral distance from it [m]."""

    start: tuple[float, float, float]
    segments: tuple[FittedSegment, ...]
    max_deviation: float
    rms_deviation: float
    closed: bool


# --------------------------------------------------------------------------- polylines


def arc_length(points: np.ndarray) -> np.ndarray:
    """Cumulative distance [m] along a polyline (N, 2), starting at 0."""
    d = np.hypot(*np.diff(points, axis=0).T)
    return np.concatenate([[0.0], np.cumsum(d)])


def resample(points: np.ndarray, ds: float, closed: bool = False) -> np.ndarray:
    """The polyline resampled every ~``ds`` metres (linear; a closed one without its repeated end)."""
    p = np.asarray(points, float)
    if closed:
        p = np.vstack([p, p[:1]])
    u = arc_length(p)
    n = max(2, int(math.ceil(u[-1] / ds)))
    t = np.linspace(0.0, u[-1], n + 1)
    if closed:
        t = t[:-1]
    return np.column_stack([np.interp(t, u, p[:, 0]), np.interp(t, u, p[:, 1])])


def catmull_rom(points: np.ndarray, closed: bool, step: float = 0.25) -> np.ndarray:
    """A centripetal Catmull-Rom curve through ``points`` (N, 2), sampled every ~``step`` metres.

    Centripetal (alpha = 0.5) parametrisation: no cusps or self-loops between unevenly spaced
    cones. The ends of an open curve use mirrored phantom points.
    """
    p = np.asarray(points, float)
    if closed:
        ext = np.vstack([p[-1:], p, p[:2]])
    else:
        ext = np.vstack([2 * p[0] - p[1], p, 2 * p[-1] - p[-2]])
    out = []
    for i in range(1, len(ext) - 2):
        p0, p1, p2, p3 = ext[i - 1], ext[i], ext[i + 1], ext[i + 2]
        t0 = 0.0
        t1 = t0 + max(np.hypot(*(p1 - p0)), 1e-9) ** 0.5
        t2 = t1 + max(np.hypot(*(p2 - p1)), 1e-9) ** 0.5
        t3 = t2 + max(np.hypot(*(p3 - p2)), 1e-9) ** 0.5
        n = max(2, int(math.ceil(np.hypot(*(p2 - p1)) / step)))
        t = np.linspace(t1, t2, n + 1)[:-1, None]
        a1 = (t1 - t) / (t1 - t0) * p0 + (t - t0) / (t1 - t0) * p1
        a2 = (t2 - t) / (t2 - t1) * p1 + (t - t1) / (t2 - t1) * p2
        a3 = (t3 - t) / (t3 - t2) * p2 + (t - t2) / (t3 - t2) * p3
        b1 = (t2 - t) / (t2 - t0) * a1 + (t - t0) / (t2 - t0) * a2
        b2 = (t3 - t) / (t3 - t1) * a2 + (t - t1) / (t3 - t1) * a3
        out.append((t2 - t) / (t2 - t1) * b1 + (t - t1) / (t2 - t1) * b2)
    if not closed:
        out.append(p[-1:])
    return np.vstack(out)


def segments_intersect(a: np.ndarray, b: np.ndarray, closed_a: bool, closed_b: bool,
                       same: bool = False) -> tuple[int, int] | None:
    """The first pair (i, j) of crossing pieces of polylines ``a`` and ``b`` (piece i runs from
    point i to i + 1), or None. ``same``: a is b, neighbouring pieces are not compared."""
    pa = np.vstack([a, a[:1]]) if closed_a else a
    pb = np.vstack([b, b[:1]]) if closed_b else b
    a0, a1 = pa[:-1], pa[1:]
    b0, b1 = pb[:-1], pb[1:]

    def orient(p, q, r):
        return np.sign((q[..., 0] - p[..., 0]) * (r[..., 1] - p[..., 1])
                       - (q[..., 1] - p[..., 1]) * (r[..., 0] - p[..., 0]))

    A0, A1 = a0[:, None, :], a1[:, None, :]
    B0, B1 = b0[None, :, :], b1[None, :, :]
    hit = ((orient(A0, A1, B0) * orient(A0, A1, B1) < 0) & (orient(B0, B1, A0) * orient(B0, B1, A1) < 0))
    if same:
        n = len(a0)
        i, j = np.indices(hit.shape)
        near = np.abs(i - j) <= 1
        if closed_a:
            near |= np.abs(i - j) >= n - 1
        hit &= ~near
    idx = np.argwhere(hit)
    return (int(idx[0, 0]), int(idx[0, 1])) if len(idx) else None


# --------------------------------------------------------------------------- cones -> centreline


def order_cones(cones: np.ndarray, start: np.ndarray, ahead: np.ndarray) -> np.ndarray:
    """Indices of ``cones`` in driving order: from the cone nearest ``start``, each next the
    nearest not yet taken, preferring those ahead (the first step along ``ahead``, then along
    the last step: a cone behind counts ten times its distance)."""
    c = np.asarray(cones, float)
    left = list(range(len(c)))
    i = int(np.argmin(np.hypot(*(c - start).T)))
    order = [i]
    left.remove(i)
    direction = np.asarray(ahead, float) / max(np.hypot(*ahead), 1e-12)
    while left:
        rest = c[left]
        v = rest - c[i]
        dist = np.hypot(*v.T)
        cosang = (v @ direction) / np.maximum(dist, 1e-12)
        score = dist * np.where(cosang > 0.0, 1.0, 10.0)
        k = int(np.argmin(score))
        j = left.pop(k)
        step = c[j] - c[i]
        direction = step / max(np.hypot(*step), 1e-12)
        order.append(j)
        i = j
    return np.array(order, int)


def nearest_on(points: np.ndarray, curve: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """For each point, the index of the nearest sample of ``curve`` and the distance to it [m]."""
    idx = np.empty(len(points), int)
    dist = np.empty(len(points))
    for a in range(0, len(points), 256):  # (256 x M) at a time
        d2 = ((points[a:a + 256, None, :] - curve[None, :, :]) ** 2).sum(-1)
        idx[a:a + 256] = np.argmin(d2, axis=1)
        dist[a:a + 256] = np.sqrt(d2[np.arange(len(idx[a:a + 256])), idx[a:a + 256]])
    return idx, dist


def centreline_from_cones(left: np.ndarray, right: np.ndarray, closed: bool,
                          ds: float = 1.0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Centreline points between the ordered left and right cones.

    Args:
        left: Left-boundary cones (N, 2) [m], in driving order.
        right: Right-boundary cones (M, 2) [m], in driving order.
        closed: The boundaries are loops.
        ds: Spacing [m] of the returned points.

    Returns:
        ``(points, left_curve, right_curve)``: the centreline (K, 2) in driving order every
        ~``ds`` m, starting level with the first cones, and both smoothed boundaries.
    """
    lc = catmull_rom(left, closed)
    rc = catmull_rom(right, closed)
    ul, ur = arc_length(np.vstack([lc, lc[:1]]) if closed else lc), arc_length(np.vstack([rc, rc[:1]]) if closed else rc)
    jl, _ = nearest_on(lc, rc)
    jr, _ = nearest_on(rc, lc)
    mid = np.vstack([(lc + rc[jl]) / 2, (rc + lc[jr]) / 2])
    # the driving order of a midpoint: the mean of its two ends' fractions along their sides
    fl = np.concatenate([ul[:len(lc)] / ul[-1], ul[jr] / ul[-1]])
    fr = np.concatenate([ur[jl] / ur[-1], ur[:len(rc)] / ur[-1]])
    if closed:  # a fraction near 1 on one side and near 0 on the other is the same place
        fr = np.where(fr - fl > 0.5, fr - 1.0, np.where(fl - fr > 0.5, fr + 1.0, fr))
    f = (fl + fr) / 2
    if closed:
        f = f % 1.0
    mid = mid[np.argsort(f, kind="stable")]
    # light smoothing (a 9-point moving average, ~2 m): the two sides' midpoints interleave,
    # and a cone set 0.1-0.2 m off its line kinks the midpoints by half that
    n = len(mid)
    k = 4
    if closed:
        ext = np.vstack([mid[-k:], mid, mid[:k]])
        sm = np.array([ext[i:i + 2 * k + 1].mean(axis=0) for i in range(n)])
    else:
        sm = mid.copy()
        for i in range(k, n - k):
            sm[i] = mid[i - k:i + k + 1].mean(axis=0)
    return resample(sm, ds, closed), lc, rc


# --------------------------------------------------------------------------- the chain


def _chain(x0, y0, h0, L, k):
    """Start poses (x, y, h) of every segment and the end pose, for a batch: x0, y0, h0 (B,),
    L and k (B, M); each result (B, M + 1)."""
    dh = k * L
    zero = np.zeros((L.shape[0], 1))
    h = h0[:, None] + np.concatenate([zero, np.cumsum(dh, axis=1)], axis=1)
    half = dh / 2
    small = np.abs(half) < 1e-9
    sinc = np.where(small, 1.0, np.sin(half) / np.where(small, 1.0, half))
    dx = L * np.cos(h[:, :-1] + half) * sinc
    dy = L * np.sin(h[:, :-1] + half) * sinc
    x = x0[:, None] + np.concatenate([zero, np.cumsum(dx, axis=1)], axis=1)
    y = y0[:, None] + np.concatenate([zero, np.cumsum(dy, axis=1)], axis=1)
    return x, y, h


def _distances(px, py, xs, ys, hs, L, k, cand):
    """Signed lateral distance (+ left) of points (P,) to candidate segments cand (P, C), for a
    batch of chains (B, ...).

    Returns (clipped, extended, u): the distance to the piece itself (its end points beyond
    its ends), to its infinite extension (line or full circle), and the distance along the
    piece of the foot point [m], each (B, P, C).
    """
    m = L.shape[1]
    x0, y0, h0 = xs[:, :m], ys[:, :m], hs[:, :m]
    # what depends on the segment alone, once a segment (B, m), then picked for each candidate
    c, s = np.cos(h0), np.sin(h0)
    straight = np.abs(k) < 1e-9
    ks = np.where(straight, 1.0, k)
    cx, cy = x0 - s / ks, y0 + c / ks  # an arc's centre
    sweep = np.abs(ks) * L
    phi0 = np.arctan2(y0 - cy, x0 - cx)
    gap = (2 * np.pi - np.minimum(sweep, 2 * np.pi)) / 2
    h1 = h0 + k * L
    x1 = np.where(straight, x0 + L * c, cx + np.sin(h1) / ks)
    y1 = np.where(straight, y0 + L * s, cy - np.cos(h1) / ks)
    x0, y0, c, s, straight, ks, cx, cy, phi0, gap, x1, y1, Lc = (
        v[:, cand] for v in (x0, y0, c, s, straight, ks, cx, cy, phi0, gap, x1, y1, L))
    X, Y = px[None, :, None], py[None, :, None]
    # arcs: radius and angle from the start
    r = np.hypot(X - cx, Y - cy)
    ext_arc = np.sign(ks) * (1.0 / np.abs(ks) - r)
    a = np.sign(ks) * (np.arctan2(Y - cy, X - cx) - phi0)
    a = np.mod(a + gap, 2 * np.pi) - gap  # in [-gap, sweep + gap)
    u_arc = a / np.abs(ks)
    # straights
    u_st = (X - x0) * c + (Y - y0) * s
    ext_st = -(X - x0) * s + (Y - y0) * c
    u = np.where(straight, u_st, u_arc)
    ext = np.where(straight, ext_st, ext_arc)
    # beyond an end: the distance to that end point, with the sign of the lateral side
    d_start = np.hypot(X - x0, Y - y0)
    d_end = np.hypot(X - x1, Y - y1)
    sgn = np.where(ext >= 0.0, 1.0, -1.0)
    clipped = np.where(u < 0.0, sgn * d_start, np.where(u > Lc, sgn * d_end, ext))
    return clipped, ext, u


@dataclass(frozen=True)
class _Evaluation:
    """One evaluation of a batch of B chains (:meth:`_Chain.evaluate`): the parameters (x0, y0,
    h0 (B,), L, k (B, M)), the poses (xs, ys, hs (B, M + 1)), and for each of the P points its
    best candidate piece ``seg``, its distances to it (``clipped``: to the piece, ``ext``: to its
    extension), its distance ``u`` along it, and ``end``: the piece is an open chain's first or
    last (each (B, P))."""

    x0: np.ndarray
    y0: np.ndarray
    h0: np.ndarray
    L: np.ndarray
    k: np.ndarray
    xs: np.ndarray
    ys: np.ndarray
    hs: np.ndarray
    seg: np.ndarray
    clipped: np.ndarray
    ext: np.ndarray
    u: np.ndarray
    end: np.ndarray


class _Chain:
    """The fitter's points and what the chain must do (close, or run from the first point to the last)."""

    def __init__(self, pts, u, closed, turns):
        self.px, self.py = pts[:, 0].copy(), pts[:, 1].copy()
        self.u = u  # the points' distance along their polyline [m]
        self.closed = closed
        self.turns = turns  # heading change of a closed lap, 2 pi * n

    @staticmethod
    def unpack(p, straight):
        """(x0, y0, h0, L, k) of a batch of parameter vectors (B, n); a single vector gives B = 1."""
        P = np.atleast_2d(p)
        m = len(straight)
        L = P[:, 3:3 + m]
        k = np.zeros((P.shape[0], m))
        k[:, ~straight] = P[:, 3 + m:]
        return P[:, 0], P[:, 1], P[:, 2], L, k

    def candidates(self, owner, m):
        """The segments a point may lie on: its owner and the owner's neighbours (P, 3)."""
        cand = owner[:, None] + np.array([-1, 0, 1])[None, :]
        if self.closed:
            return cand % m
        return np.clip(cand, 0, m - 1)

    def evaluate(self, p, straight, owner):
        """The chain of a batch of parameter vectors (B, n) and each point's best candidate: what
        :meth:`residuals`, :meth:`jacobian` and :meth:`deviation` all start from (one evaluation)."""
        x0, y0, h0, L, k = self.unpack(p, straight)
        xs, ys, hs = _chain(x0, y0, h0, L, k)
        m = L.shape[1]
        cand = self.candidates(owner, m)
        clipped, ext, uu = _distances(self.px, self.py, xs, ys, hs, L, k, cand)
        best = np.argmin(np.abs(clipped), axis=2)  # (B, P): each point's candidate
        rows = np.arange(len(self.px))[None, :]
        pick = (np.arange(len(x0))[:, None], rows, best)  # fancy indices, faster than take_along_axis
        seg = cand[rows, best]
        end = ((seg == 0) | (seg == m - 1)) if not self.closed else np.zeros(seg.shape, bool)
        return _Evaluation(x0, y0, h0, L, k, xs, ys, hs, seg, clipped[pick], ext[pick], uu[pick], end)

    def parts(self, e, owner):
        """The residual vector's parts, each (B, .), of an evaluation (:meth:`evaluate`): the
        points' distances to their pieces' extensions (an open chain's end pieces: to the pieces
        themselves), the points' distances beyond their pieces along them, the joints' distances
        along the points, and the open chain's ends or the closed chain's closure."""
        m = e.L.shape[1]
        r = np.where(e.end, e.clipped, e.ext)  # beyond the open chain's ends: the distance to its end point
        L_b = e.L[np.arange(len(e.L))[:, None], e.seg]
        over = _OVER_W * np.where(e.u < 0.0, e.u, np.where(e.u > L_b, e.u - L_b, 0.0))
        over = np.where(e.end, 0.0, over)
        # the joints stay near the first point of their segment along the points (weakly:
        # a joint slid along a constant curvature changes nothing else, and must not drift)
        first = np.searchsorted(owner, np.arange(1, m))
        joints = _JOINT_W * (np.cumsum(e.L, axis=1)[:, :-1] - self.u[np.minimum(first, len(self.u) - 1)][None, :])
        if not self.closed:  # an open chain runs from the first point to the last, no farther
            ends = np.column_stack([e.xs[:, 0] - self.px[0], e.ys[:, 0] - self.py[0],
                                    e.xs[:, -1] - self.px[-1], e.ys[:, -1] - self.py[-1]])
        else:
            ends = _CLOSE_W * np.column_stack([e.xs[:, -1] - e.x0, e.ys[:, -1] - e.y0,
                                               e.hs[:, -1] - e.h0 - self.turns])
        return r, over, joints, ends

    def residuals(self, p, straight, owner):
        """The residual vectors (B, R) of a batch of parameter vectors (B, n)."""
        return np.concatenate(self.parts(self.evaluate(p, straight, owner), owner), axis=1)

    def jacobian(self, p, straight, owner, compact=True):
        """The residuals (R,) of one parameter vector (n,) and their exact derivatives (R, n);
        the residuals are :meth:`residuals`' (one assembly, :meth:`parts`); ``compact``:
        without the along-the-piece rows of points within their pieces (zero, as their
        derivatives: they add nothing to J'J or J'r, and are most of those rows).

        A point's residual is its distance to one piece (its best candidate, as in
        :meth:`residuals`), a function of that piece's start pose (x, y, h) and own curvature,
        or, beyond an open chain's end, of the end pose; call it the point's reference pose q.
        A change of segment j's length or curvature moves every later pose rigidly: segment
        j's end pose by a translation t and a rotation w about it, so pose q (q > j) by
        ``(t_x - w (y_q - y_e), t_y + w (x_q - x_e), w)``. The derivative of a residual is its
        gradient g with respect to its reference pose dotted with that: one (P, 3) x (3, n)
        product instead of n evaluations of every point's distance (the forward differences
        this replaced cost O(n P) distance evaluations an iteration).
        """
        e = self.evaluate(p, straight, owner)
        r, over, joints, r_end = (v[0] for v in self.parts(e, owner))
        xs, ys, hs, L, k = e.xs[0], e.ys[0], e.hs[0], e.L[0], e.k[0]
        x0, y0 = e.x0[0], e.y0[0]
        m = len(L)
        c, u_c, end = e.seg[0], e.u[0], e.end[0]  # each point's piece, its distance along it, open ends
        rows = np.arange(len(self.px))
        X, Y = self.px, self.py
        # 0 the piece's extension, 1 its start point, 2 its end point (only beyond an open chain's ends)
        mode = np.where(end & (u_c < 0.0), 1, np.where(end & (u_c > L[c]), 2, 0))
        q = np.where(mode == 2, c + 1, c)
        xq, yq, hq = xs[q], ys[q], hs[q]
        kc = k[c]
        cs, sn = np.cos(hq), np.sin(hq)
        flat = np.abs(kc) < 1e-9
        ks = np.where(flat, 1.0, kc)
        # the extension: an arc's signed distance sgn(k) (1/|k| - |X - centre|), a line's lateral offset
        cx, cy = xq - sn / ks, yq + cs / ks
        R = np.maximum(np.hypot(X - cx, Y - cy), 1e-300)
        gx_a, gy_a = np.sign(ks) * (X - cx) / R, np.sign(ks) * (Y - cy) / R
        gh_a = -(gx_a * cs + gy_a * sn) / ks
        gk_a = -1.0 / ks ** 2 + (gx_a * sn - gy_a * cs) / ks ** 2
        u_l = (X - xq) * cs + (Y - yq) * sn
        e_l = -(X - xq) * sn + (Y - yq) * cs
        gx = np.where(flat, sn, gx_a)
        gy = np.where(flat, -cs, gy_a)
        gh = np.where(flat, -u_l, gh_a)
        gk = np.where(flat, -(u_l ** 2 + e_l ** 2) / 2, gk_a)
        # beyond an end: the distance to the end point, with the side's sign
        d = np.maximum(np.hypot(X - xq, Y - yq), 1e-300)
        sgn = np.where(e.ext[0] >= 0.0, 1.0, -1.0)
        pt = mode > 0
        gx = np.where(pt, -sgn * (X - xq) / d, gx)
        gy = np.where(pt, -sgn * (Y - yq) / d, gy)
        gh = np.where(pt, 0.0, gh)
        gk = np.where(pt, 0.0, gk)
        # beyond the piece's ends, along it: u (before its start) or u - L (after its end)
        Lc = L[c]
        before, after = (u_c < 0.0) & ~end, (u_c > Lc) & ~end
        ux_a = np.sign(ks) * (Y - cy) / R ** 2 / np.abs(ks)  # u = a / |k|, a the angle about the centre
        uy_a = -np.sign(ks) * (X - cx) / R ** 2 / np.abs(ks)
        uh_a = ux_a * (-cs / ks) + uy_a * (-sn / ks) - 1.0 / ks
        uk_a = (ux_a * sn - uy_a * cs) / ks ** 2 - u_c / ks
        on = before | after
        ox = _OVER_W * np.where(on, np.where(flat, -cs, ux_a), 0.0)
        oy = _OVER_W * np.where(on, np.where(flat, -sn, uy_a), 0.0)
        oh = _OVER_W * np.where(on, np.where(flat, e_l, uh_a), 0.0)
        ok = _OVER_W * np.where(on, np.where(flat, 0.0, uk_a), 0.0)
        # each segment's length and curvature: the translation and rotation of its end pose
        xe, ye, he = xs[1:], ys[1:], hs[1:]
        te = np.column_stack([np.cos(he), np.sin(he)])
        chord = np.column_stack([xe - xs[:-1], ye - ys[:-1]])
        kL = k * L
        tiny = np.abs(kL) < 1e-4
        kd = np.where(tiny, 1.0, k)
        hm = hs[:-1] + 2.0 * kL / 3.0  # d(end)/dk = int_0^L s n(s) ds; small kL: L^2/2 n(h + 2kL/3)
        dk = np.where(tiny[:, None], (L ** 2 / 2)[:, None] * np.column_stack([-np.sin(hm), np.cos(hm)]),
                      (L[:, None] * te - chord) / kd[:, None])
        AL = np.column_stack([te[:, 0] + k * ye, te[:, 1] - k * xe, k])
        Ak = np.column_stack([dk[:, 0] + L * ye, dk[:, 1] - L * xe, L])
        A0 = np.array([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [y0, -x0, 1.0]])
        w0 = np.array([0.0, 0.0, 1.0])
        arcs = ~straight
        A = np.vstack([A0, AL, Ak[arcs]])  # (n, 3): the parameters' rigid moves of later poses
        w = np.concatenate([w0, k, L[arcs]])
        seg = np.concatenate([[-1, -1, -1], np.arange(m), np.nonzero(arcs)[0]])

        def moved(gx, gy, gh, q):
            """Derivatives (len(q), n) of quantities with gradients (gx, gy, gh) in poses q."""
            G = np.column_stack([gx, gy, gh])
            s = gy * xs[q] - gx * ys[q]
            return np.where(q[:, None] > seg[None, :], G @ A.T + s[:, None] * w[None, :], 0.0)

        Jp = moved(gx, gy, gh, q)
        own = (mode == 0) & arcs[c]
        col = 3 + m + np.cumsum(arcs) - 1  # segment -> its curvature's column
        Jp[rows[own], col[c[own]]] += gk[own]
        Jo = np.zeros((len(c), len(p)))
        Jo[on] = moved(ox[on], oy[on], oh[on], c[on])
        Jo[rows[own & on], col[c[own & on]]] += ok[own & on]
        Jo[rows[after], 3 + c[after]] -= _OVER_W
        if compact:
            Jo, over = Jo[on], over[on]
        # the joints' distance along the points: the lengths before them
        Jj = np.zeros((m - 1, len(p)))
        Jj[:, 3:3 + m] = _JOINT_W * np.tril(np.ones((m - 1, m)))
        one, zero = np.ones(1), np.zeros(1)
        qm = np.array([m])
        if not self.closed:
            Je = np.zeros((4, len(p)))
            Je[0, 0] = Je[1, 1] = 1.0
            Je[2] = moved(one, zero, zero, qm)[0]
            Je[3] = moved(zero, one, zero, qm)[0]
        else:
            Je = np.vstack([moved(one, zero, zero, qm), moved(zero, one, zero, qm), moved(zero, zero, one, qm)])
            Je[:, :3] -= np.eye(3)
            Je *= _CLOSE_W
        return np.concatenate([r, over, joints, r_end]), np.vstack([Jp, Jo, Jj, Je])

    def deviation(self, p, straight, owner):
        """Each point's distance to the chain (its candidates' pieces) and the piece, for one vector."""
        e = self.evaluate(p, straight, owner)
        return e.clipped[0], e.seg[0]


def _lm(chain, p, straight, owner, iters=40):
    """Levenberg-Marquardt on the chain's parameters (the exact Jacobian of :meth:`_Chain.jacobian`)."""
    m = len(straight)
    n = len(p)
    lo = np.concatenate([[-np.inf] * 3, np.full(m, 0.2 * LENGTH_MIN), np.full(n - 3 - m, -1.0 / RADIUS_MIN)])
    hi = np.concatenate([[np.inf] * 3, np.full(m, np.inf), np.full(n - 3 - m, 1.0 / RADIUS_MIN)])
    p = np.clip(p, lo, hi)
    r = chain.residuals(p, straight, owner)[0]
    cost = r @ r
    lam = 1e-3
    for _ in range(iters):
        r, J = chain.jacobian(p, straight, owner)
        A = J.T @ J
        g = J.T @ r
        diag = np.diag(A).copy() + 1e-12
        improved = False
        rel = 0.0
        for _ in range(10):
            try:
                dp = -np.linalg.solve(A + lam * np.diag(diag), g)
            except np.linalg.LinAlgError:
                lam *= 10
                continue
            q = np.clip(p + dp, lo, hi)
            rq = chain.residuals(q, straight, owner)[0]
            cq = rq @ rq
            if cq < cost:
                rel = (cost - cq) / max(cost, 1e-300)
                p, r, cost = q, rq, cq
                lam = max(lam / 3, 1e-9)
                improved = True
                break
            lam *= 4
        if not improved or rel < 1e-7:
            break
    return p


def _heading(pts, closed):
    """Unwrapped heading [rad] of the points' direction at each point."""
    if closed:
        d = np.roll(pts, -1, axis=0) - np.roll(pts, 1, axis=0)
    else:
        d = np.gradient(pts, axis=0)
    return np.unwrap(np.arctan2(d[:, 1], d[:, 0]))


def fit_arcs(points: np.ndarray, *, closed: bool, tolerance: float = 0.10,
             start_length: float = 10.0, merge: bool = True) -> ArcFit:
    """Fit straights and arcs to ordered centreline points within ``tolerance``.

    BLAS runs on one thread meanwhile: the fit's matrices are small (the 52-point Oschersleben
    route: ~230 parameters), where threads only synchronise, and on a loaded machine a solve
    with two threads took 50 times as long as with one.

    Args:
        points: Centreline points (N, 2) [m] in driving order, roughly evenly spaced (a closed
            course without its repeated first point). The chain starts at the first point.
        closed: The course is a loop: the chain ends where and as it starts.
        tolerance: Largest lateral distance [m] of any point from the chain.
        start_length: Length [m] of the pieces the fit starts from.
        merge: Merge neighbours and make straights while the tolerance holds.

    Returns:
        The fitted chain.

    Raises:
        FitError: Fewer than 4 points, or the tolerance is not reached with segments of
            at least ``LENGTH_MIN``.
    """
    with threadpool_limits(1, user_api="blas"):
        return _fit_arcs(np.asarray(points, float), closed, tolerance, start_length, merge)


def _fit_arcs(pts, closed, tolerance, start_length, merge):
    if len(pts) < 4:
        raise FitError(f"{len(pts)} centreline points; at least 4 are needed")
    u = arc_length(np.vstack([pts, pts[:1]]) if closed else pts)
    total = u[-1]
    u = u[:len(pts)]
    head = _heading(pts, closed)
    turns = 0.0
    if closed:
        net = head[-1] - head[0] + (math.atan2(*np.flip(pts[0] - pts[-1])) - head[-1] + math.pi) % (2 * math.pi) - math.pi
        turns = 2 * math.pi * round(net / (2 * math.pi))
    chain = _Chain(pts, u, closed, turns)
    # 1. pieces of about start_length, curvature the heading's slope over each
    m = max(1 if not closed else 3, int(round(total / start_length)))
    bounds = np.searchsorted(u, np.linspace(0.0, total, m + 1)[:-1])
    bounds = np.unique(np.clip(bounds, 0, len(pts) - 1))
    m = len(bounds)
    ends = np.append(bounds[1:], len(pts))
    L = np.array([(u[e] if e < len(pts) else total) - u[b] for b, e in zip(bounds, ends)])
    k = np.empty(m)
    for i, (b, e) in enumerate(zip(bounds, ends)):
        seg_u, seg_h = u[b:e], head[b:e]
        k[i] = np.polyfit(seg_u, seg_h, 1)[0] if e - b >= 2 else 0.0
    k = np.clip(k, -1.0 / RADIUS_MIN, 1.0 / RADIUS_MIN)
    owner = np.repeat(np.arange(m), ends - bounds)
    straight = np.zeros(m, bool)
    p = np.concatenate([[pts[0, 0], pts[0, 1], head[0]], L, k])

    def reown(p, straight, owner):
        _, seg = chain.deviation(p, straight, owner)
        return seg

    def refit(p, straight, owner, iters=40):
        p = _lm(chain, p, straight, owner, iters)
        owner2 = reown(p, straight, owner)
        if not np.array_equal(owner2, owner):
            p = _lm(chain, p, straight, owner2, iters)
            owner = owner2
        dev, _ = chain.deviation(p, straight, owner)
        return p, owner, float(np.abs(dev).max())

    # 2.-3. refine, split where the points lie too far
    p, owner, worst = refit(p, straight, owner)
    history = [worst]
    for _ in range(30):
        if worst <= tolerance:
            break
        if len(history) >= 3 and worst > 0.95 * history[-3]:
            break  # two rounds of splits gained nothing: fitting noise
        dev, _ = chain.deviation(p, straight, owner)
        L = p[3:3 + len(straight)]
        bad = {int(owner[j]) for j in np.nonzero(np.abs(dev) > tolerance)[0]}
        bad = [i for i in sorted(bad) if L[i] >= 2 * LENGTH_MIN and np.count_nonzero(owner == i) >= 2]
        if not bad:
            break
        p, straight, owner = _split(p, straight, owner, bad)
        p, owner, worst = refit(p, straight, owner)
        history.append(worst)
    if worst > tolerance:
        raise FitError(f"the points lie up to {worst:.3f} m from the best chain found with segments of at "
                       f"least {LENGTH_MIN:g} m; tolerance {tolerance:g} m (noisy points? try a larger --tolerance)")
    # 4. fewer segments while the tolerance holds
    if merge:
        p, straight, owner = _simplify(chain, p, straight, owner, tolerance, refit)
    dev, _ = chain.deviation(p, straight, owner)
    x0, y0, h0, L, k = (v[0] for v in chain.unpack(p, straight))
    segs = []
    for Li, ki, st in zip(L, k, straight):
        if st or abs(ki) < 1.0 / RADIUS_MAX:
            segs.append(FittedSegment("straight", float(Li)))
        else:
            segs.append(FittedSegment("turn_left" if ki > 0 else "turn_right", float(Li), float(1.0 / abs(ki)),
                                      float(math.degrees(abs(ki) * Li))))
    return ArcFit((float(x0), float(y0), float(h0)), tuple(segs), float(np.abs(dev).max()),
                  float(np.sqrt(np.mean(dev ** 2))), closed)


def _split(p, straight, owner, which):
    """Split the segments ``which`` in half (by their points), same curvature."""
    m = len(straight)
    L = p[3:3 + m]
    kfull = np.zeros(m)
    kfull[~straight] = p[3 + m:]
    newL, newk, newst, newowner = [], [], [], owner.copy()
    idx_map = []
    for i in range(m):
        if i in which:
            newL += [L[i] / 2, L[i] / 2]
            newk += [kfull[i]] * 2
            newst += [straight[i]] * 2
            idx_map.append(len(newL) - 2)
        else:
            newL.append(L[i])
            newk.append(kfull[i])
            newst.append(straight[i])
            idx_map.append(len(newL) - 1)
    for i in range(m):
        js = np.nonzero(owner == i)[0]
        newowner[js] = idx_map[i]
        if i in which and len(js):
            newowner[js[len(js) // 2:]] = idx_map[i] + 1
    newst = np.array(newst, bool)
    newk = np.array(newk)
    return np.concatenate([p[:3], newL, newk[~newst]]), newst, newowner


def _merged(p, straight, owner, i):
    """Segments i and i + 1 (cyclic) as one of their mean curvature."""
    m = len(straight)
    j = (i + 1) % m
    L = p[3:3 + m].copy()
    k = np.zeros(m)
    k[~straight] = p[3 + m:]
    Lm = L[i] + L[j]
    km = (k[i] * L[i] + k[j] * L[j]) / Lm
    st = straight[i] and straight[j]
    keep = [a for a in range(m) if a != j]
    L[i], k[i] = Lm, km
    newst = straight.copy()
    newst[i] = st
    newowner = owner.copy()
    newowner[owner == j] = i
    remap = np.cumsum([a != j for a in range(m)]) - 1
    newowner = remap[newowner]
    L, k, newst = L[keep], k[keep], newst[keep]
    return np.concatenate([p[:3], L, k[~newst]]), newst, newowner  # (never across a closed chain's start)


def _straightened(p, straight, owner, i):
    """Segment i made a straight (its curvature no longer a parameter)."""
    m = len(straight)
    k = np.zeros(m)
    k[~straight] = p[3 + m:]
    newst = straight.copy()
    newst[i] = True
    return np.concatenate([p[:3 + m], k[~newst]]), newst, owner


def _simplify(chain, p, straight, owner, tol, refit):
    """Merge neighbours, then make flat arcs straights, one at a time while ``tol`` holds.

    A change that failed is not tried again while the segments it joins are unchanged (each
    segment carries an id; a merged or straightened one gets a new id), so a chain of M
    segments costs O(M) refits, not O(M^2).
    """
    failed: set[tuple] = set()
    ids = list(range(len(straight)))
    next_id = len(ids)
    while True:
        m = len(straight)
        if m <= 1:
            break
        L = p[3:3 + m]
        k = np.zeros(m)
        k[~straight] = p[3 + m:]
        last = m if chain.closed else m - 1
        pairs = []
        for i in range(last):
            j = (i + 1) % m
            if chain.closed and j == 0:
                continue  # the chain starts at the start line: keep the joint there
            key = ("m", ids[i], ids[j])
            if key not in failed:
                pairs.append((abs(k[i] - k[j]) * min(L[i], L[j]), i, key))
        for i in range(m):
            if not straight[i] and abs(k[i]) * L[i] < math.radians(8.0):
                key = ("s", ids[i])
                if key not in failed:
                    pairs.append((abs(k[i]) * L[i] ** 2, -1 - i, key))
        if not pairs:
            break
        pairs.sort()
        done = False
        for _, i, key in pairs:
            if i >= 0:
                q, st, ow = _merged(p, straight, owner, i)
            else:
                q, st, ow = _straightened(p, straight, owner, -1 - i)
            q, ow, worst = refit(q, st, ow, iters=15)
            if worst <= tol:
                p, straight, owner = q, st, ow
                if i >= 0:
                    j = (i + 1) % m
                    ids[i] = next_id
                    del ids[j]
                else:
                    ids[-1 - i] = next_id
                next_id += 1
                done = True
                break
            failed.add(key)
        if not done:
            break
    return p, straight, owner


__all__ = ["ArcFit", "FitError", "FittedSegment", "LENGTH_MIN", "RADIUS_MAX", "RADIUS_MIN", "arc_length",
           "catmull_rom", "centreline_from_cones", "fit_arcs", "nearest_on", "order_cones", "resample",
           "segments_intersect"]
