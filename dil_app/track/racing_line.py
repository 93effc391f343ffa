"""A minimum-curvature racing line within the road, by a sequence of box-constrained quadratic programmes.

The line is a lateral offset ``n(s)`` (+ left) along the centreline's normals at stations
``s`` every ``ds`` metres: point ``p_i = r_i + n_i N_i``. Its curvature at node ``i`` is that
of the circle through ``p_{i-1}, p_i, p_{i+1}`` (``2 (a x b) / (|a| |b| |c|)``), and the line
minimises the squared curvature integrated along it,

    minimise  sum_i h_i kappa_i(n)^2 + eps |n|^2    subject to  lo_i <= n_i <= hi_i

(``h_i`` the node's share of the line's length; ``eps``: a ridge 1e-9 of the curvature
term's scale, which makes a straight's line unique: ``n = 0``, the centreline, among the
zero-curvature lines). As in the classic minimum-curvature formulation (Heilmeier et al.
2019, "Minimum curvature trajectory planning and control for an autonomous race car", TUM;
Braghin et al. 2008) the curvature is linearised in the offsets, which makes each step a
convex QP with box bounds; here the linearisation is the exact derivative of the three-point
curvature (Gauss-Newton, with a Levenberg-Marquardt proximal term raised when a step does
not lower the objective), repeated until the line moves less than ``tol``. Holding the
tangent and step fixed instead (Heilmeier's form) makes ``kappa`` proportional to the local
radius on a circle, and the line then hugs the inside of every turn.

Each QP is solved by a primal-dual active-set method (Hintermueller, Ito and Kunisch 2003:
each iteration one solve of the pentadiagonal system of the free offsets, LDL' in plain
Python floats; on a closed line with a rank-4 correction for the corners across the seam),
finished by the primal active-set method when it cycles; numpy only (scipy is not a
dependency, and this needs nothing of it).

The bounds are the road's half width less ``margin`` on both sides (one margin, or one per
station: the autopilot's room learned per place; the caller's choice:
``dil laptime`` uses the car's half-track plus 0.3 m, so the wheel centres keep 0.3 m from
the road edge). An open course's line starts on the centreline (the car starts there) and
its end is free. It is not iterated towards minimum time: the line is the minimum-curvature
one, and the lap-time simulation runs on it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from dil_app.track.course import Course

RIDGE = 1e-9  # [-] the ridge, as a fraction of the mean diagonal of the curvature term


@dataclass(frozen=True)
class RacingLine:
    """A line along a course: offsets from the centreline at stations, its points and curvature."""

    s: np.ndarray  # [m] centreline stations of the nodes
    offset: np.ndarray  # [m] lateral offset of the line from the centreline (+ left)
    x: np.ndarray  # [m] world x of the line's nodes
    y: np.ndarray  # [m] world y
    step: np.ndarray  # [m] length of each step between nodes (closed: the last back to the first)
    curvature: np.ndarray  # [1/m] the line's curvature at each node (circle through the neighbours)
    lower: np.ndarray  # [m] the offset's bounds
    upper: np.ndarray
    closed: bool
    iterations: int  # outer iterations (linearisations) used
    converged: bool

    @property
    def length(self) -> float:
        """[m] the line's length (closed: one lap)."""
        return float(np.sum(self.step))


def stations(course: Course, ds: float) -> np.ndarray:
    """Centreline stations [m] every ~``ds`` (closed: the end, which is the start, left out)."""
    n = max(int(math.ceil(course.length / ds)), 3)
    s = np.linspace(0.0, course.length, n + 1)
    return s[:-1] if course.closed else s


