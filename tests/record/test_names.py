"""Names that become paths: one sanitiser, and run folders that never leave --record."""

from __future__ import annotations

from pathlib import Path

import pytest

from dil_app.record.names import MAX_NAME, inside, safe_name
from dil_app.record.recorder import run_folder
from dil_app.record.recording import RecordingError

ROOT = Path(__file__).resolve().parents[2]


@pytest.mark.parametrize("text, safe", [
    ("step_steer_left", "step_steer_left"),
    ("x/../../..", "x_._._."),
    ("../../etc/passwd", "etc_passwd"),
    ("..", "run"),
    (".hidden", "hidden"),
    ("a..b", "a.b"),
    ("Autocross 2007", "Autocross_2007"),
    ("C:\\Windows\\x", "C_Windows_x"),
    ("", "run"),
    ("/", "run"),
    ("Ölwechsel", "lwechsel"),
])
def test_safe_name(text, safe):
    got = safe_name(text)
    assert got == safe
    assert ".." not in got and "/" not in got and not got.startswith(".")


def test_safe_name_is_capped():
    assert safe_name("a" * 500) == "a" * MAX_NAME


def test_inside(tmp_path):
    assert inside(tmp_path, tmp_path / "a") == tmp_path / "a"
    for p in (tmp_path / ".." / "a", tmp_path, Path("/tmp")):
        with pytest.raises(RecordingError, match="outside the recording folder"):
            inside(tmp_path, p)


class _Car:
    class vehicle:  # noqa: N801 - the attribute run_folder reads
        path = "vehicles/../../fs racecar.yaml"


def test_run_folder_parts_are_sanitised(tmp_path):
    f = run_folder(tmp_path, "maneuver", _Car(), name="x/../../..")
    assert f.parent == tmp_path and f.name.startswith("maneuver_fs_racecar_x_._._._")


def test_a_maneuver_named_to_escape_records_inside_record(tmp_path, capsys):
    """``name: x/../../..`` in a maneuver file: the run folder is still under --record."""
    from dil_app.cli import main

    text = (ROOT / "tracks" / "maneuvers" / "step_steer_left.yaml").read_text()
    assert "name: step_steer_left\n" in text
    m = tmp_path / "evil.yaml"
    m.write_text(text.replace("name: step_steer_left\n", "name: x/../../..\n"))
    root = tmp_path / "deep" / "er" / "runs"
    before = set(tmp_path.rglob("*"))
    assert main(["maneuver", str(m), "--record", str(root)]) == 0, capsys.readouterr().err
    made = set(tmp_path.rglob("*")) - before
    laps = [p for p in made if p.name == "lap_01.mf4"]
    assert len(laps) == 1 and laps[0].parent.parent == root
    assert all(p == root or root in p.parents or p in root.parents for p in made)
