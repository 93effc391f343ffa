"""The compiled block loop: many of :meth:`Loop.tick <dil_app.runtime.loop.Loop.tick>`'s blocks in
one numba call, for headless sessions (issue 14).

:func:`run_blocks` (the kernel) runs up to ``nmax`` blocks and stops at the first event that
ends the lap: the finish line, a spin, a non-finite input or state (what ``Car.run`` raises as
:class:`~dil_app.errors.SimulationError`). Per block it does what ``Loop.tick`` does, in the
same order and with the same arithmetic:

1. the autopilot's control (:func:`dil_app.driver.autopilot_kernel.control`: pure pursuit /
   Stanley steering, counter-steer, steering-rate limit, the speed profile with preview, the
   longitudinal controller's feet and gears, the observation bookkeeping for learning);
2. the contact points' lateral offsets and the surface under each tire (``mu_at_offset``);
3. the coupling source's ECU period (:func:`coupling_period`, the *ECU slot*, below);
4. the car's steps (``model.run``, the function ``Car.run`` calls, with its input and state
   checks);
5. the rows the loop keeps (``_rows``, one per ECU period) and, for a recorder, every step's
   output and input rows; off-road time, the largest body slip, the lap timer
   (:func:`dil_app.track.timer_kernel.update`; a cone hit or a wheel off marks the bin).

:func:`run` packs a :class:`~dil_app.runtime.loop.Loop` into the kernel's arrays, calls it and
writes everything back into the same Python objects (the autopilot, its longitudinal
controller and observations, the lap timer and its LapRecords, the loop's counters and rows,
the recorder), so the Python path (``Loop.tick``) stays the reference implementation and the
two can alternate block by block. A flying lap (:meth:`Loop.continue_lap
<dil_app.runtime.loop.Loop.continue_lap>`) needs nothing of its own here: what it carries over
(the car state and time, the autopilot's hands and feet, the lap timer, the ECU's state and the
rows its next tick samples) is what a call packs from the loop anyway. :func:`why_python` says when the compiled path does not
apply (then the loop ticks in Python): anything not built in (a driver other than the
autopilot, a coupling source other than :class:`~dil_app.vehicle.coupling_source.FixedCoupling`
or an :class:`~dil_app.ecu.ecu.Ecu` on its compiled tick, observers, a pacer, a switch in
flight, a wrapped method). ``DIL_LOOP=python`` in the environment turns the compiled path off.

The ECU slot
------------
Every ECU period (``ecu_steps`` model steps; the compiled path requires one block per period)
:func:`coupling_period` fills the command column for the next period's steps, ``cc[0:ecu_steps]``
[MBengt], from the time ``t`` [s] of the last output row and the output rows of the period just
run (``rows``, shape (ecu_steps, O_SIZE); at a lap's first tick the single row of the first step,
``LS[LS_FIRST_N]`` rows).
With a :class:`~dil_app.vehicle.coupling_source.FixedCoupling` it writes the fixed command
``LP[LP_CC]``. With an :class:`~dil_app.ecu.ecu.Ecu` whose compiled tick applies
(:func:`dil_app.ecu.kernel_host.why_python` is None; ``LP[LP_ECU]`` set) it does what
``Ecu.command_column`` does: :func:`dil_app.ecu.kernel.ecu_tick` over ``rows`` at ``t`` (the
ECU's arrays ``P, C, CI, S`` from its :class:`~dil_app.ecu.kernel_host.EcuKernel`, updated in
place) with the tick's signals into row ``b`` of a (blocks, n_signals) array, then
:func:`dil_app.ecu.kernel.command_profile` at ``t + (1 .. ecu_steps) dt`` (the 25 ms transport
delay) into ``cc``. After the call :func:`run` puts the signal rows where ``Loop.tick`` puts them
(``loop._ecu_list`` for ``LapResult.ecu``, one per period whose block ran; ``recorder.add_ecu``
one per tick), the last into ``ecu.last`` / ``signal_row()``, and sets ``ecu.t`` and its last
command. The ECU's state stays in its kernel's arrays (loaded), as after ``Ecu.tick`` on the
compiled path: a following ``Loop.tick`` continues from it, and ``kernel_host.select`` hands it
to the Python objects when the ECU goes to its Python path. The pre-drawn sensor noise is
refilled before a call; a call stops, alive (``NOISE_LOW``), before a tick that might run out
of it. An ECU tick's error (a non-finite command, time going back) stops the call and raises
the ValueError ``Ecu.tick`` raises. Anything else (a plugin or the fuzzy controller, a
python-can bus, injected faults, an ECU method wrapped, a controller switch in flight) keeps
the loop ticking in Python, and ``loop.path_reason`` says why.

Arrays (float64; indices are the named constants here): ``LP`` the loop's constants (``LP_*``),
``LS`` its state (``LS_*``); the driver's and the timer's arrays are described in their modules.
"""

