"""No third-party print reaches the user's terminal (issue 17): asammdf's into the log, our lines only.

asammdf prints ``2.700929 MB/s cc=1 vv=11.84`` from ``blocks/mdf_v4.py`` when reading one data
block takes over 10 s (a busy machine), and ``print(format_exc())`` on a bad header comment or
attachment. The tests make that print fire on every data-block read, in this process and, through
a ``sitecustomize`` hook, in every process of a session (the recorder's conversion worker too),
and check that stdout holds only dil-app's own lines while the hook did fire.
"""

from __future__ import annotations

import logging
import os
import re
import subprocess
import sys
import threading
import warnings
from pathlib import Path

import numpy as np
import pytest

from dil_app.record.recording import THIRD_PARTY_LOG, quiet_third_party, read_lap, write_lap_mdf
from dil_app.vehicle import layout as L

ROOT = Path(__file__).resolve().parents[2]
NOISE = "2.700929 MB/s cc=1 vv=11.84"
HOOK = f'''"""Test hook (tests/record/test_quiet.py): asammdf's slow-read debug print on every data-block read."""
import os

if os.environ.get("DIL_TEST_NOISY_ASAMMDF"):
    import asammdf.blocks.mdf_v4 as _m

    _orig = _m.MDF4._load_data

    def _noisy(self, *a, **k):
        with open(os.environ["DIL_TEST_NOISY_ASAMMDF"], "a") as f:
            f.write(f"{{os.getpid()}}\\n")  # the hook fired in this process
        print({NOISE!r})
        yield from _orig(self, *a, **k)

    _m.MDF4._load_data = _noisy
'''


@pytest.fixture
def noisy_asammdf(monkeypatch):
    """asammdf's debug print, made to fire on every data-block read in this process."""
    import asammdf.blocks.mdf_v4 as m

    orig = m.MDF4._load_data
    fired = []

    def noisy(self, *a, **k):
        fired.append(1)
        print(NOISE)
        yield from orig(self, *a, **k)

    monkeypatch.setattr(m.MDF4, "_load_data", noisy)
    return fired


def _rows(n: int = 300) -> np.ndarray:
    rows = np.zeros((n, L.O_SIZE + L.U_SIZE))
    rows[:, L.O_TIME] = np.cumsum(np.full(n, 0.001))
    rows[:, L.O_SPEED] = np.linspace(0.0, 20.0, n)
    rows[:, L.O_SIZE + L.U_STEER] = np.sin(np.arange(n) / 30.0)
    return rows


def test_asammdf_prints_go_to_the_log_not_stdout(tmp_path, noisy_asammdf, capsys, caplog):
    caplog.set_level(logging.INFO, logger=THIRD_PARTY_LOG)
    path = write_lap_mdf(tmp_path / "lap_01.mf4", {"vehicle": {"dt": 0.001}}, {"number": 1}, _rows(), None)
    lap = read_lap(path)
    assert noisy_asammdf  # the print did fire (while writing and reading)
    assert len(lap.t) == 300
    assert capsys.readouterr().out == ""
    logged = [r.getMessage() for r in caplog.records if r.name == THIRD_PARTY_LOG]
    assert logged and all(m.startswith("asammdf printed: ") for m in logged) and NOISE in logged[0]


def test_an_inline_recorders_conversion_logs_into_its_run_folder(tmp_path, noisy_asammdf, capsys, car):
    from dil_app.record.recorder import LOG_NAME, Recorder, run_metadata

    rec = Recorder(tmp_path, run_metadata(car=car, driver="script: test", kind="sim"))
    rec.begin_lap(1, initial_state=car.initial_state(gear=1))
    rows = _rows()
    rec.add(rows[:, :L.O_SIZE], rows[:, L.O_SIZE:])
    rec.end_lap({"number": 1, "reason": "finished"})
    rec.close()
    assert noisy_asammdf and read_lap(tmp_path / "lap_01.mf4").reproduced_by(rows[:, :L.O_SIZE], rows[:, L.O_SIZE:])
    assert capsys.readouterr().out == ""
    assert NOISE in (tmp_path / LOG_NAME).read_text()


def test_only_the_quiet_threads_output_is_captured(capsys, caplog):
    """Another thread's lines (the loop's, the viewer's) still reach stdout during a quiet block."""
    caplog.set_level(logging.INFO, logger=THIRD_PARTY_LOG)
    real = sys.stdout
    with quiet_third_party("lib"):
        print("from the library")
        t = threading.Thread(target=lambda: print("ours, from another thread"))
        t.start()
        t.join()
        warnings.warn("a library warning", UserWarning, stacklevel=1)
    assert sys.stdout is real  # put back as it was
    out = capsys.readouterr().out
    assert out == "ours, from another thread\n"
    msgs = [r.getMessage() for r in caplog.records if r.name == THIRD_PARTY_LOG]
    assert msgs[0] == "lib printed: from the library" and "a library warning" in msgs[1]