def polyline_curvature(x: np.ndarray, y: np.ndarray, closed: bool) -> tuple[np.ndarray, np.ndarray]:
    """Steps [m] and curvature [1/m] (+ left) of a polyline: the circle through each node and its
    neighbours (an open line's ends take their neighbour's)."""
    x, y = np.asarray(x, float), np.asarray(y, float)
    if closed:
        xa, ya, xb, yb, xm, ym = np.roll(x, 1), np.roll(y, 1), np.roll(x, -1), np.roll(y, -1), x, y
    else:
        xa, ya, xb, yb, xm, ym = x[:-2], y[:-2], x[2:], y[2:], x[1:-1], y[1:-1]
    ax, ay = xm - xa, ym - ya
    bx, by = xb - xm, yb - ym
    cross = ax * by - ay * bx
    den = np.hypot(ax, ay) * np.hypot(bx, by) * np.hypot(xb - xa, yb - ya)
    k = 2.0 * cross / np.maximum(den, 1e-12)
    if closed:
        step = np.hypot(np.roll(x, -1) - x, np.roll(y, -1) - y)
    else:
        k = np.concatenate([k[:1], k, k[-1:]])
        step = np.hypot(np.diff(x), np.diff(y))
    return step, k


class Banded:
    """A symmetric pentadiagonal matrix by its diagonals: ``d0[i] = H[i, i]``, ``d1[i] = H[i, i+1]``,
    ``d2[i] = H[i, i+2]``; on a closed line also the wrapped corners (kept dense; solved as the
    pentadiagonal part and a rank-4 correction for the corners, :meth:`solve_free`)."""

    def __init__(self, n: int, closed: bool):
        self.n = n
        self.closed = closed
        self.dense = np.zeros((n, n)) if closed else None
        self.d0, self.d1, self.d2 = np.zeros(n), np.zeros(max(n - 1, 0)), np.zeros(max(n - 2, 0))

    def add(self, i: np.ndarray, j: np.ndarray, v: np.ndarray) -> None:
        """Add ``v`` at (i, j) and (j, i) (|i - j| <= 2, or wrapped on a closed line); once when i == j."""
        if self.dense is not None:
            np.add.at(self.dense, (i, j), v)
            off = i != j
            np.add.at(self.dense, (j[off], i[off]), v[off])
            return
        lo, d = np.minimum(i, j), np.abs(i - j)
        np.add.at(self.d0, lo[d == 0], v[d == 0])
        np.add.at(self.d1, lo[d == 1], v[d == 1])
        np.add.at(self.d2, lo[d == 2], v[d == 2])

    def diagonal(self) -> np.ndarray:
        """The main diagonal."""
        return np.diag(self.dense).copy() if self.dense is not None else self.d0.copy()

    def add_diagonal(self, v: float) -> None:
        """Add ``v`` to every diagonal entry."""
        if self.dense is not None:
            self.dense[np.diag_indices(self.n)] += v
        else:
            self.d0 += v

    def copy_with_diagonal(self, v: float) -> Banded:
        """A copy with ``v`` added to every diagonal entry."""
        out = Banded(self.n, self.closed)
        if self.dense is not None:
            out.dense = self.dense.copy()
        out.d0, out.d1, out.d2 = self.d0.copy(), self.d1.copy(), self.d2.copy()
        out.add_diagonal(v)
        return out

    def matvec(self, x: np.ndarray) -> np.ndarray:
        """H x."""
        if self.dense is not None:
            return self.dense @ x
        y = self.d0 * x
        y[:-1] += self.d1 * x[1:]
        y[1:] += self.d1 * x[:-1]
        y[:-2] += self.d2 * x[2:]
        y[2:] += self.d2 * x[:-2]
        return y

    def solve_free(self, free: np.ndarray, rhs: np.ndarray) -> np.ndarray:
        """Solve ``H[free, free] z = rhs`` (the rows and columns of the free variables)."""
        if self.dense is not None:
            return self._solve_free_closed(np.flatnonzero(free), np.asarray(rhs, float))
        F = np.flatnonzero(free)
        g1, g2 = np.diff(F), F[2:] - F[:-2]
        a0 = self.d0[F]
        a1 = np.where(g1 == 1, self.d1[np.minimum(F[:-1], self.n - 2)],
                      np.where(g1 == 2, self.d2[np.minimum(F[:-1], max(self.n - 3, 0))], 0.0)) if len(F) > 1 \
            else np.zeros(0)
        a2 = np.where(g2 == 2, self.d2[np.minimum(F[:-2], max(self.n - 3, 0))], 0.0) if len(F) > 2 else np.zeros(0)
        return _penta_solve(a0.tolist(), a1.tolist(), a2.tolist(), np.asarray(rhs, float).tolist())


    def _solve_free_closed(self, F: np.ndarray, rhs: np.ndarray) -> np.ndarray:
        """The closed line's free system: in the order of the free stations it is pentadiagonal but
        for its corners (the first two free stations coupled to the last two across the seam), so
        ``A = P + U C U'`` with ``U`` the four corner columns of the identity, and (Woodbury)
        ``A^-1 b = y - Z (I + C U' Z)^-1 C U' y`` with ``y = P^-1 b``, ``Z = P^-1 U``: one LDL' of
        ``P`` and five pentadiagonal solves, where a dense solve of the 1125 free stations of
        Oschersleben took 24 ms (``np.linalg.solve``; its whole line 34 s, now 9.4 s)."""
        m = len(F)
        D = self.dense
        if m < 8:  # so few that the corners overlap the band: dense
            return np.linalg.solve(D[np.ix_(F, F)], rhs)
        a0 = D[F, F]
        a1 = D[F[:-1], F[1:]]
        a2 = D[F[:-2], F[2:]]
        head, tail = F[:2], F[-2:]
        W = D[np.ix_(head, tail)]  # the corners: rows of the first two free, columns of the last two
        if not W.any():
            return _penta_solve(a0.tolist(), a1.tolist(), a2.tolist(), rhs.tolist())
        factors = _penta_factor(a0.tolist(), a1.tolist(), a2.tolist())
        y = _penta_back(factors, rhs.tolist())
        cols = (0, 1, m - 2, m - 1)
        Z = np.empty((m, 4))
        for j, c in enumerate(cols):
            e = [0.0] * m
            e[c] = 1.0
            Z[:, j] = _penta_back(factors, e)
        C = np.zeros((4, 4))
        C[:2, 2:] = W
        C[2:, :2] = W.T
        UtZ = Z[list(cols), :]  # U' Z: the corner rows of Z
        Uty = y[list(cols)]
        corr = np.linalg.solve(np.eye(4) + C @ UtZ, C @ Uty)
        return y - Z @ corr