from __future__ import annotations

import math
import os

import numpy as np
from numba import njit

from dil_app.driver import autopilot_kernel as AK
from dil_app.ecu import kernel as EK
from dil_app.ecu import kernel_layout as EKL
from dil_app.errors import SimulationError
from dil_app.track import kernels as K
from dil_app.track import timer_kernel as TK
from dil_app.vehicle import layout as L
from dil_app.vehicle import model

# DIL_LOOP=python: every loop ticks in Python (the reference path), e.g. to time the difference
ENABLED = os.environ.get("DIL_LOOP", "").lower() != "python"

CHUNK_BLOCKS = 1000  # [blocks] per kernel call (10 s of 10 ms blocks): Python's share is ~0.1 ms a call
CHUNK_BLOCKS_RECORDING = 200  # [blocks] with a recorder: the 1 ms rows of 2 s a call (~2 MB)
EVENT_ROOM = 256  # [rows] timing events a call can hold (it returns early, alive, when nearly full)

# --- LP: the loop's constants
LP_BLOCK = 0  # [steps] model steps per block (= the ECU period on the compiled path)
LP_BLOCK_DT = 1  # [s] the driver's period
LP_ROAD_HALF = 2  # [m] half the road width
LP_MARGIN_WIDTH = 3  # [m]
LP_MU_ROAD = 4  # [-] friction on the road, margin, outside (course.mu_at_offset)
LP_MU_MARGIN = 5
LP_MU_OUTSIDE = 6
LP_HX = 7  # [m] x of the four contact points from the CG, FL FR RL RR (4 slots)
LP_HY = 11  # [m] y of the four contact points (4 slots)
LP_STOP_SPUN = 15  # 0/1: a spin ends the run
LP_KEEP_ROWS = 16  # 0/1: keep the last row of every ECU period (LapResult.outputs)
LP_RECORD = 17  # 0/1: every step's output and input rows for the recorder
LP_CC = 18  # [MBengt] the fixed coupling command
LP_SPIN_BETA = 19  # [rad] loop.SPIN_BETA
LP_SPIN_SPEED = 20  # [m/s] loop.SPIN_SPEED
LP_ECU = 21  # 0/1: the coupling source is the ECU's compiled tick (else the fixed command LP_CC)
LP_SIZE = 22

# --- LS: the loop's state
LS_K = 0  # [steps] loop.k
LS_OFF_TIME = 1  # [s] loop.off_time
LS_MAX_BETA = 2  # [rad] loop.max_beta
LS_S = 3  # [m] loop.s
LS_D = 4  # [m] loop.d
LS_DW = 5  # [m] loop.dw, the contact points' lateral offsets (4 slots)
LS_BLOCKS = 9  # [-] blocks this call ran (the one that failed included)
LS_NROWS = 10  # [-] rows written to ``rows``
LS_NREC = 11  # [-] steps written to ``rec_out`` / ``rec_in``
LS_LAST = 12  # [-] ping-pong buffer of the last block run (-1: none this call)
LS_ERR_KIND = 13  # 0 none, ERR_INPUT, ERR_STATE
LS_ERR_START = 14  # [steps] S_STEP before the failing block
LS_ERR_ROW = 15  # [-] the failing row (input) or the steps done (state)
LS_ERR_COL = 16  # [-] the input column that was not finite
LS_FIRST_N = 17  # [rows] rows of ``blk[0]`` the first ECU period of the call samples (a lap's first: 1)
LS_ECU_ERR = 18  # the ECU tick's error code (kernel.ERR_*), 0 none
LS_ECU_T = 19  # [s] the time of the ECU tick that failed
LS_SIZE = 20

ERR_INPUT, ERR_STATE = 1, 2

# kernel results
RAN, FINISHED, SPUN, DIVERGED, EVENTS_FULL, NOISE_LOW, ECU_ERROR = 0, 1, 2, 3, 4, 5, 6


