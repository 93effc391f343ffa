"""The autopilot's learning rule (no dead band), its rejoin and launch off the line, and the
commands that use it: the default controller line and ``dil evaluate-driver``'s table."""

from __future__ import annotations

import math

import numpy as np
import pytest

from dil_app.cli import main
from dil_app.config.vehicle_file import load_vehicle
from dil_app.driver.autopilot import Autopilot, AutopilotParams, LapObservation
from dil_app.runtime.loop import Loop
from dil_app.runtime.session import TICK, lap_timeout
from dil_app.track.course import Course, Segment
from dil_app.vehicle import layout as L
from dil_app.vehicle.coupling_source import FixedCoupling
from dil_app.vehicle.pack import Car


@pytest.fixture(scope="module")
def car():
    return Car.from_vehicle(load_vehicle("fs_racecar"))


def _small_course() -> Course:
    return Course([Segment("straight", 60.0), Segment("turn_left", 15 * math.pi / 2, 15.0, 90.0),
                   Segment("straight", 60.0)], name="bend", sectors=(), cone_spacing=0.0)


def _observed(pilot: Autopilot, beta: dict[int, float], error: dict[int, float] | None = None,
              off: tuple[int, ...] = ()) -> None:
    """A lap's observation: the listed bins visited with that slip beyond the line's own [rad]."""
    o = LapObservation.empty(pilot.nbins)
    for b, x in beta.items():
        o.visited[b] = True
        o.max_beta[b] = x
        o.max_error[b] = (error or {}).get(b, 0.1)
    for b in off:
        o.off_road[b] = True
    pilot.obs = o


def test_a_bin_in_the_old_dead_band_gains_by_its_margin_and_a_slide_backs_off(car):
    pilot = Autopilot(car, _small_course())
    p = pilot.params
    g0 = pilot.grip.copy()
    # bin 2 clean, bin 5 between the old "clean" (0.05) and "slide" (0.12) limits, bin 9 slid
    # (0.15 rad), bin 12 at the slide limit exactly, bin 14 in the dead band of the line error
    _observed(pilot, {2: 0.01, 5: 0.085, 9: 0.15, 12: p.slide_beta, 14: 0.01}, error={14: 0.75})
    pilot.learn()
    g = pilot.grip
    cap = p.grip_max
    # clean: the full learn rate of the way to the ceiling
    assert g[2] == pytest.approx(g0[2] + p.learn_rate * (cap - g0[2]))
    # the old dead band: it gains, by its margin (0.12 - 0.085) / (0.12 - 0.05) = 0.5
    assert g[5] > g0[5]
    assert g[5] == pytest.approx(g0[5] + p.learn_rate * 0.5 * (cap - g0[5]))
    assert g[14] == pytest.approx(g0[14] + p.learn_rate * 0.5 * (cap - g0[14]))  # (0.9 - 0.75) / 0.3
    # a slide backs off in proportion to its excess: margin (0.12 - 0.15) / 0.07, cut r (1 - m)
    m9 = (p.slide_beta - 0.15) / (p.slide_beta - p.clean_beta)
    assert g[9] == pytest.approx(g0[9] * (1 - p.learn_rate * (1 - m9)))
    # ... and so do the two bins before it (its braking), with a ceiling under what failed
    assert g[7] == pytest.approx(g[9]) and g[8] == pytest.approx(g[9])
    assert pilot.ceiling[9] == pytest.approx(0.97 * g0[9])
    # at the limit exactly: it backs off by the learn rate, never sits still
    assert g[12] == pytest.approx(g0[12] * (1 - p.learn_rate))
    # bins not reached are left alone
    assert g[0] == g0[0] and g[6] == g0[6] and g[-1] == g0[-1]


def test_every_visited_bin_moves_and_a_wheel_off_backs_off(car):
    pilot = Autopilot(car, _small_course())
    g0 = pilot.grip.copy()
    rng = np.random.default_rng(3)
    beta = {b: float(x) for b, x in enumerate(rng.uniform(0.0, 0.2, pilot.nbins))}
    _observed(pilot, beta, off=(4,))
    pilot.learn()
    assert np.all(pilot.grip != g0)  # every bin gained or backed off
    assert pilot.grip[4] < g0[4]  # a wheel off the road (little slip or not) backs off
    # a spin (an unfinished run): the last bins reached back off
    pilot2 = Autopilot(car, _small_course())
    _observed(pilot2, {0: 0.01, 1: 0.01, 2: 0.01, 3: 0.01})
    pilot2.learn(finished=False)
    assert pilot2.grip[3] < pilot2.params.grip_start and pilot2.grip[2] < pilot2.params.grip_start


def _offset_start(car, monkeypatch, dy: float) -> None:
    """Start every run ``dy`` [m] to the left of the start pose (the line starts on the centre line)."""
    orig = car.initial_state

    def shifted(*a, **k):
        k["y"] = float(k.get("y", 0.0)) + dy
        return orig(*a, **k)

    monkeypatch.setattr(car, "initial_state", shifted)