def _penta_factor(a0: list, a1: list, a2: list) -> tuple[list, list, list]:
    """LDL' of a symmetric positive definite pentadiagonal matrix: (D, L[i, i-1], L[i, i-2])."""
    n = len(a0)
    D = [0.0] * n
    l1 = [0.0] * n
    l2 = [0.0] * n
    for i in range(n):
        if i >= 2:
            l2[i] = a2[i - 2] / D[i - 2]
        if i >= 1:
            l1[i] = (a1[i - 1] - (l2[i] * l1[i - 1] * D[i - 2] if i >= 2 else 0.0)) / D[i - 1]
        D[i] = a0[i] - (l1[i] * l1[i] * D[i - 1] if i >= 1 else 0.0) - (l2[i] * l2[i] * D[i - 2] if i >= 2 else 0.0)
    return D, l1, l2


def _penta_back(factors: tuple[list, list, list], b: list) -> np.ndarray:
    """Solve with the factors of :func:`_penta_factor`: forward, diagonal and back substitution."""
    D, l1, l2 = factors
    n = len(D)
    z = [0.0] * n
    for i in range(n):
        z[i] = b[i] - (l1[i] * z[i - 1] if i >= 1 else 0.0) - (l2[i] * z[i - 2] if i >= 2 else 0.0)
    x = [0.0] * n
    for i in range(n - 1, -1, -1):
        v = z[i] / D[i]
        if i + 1 < n:
            v -= l1[i + 1] * x[i + 1]
        if i + 2 < n:
            v -= l2[i + 2] * x[i + 2]
        x[i] = v
    return np.array(x)


def _penta_solve(a0: list, a1: list, a2: list, b: list) -> np.ndarray:
    """Solve a symmetric positive definite pentadiagonal system by LDL' (plain floats: ~1 ms per 1000)."""
    return _penta_back(_penta_factor(a0, a1, a2), b)