@njit(cache=True)
def coupling_period(LP, rows, t, cc, ecu, b):
    """The ECU slot (see the module doc): the next period's per-step commands [MBengt] into ``cc``;
    with the ECU (``LP_ECU``) its tick into signal row ``b``. Returns the ECU tick's error code (0 ok)."""
    if LP[LP_ECU] > 0.5:
        EP, EC, ECI, ES, times, tt, sigs = ecu
        err = EK.ecu_tick(t, rows, EP, EC, ECI, ES, sigs[b])
        if err != 0:
            return err
        for i in range(times.shape[0]):
            tt[i] = t + times[i]
        EK.command_profile(ES, EC, tt, cc)
        return 0
    cc[:] = LP[LP_CC]
    return 0


@njit(cache=True)
def _mu_at_offset(LP, d):
    """Course.mu_at_offset(d)."""
    a = abs(d)
    half = LP[LP_ROAD_HALF]
    if a <= half:
        return LP[LP_MU_ROAD]
    if a <= half + LP[LP_MARGIN_WIDTH]:
        return LP[LP_MU_MARGIN]
    return LP[LP_MU_OUTSIDE]


@njit(cache=True)
def _physics(S, U, P, T, blk, LS):
    """Car.run(S, U, 1) into ``blk``: True if every step ran; else the error into LS (as Car.run's
    checks: the first non-finite input (row-major) stops before its row, a non-finite state
    after the step that made it)."""
    n = U.shape[0]
    start = S[L.S_STEP]
    bad_row = -1
    bad_col = -1
    for r in range(n):
        for c in range(U.shape[1]):
            if not math.isfinite(U[r, c]):
                bad_row = r
                bad_col = c
                break
        if bad_row >= 0:
            break
    if bad_row >= 0:
        done = model.run(S, U[:bad_row], P, T, blk, 1) if bad_row > 0 else 0
        if done == bad_row:
            LS[LS_ERR_KIND] = ERR_INPUT
            LS[LS_ERR_START] = start
            LS[LS_ERR_ROW] = bad_row
            LS[LS_ERR_COL] = bad_col
            return False
    else:
        done = model.run(S, U, P, T, blk, 1)
    if done < n:
        LS[LS_ERR_KIND] = ERR_STATE
        LS[LS_ERR_START] = start
        LS[LS_ERR_ROW] = done
        return False
    return True