@pytest.mark.slow  # two laps of the autocross, one on each path
@pytest.mark.parametrize("dy", [2.0, -2.0])
def test_placed_2_m_off_the_line_at_standstill_it_launches_rejoins_and_finishes(autocross, monkeypatch, dy):
    car = Car.from_vehicle(load_vehicle("fs_racecar"))
    _offset_start(car, monkeypatch, dy)
    runs = []
    for compiled in (False, True):
        pilot = Autopilot(car, autocross, AutopilotParams())
        loop = Loop(car, autocross, pilot, FixedCoupling(0.0), block=TICK, ecu_steps=TICK)
        loop.allow_compiled = compiled
        loop.begin_lap(1)
        assert abs(loop.out[L.O_Y] - dy) < 0.05  # it stands 2 m beside the line, at rest
        loop.run_blocks(int(lap_timeout(autocross) / loop.block_dt))
        runs.append(loop.end_lap())
    ref, got = runs
    assert got.finished and got.reason == "finished", got.reason
    assert np.array_equal(ref.outputs, got.outputs)  # the Python reference and the kernel agree
    O = got.outputs
    s, d = autocross.project(O[:, L.O_X], O[:, L.O_Y])
    on = s > 40.0  # rejoined within 40 m: on its line from there on
    line = np.interp(s[on], pilot.grid, pilot.offset)
    assert np.abs(d[on] - line).max() < 0.9


def test_autopilot_says_which_controller_drives_by_default(capsys):
    assert main(["autopilot", "--laps", "1", "--no-record"]) == 0
    out = capsys.readouterr().out
    first = out.splitlines()[0]
    assert "ECU controller ytdc" in first and "the default: the shipped controller" in first, first
    assert main(["autopilot", "--laps", "1", "--no-record", "--vehicle", "fs_racecar_passive"]) == 0
    first = capsys.readouterr().out.splitlines()[0]
    assert "no controller: a viscous centre coupling" in first, first
    assert main(["autopilot", "--laps", "1", "--no-record", "--coupling", "2500"]) == 0
    first = capsys.readouterr().out.splitlines()[0]
    assert "Haldex command 2500 MBengt" in first and "default" not in first, first


@pytest.mark.slow  # the RWD car's envelope runs (~4 s) and two laps
def test_evaluate_driver_prints_its_table(capsys):
    assert main(["evaluate-driver", "--laps", "2", "--vehicles", "fs_racecar_rwd", "--workers", "1"]) == 0
    out = capsys.readouterr().out
    lines = out.splitlines()
    head = next(i for i, x in enumerate(lines) if x.startswith("car "))
    for word in ("QSS", "lap 1", "lap 10", "lap 15", "best", "gap %", "cones/lap", "off s/lap", "goal"):
        assert word in lines[head], lines[head]
    row = lines[head + 2].split()
    qss, lap1 = float(row[-10]), float(row[-9])
    assert 50.0 < qss < lap1 < 90.0  # the bound under the first lap
    assert row[-1] == "FAILS"  # two laps cannot be within 4 % by lap 15 (no lap 15)
    assert "no controller: no centre coupling" in out and "within 4 % by lap 15" in out


def test_evaluate_driver_set_drives_the_sessions_with_that_setting(capsys, monkeypatch):
    import dil_app.analysis.driver_eval as DE

    seen = []

    def fake_session(car, course, laps, source, params=None, record=True, standing=False):  # the session, not the device: the
        seen.append(params)  # driver's parameters are what is checked here, so the session is not driven
        raise SystemExit(0)

    monkeypatch.setattr("dil_app.runtime.session.learning_session", fake_session)
    with pytest.raises(SystemExit):
        DE.evaluate("fs_racecar_rwd", "skidpad", 1, "band", (("edge_margin", 1.25), ("learn_rate", 0.1001)))
    assert seen[0].edge_margin == 1.25 and seen[0].learn_rate == 0.1001 and seen[0].line == "band"
    from dil_app.commands.evaluate_driver import _settings

    assert _settings(["autopilot.edge_margin=1.25", "autopilot.lateral_gain=5"]) == (
        ("edge_margin", 1.25), ("lateral_gain", 5.0))