def box_qp(H: Banded, f: np.ndarray, lo: np.ndarray, hi: np.ndarray, x0: np.ndarray | None = None,
           max_iter: int = 200) -> tuple[np.ndarray, bool]:
    """Minimise ``x'Hx/2 + f'x`` subject to ``lo <= x <= hi`` (H symmetric positive definite).

    Primal-dual active set: the bounds predicted active by ``lam + c (x - bound)`` are fixed,
    the free variables solved for, the multipliers of the fixed ones read from the gradient;
    until the active sets repeat (then the KKT conditions hold). ``lo == hi`` fixes a
    variable. Returns (x within the bounds, converged).
    """
    n = len(f)
    x = np.clip(np.zeros(n) if x0 is None else np.asarray(x0, float), lo, hi)
    lam = -(H.matvec(x) + f)  # the multiplier guess: the negative gradient (Hx + f + lam = 0)
    c = float(np.mean(H.diagonal()))
    fixed = lo >= hi
    seen: set = set()
    prev = None
    for _ in range(max_iter):
        up = ((lam + c * (x - hi)) > 0.0) & ~fixed
        down = ((lam + c * (x - lo)) < 0.0) & ~fixed & ~up
        key = (up.tobytes(), down.tobytes())
        if key == prev:
            return np.clip(x, lo, hi), True
        if key in seen:  # a cycle (H is not an M-matrix): finish with the primal method
            break
        seen.add(key)
        prev = key
        free = ~(up | down | fixed)
        x = np.where(up, hi, np.where(down | fixed, lo, x))
        if free.any():
            xa = np.where(free, 0.0, x)
            rhs = -(f + H.matvec(xa))[free]
            x[free] = H.solve_free(free, rhs)
        lam = -(H.matvec(x) + f)
        lam[free] = 0.0
    return _primal_active_set(H, f, lo, hi, np.clip(x, lo, hi), max_iter)


def _primal_active_set(H: Banded, f: np.ndarray, lo: np.ndarray, hi: np.ndarray, x: np.ndarray,
                       max_iter: int) -> tuple[np.ndarray, bool]:
    """The primal active-set method from the feasible ``x`` (Nocedal and Wright, algorithm 16.3):
    a Newton step on the free variables, cut at the first bound it meets (which joins the working
    set); at a stationary point the bound with the most wrongly signed multiplier is released.
    Finite; slower than the primal-dual method, which hands it a point close to the answer."""
    fixed = lo >= hi
    work = np.where(fixed, 2, np.where(x <= lo, -1, np.where(x >= hi, 1, 0)))  # -1 lower, 1 upper, 2 fixed
    scale = 1e-10 * (1.0 + float(np.max(np.abs(hi - lo), initial=1.0)))
    for _ in range(20 * max_iter):
        free = work == 0
        g = H.matvec(x) + f
        p = np.zeros_like(x)
        if free.any():
            p[free] = H.solve_free(free, -g[free])
        if float(np.max(np.abs(p))) <= scale:
            wrong = np.where(work == -1, -g, np.where(work == 1, g, 0.0))  # > 0: the bound holds x back wrongly
            k = int(np.argmax(wrong))
            if wrong[k] <= 1e-12 * (1.0 + float(np.max(np.abs(g)))):
                return np.clip(x, lo, hi), True
            work[k] = 0
            continue
        with np.errstate(divide="ignore", invalid="ignore"):
            room = np.where(p > 0.0, (hi - x) / p, np.where(p < 0.0, (lo - x) / p, np.inf))
        room[~free] = np.inf
        k = int(np.argmin(room))
        alpha = min(1.0, float(room[k]))
        x = np.clip(x + alpha * p, lo, hi)
        if alpha < 1.0:
            work[k] = 1 if p[k] > 0.0 else -1
    return np.clip(x, lo, hi), False


def _rows(n: int, closed: bool) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Indices of each curvature row's previous, own and next node (closed: wrapped)."""
    i = np.arange(n) if closed else np.arange(1, n - 1)
    return (i - 1) % n, i, (i + 1) % n