@njit(cache=True)
def run_blocks(nmax, car, course_arrs, pilot, timer, LP, LS, out, U, cc, blk, rows, rec_out, rec_in, ecu):
    """Up to ``nmax`` blocks of Loop.tick (see the module doc); returns RAN, FINISHED, SPUN,
    DIVERGED or EVENTS_FULL (alive, the event rows nearly full). ``out`` (O_SIZE,) is the last
    output row (updated), ``U`` (block, U_SIZE) and ``cc`` (block,) scratch, ``blk`` (2, block,
    O_SIZE) the ping-pong block buffers; ``ecu`` the ECU's arrays (P, C, CI, S, the period's step
    times, their scratch, the (nmax, n_signals) signal rows), placeholders with a fixed command.
    With the ECU a call stops, alive (NOISE_LOW), before a block whose tick might run out of
    the pre-drawn noise (the Python side refills it)."""
    S, P, T = car
    AP, GP, best, upshift, total_ratio, mass_eq, grid, DS, obs = pilot
    TP, sectors, cones, cone_s, cone_order, TS, splits, cones_lap, recs, rec_sectors, ev, lines = timer
    n = int(LP[LP_BLOCK])
    block_dt = LP[LP_BLOCK_DT]
    keep = LP[LP_KEEP_ROWS] > 0.5
    record = LP[LP_RECORD] > 0.5
    dw = np.empty(4)
    last = int(LS[LS_LAST])
    first_n = int(LS[LS_FIRST_N])
    with_ecu = LP[LP_ECU] > 0.5
    ES = ecu[3]
    ev_limit = ev.shape[0] - TK.EV_PER_UPDATE
    for b in range(nmax):
        if with_ecu and ES[EKL.F_NOISE_POS] > ES[EKL.F_NOISE_N] - EKL.MAX_DRAWS:
            return NOISE_LOW  # as Ecu.tick would refill first: the Python side does
        LS[LS_BLOCKS] = b + 1
        steer, thr, brk, clu, gear = AK.control(course_arrs, AP, GP, best, upshift, total_ratio, mass_eq, P,
                                                grid, DS, obs, out, block_dt)
        s = DS[AK.D_S]
        d = DS[AK.D_D]
        _, _, hd = K.pose_kernel(course_arrs, s)
        dpsi = out[L.O_YAW] - hd
        sp = math.sin(dpsi)
        cp = math.cos(dpsi)
        for i in range(4):
            dw[i] = d + sp * LP[LP_HX + i] + cp * LP[LP_HY + i]
        mu0 = _mu_at_offset(LP, dw[0])
        mu1 = _mu_at_offset(LP, dw[1])
        mu2 = _mu_at_offset(LP, dw[2])
        mu3 = _mu_at_offset(LP, dw[3])
        # the ECU slot: this block is one ECU period; the rows it samples are the last block's
        m = n if last >= 0 else first_n
        prev = blk[max(last, 0), :m]
        t_ecu = out[L.O_TIME]
        err = coupling_period(LP, prev, t_ecu, cc, ecu, b)
        if err != 0:
            LS[LS_ECU_ERR] = err
            LS[LS_ECU_T] = t_ecu
            return ECU_ERROR
        for k in range(n):
            U[k, L.U_STEER] = steer
            U[k, L.U_THROTTLE] = thr
            U[k, L.U_BRAKE] = brk
            U[k, L.U_CLUTCH] = clu
            U[k, L.U_GEAR] = gear
            U[k, L.U_CC_CMD] = cc[k]
            U[k, L.U_MU] = mu0
            U[k, L.U_MU + 1] = mu1
            U[k, L.U_MU + 2] = mu2
            U[k, L.U_MU + 3] = mu3
        cur = 0 if last != 0 else 1
        ok = _physics(S, U, P, T, blk[cur], LS)
        LS[LS_K] += n
        if not ok:
            return DIVERGED
        last = cur
        LS[LS_LAST] = last
        B = blk[cur]
        out[:] = B[n - 1]
        if keep:
            r = int(LS[LS_NROWS])
            rows[r, :] = out
            LS[LS_NROWS] = r + 1
        if record:
            m = int(LS[LS_NREC])
            rec_out[m:m + n, :] = B
            rec_in[m:m + n, :] = U
            LS[LS_NREC] = m + n
        LS[LS_S] = s
        LS[LS_D] = d
        for i in range(4):
            LS[LS_DW + i] = dw[i]
        half = LP[LP_ROAD_HALF]
        if abs(dw[0]) > half or abs(dw[1]) > half or abs(dw[2]) > half or abs(dw[3]) > half:
            LS[LS_OFF_TIME] += block_dt
            AK.note_off_road(AP, DS, obs)
        beta = abs(out[L.O_BETA])
        if beta > LS[LS_MAX_BETA]:  # noqa: PLR1730 - as Loop.tick
            LS[LS_MAX_BETA] = beta
        e0 = int(TS[TK.TS_NEV])
        finished = TK.update(TP, sectors, cones, cone_s, cone_order, TS, splits, cones_lap, recs, rec_sectors,
                             ev, out[L.O_TIME], s, dw, out[L.O_X], out[L.O_Y], out[L.O_YAW], lines)
        for e in range(e0, int(TS[TK.TS_NEV])):
            if ev[e, TK.EV_KIND] == TK.K_CONE_HIT:
                AK.note_off_road(AP, DS, obs)  # a cone is as bad as a wheel off
        if finished:
            return FINISHED
        if LP[LP_STOP_SPUN] > 0.5 and beta > LP[LP_SPIN_BETA] and out[L.O_SPEED] < LP[LP_SPIN_SPEED]:
            return SPUN
        if TS[TK.TS_NEV] > ev_limit:
            return EVENTS_FULL
    return RAN


# ---------------------------------------------------------------------------- Python side
def _qualname(fn) -> str:
    return getattr(getattr(fn, "__func__", fn), "__qualname__", "")


