"""``dil laptime`` in process on the shipped car and course: the lap, the figures, the trace, bad input."""

from __future__ import annotations

import re

import numpy as np
import pytest

from dil_app.cli import main


def lap_time(out: str) -> float:
    m = re.search(r"QSS lap (\d+\.\d+) s", out)
    assert m, out
    return float(m.group(1))


@pytest.mark.slow  # ~6 s: the envelope's runs of the model (~4 s) and three laps
def test_the_shipped_car_on_the_autocross_along_both_lines(tmp_path, capsys):
    csv = tmp_path / "trace.csv"
    png = tmp_path / "lap.png"
    assert main(["laptime", "--csv", str(csv), "--plot", str(png)]) == 0
    out = capsys.readouterr().out
    best = lap_time(out)
    assert 50.0 < best < 75.0
    assert "minimum-curvature line" in out
    # the envelope's figures: a row per speed with lateral, drive and braking in g
    rows = re.findall(r"^\s+15\.0\s+(\d\.\d+)\s+(\d\.\d+)\s+(\d\.\d+)\s+(\d\.\d+)$", out, re.M)
    assert rows, out
    ay_l, ay_r, drive, brake = map(float, rows[0])
    assert 1.2 < ay_l < 1.8 and 1.2 < ay_r < 1.8 and drive < 1.3 and 1.2 < brake < 2.0
    # three sectors (the course's two splits), summing to the lap
    sectors = [float(v) for v in re.search(r"^sectors (.*) s$", out, re.M).group(1).split()]
    assert len(sectors) == 3 and sum(sectors) == pytest.approx(best, abs=2e-3)
    # the speed trace
    header = csv.read_text().splitlines()[0]
    assert header.startswith("s_centre [m],s_line [m],time [s],speed [m/s]")
    data = np.loadtxt(csv, delimiter=",", skiprows=1)
    assert len(data) > 1000
    assert data[0, 3] == 0.0 and np.all(data[1:, 3] > 0.0)  # from rest, then moving
    assert np.all(np.diff(data[:, 2]) > 0.0)  # time runs forward
    assert np.all(data[:, 3] <= data[:, 6] + 1e-9)  # never above the apex speed
    assert png.stat().st_size > 10_000 and png.read_bytes()[:4] == b"\x89PNG"
    # the centreline is slower, the autopilot's own line in between
    assert main(["laptime", "--line", "centre"]) == 0
    centre = lap_time(capsys.readouterr().out)
    assert main(["laptime", "--line", "autopilot"]) == 0
    autopilot = lap_time(capsys.readouterr().out)
    assert best < autopilot < centre


@pytest.mark.parametrize("argv, words", [
    (["--track", "no_such_course"], "no_such_course"),
    (["--vehicle", "no_such_car"], "no_such_car"),
    (["--csv", "/no/such/folder/x.csv"], "does not exist"),
    (["--plot", "lap.svg"], "must end in .png"),
    (["--coupling", "-1"], "--coupling"),
])
def test_bad_input_is_one_line_and_exit_2(argv, words, capsys):
    assert main(["laptime", *argv]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("dil: error: ") and words in err, err


def test_an_output_onto_an_input_file_is_refused(tmp_path, capsys):
    track = tmp_path / "course.yaml"
    track.write_text("name: t\nroad: {width: 4.0}\ncones: {spacing: 0}\nsegments:\n"
                     "  - straight: {length: 50}\n  - turn_left: {radius: 10, angle: 90}\n"
                     "  - straight: {length: 50}\n")
    before = track.read_text()
    assert main(["laptime", "--track", str(track), "--csv", str(track), "--force"]) == 2
    err = capsys.readouterr().err
    assert "--csv" in err and "is an input of this command" in err and err.count("\n") == 1, err
    assert track.read_text() == before


def test_an_existing_trace_needs_force(tmp_path, capsys):
    out = tmp_path / "trace.csv"
    out.write_text("mine\n")
    assert main(["laptime", "--csv", str(out)]) == 2
    err = capsys.readouterr().err
    assert "--csv" in err and "--force" in err, err
    assert out.read_text() == "mine\n"


def test_a_car_that_cannot_drive_off_is_one_line_not_a_traceback(monkeypatch, capsys):
    import dil_app.analysis.laptime as laptime

    def no_drive(car, coupling=0.0, mu=0.8):
        return laptime.GGV.constant(ay=12.0, ax=0.0, brake=12.0)

    monkeypatch.setattr(laptime, "envelope", no_drive)
    assert main(["laptime", "--line", "centre"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "no lap on" in err and "stands still" in err, err