def _curvature_and_jacobian(px, py, nx, ny, closed):
    """Curvature of the circle through each node and its neighbours, and its derivatives in the
    three offsets: ``kappa = 2 (a x b) / (|a| |b| |c|)``, a = p_i - p_{i-1}, b = p_{i+1} - p_i,
    c = p_{i+1} - p_{i-1}, each p_j moving along its normal N_j with its offset."""
    im, i, ip = _rows(len(px), closed)
    ax, ay = px[i] - px[im], py[i] - py[im]
    bx, by = px[ip] - px[i], py[ip] - py[i]
    cx, cy = px[ip] - px[im], py[ip] - py[im]
    la, lb, lc = np.hypot(ax, ay), np.hypot(bx, by), np.hypot(cx, cy)
    C = ax * by - ay * bx
    D = np.maximum(la * lb * lc, 1e-12)
    kappa = 2.0 * C / D

    def d(da, db, dc, dC):  # d kappa for the changes of a, b, c (vectors) and of a x b
        dD = (ax * da[0] + ay * da[1]) / la ** 2 + (bx * db[0] + by * db[1]) / lb ** 2 \
            + (cx * dc[0] + cy * dc[1]) / lc ** 2
        return 2.0 * (dC - C * dD) / D

    zero = (0.0, 0.0)
    nm, n0, npl = (nx[im], ny[im]), (nx[i], ny[i]), (nx[ip], ny[ip])
    neg = lambda v: (-v[0], -v[1])
    j_m = d(neg(nm), zero, neg(nm), -(nm[0] * by - nm[1] * bx))
    j_0 = d(n0, neg(n0), zero, (n0[0] * by - n0[1] * bx) - (ax * n0[1] - ay * n0[0]))
    j_p = d(zero, npl, npl, ax * npl[1] - ay * npl[0])
    h = 0.5 * (la + lb)  # the node's share of the line's length
    return kappa, (j_m, j_0, j_p), (im, i, ip), h


def _objective(px, py, closed) -> float:
    """Sum of h kappa^2 over the curvature rows (the squared curvature integrated along the line)."""
    zeros = np.zeros_like(px)
    kappa, _, _, h = _curvature_and_jacobian(px, py, zeros, zeros, closed)
    return float(np.sum(h * kappa ** 2))


def _gauss_newton_qp(kappa, jac, idx, h, off, n, closed) -> tuple[Banded, np.ndarray]:
    """(H, f) of sum h (kappa + J (x - off))^2 in x: the curvature linearised at ``off``."""
    H = Banded(n, closed)
    r = kappa - sum(j * off[c] for j, c in zip(jac, idx))  # kappa at x = 0 of the linear model
    f = np.zeros(n)
    for p in range(3):
        np.add.at(f, idx[p], 2.0 * h * jac[p] * r)
        for q in range(p, 3):
            H.add(idx[p], idx[q], 2.0 * h * jac[p] * jac[q])
    return H, f


