"""The main install (`pip install -e .`, no extras) runs the driving commands; plotting, training
and Dask sweeps say which extra they need in one line."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

from dil_app.errors import DilError, MissingExtra, require_extra

ROOT = Path(__file__).resolve().parents[1]
EXTRAS = ("torch", "matplotlib", "dask", "distributed", "playwright", "pytest")  # not in the main install


def _without_extras(argv: list[str], cwd: Path) -> subprocess.CompletedProcess:
    """``dil ARGV`` in a process where importing any extra fails, as in a venv without them."""
    code = (f"import sys\nfor m in {EXTRAS!r}: sys.modules[m] = None\n"
            "from dil_app.cli import main\n"
            f"raise SystemExit(main({argv!r}))")
    return subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=cwd,
                          env={**__import__("os").environ, "PYTHONPATH": str(ROOT)})


def test_a_missing_extra_is_one_line_naming_the_extra(monkeypatch):
    with pytest.raises(MissingExtra) as e:
        require_extra("no_such_module_here.sub", "dil frobnicate --plot", "plot")
    assert str(e.value) == "dil frobnicate --plot needs no_such_module_here: pip install 'dil-app[plot]'"
    assert isinstance(e.value, DilError) and e.value.exit_status == 2
    monkeypatch.setitem(sys.modules, "matplotlib.figure", None)
    from dil_app.analysis.report import figure

    with pytest.raises(MissingExtra, match=r"needs matplotlib: pip install 'dil-app\[plot\]'"):
        figure()


@pytest.mark.slow
def test_the_driving_commands_run_without_any_extra(tmp_path):
    runs = [["check"], ["maneuver", "step_steer_left", "--controller", "ytdc", "--no-record"],
            ["autopilot", "--laps", "1", "--track", "skidpad", "--no-record"],
            ["drive", "--duration", "2", "--unpaced", "--no-viewer", "--no-sound", "--no-wheel", "--no-record",
             "--record", str(tmp_path / "runs")]]
    for argv in runs:
        r = _without_extras(argv, tmp_path)
        assert r.returncode == 0, (argv, r.stderr[-2000:])
    r = _without_extras(["laptime", "--plot", str(tmp_path / "lap.png")], tmp_path)
    assert r.returncode == 2 and r.stderr.strip().endswith("needs matplotlib: pip install 'dil-app[plot]'")
    assert len(r.stderr.strip().splitlines()) == 1