def why_python(loop) -> str:
    """Why ``loop``'s next blocks tick in Python; "" when the compiled block loop applies."""
    from dil_app.driver.autopilot import Autopilot
    from dil_app.driver.longitudinal import Longitudinal
    from dil_app.ecu.ecu import Ecu
    from dil_app.track.course import Course
    from dil_app.vehicle.coupling_source import FixedCoupling
    from dil_app.vehicle.pack import Car

    if not ENABLED:
        return "DIL_LOOP=python"
    if not getattr(loop, "allow_compiled", True):
        return "the compiled path is turned off for this loop"
    if not loop.in_lap:
        return "no lap under way"
    if loop.pacer.paced:
        return "paced (the pacer runs between blocks)"
    if loop.paused:
        return "paused"
    if loop.observers:
        return "observers run between blocks"
    if loop.block != loop.ecu_steps:
        return "blocks shorter than the ECU period"
    if loop._pending is not None or loop._handover is not None:
        return "a coupling switch in flight"
    cpl = loop.coupling
    if type(cpl) is Ecu:
        why = _ecu_why(cpl)
        if why:
            return f"the ECU ticks in Python: {why}"
    elif type(cpl) is not FixedCoupling:
        return (f"coupling source {type(cpl).__name__} (only a fixed command or the built-in Ecu "
                "is compiled)")
    drv = loop.driver
    if type(drv) is not Autopilot or _qualname(Autopilot.control) != "Autopilot.control" or \
            _qualname(Autopilot.note_off_road) != "Autopilot.note_off_road" or "control" in vars(drv):
        return f"driver {type(drv).__name__} (only the autopilot is compiled)"
    if type(drv.long) is not Longitudinal or _qualname(Longitudinal.update) != "Longitudinal.update":
        return "the autopilot's longitudinal controller is not the built-in one"
    if not AK.obs_compatible(drv):
        return "the autopilot's observation arrays are not the kernel's dtypes"
    if type(loop.car) is not Car or _qualname(loop._run) != "Car.run" or \
            getattr(loop._run, "__self__", None) is not loop.car:
        return "the car's run is wrapped"
    if _qualname(type(loop).tick) != "Loop.tick":
        return "Loop.tick is wrapped"
    if not TK.compatible(loop.timer):
        return "the lap timer is not the built-in one"
    if type(loop.course) is not Course:
        return "the course is not a Course"
    return ""


# the Ecu methods the loop calls in a period (coupling_inputs): the compiled path does what they do
_ECU_METHODS = ("tick", "command", "command_column", "command_profile", "signal_row")


def _ecu_why(ecu) -> str | None:
    """Why the ECU ``ecu`` cannot tick inside the block loop (None: it can)."""
    from dil_app.ecu import kernel_host
    from dil_app.ecu.ecu import Ecu

    for name in _ECU_METHODS:
        if name in vars(ecu):
            return f"Ecu.{name} is replaced on the instance"
        if _qualname(getattr(Ecu, name)) != f"{_base_of(name)}.{name}":
            return f"Ecu.{name} is wrapped"
    return kernel_host.why_python(ecu)


def _base_of(name: str) -> str:
    """The class that defines the Ecu method ``name`` (command_column is the base class's)."""
    return "CouplingSource" if name == "command_column" else "Ecu"


class _Static:
    """What a loop's kernel calls share (the car's, the course's, the autopilot's, the timer's
    constants), built once per (car, course, driver, timer)."""

    def __init__(self, loop):
        car, course, pilot = loop.car, loop.course, loop.driver
        self.key = _key(loop)
        self.car = (loop.S, car.P, car.T)
        self.pilot_consts = AK.constants(pilot)
        self.timer_consts = TK.constants(loop.timer)
        self.lines = TK.scratch_lines()
        from dil_app.runtime.loop import SPIN_BETA, SPIN_SPEED

        LP = np.zeros(LP_SIZE)
        LP[LP_BLOCK] = loop.block
        LP[LP_BLOCK_DT] = loop.block_dt
        LP[LP_ROAD_HALF] = course.road_width / 2
        LP[LP_MARGIN_WIDTH] = course.margin_width
        LP[LP_MU_ROAD] = course.mu_road
        LP[LP_MU_MARGIN] = course.mu_margin
        LP[LP_MU_OUTSIDE] = course.mu_outside
        LP[LP_HX:LP_HX + 4] = loop._hx
        LP[LP_HY:LP_HY + 4] = loop._hy
        LP[LP_SPIN_BETA] = SPIN_BETA
        LP[LP_SPIN_SPEED] = SPIN_SPEED
        self.LP = LP
        n = loop.block
        self.U = np.zeros((n, L.U_SIZE))
        self.cc = np.zeros(n)
        self.blk = np.zeros((2, n, L.O_SIZE))
        self.ecu_times = np.array(loop._ecu_times, dtype=float)  # [s] the period's steps after a tick
        self.ecu_tt = np.zeros(n)
        self.no_ecu = (np.zeros(1), np.zeros(1), np.zeros(1, np.int64), np.zeros(EKL.F_SIZE), self.ecu_times,
                       self.ecu_tt, np.zeros((0, len(EKL.SIGNAL_NAMES))))