@pytest.mark.parametrize("argv, words", [
    (["--vehicles", "no_such_car"], "no_such_car"),
    (["--tracks", "no_such_course"], "no_such_course"),
    (["--laps", "0"], "--laps"),
    (["--vehicles", ","], "--vehicles"),
    (["--set", "autopilot.no_such_field=1"], "autopilot.no_such_field"),
    (["--set", "autopilot.edge_margin=wide"], "autopilot.edge_margin"),
    (["--set", "tires.scaling.LMUY=0.7"], "autopilot.FIELD=VALUE settings only"),
    (["--set", "edge_margin"], "--set"),
])
def test_evaluate_driver_bad_input_is_one_line_and_exit_2(argv, words, capsys):
    assert main(["evaluate-driver", *argv]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("dil: error: ") and words in err, err


def _edge_course() -> Course:
    """A 90-degree bend on a 6 m road with cones on its edges: the min-curvature line touches the
    outside before and after the bend and the inside at its apex."""
    return Course([Segment("straight", 60.0), Segment("turn_left", 20 * math.pi / 2, 20.0, 90.0),
                   Segment("straight", 60.0)], name="bend", road_width=6.0, sectors=(), cone_spacing=5.0)


def test_a_cone_hit_gives_its_bins_room_and_the_line_moves_in_there(car):
    p = AutopilotParams(line="min-curvature")
    pilot = Autopilot(car, _edge_course(), p)
    before = pilot.offset.copy()
    half = pilot.half_road - p.edge_margin
    apex = int(np.argmax(pilot.offset))  # the line's inside point in the bend
    b = apex // int(p.bin_length)
    assert pilot.offset[apex] == pytest.approx(half, abs=0.01)  # (interpolated onto the grid)
    g0 = pilot.grip.copy()
    _observed(pilot, {k: 0.01 for k in range(pilot.nbins)}, off=(b,))
    pilot.learn()
    assert np.array_equal(np.flatnonzero(pilot.room), [b - 1, b, b + 1])
    assert np.all(pilot.room[b - 1:b + 2] == p.room_step)
    assert pilot.grip[b] < g0[b]  # a cone hit still backs off
    near = (pilot.grid // p.bin_length).astype(int)
    assert np.all(np.abs(pilot.offset[np.isin(near, [b - 1, b, b + 1])]) <= half - p.room_step + 1e-9)
    assert pilot.offset[apex] < before[apex] - 0.1  # the line moved in from the edge
    # the line the hands follow and the profile the feet follow are the new line's
    assert not np.array_equal(pilot.kappa, Autopilot(car, _edge_course(), p).kappa)
    assert pilot.profile.shape == pilot.grid.shape


def test_a_near_miss_gives_room_and_keeps_its_speed(car):
    p = AutopilotParams(line="min-curvature")
    pilot = Autopilot(car, _edge_course(), p)
    assert np.all(pilot.cone_gap[np.isfinite(pilot.cone_gap)] == pytest.approx(-pilot.cone_radius))  # on the edge
    g0 = pilot.grip.copy()
    _observed(pilot, {k: 0.01 for k in range(pilot.nbins)})
    pilot.obs.min_room[:] = 0.5
    pilot.obs.min_room[7] = pilot.cone_radius + p.room_near - 0.01  # 1 cm inside the near-miss clearance
    pilot.obs.min_room[9] = pilot.cone_radius + p.room_near + 0.01  # 1 cm outside it
    pilot.learn()
    assert np.array_equal(np.flatnonzero(pilot.room), [6, 7, 8])
    assert pilot.grip[7] > g0[7]  # clean: it gains as any clean bin


def test_room_is_capped_by_room_max_and_the_road_and_the_band_learns_none(car):
    p = AutopilotParams(line="min-curvature", room_step=0.25)
    pilot = Autopilot(car, _edge_course(), p)
    for _ in range(6):
        _observed(pilot, {k: 0.01 for k in range(pilot.nbins)}, off=(8,))
        pilot.learn()
    assert pilot.room.max() == pytest.approx(p.room_max)
    narrow = Course([Segment("straight", 60.0), Segment("turn_left", 20 * math.pi / 2, 20.0, 90.0),
                     Segment("straight", 60.0)], name="bend", road_width=2.9, sectors=(), cone_spacing=5.0)
    tight = Autopilot(car, narrow, p)
    for _ in range(6):
        _observed(tight, {k: 0.01 for k in range(tight.nbins)}, off=(8,))
        tight.learn()
    assert tight.room.max() == pytest.approx(2.9 / 2 - p.edge_margin - 0.1)  # 0.1 m of road left each side
    band = Autopilot(car, _edge_course(), AutopilotParams())
    line = band.offset.copy()
    _observed(band, {k: 0.01 for k in range(band.nbins)}, off=(8,))
    band.learn()
    assert not band.room.any() and np.array_equal(band.offset, line)
    off = Autopilot(car, _edge_course(), AutopilotParams(line="min-curvature", room_step=0.0))
    _observed(off, {k: 0.01 for k in range(off.nbins)}, off=(8,))
    off.learn()
    assert not off.room.any()


def test_the_understeer_lift_is_the_lines_own_unless_set(car):
    course = _edge_course()
    assert Autopilot(car, course, AutopilotParams(line="min-curvature")).understeer_lift == 15.0
    assert Autopilot(car, course, AutopilotParams()).understeer_lift == 0.0  # the band line
    assert Autopilot(car, course, AutopilotParams(line="min-curvature", understeer_lift=0.0)).understeer_lift == 0.0
    assert Autopilot(car, course, AutopilotParams(understeer_lift=7.0)).understeer_lift == 7.0