def min_curvature_line(course: Course, margin, ds: float = 1.0, tol: float = 1e-3,
                       max_outer: int = 30, start: np.ndarray | None = None) -> RacingLine:
    """The minimum-curvature line of ``course`` within ``+-(road_width / 2 - margin)`` of its centreline.

    Args:
        course: the course.
        margin: [m] distance the line keeps from each road edge (the car's half-track and room):
            one value, or one per station (``stations(course, ds)``: a driver's room learned per place).
        ds: [m] station spacing.
        tol: [m] stop when no offset moves more than this between two linearisations.
        max_outer: most linearisations.
        start: [m] offsets per station to start from (another margin's line: fewer linearisations);
            None: the centreline.

    Returns:
        The :class:`RacingLine` (``converged`` False if the linearisations did not settle
        within ``max_outer``; its offsets are within the bounds either way).

    Raises:
        ValueError: if the margin leaves no road (``margin >= road_width / 2``) or ds <= 0, or
            ``margin`` or ``start`` is an array of another length than the stations.
    """
    if not ds > 0.0:
        raise ValueError(f"station spacing must be > 0 m, got {ds}")
    closed = course.closed
    s = stations(course, ds)
    n = len(s)
    margins = np.broadcast_to(np.asarray(margin, float), (n,)) if np.ndim(margin) == 0 else np.asarray(margin, float)
    if margins.shape != (n,):
        raise ValueError(f"{margins.size} margins for the {n} stations of the line")
    half = course.road_width / 2.0 - margins
    if not np.all(half > 0.0):
        raise ValueError(f"a margin of {float(np.max(margins)):g} m leaves no road of the {course.road_width:g} m width")
    rx, ry, hd = (np.asarray(a, float) for a in course.pose(s))
    nx, ny = -np.sin(hd), np.cos(hd)
    lo, hi = -half.copy(), half.copy()
    if not closed:
        lo[0] = hi[0] = 0.0  # the car starts on the centreline
    if start is None:
        off = np.zeros(n)
    else:
        off = np.asarray(start, float)
        if off.shape != (n,):
            raise ValueError(f"{off.size} start offsets for the {n} stations of the line")
        off = np.clip(off, lo, hi)
    value = _objective(rx + off * nx, ry + off * ny, closed)  # (no start: off = 0, the centreline exactly)
    damping = 1e-6  # Levenberg-Marquardt: a proximal term, raised when a step does not pay
    iterations, converged = 0, False
    for iterations in range(1, max_outer + 1):
        kappa, jac, idx, h = _curvature_and_jacobian(rx + off * nx, ry + off * ny, nx, ny, closed)
        H, f = _gauss_newton_qp(kappa, jac, idx, h, off, n, closed)
        scale = max(float(np.mean(H.diagonal())), 1e-12)
        H.add_diagonal(RIDGE * scale)
        while True:
            Hd = H.copy_with_diagonal(damping * scale)
            new, qp_ok = box_qp(Hd, f - damping * scale * off, lo, hi, x0=off)
            new_value = _objective(rx + new * nx, ry + new * ny, closed)
            if new_value <= value * (1.0 + 1e-12) or damping > 1e6:
                break
            damping *= 10.0
        moved = float(np.max(np.abs(new - off)))
        off, value = new, new_value
        damping = max(damping / 10.0, 1e-6)
        if moved < tol and qp_ok:
            converged = True
            break
    x, y = rx + off * nx, ry + off * ny
    step, kappa = polyline_curvature(x, y, closed)
    return RacingLine(s=s, offset=off, x=x, y=y, step=step, curvature=kappa, lower=lo, upper=hi,
                      closed=closed, iterations=iterations, converged=converged)


def line_from_offsets(course: Course, s: np.ndarray, offset: np.ndarray, smooth: float = 0.0) -> RacingLine:
    """A :class:`RacingLine` through given offsets [m] at stations ``s`` [m] (another planner's line).

    ``smooth`` [m]: the curvature averaged over +-``smooth`` along the line (a Hann window), for
    lines with kinks where a planner clipped them to the road (0: as it is).
    """
    s = np.asarray(s, float)
    offset = np.asarray(offset, float)
    rx, ry, hd = (np.asarray(a, float) for a in course.pose(s))
    x, y = rx - offset * np.sin(hd), ry + offset * np.cos(hd)
    step, kappa = polyline_curvature(x, y, course.closed)
    if smooth > 0.0 and len(s) > 2:
        k = max(int(round(smooth / float(np.mean(step)))), 1)
        w = np.hanning(2 * k + 3)[1:-1]
        w /= w.sum()
        ext = np.concatenate((kappa[-k:], kappa, kappa[:k])) if course.closed else \
            np.concatenate((np.full(k, kappa[0]), kappa, np.full(k, kappa[-1])))
        kappa = np.convolve(ext, w, mode="valid")
    half = np.full(len(s), course.road_width / 2.0)
    return RacingLine(s=s, offset=offset, x=x, y=y, step=step, curvature=kappa, lower=-half, upper=half,
                      closed=course.closed, iterations=0, converged=True)


def centre_line(course: Course, ds: float = 1.0) -> RacingLine:
    """The centreline as a :class:`RacingLine` (offset 0), at the same stations."""
    s = stations(course, ds)
    x, y, _ = (np.asarray(a, float) for a in course.pose(s))
    step, kappa = polyline_curvature(x, y, course.closed)
    half = np.full(len(s), course.road_width / 2.0)
    return RacingLine(s=s, offset=np.zeros(len(s)), x=x, y=y, step=step, curvature=kappa, lower=-half,
                      upper=half, closed=course.closed, iterations=0, converged=True)


__all__ = ["Banded", "RacingLine", "box_qp", "centre_line", "line_from_offsets", "min_curvature_line",
           "polyline_curvature", "stations"]