def _key(loop) -> tuple:
    """The objects a _Static was built from (held, so none is freed and its id reused)."""
    return loop.car, loop.course, loop.driver, loop.driver.long, loop.timer


def _static(loop) -> _Static:
    st = getattr(loop, "_fast_static", None)
    if st is None or any(a is not b for a, b in zip(st.key, _key(loop))):
        st = _Static(loop)
        loop._fast_static = st
    st.car = (loop.S, loop.car.P, loop.car.T)  # a new lap has a new state array
    return st


def run(loop, nmax: int) -> tuple[int, bool]:
    """Run up to ``nmax`` blocks of ``loop`` in the kernel (call only when :func:`why_python` is "").

    Returns (blocks run, alive): as ``nmax`` calls of ``loop.tick()`` would, stopping after the
    one that returned False; the loop, its driver, timer and recorder are left as they would.
    The timer's events of the call (what its updates returned) are in ``loop.timer_events``."""
    st = _static(loop)
    pilot = loop.driver
    n = loop.block
    grid, DS, obs = AK.pack(pilot)
    ta = TK.pack(loop.timer, max_events=EVENT_ROOM + TK.EV_PER_UPDATE)
    LP = st.LP
    LP[LP_STOP_SPUN] = 1.0 if loop.stop_spun else 0.0
    LP[LP_KEEP_ROWS] = 1.0 if loop.keep_rows else 0.0
    record = loop.recorder is not None
    LP[LP_RECORD] = 1.0 if record else 0.0
    ecu = loop.coupling if _is_ecu(loop) else None
    if ecu is not None:
        from dil_app.ecu import kernel_host

        ek = kernel_host.select(ecu)  # loads the state from the Python objects if they had it
        ES = ek.S
        if ES[EKL.F_NOISE_POS] > ES[EKL.F_NOISE_N] - EKL.MAX_DRAWS * nmax:
            ek.refill()  # as Ecu.tick does, early: the draws are the same
        sigs = np.empty((nmax, len(EKL.SIGNAL_NAMES)))
        ecu_arrs = (ek.P, ek.C, ek.CI, ES, st.ecu_times, st.ecu_tt, sigs)
        LP[LP_ECU] = 1.0
        LP[LP_CC] = 0.0
    else:
        ecu_arrs = st.no_ecu
        LP[LP_ECU] = 0.0
        LP[LP_CC] = float(loop.coupling.value)
    LS = np.zeros(LS_SIZE)
    LS[LS_K] = loop.k
    LS[LS_OFF_TIME] = loop.off_time
    LS[LS_MAX_BETA] = loop.max_beta
    LS[LS_LAST] = -1
    out = np.array(loop.out, dtype=float)
    first = loop._ecu_rows[-n:]
    st.blk[0, :len(first)] = first  # what the ECU slot samples first (a lap's first tick: one row)
    LS[LS_FIRST_N] = len(first)
    rows = np.empty((nmax if loop.keep_rows else 0, L.O_SIZE))
    rec_out = np.empty((nmax * n if record else 0, L.O_SIZE))
    rec_in = np.empty((nmax * n if record else 0, L.U_SIZE))
    AP, GP, best, upshift, total_ratio, mass_eq = st.pilot_consts
    TP, sectors, cones, cone_s, cone_order = st.timer_consts
    timer_arrs = (TP, sectors, cones, cone_s, cone_order, ta["TS"], ta["splits"], ta["cones_lap"], ta["recs"],
                  ta["rec_sectors"], ta["ev"], st.lines)
    code = run_blocks(int(nmax), st.car, loop.course.arrays, (AP, GP, best, upshift, total_ratio, mass_eq, grid, DS, obs),
                      timer_arrs, LP, LS, out, st.U, st.cc, st.blk, rows, rec_out, rec_in, ecu_arrs)
    # ---- back into the Python objects
    ran = int(LS[LS_BLOCKS])
    AK.unpack(pilot, DS)
    loop.timer_events = TK.unpack(loop.timer, ta)
    if ran:
        loop._drivers.add(pilot.name)
    loop.k = int(LS[LS_K])
    last = int(LS[LS_LAST])
    if last >= 0:
        loop.block_out = st.blk[last].copy()
        loop.out = loop.block_out[-1]
        loop._ecu_rows = loop.block_out
        loop.off_time = float(LS[LS_OFF_TIME])
        loop.max_beta = float(LS[LS_MAX_BETA])
        loop.s, loop.d = float(LS[LS_S]), float(LS[LS_D])
        loop.dw = [float(v) for v in LS[LS_DW:LS_DW + 4]]
    ticked = ran - 1 if code == ECU_ERROR else ran  # ECU periods ticked (the failing one not)
    if ran:
        loop._ecu_fill = 0
        loop._ecu_left = loop.ecu_steps if code == DIVERGED else 0
    nrows = int(LS[LS_NROWS])
    if ecu is None:
        if ran:
            loop._cc = float(loop.coupling.value)
    elif ticked:
        # the ECU as its last tick left it (its state stays in the kernel's arrays, loaded)
        row = sigs[ticked - 1]
        ecu._sig[:] = row
        ecu.t = float(row[EKL.G_ECU_TIME])
        ecu._last_command = float(row[EKL.G_CMD_SHAPED])
        loop._cc = st.cc.copy()
        if loop.recorder is not None:
            for i in range(ticked):
                loop.recorder.add_ecu(sigs[i])
        if nrows:
            loop._ecu_list.extend(sigs[:nrows])  # the signal row of every period whose block ran
    if nrows:
        loop._rows.extend(rows[:nrows])
    nrec = int(LS[LS_NREC])
    if nrec:
        loop.recorder.add(rec_out[:nrec], rec_in[:nrec])
    if code == FINISHED:
        loop.finished = True
        loop.reason = "finished"
    elif code == SPUN:
        loop.reason = "spun"
    elif code == DIVERGED:
        loop.reason = str(_error(loop, LS))
    elif code == ECU_ERROR:
        t = float(LS[LS_ECU_T])
        if int(LS[LS_ECU_ERR]) == EKL.ERR_NOT_FINITE:  # what EcuKernel.tick raises
            raise ValueError(f"output shaping: raw command is not finite ({float(ES[EKL.F_ERR_VALUE])}) "
                             f"at t = {t:.3f} s")
        raise ValueError(f"transport delay: tick at t = {t} s is earlier than the last one")
    return ran, code in (RAN, EVENTS_FULL, NOISE_LOW)


