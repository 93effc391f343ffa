"""dil compare: distance alignment and delta time on synthetic laps with known answers, bad input, the report."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from dil_app.analysis import compare as C
from dil_app.errors import DilError
from dil_app.record.csv_writer import CsvWriter
from dil_app.track.course import Course, Segment
from dil_app.vehicle import layout as L

RATE = 100.0  # [Hz]


def straight(length: float = 300.0, **kw) -> Course:
    return Course([Segment("straight", length)], name="straight", **kw)


def bend() -> Course:
    """30 m straight, a 90 deg left turn of radius 20 m, 60 m straight: 121.4 m."""
    return Course([Segment("straight", 30.0), Segment("turn_left", 20.0 * math.pi / 2, 20.0, 90.0),
                   Segment("straight", 60.0)], name="bend")


def lap_on(course: Course, speed, offset: float = 0.0, wait: float = 0.0, t0: float = 0.0,
           name: str = "lap", meta: dict | None = None, s_end: float | None = None) -> C.LapTrace:
    """A lap that stands ``wait`` s on the start and then follows the centreline at ``offset`` [m]
    (+ left), its centreline distance growing as ``speed(t)`` [m/s] (a constant or a function)."""
    end = course.length + 5.0 if s_end is None else s_end  # a whole lap runs on past the finish line
    v = speed if callable(speed) else (lambda _t, v=speed: np.full_like(_t, v))
    T = wait + 3.0 * end / float(np.min(v(np.linspace(0, 100, 50))))
    t = np.arange(0.0, T, 1.0 / RATE)
    run = np.clip(t - wait, 0.0, None)
    s = np.concatenate([[0.0], np.cumsum(0.5 * (v(run[1:]) + v(run[:-1])) * np.diff(run))])
    keep = s <= end
    t, s = t[keep], s[keep]
    x, y, h = course.pose(s)
    x, y = x - offset * np.sin(h), y + offset * np.cos(h)
    ch = {"x": x, "y": y, "yaw": h, "speed": np.gradient(s, t), "beta": 0.01 * np.sin(s / 10.0)}
    return C.LapTrace(path=Path(f"/synthetic/{name}"), meta={"label": name, **(meta or {})}, t=t + t0, channels=ch)


# ----------------------------------------------------------------------------- alignment


def test_constant_speeds_delta_is_linear_in_distance():
    course = straight()
    v1, v2 = 20.0, 25.0
    al = C.align([lap_on(course, v1, name="slow"), lap_on(course, v2, offset=1.0, name="fast")], course,
                 ds=1.0, ref=1)
    assert al.s[0] == pytest.approx(0.0) and al.s[-1] == pytest.approx(course.length)
    np.testing.assert_allclose(al.t[0], al.s / v1, atol=1e-6)
    np.testing.assert_allclose(al.t[1], al.s / v2, atol=1e-6)
    np.testing.assert_allclose(al.delta[0], al.s / v1 - al.s / v2, atol=1e-6)
    assert np.all(al.delta[1] == 0.0)
    assert al.delta[0][-1] == pytest.approx(course.length * (1 / v1 - 1 / v2), abs=1e-6)  # 3.0 s


def test_alignment_on_a_bend_with_offsets_standstill_and_clock_offset():
    course = bend()
    v1, v2 = 12.0, 15.0
    # lap a: 1.5 m left of the centreline (inside the turn), its clock starting at 100 s;
    # lap b: 1 m right, standing 3 s on the start line before it goes
    a = lap_on(course, v1, offset=1.5, t0=100.0, name="a")
    b = lap_on(course, v2, offset=-1.0, wait=3.0, name="b")
    al = C.align([a, b], course, ds=0.5, ref=0)
    # the distance is the centreline's, whatever line the car drives (inside the turn it covers less)
    np.testing.assert_allclose(al.t[0], al.s / v1, atol=2e-3)
    np.testing.assert_allclose(al.t[1], al.s / v2, atol=2e-3)
    np.testing.assert_allclose(al.delta[1], al.s / v2 - al.s / v1, atol=3e-3)
    # the standstill counts from when the car leaves the line
    assert al.t_abs[1][0] == pytest.approx(3.0, abs=0.011)


def test_varying_speed_delta_matches_the_integral():
    course = straight(200.0)
    a0 = 2.0  # [m/s^2]: lap "acc" starts at 5 m/s and accelerates, lap "const" holds 15 m/s
    acc = lap_on(course, lambda t: 5.0 + a0 * t, name="acc")
    const = lap_on(course, 15.0, name="const")
    al = C.align([acc, const], course, ds=2.0, ref=1)
    t_acc = (-5.0 + np.sqrt(25.0 + 2 * a0 * al.s)) / a0  # s = 5 t + t^2: solved for t
    np.testing.assert_allclose(al.delta[0], t_acc - al.s / 15.0, atol=2e-3)
    assert np.any(al.delta[0] > 0.1) and al.delta[0][-1] < 0.0  # behind early, ahead at the end


def test_common_stretch_is_what_every_lap_covers():
    course = straight(300.0)
    al = C.align([lap_on(course, 20.0), lap_on(course, 20.0, s_end=180.0)], course, ds=1.0)
    assert al.s[-1] == pytest.approx(180.0, abs=0.2)
    with pytest.raises(DilError, match="share no stretch"):
        C.align([lap_on(course, 20.0, wait=5.0, s_end=0.0)], course)


def test_channels_are_resampled_at_the_same_distance():
    course = straight()
    al = C.align([lap_on(course, 20.0), lap_on(course, 30.0)], course, ds=1.0)
    beta0, beta1 = al.values(0, "beta"), al.values(1, "beta")
    np.testing.assert_allclose(beta0, 0.01 * np.sin(al.s / 10.0), atol=2e-5)
    np.testing.assert_allclose(beta0, beta1, atol=2e-5)  # same place, same value, whatever the speed
    assert al.values(0, "no_such_channel") is None


def test_lap_and_sector_times_from_the_trajectory_and_the_recorded_timer():
    course = straight(300.0, sectors=(100.0, 250.0))
    laps = [lap_on(course, 20.0, name="traj"),
            lap_on(course, 25.0, name="rec", meta={"time": 12.5, "sectors": [4.0, 6.0, 2.5], "valid": True,
                                                  "penalty": 2.0})]
    times = C.lap_times(C.align(laps, course, ref=1), course)
    assert times[0].source == "trajectory"
    assert times[0].time == pytest.approx(15.0, abs=1e-6)
    np.testing.assert_allclose(times[0].sectors, [5.0, 7.5, 2.5], atol=1e-6)
    assert times[0].delta == pytest.approx(15.0 - 12.0, abs=1e-6)
    assert times[1].source == "recorded" and times[1].time == 12.5 and times[1].penalty == 2.0


def test_closed_course_distance_unwraps_past_the_line():
    loop = Course([Segment("straight", 50.0), Segment("turn_left", 10 * math.pi, 10.0, 180.0),
                   Segment("straight", 50.0), Segment("turn_left", 10 * math.pi, 10.0, 180.0)],
                  name="loop", closed=True)
    s_true = np.linspace(0.0, 1.3 * loop.length, 2000)
    x, y, _h = loop.pose(np.mod(s_true, loop.length))
    s, _d = C.distance_along(loop, np.linspace(0, 60, 2000), x, y)
    np.testing.assert_allclose(s, s_true, atol=0.05)


def test_maneuvers_align_by_distance_travelled():
    course = straight(400.0)
    a = lap_on(course, 20.0, name="m1", meta={"kind": "maneuver"})
    b = lap_on(course, 16.0, name="m2", meta={"kind": "maneuver"})
    cmp = C.compare([a, b], None, ref=0)
    assert cmp.course is None
    np.testing.assert_allclose(cmp.aligned.delta[1], cmp.aligned.s / 16.0 - cmp.aligned.s / 20.0, atol=1e-6)
    assert cmp.maneuvers[0].peak_beta == pytest.approx(0.01, abs=1e-4)


# ----------------------------------------------------------------------------- files and bad input


def write_csv_lap(path: Path, lap: C.LapTrace) -> Path:
    rows = np.zeros((len(lap.t), L.O_SIZE))
    rows[:, L.O_TIME] = lap.t
    rows[:, L.O_X] = lap.channels["x"]
    rows[:, L.O_Y] = lap.channels["y"]
    rows[:, L.O_YAW] = lap.channels["yaw"]
    rows[:, L.O_SPEED] = lap.channels["speed"]
    rows[:, L.O_BETA] = lap.channels["beta"]
    with CsvWriter(path) as w:
        w.write(rows)
    return path


@pytest.fixture
def lap_files(tmp_path):
    course = bend()
    good1 = write_csv_lap(tmp_path / "lap_01.csv", lap_on(course, 12.0))
    good2 = write_csv_lap(tmp_path / "lap_02.csv", lap_on(course, 14.0, offset=0.5))
    text = good2.read_text()
    trunc = tmp_path / "lap_03.csv"
    trunc.write_text(text[: len(text) // 2])  # cut mid-line
    foreign = tmp_path / "notes.csv"
    foreign.write_text("a,b\n1,2\n")
    binary = tmp_path / "lap_04.mf4"
    binary.write_bytes(b"\x00\x01not an mdf file\xff" * 10)
    header = text.splitlines()[0].split(",")
    keep = [i for i, h in enumerate(header) if not h.startswith(("x ", "y "))]
    nox = tmp_path / "lap_05.csv"
    nox.write_text("\n".join(",".join(ln.split(",")[i] for i in keep) for ln in text.splitlines()) + "\n")
    elsewhere = write_csv_lap(tmp_path / "lap_06.csv", lap_on(Course(
        [Segment("straight", 30.0), Segment("turn_right", 20.0 * math.pi / 2, 20.0, 90.0),
         Segment("straight", 60.0)], name="other"), 12.0))
    return course, {"good1": good1, "good2": good2, "trunc": trunc, "foreign": foreign, "binary": binary,
                    "nox": nox, "elsewhere": elsewhere}


def test_bad_files_are_skipped_with_one_line_each(lap_files):
    course, f = lap_files
    laps, skipped = C.read_for_compare(list(f.values()), course)
    assert [Path(x.path).name for x in laps] == ["lap_01.csv", "lap_02.csv"]
    why = {p.name: r for p, r in skipped}
    assert set(why) == {"lap_03.csv", "notes.csv", "lap_04.mf4", "lap_05.csv", "lap_06.csv"}
    assert "truncated" in why["lap_03.csv"]
    assert "not a dil-app lap recording" in why["notes.csv"]
    assert "channels missing: x, y" in why["lap_05.csv"]
    assert "does not follow course" in why["lap_06.csv"]
    assert all("\n" not in r and r for r in why.values())


def test_recording_from_another_course_by_its_metadata():
    course = bend()
    lap = lap_on(course, 12.0, meta={"course": "skidpad"})
    assert "recorded on course 'skidpad'" in C.check_lap(lap, course)
    assert C.check_lap(lap_on(course, 12.0, meta={"course": "bend"}), course) is None


def test_report_contains_every_plot_it_lists(tmp_path):
    course = bend()
    cmp = C.compare([lap_on(course, 12.0, name="a"), lap_on(course, 14.0, name="b")], course, ref=1)
    index = C.write_report(cmp, tmp_path / "rep", png=True)  # --png: the figures for papers too
    page = index.read_text()
    pngs = sorted((tmp_path / "rep").glob("*.png"))
    names = {p.stem for p in pngs}
    assert {name for name, *_ in C.PLOTS} | {"delta_time", "path"} <= names
    for p in pngs:
        assert p.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
        assert f'href="{p.name}"' in page
    assert "Lap and sector times" in page
    # the synthetic laps have x, y, speed and beta only: the other plots are named as not recorded
    assert "Not recorded in any of these laps: Throttle and brake, Steering-wheel angle, Gear" in page
    charts, tmap, absent = C.charts(cmp)
    assert [ch.title for ch in charts] == ["Delta time to the reference", "Speed", "Body slip angle"]
    assert tmap is not None and len(absent) == len(C.PLOTS) - 2


def test_cli_compare_goes_on_with_the_laps_it_can_read(lap_files, tmp_path, capsys):
    from dil_app.cli import main

    _course, f = lap_files
    yaml = tmp_path / "bend.yaml"
    yaml.write_text("name: bend\nroad: {width: 4.0}\n"
                    "segments:\n  - straight: {length: 30}\n  - turn_left: {radius: 20, angle: 90}\n"
                    "  - straight: {length: 60}\n")
    out = tmp_path / "report"
    rc = main(["compare", str(f["good1"]), str(f["trunc"]), str(f["good2"]), str(f["foreign"]),
               "--track", str(yaml), "--out", str(out)])
    cap = capsys.readouterr()
    assert rc == 0
    assert "lap_01" in cap.out and "lap_02 (ref)" in cap.out  # the faster lap is the reference
    assert f"skipped {f['trunc']}: truncated" in cap.err and f"skipped {f['foreign']}" in cap.err
    assert (out / "index.html").exists() and not list(out.glob("*.png"))  # the interactive page alone
    report = (out / "index.html").read_bytes()
    rc = main(["compare", str(f["good1"]), "--track", str(yaml), "--out", str(out)])  # a report is there
    cap = capsys.readouterr()
    assert rc == 2 and "index.html exists; add --force" in cap.err and (out / "index.html").read_bytes() == report
    rc = main(["compare", str(f["trunc"]), str(f["foreign"]), "--track", str(yaml), "--out", str(out), "--force"])
    cap = capsys.readouterr()
    assert rc == 2 and "no lap could be read" in cap.err and "Traceback" not in cap.err
    assert main(["compare", str(f["good1"]), str(f["good2"]), "--track", str(yaml), "--out", str(out), "--force",
                 "--png"]) == 0  # for papers: the figures as PNG beside the page
    assert {"delta_time.png", "path.png", "speed.png"} <= {p.name for p in out.glob("*.png")}


# ----------------------------------------------------------------------------- real laps


@pytest.fixture(scope="module")
def real_lap():
    """One autopilot lap of the 2007 autocross (100 Hz rows) and its LapTimer result."""
    from dil_app.config.course_file import load_course
    from dil_app.config.vehicle_file import load_vehicle
    from dil_app.runtime.session import learning_session
    from dil_app.vehicle.pack import Car

    course = load_course("autocross_2007")
    laps, _ = learning_session(Car.from_vehicle(load_vehicle("fs_racecar_passive")), course, 1)
    return course, laps[0]


def test_trajectory_lap_and_sector_times_match_the_lap_timer(real_lap):
    course, lap = real_lap
    out = lap.outputs
    names = [n for n, _u in L.output_columns()]
    trace = C.LapTrace(Path("real/lap_01"), {}, out[:, L.O_TIME], {n: out[:, i] for i, n in enumerate(names)})
    times = C.lap_times(C.align([trace], course), course)[0]
    assert lap.finished and times.source == "trajectory"
    # the timer interpolates its line crossings between 10 ms ticks; alignment between 100 Hz rows
    assert times.time == pytest.approx(lap.time, abs=0.02)
    np.testing.assert_allclose(times.sectors, lap.sectors, atol=0.02)


def test_mdf4_recordings_are_compared_and_another_course_is_skipped(tmp_path):
    from dil_app.config.maneuver_file import load_maneuver
    from dil_app.config.vehicle_file import load_vehicle
    from dil_app.driver.maneuver_driver import run_maneuver
    from dil_app.record import recorder as rec_mod
    from dil_app.runtime.headless import maneuver_metadata
    from dil_app.vehicle.coupling_source import FixedCoupling
    from dil_app.vehicle.pack import Car

    car = Car.from_vehicle(load_vehicle("fs_racecar"))
    m = load_maneuver("step_steer_left")
    files = []
    for cmd in (0.0, 5000.0):
        src = FixedCoupling(cmd)
        rec = rec_mod.Recorder(tmp_path / f"cc{cmd:.0f}", maneuver_metadata(car, m, src))
        run_maneuver(car, m, src, recorder=rec)
        files += rec.close() or sorted((tmp_path / f"cc{cmd:.0f}").glob("*.mf4"))
    laps, skipped = C.read_for_compare(files, None)
    assert len(laps) == 2 and not skipped
    cmp = C.compare(laps, None, ref=0)
    assert cmp.course is None and len(cmp.maneuvers) == 2
    assert all(math.isfinite(r.peak_beta) and r.peak_beta > 0.01 for r in cmp.maneuvers)
    assert cmp.maneuvers[0].peak_beta != cmp.maneuvers[1].peak_beta  # open vs locked coupling differ
    # a maneuver recording has no course: checked against a course lap's it is skipped
    laps2, _ = C.read_for_compare(files[:1], None)
    assert "maneuver recording" in C.compare([*laps2, *[lap_on(bend(), 12.0)]], bend(), ref=1).skipped[0][1]


def test_lap_course_names_the_course_file_not_its_display_name(tmp_path):
    """A recording names its course by display name, id (the file's stem) and path: compare loads
    the path if it is there, else the id ("EUFS small track" is as long as "eufs_small_track",
    and the shortest name used to win by chance)."""
    from types import SimpleNamespace

    from dil_app.config.course_file import load_course

    here = tmp_path / "my_course.yaml"
    here.write_text("x")
    meta = {"course": {"name": "EUFS small track", "id": "eufs_small_track", "path": "/gone/eufs_small_track.yaml"}}
    assert C.lap_course([SimpleNamespace(meta={}), SimpleNamespace(meta=meta)]) == "eufs_small_track"
    assert load_course(C.lap_course([SimpleNamespace(meta=meta)])).name == "EUFS small track"
    moved = {"course": {"name": "Mine", "id": "my_course", "path": str(here)}}
    assert C.lap_course([SimpleNamespace(meta=moved)]) == str(here)
    assert C.lap_course([SimpleNamespace(meta={"course": "autocross_2007"})]) == "autocross_2007"
    assert C.lap_course([SimpleNamespace(meta=None)]) is None


@pytest.mark.slow  # one recorded lap of the 150 m EUFS course
def test_cli_compare_finds_an_imported_course_from_the_recording(tmp_path):
    from dil_app.cli import main

    rec = tmp_path / "rec"
    assert main(["autopilot", "--track", "eufs_small_track", "--laps", "1", "--record", str(rec)]) == 0
    out = tmp_path / "report"
    assert main(["compare", str(next(rec.iterdir())), "--out", str(out)]) == 0
    assert "EUFS small track" in (out / "index.html").read_text()
