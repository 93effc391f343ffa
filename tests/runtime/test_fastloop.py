"""The compiled block loop (runtime/fastloop.py) against the Python loop it compiles (Loop.tick).

The Python objects are the reference: every comparison here is np.array_equal / ==, bit for bit.
That holds because the kernels do the Python code's float operations in its order (numba does
not reorder them without fastmath), call the same compiled model and course kernels, and use
the same libm for sin, cos, atan and pow (numpy's float64 ** 2 is libm's pow, which differs
from x * x in the last bit for ~0.1 % of values: the autopilot kernel calls pow too).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from dil_app.config.ecu_calibration import load_ecu
from dil_app.driver.autopilot import Autopilot, AutopilotParams
from dil_app.ecu.ecu import EcuConfig
from dil_app.runtime import fastloop
from dil_app.runtime.loop import Loop, observer
from dil_app.vehicle import layout as L
from dil_app.runtime.pacer import FakeClock, Pacer
from dil_app.runtime.session import lap_timeout, learning_session
from dil_app.track import timer_kernel as TK
from dil_app.track.course import Course, Segment
from dil_app.track.racing_line import stations
from dil_app.track.timing import LapTimer
from dil_app.vehicle.coupling_source import FixedCoupling


class _Capture:
    """A recorder: keeps every output and input row it is given."""

    def __init__(self):
        self.out: list[np.ndarray] = []
        self.inp: list[np.ndarray] = []
        self.ecu: list[np.ndarray] = []

    def begin_lap(self, number, initial_state=None, lap_meta=None):
        pass

    def add(self, outputs, inputs):
        self.out.append(np.array(outputs))
        self.inp.append(np.array(inputs))

    def add_ecu(self, row):
        self.ecu.append(np.array(row))

    def end_lap(self, summary):
        pass

    def rows(self):
        return np.vstack(self.out), np.vstack(self.inp)


def _session(car, course, laps, compiled, coupling=0.0, recorder=None, grip=None, params=None, pilots=None):
    """A learning session on one loop; per lap (LapResult, path, grip and ceiling after learning,
    the lap's observation arrays). ``pilots``: a list the driver is appended to."""
    pilot = Autopilot(car, course, params or AutopilotParams())
    if pilots is not None:
        pilots.append(pilot)
    pilot.name = "autopilot"
    if grip is not None:
        pilot.grip[:] = grip
        pilot.profile = pilot.speed_profile()
    loop = Loop(car, course, pilot, FixedCoupling(coupling), block=10, ecu_steps=10, recorder=recorder)
    loop.allow_compiled = compiled
    out = []
    for n in range(1, laps + 1):
        loop.begin_lap(n)
        path = loop.path
        loop.run_blocks(int(lap_timeout(course) / loop.block_dt))
        lap = loop.end_lap()
        o = pilot.obs
        obs = tuple(np.array(a) for a in (o.max_error, o.max_beta, o.off_road, o.visited, o.min_room))
        pilot.learn(finished=lap.finished)
        out.append((lap, path, pilot.grip.copy(), pilot.ceiling.copy(), obs, loop.k))
    return out


def _assert_same(ref, got):
    assert len(ref) == len(got)
    for (a, pa, ga, ca, oa, ka), (b, pb, gb, cb, ob, kb) in zip(ref, got):
        assert (pa, pb) == ("python", "compiled")
        assert np.array_equal(a.outputs, b.outputs)  # every 10 ms row, bit for bit
        assert (a.time, a.finished, a.valid, a.sectors, a.cones, a.penalty, a.reason) == \
               (b.time, b.finished, b.valid, b.sectors, b.cones, b.penalty, b.reason) or math.isnan(a.time)
        assert (a.off_road_s, a.max_beta, a.driver, ka) == (b.off_road_s, b.max_beta, b.driver, kb)
        for x, y in zip(oa, ob):
            assert np.array_equal(x, y)  # what the autopilot observed in each bin
        assert np.array_equal(ga, gb) and np.array_equal(ca, cb)  # what it learned


def test_autocross_learning_session_is_bit_for_bit(car, autocross):
    ref = _session(car, autocross, 3, compiled=False)
    got = _session(car, autocross, 3, compiled=True)
    _assert_same(ref, got)
    assert [lap.finished for lap, *_ in got] == [True, True, True]
    assert got[2][0].time < got[0][0].time  # it learned


def test_acceleration_course_is_bit_for_bit(car, accel):
    ref = _session(car, accel, 2, compiled=False, coupling=2500.0)
    got = _session(car, accel, 2, compiled=True, coupling=2500.0)
    _assert_same(ref, got)
    assert got[0][0].finished


def _oval() -> Course:
    """A closed course (none is shipped). Its road is 3 m wide: the car starts on the centre line
    and, on a closed course, the autopilot's line is not pinned to it at the start; on a wider
    road the line there lies more than ``wide_error`` (0.7 m) away and the autopilot starts
    "running wide", rejoining at its rejoin speed (``tests/driver/test_autopilot_learning.py``)."""
    return Course([Segment("straight", 40.0), Segment("turn_left", 15 * math.pi, 15.0, 180.0),
                   Segment("straight", 40.0), Segment("turn_left", 15 * math.pi, 15.0, 180.0)],
                  name="oval", closed=True, start_s=0.3, sectors=(60.0, 120.0), road_width=3.0)


def test_closed_course_is_bit_for_bit(car):
    oval = _oval()
    ref = _session(car, oval, 1, compiled=False)
    got = _session(car, oval, 1, compiled=True)
    _assert_same(ref, got)
    assert got[0][0].finished and len(got[0][0].sectors) == 3


def test_a_spin_and_cones_end_the_same(car, autocross):
    """Believing twice the grip it has, the autopilot slides off and spins (or hits cones)."""
    ref = _session(car, autocross, 1, compiled=False, grip=2.5)
    got = _session(car, autocross, 1, compiled=True, grip=2.5)
    _assert_same(ref, got)
    lap = got[0][0]
    assert lap.reason == "spun" or lap.cones > 0 or lap.off_road_s > 0


def test_the_recorder_gets_the_same_rows(car, accel):
    ra, rb = _Capture(), _Capture()
    ref = _session(car, accel, 1, compiled=False, recorder=ra)
    got = _session(car, accel, 1, compiled=True, recorder=rb)
    _assert_same(ref, got)
    (oa, ia), (ob, ib) = ra.rows(), rb.rows()
    assert np.array_equal(oa, ob) and np.array_equal(ia, ib)  # every 1 ms step's outputs and inputs
    assert len(rb.out) < len(ra.out) / 50  # fed after each kernel call, not each block


def test_python_and_compiled_blocks_alternate_within_a_lap(car, autocross):
    """Everything the kernel advances is written back: tick() can take over mid-lap and back."""
    ref = _session(car, autocross, 1, compiled=False)
    pilot = Autopilot(car, autocross, AutopilotParams())
    pilot.name = "autopilot"
    loop = Loop(car, autocross, pilot, FixedCoupling(0.0), block=10, ecu_steps=10)
    loop.begin_lap(1)
    alive = True
    for k in range(200):
        if k % 2:
            alive = loop.run_blocks(37)  # compiled
        else:
            for _ in range(13):
                alive = loop.tick()  # the reference
                if not alive:
                    break
        if not alive:
            break
    if alive:
        loop.run_blocks(int(lap_timeout(autocross) / loop.block_dt))
    lap = loop.end_lap()
    assert np.array_equal(lap.outputs, ref[0][0].outputs)
    assert lap.time == ref[0][0].time and lap.sectors == ref[0][0].sectors


def test_a_call_whose_event_rows_fill_up_returns_alive_and_the_next_goes_on(car, autocross, monkeypatch):
    ref = _session(car, autocross, 1, compiled=False)
    calls = []
    orig = fastloop.run

    def spy(loop, n):
        got = orig(loop, n)
        calls.append((got, [e.kind for e in loop.timer_events]))
        return got

    monkeypatch.setattr(fastloop, "EVENT_ROOM", 0)  # room for one update's events a call: it returns after them
    monkeypatch.setattr(fastloop, "run", spy)
    got = _session(car, autocross, 1, compiled=True)
    _assert_same(ref, got)
    with_events = [(ran, alive, ks) for (ran, alive), ks in calls if ks]
    assert [ks for _, _, ks in with_events] == [["lap_started"], ["sector"], ["sector"], ["lap_finished"]]
    assert [alive for _, alive, _ in with_events] == [True, True, True, False]


def test_a_non_finite_command_ends_both_paths_alike(car, accel):
    ref = _session(car, accel, 1, compiled=False, coupling=math.nan)
    got = _session(car, accel, 1, compiled=True, coupling=math.nan)
    _assert_same(ref, got)
    assert "input cc_cmd is not finite" in got[0][0].reason


def test_the_loop_says_which_path(car, autocross):
    pilot = Autopilot(car, autocross, AutopilotParams())
    pilot.name = "autopilot"

    def loop_with(**kw):
        lp = Loop(car, autocross, pilot, kw.pop("coupling", FixedCoupling(0.0)), **kw)
        lp.begin_lap(1)
        return lp

    assert loop_with().path == "compiled"
    ecu = load_ecu(car, EcuConfig(controller="ytdc"))
    try:
        assert loop_with(coupling=ecu).path == "compiled"  # the ECU ticks inside the block loop
        ecu.compiled = False
        assert "compiled=False" in loop_with(coupling=ecu).path_reason
    finally:
        ecu.close()
    ecu = load_ecu(car, EcuConfig(controller="fuzzy"))
    try:
        assert "the ECU ticks in Python" in loop_with(coupling=ecu).path_reason
        assert "fuzzy" in loop_with(coupling=ecu).path_reason
    finally:
        ecu.close()
    assert loop_with(observers=[observer("x", 10, False, lambda lp: None)]).path == "python"
    assert loop_with(pacer=Pacer(car.dt, clock=FakeClock())).path == "python"
    assert loop_with(block=2).path == "python"
    lp = loop_with()
    lp.allow_compiled = False
    assert lp.path == "python"
    lp = loop_with()
    lp.switch_coupling(FixedCoupling(100.0), "fixed 100")
    assert lp.path_reason == "a coupling switch in flight"
    run = car.run
    car.run = lambda *a, **k: run(*a, **k)  # a wrapped car.run (a benchmark's timer) is honoured
    try:
        assert loop_with().path == "python"
    finally:
        del car.run
    assert loop_with().path == "compiled"


def test_learning_session_uses_the_compiled_path(car, accel, monkeypatch):
    paths = []
    orig = fastloop.run

    def spy(loop, n):
        paths.append(n)
        return orig(loop, n)

    monkeypatch.setattr(fastloop, "run", spy)
    laps, _ = learning_session(car, accel, 1, FixedCoupling(0.0))
    assert paths and laps[0].finished


# ----------------------------------------------------------------------------- the lap timer alone
def _weave(course, n=4000, amp=3.4, wave=23.0, ds=0.3):
    """A reference point weaving across the road edges (cones hit, all wheels off and back),
    10 ms apart: (t, s, dw (n, 4), x, y, yaw)."""
    s = np.arange(n) * ds - 1.0
    d = amp * np.sin(s / wave * 2 * math.pi)
    x, y, h = course.pose(s)
    x, y = x - d * np.sin(h), y + d * np.cos(h)
    dw = d[:, None] + np.array([0.6, -0.6, 0.6, -0.6])[None, :]
    if course.closed:
        s = s % course.length
    return np.arange(n) * 0.01, s, np.ascontiguousarray(dw), x, y, h + 0.2 * np.cos(s / wave * 2 * math.pi)


@pytest.mark.parametrize("which", ["autocross", "oval"])
def test_timer_kernel_matches_the_lap_timer(autocross, which):
    course = autocross if which == "autocross" else _oval()
    t, s, dw, x, y, h = _weave(course, n=4000 if which == "autocross" else 1800)
    ref = LapTimer(course)
    events = []
    for k in range(len(t)):
        events += ref.update(float(t[k]), float(s[k]), dw[k], float(x[k]), float(y[k]), float(h[k]))
    got = LapTimer(course)
    TP, sectors, cones, cone_s, order = TK.constants(got)
    a = TK.pack(got, max_recs=8, max_events=4000)
    TK.update_many(TP, sectors, cones, cone_s, order, a["TS"], a["splits"], a["cones_lap"], a["recs"],
                   a["rec_sectors"], a["ev"], t, s, dw, x, y, h)
    ev = TK.unpack(got, a)
    kinds = {e.kind for e in events}
    assert {"cone_hit", "off_course", "back_on_course", "lap_started"} <= kinds
    assert which == "autocross" or "lap_finished" in kinds
    assert ev == events  # kinds, times, laps, values, indices, messages
    assert got.laps == ref.laps
    for f in ("_t_prev", "_s_prev", "_t_now", "_running", "_done", "_t_start", "_lap_no", "_next_sector",
              "_splits", "_cones_lap", "_valid", "_off"):
        assert getattr(got, f) == getattr(ref, f), f


# ----------------------------------------------------------------------------- planning, compiled
def test_compiled_planning_is_the_python_planning(car, autocross):
    """The autopilot's racing line and speed profile (compiled passes) against its numpy and
    Python loops, on the shipped course and a closed one, for the grip it starts with and for a
    grip learned unevenly."""
    from dil_app.driver.autopilot import racing_line

    rng = np.random.default_rng(14)
    for course in (autocross, _oval()):
        pilot = Autopilot(car, course, AutopilotParams())
        x, y, hd = (np.asarray(a, float) for a in course.pose(pilot.grid))
        half = course.road_width / 2 - pilot.params.edge_margin
        for closed in (course.closed, not course.closed):
            assert np.array_equal(racing_line(x, y, hd, half, closed),
                                  racing_line(x, y, hd, half, closed, compiled=False))
        for grip in (None, rng.uniform(0.3, 1.25, pilot.nbins)):
            if grip is not None:
                pilot.grip[:] = grip
            assert np.array_equal(pilot.speed_profile(), pilot.speed_profile(compiled=False))


# ----------------------------------------------------------------------------- the ECU in the block loop
def _ecu_session(car, course, laps, compiled, controller, estimator, recorder=None):
    """A learning session driven with the ECU: compiled (the block loop with the ECU's tick inside)
    or the pure Python reference (Loop.tick and Ecu(compiled=False)). Per lap as :func:`_session`,
    and the ECU's last signal row and command."""
    pilot = Autopilot(car, course, AutopilotParams())
    pilot.name = "autopilot"
    ecu = load_ecu(car, EcuConfig(controller=controller, estimator=estimator), compiled=compiled)
    loop = Loop(car, course, pilot, ecu, block=10, ecu_steps=10, recorder=recorder)
    loop.allow_compiled = compiled
    out = []
    try:
        for n in range(1, laps + 1):
            loop.begin_lap(n)
            path = loop.path
            loop.run_blocks(int(lap_timeout(course) / loop.block_dt))
            lap = loop.end_lap()
            o = pilot.obs
            obs = tuple(np.array(a) for a in (o.max_error, o.max_beta, o.off_road, o.visited, o.min_room))
            pilot.learn(finished=lap.finished)
            out.append((lap, path, pilot.grip.copy(), pilot.ceiling.copy(), obs, loop.k,
                        ecu.signal_row(), ecu.last_command, dict(ecu.last)))
    finally:
        ecu.close()
    return out


def _assert_same_ecu(ref, got):
    _assert_same([r[:6] for r in ref], [g[:6] for g in got])
    for a, b in zip(ref, got):
        assert a[0].ecu is not None and np.array_equal(a[0].ecu, b[0].ecu)  # every ECU period's signals
        assert len(b[0].ecu) == len(b[0].outputs)
        assert np.array_equal(a[6], b[6]) and a[7] == b[7] and a[8] == b[8]  # ecu.signal_row(), last


@pytest.mark.slow
@pytest.mark.parametrize("controller,estimator", [("svc", "net"), ("svc", "oracle"), ("ytdc", "oracle")])
def test_an_ecu_learning_session_is_bit_for_bit(car, autocross, controller, estimator):
    ref = _ecu_session(car, autocross, 2, False, controller, estimator)
    got = _ecu_session(car, autocross, 2, True, controller, estimator)
    _assert_same_ecu(ref, got)
    assert all(lap.finished for lap, *_ in got)


def test_the_recorder_gets_the_same_ecu_rows(car, accel):
    ra, rb = _Capture(), _Capture()
    ref = _ecu_session(car, accel, 1, False, "svc", "net", recorder=ra)
    got = _ecu_session(car, accel, 1, True, "svc", "net", recorder=rb)
    _assert_same_ecu(ref, got)
    (oa, ia), (ob, ib) = ra.rows(), rb.rows()
    assert np.array_equal(oa, ob) and np.array_equal(ia, ib)
    assert np.array_equal(np.array(ra.ecu), np.array(rb.ecu))  # add_ecu: one row per ECU tick
    assert len(rb.out) < len(ra.out) / 50


def test_ecu_blocks_alternate_with_python_ones_within_a_lap(car, autocross):
    """The block loop hands the ECU's state back: Loop.tick with the Python ECU objects
    (``compiled=False``: EcuKernel.store) and with the compiled tick take over mid-lap, and back."""
    ref = _ecu_session(car, autocross, 1, False, "svc", "net")
    pilot = Autopilot(car, autocross, AutopilotParams())
    pilot.name = "autopilot"
    ecu = load_ecu(car, EcuConfig(controller="svc", estimator="net"))
    loop = Loop(car, autocross, pilot, ecu, block=10, ecu_steps=10)
    loop.begin_lap(1)
    alive = True
    paths = set()
    try:
        for k in range(300):
            if k % 2:
                ecu.compiled = True
                paths.add(loop.path)
                alive = loop.run_blocks(29 + k % 7)  # the block loop, the ECU inside
                assert np.array_equal(ecu.signal_row(), loop._ecu_list[-1])
            else:
                ecu.compiled = k % 4 == 0  # the Python objects every other time
                paths.add(ecu.path)
                for _ in range(11):
                    alive = loop.tick()  # the reference
                    if not alive:
                        break
            if not alive:
                break
        ecu.compiled = True
        if alive:
            loop.run_blocks(int(lap_timeout(autocross) / loop.block_dt))
        lap = loop.end_lap()
    finally:
        ecu.close()
    assert paths == {"compiled", "python"}
    r = ref[0][0]
    assert np.array_equal(lap.outputs, r.outputs) and np.array_equal(lap.ecu, r.ecu)
    assert lap.time == r.time and lap.sectors == r.sectors
    assert np.array_equal(ecu.signal_row(), ref[0][6])


def test_the_understeer_lift_is_bit_for_bit_and_eases_the_throttle(car, autocross):
    """Over-grip (2.5 of the estimate: the fronts past their peak in the corners) with the lift on:
    the compiled and Python loops agree, and the lift took throttle off where the fronts were past
    ``understeer_slip`` of their peak (and nowhere else) against the same lap without it."""
    lift = AutopilotParams(understeer_lift=15.0, understeer_slip=0.8)
    ref = _session(car, autocross, 1, compiled=False, grip=2.5, params=lift)
    got = _session(car, autocross, 1, compiled=True, grip=2.5, params=lift)
    _assert_same(ref, got)
    plain = _session(car, autocross, 1, compiled=True, grip=2.5)[0][0].outputs
    lifted = got[0][0].outputs
    n = min(len(plain), len(lifted))
    first = int(np.argmax(plain[:n, L.O_THROTTLE] != lifted[:n, L.O_THROTTLE]))  # the first row they differ
    assert first > 0 and plain[first, L.O_THROTTLE] > lifted[first, L.O_THROTTLE]
    peak = Autopilot(car, autocross).front_peak_slip
    a_f = 0.5 * np.abs(plain[first - 10:first + 1, L.O_ALPHA:L.O_ALPHA + 2]).sum(axis=1) / peak
    assert (a_f > 0.8).any()  # the driver period before: its fronts past 0.8 of their peak
    assert 0.05 < peak < 0.2  # [rad] the MF front tire's peak slip angle at its static load


@pytest.mark.slow  # two laps of the autocross on each path, and the line planned again between them
def test_room_learned_on_the_min_curvature_line_is_bit_for_bit_and_moves_the_line_in(car, autocross):
    """Over-grip (1.6 of the estimate) on the min-curvature line: the first lap's cones, wheels off
    and near misses give those bins room, the line is planned again with it, and the second lap
    drives the new line: the compiled and Python loops agree on both laps."""
    p = AutopilotParams(line="min-curvature")
    pilots: list = []
    ref = _session(car, autocross, 2, compiled=False, grip=1.6, params=p, pilots=pilots)
    got = _session(car, autocross, 2, compiled=True, grip=1.6, params=p, pilots=pilots)
    _assert_same(ref, got)
    a, b = pilots
    assert np.array_equal(a.room, b.room) and np.array_equal(a.offset, b.offset)
    assert got[0][0].cones > 0 or got[0][0].off_road_s > 0  # the over-grip lap went wide somewhere
    roomy = np.flatnonzero(b.room > 0.0)
    assert len(roomy) > 0 and b.room.max() <= p.room_max + 1e-12
    fresh = Autopilot(car, autocross, p)
    half = autocross.road_width / 2 - p.edge_margin
    st = stations(autocross, p.ds)  # the line's own stations (the grid's offsets are interpolated from them)
    k = np.minimum((st / p.bin_length).astype(int), b.nbins - 1)
    assert np.all(np.abs(b._line_stations) <= half - b.room[k] + 1e-9)  # within the room it learned
    moved = np.abs(b._line_stations - fresh._line_stations)
    assert moved[np.isin(k, roomy)].max() > 0.1  # the line moved in where it had been too close