def _is_ecu(loop) -> bool:
    """True when the loop's coupling source is an Ecu (ticking compiled: run is called only then)."""
    from dil_app.ecu.ecu import Ecu

    return type(loop.coupling) is Ecu


def _error(loop, LS) -> SimulationError:
    """The SimulationError Car.run would have raised for the failing block."""
    dt = loop.car.dt
    start = int(LS[LS_ERR_START])
    row = int(LS[LS_ERR_ROW])
    if int(LS[LS_ERR_KIND]) == ERR_INPUT:
        return SimulationError(start + row + 1, (start + row + 1) * dt,
                               f"input {L.INPUTS.names()[int(LS[LS_ERR_COL])].lower()}")
    S = loop.S
    names = L.STATE.names()
    bad = [names[k] for k in range(S.size) if not np.isfinite(S[k])]
    what = ", ".join(bad[:4]) + (f" and {len(bad) - 4} more" if len(bad) > 4 else "")
    return SimulationError(start + row + 1, (start + row + 1) * dt, what or "state")


# blocks run by run_loop_blocks on each path since the process started (benchmarks, `dil autopilot`)
BLOCKS = {"compiled": 0, "python": 0}


def run_loop_blocks(loop, n: int) -> bool:
    """``n`` blocks of ``loop`` (fewer if the lap ends): compiled chunks while :func:`why_python`
    allows, else ``loop.tick()``; False when the lap has ended."""
    left = int(n)
    while left > 0:
        if why_python(loop):
            left -= 1
            BLOCKS["python"] += 1
            if not loop.tick():
                return False
            continue
        chunk = CHUNK_BLOCKS_RECORDING if loop.recorder is not None else CHUNK_BLOCKS
        ran, alive = run(loop, min(left, chunk))
        left -= ran
        BLOCKS["compiled"] += ran
        if not alive:
            return False
    return True


__all__ = ["BLOCKS", "ENABLED", "coupling_period", "run", "run_blocks", "run_loop_blocks", "why_python"]