# what dil-app itself prints on stdout in the session below: each line must be one of these
OURS = re.compile("|".join([
    r"autopilot: .+ on .+, \d+ laps, .+",  # dil autopilot
    r"lap +\d+ +[\d.]+ s +sectors( +[\d.]+)+ +max slip +[\d.]+ deg +\[ *[\d.]+ s\]",
    r"best lap [\d.]+ s on lap \d+ \(first [\d.]+ s\); \d+ s driven in [\d.]+ s wall",
    r"\d+ laps recorded \(MDF4.*\) -> .+/",
    r"dil-app \S+ \w+ run, \S+ on \S+",  # dil info
    r"(driver|vehicle|course|coupling|maneuver|calibration|CAN log) +.+",
    r"lap \d+: [\d.]+ s, (valid|invalid).*",
    r"\d+ model-rate samples, t [\d.]+ \.\. [\d.]+ s; .+",
    r"channels: .+",
    r"\d+ laps",
    r"  lap +\d+ +[\d.]+ s +(valid|invalid) +lap_\d+\.mf4 +.*",
    r".+\.mf4 \(lap \d+: .+\) -> .+\.csv at .+",  # dil export
    r"laps on .+ \(reference .+\)",  # dil compare
    r"lap +lap time \[s\].+",
    r"[- ]+",
    r"\S+/lap_\d+( \(ref\))? +[\d.]+ +.+ +(recorded|trajectory)",
    r"report -> .+",
    r"maneuver +\S+ \((left|right)\) +vehicle .+",  # dil maneuver
    r"(result|events) +.+",
    r"(peak|yaw|yaw-rate|settled|lateral|final|lost) .+",
    r"recorded \(MDF4.*\) -> .+/",
    r"ECU faults +.+",  # dil maneuver with the ECU in the loop (the Haldex car's default, YTDC)
    r"replay .+\.mf4: .+",  # dil replay
    r"  (vehicle|coupling|note:) .+",
    r"  \d+ of \d+ steps in [\d.]+ s wall.*",
    r"  replayed outputs equal the recorded ones bit for bit .+",
]))
THEIRS = re.compile(r"MB/s cc=|Traceback|Hello from the pygame community|^\s*File \"|Warning|warn\(|"
                    r"\(viser\)|^\s*\^+\s*$")


@pytest.mark.slow
def test_a_sessions_stdout_holds_only_our_lines(tmp_path):
    """autopilot, maneuver, info, export, compare and replay with asammdf printing on every block read."""
    (tmp_path / "hook").mkdir()
    (tmp_path / "hook" / "sitecustomize.py").write_text(HOOK)
    fired = tmp_path / "fired.txt"
    env = {**os.environ, "DIL_TEST_NOISY_ASAMMDF": str(fired),
           "PYTHONPATH": os.pathsep.join([str(tmp_path / "hook"), str(ROOT), os.environ.get("PYTHONPATH", "")])}

    def dil(*args: str, reads_mdf: bool = True) -> str:
        before = fired.read_text().count("\n") if fired.exists() else 0
        r = subprocess.run([sys.executable, "-m", "dil_app.cli", *args], capture_output=True, text=True,
                           cwd=str(tmp_path), env=env, timeout=600)
        assert r.returncode == 0, r.stdout + r.stderr
        if reads_mdf:  # the print fired in that command (else this test could not fail)
            assert (fired.read_text().count("\n") if fired.exists() else 0) > before, f"no print in {args}"
        return r.stdout

    outs = [dil("autopilot", "--laps", "1", "--record", str(tmp_path / "runs"))]
    folder = next((tmp_path / "runs").glob("autopilot_*"))
    lap = folder / "lap_01.mf4"
    log = (folder / "recorder.log").read_text()
    assert NOISE in log  # the conversion worker's print: in the run folder's log, not on the terminal
    outs.append(dil("maneuver", "step_steer_left", "--record", str(tmp_path / "man")))
    outs += [dil("info", str(lap)), dil("info", str(folder), reads_mdf=False),
             dil("export", str(lap), "--csv", str(tmp_path / "lap.csv")),
             dil("compare", str(lap), str(lap), "--out", str(tmp_path / "cmp")),
             dil("replay", str(lap))]
    lines = [ln for out in outs for ln in out.splitlines() if ln.strip()]
    assert len(lines) > 30
    theirs = [ln for ln in lines if THEIRS.search(ln)]
    assert not theirs, theirs
    unknown = [ln for ln in lines if not OURS.fullmatch(ln)]
    assert not unknown, unknown
