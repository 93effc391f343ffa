"""``dil import-course`` in process: a course written and loadable, bad input as one line and exit 2."""

from __future__ import annotations

import math

import numpy as np

from dil_app.cli import main
from dil_app.config.course_file import load_course
from dil_app.track.course import Course, Segment


def oval_csv(path):
    c = Course([Segment("straight", 30.0), Segment("turn_left", math.pi * 9, 9.0, 180.0),
                Segment("straight", 30.0), Segment("turn_left", math.pi * 9, 9.0, 180.0)],
               closed=True, cone_spacing=0.0)
    s = np.arange(0.0, c.length - 1.0, 4.0)
    x, y, h = c.pose(s)
    rows = ["tag,x,y"]
    rows += [f"blue,{a - 2 * math.sin(b):.3f},{y_ + 2 * math.cos(b):.3f}" for a, y_, b in zip(x, y, h)]
    rows += [f"yellow,{a + 2 * math.sin(b):.3f},{y_ - 2 * math.cos(b):.3f}" for a, y_, b in zip(x, y, h)]
    path.write_text("\n".join(rows) + "\n")
    return path


def test_import_writes_a_course_and_refuses_to_overwrite_it(tmp_path, capsys):
    csv = oval_csv(tmp_path / "oval.csv")
    out = tmp_path / "oval.yaml"
    assert main(["import-course", str(csv), "--out", str(out), "--name", "Oval", "--source", "made by the test"]) == 0
    text = capsys.readouterr().out
    assert "max deviation" in text and "(tolerance 0.1 m)" in text and str(out) in text
    c = load_course(out)
    assert c.name == "Oval" and c.closed and len(c.cones) == len(csv.read_text().splitlines()) - 1
    assert "# made by the test" in out.read_text()
    # again: refused without --force, one line, exit 2
    assert main(["import-course", str(csv), "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and "--force" in err
    assert main(["import-course", str(csv), "--out", str(out), "--force"]) == 0


def test_never_into_the_shipped_tracks_or_over_the_input(tmp_path, capsys):
    csv = oval_csv(tmp_path / "oval.csv")
    assert main(["import-course", str(csv), "--out", "tracks/new_oval.yaml"]) == 2
    assert "shipped" in capsys.readouterr().err
    assert main(["import-course", str(csv), "--out", str(csv)]) == 2  # not .yaml, and the input
    capsys.readouterr()


def test_bad_inputs_are_one_line_and_exit_2(tmp_path, capsys):
    cases = {
        "unknown.csv": ("tag,x,y\nblue,0,2\ngreen,4,2\n", "line 3: unknown cone tag 'green'"),
        "nonnum.csv": ("tag,x,y\nblue,0,2\nblue,x4,2\n", "line 3: x must be a number"),
        "few.csv": ("tag,x,y\nblue,0,2\nblue,4,2\nblue,8,2\nyellow,0,-2\n", "1 yellow (right) cones"),
        "one.gpx": ('<?xml version="1.0"?><gpx><trk><trkseg><trkpt lat="1" lon="2"/></trkseg></trk></gpx>',
                    "1 distinct track point"),
        "none.gpx": ('<?xml version="1.0"?><gpx><wpt lat="1" lon="2"/></gpx>', "no track"),
    }
    for name, (body, expect) in cases.items():
        f = tmp_path / name
        f.write_text(body)
        args = ["import-course", str(f), "--out", str(tmp_path / (name + ".yaml"))]
        if name.endswith(".gpx"):
            args += ["--width", "4"]
        assert main(args) == 2, name
        err = capsys.readouterr().err.strip()
        assert "\n" not in err and str(f) in err and expect in err, (name, err)
        assert not (tmp_path / (name + ".yaml")).exists()
    # a GPX track needs --width; a file that is neither
    f = tmp_path / "t.gpx"
    f.write_text(cases["one.gpx"][0])
    assert main(["import-course", str(f), "--out", str(tmp_path / "t.yaml")]) == 2
    assert "--width" in capsys.readouterr().err
    f = tmp_path / "t.txt"
    f.write_text("x")
    assert main(["import-course", str(f), "--out", str(tmp_path / "t.yaml")]) == 2
    assert "cone map (.csv) or a GPS track (.gpx)" in capsys.readouterr().err
