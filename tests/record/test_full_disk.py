"""A failed write (disk full) stops the recording at once, keeps what is durable, and is one line.

The fault is injected at the file boundary: the journal's writer raising ENOSPC from its
N-th write of a lap (in the caller's thread, or the background journal thread), the MDF4
writer raising it, ``session.json``'s atomic write raising it; and ``/dev/full`` for the
CLI's CSV output.
"""

from __future__ import annotations

import errno
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from dil_app.record import journal as J
from dil_app.record import recording as R
from dil_app.record.journal import read_journal
from dil_app.record.recorder import Recorder, RecordingStopped, run_metadata
from dil_app.record.recording import RecordingError, read_lap, read_session, recover_folder
from dil_app.vehicle import layout as L

ROOT = Path(__file__).resolve().parents[2]


def _full_after(monkeypatch, lap_name: str, writes: int) -> list[int]:
    """The journal of ``lap_name`` fails (ENOSPC) from its ``writes + 1``-th record on."""
    real = J.JournalWriter.write
    count = [0]

    def write(self, tag, rows):
        if self.path.name == lap_name:
            count[0] += 1
            if count[0] > writes:
                raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
        return real(self, tag, rows)

    monkeypatch.setattr(J.JournalWriter, "write", write)
    return count


def _seconds(car, rec, seconds: float, S=None):
    """Feed ``seconds`` of 10-step blocks; returns the rows fed and the block at which rec.error appeared."""
    S = car.initial_state(gear=1) if S is None else S
    U = car.inputs(10)
    U[:, L.U_THROTTLE] = 0.5
    rows, seen = [], None
    for k in range(int(round(seconds * 100))):
        o = car.run(S, U, 1)
        rows.append(o)
        rec.add(o, U)
        if seen is None and rec.error is not None:
            seen = k
    return np.vstack(rows), seen


@pytest.mark.parametrize("background", [False, pytest.param(True, marks=pytest.mark.slow)],
                         ids=["inline", "journal-thread"])
def test_a_full_disk_stops_the_recording_at_once_and_keeps_what_is_durable(tmp_path, car, course,
                                                                           monkeypatch, background):
    rec = Recorder(tmp_path, run_metadata(car=car, course=course, driver="autopilot", kind="session"),
                   background=background)
    try:
        S = car.initial_state(gear=1)
        rec.begin_lap(1, initial_state=S)
        _seconds(car, rec, 1.5)
        rec.end_lap({"number": 1, "time": 1.5, "valid": True, "finished": True, "reason": "finished"})
        _full_after(monkeypatch, "lap_02.partial", writes=2)  # lap 2: two seconds of rows, then the disk is full
        rec.begin_lap(2, initial_state=S)
        rows2, seen = _seconds(car, rec, 4.0)
        if background:  # the thread's failure is taken up at a later flush, or by the lap's end
            rec.end_lap({"number": 2, "time": 4.0, "valid": True, "finished": True})
            assert rec.durable(1).result() is True and rec.durable(2).result() is False
            rec.wait()
        else:  # the caller's own write failed: seen at the very block whose flush failed (3 s of rows)
            assert seen == 299
        err = rec.error
        assert isinstance(err, RecordingStopped) and isinstance(err, RecordingError)
        line = str(err)
        assert line.startswith(f"recording stopped: {tmp_path}: No space left on device")
        assert "laps 1 kept" in line and "lap_02.partial" in line and f"dil recover {tmp_path}" in line
        assert "\n" not in line
        # stopped: nothing more is written and nothing raises
        rec.end_lap({"number": 2, "time": 4.0, "valid": True, "finished": True})
        rec.begin_lap(3, initial_state=S)
        rec.add(rows2[:10, :L.O_SIZE], car.inputs(10))
        assert not (tmp_path / "lap_03.partial").exists()
    finally:
        paths = rec.close()  # never raises the write's error: the owner reports it
    assert [p.name for p in paths] == ["lap_01.mf4"]
    assert len(read_lap(tmp_path / "lap_01.mf4").t) == 1500
    assert [e["number"] for e in read_session(tmp_path)["laps"]] == [1]
    c = read_journal(tmp_path / "lap_02.partial")  # lap 2 up to its last complete block
    assert c.summary is None and len(c.veh) == 2000
    assert np.array_equal(c.veh[:, :L.O_SIZE], rows2[:len(c.veh)])
    monkeypatch.undo()
    (lap2, what), = recover_folder(tmp_path)
    assert lap2.name == "lap_02.mf4" and "aborted" in what
    assert read_lap(lap2).meta["valid"] is False


def test_a_lap_file_that_cannot_be_written_keeps_its_complete_journal(tmp_path, car, course, monkeypatch):
    def full(path, *a, **k):
        Path(path).write_bytes(b"MDF     ")  # the disk fills up while the file is written
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))

    rec = Recorder(tmp_path, run_metadata(car=car, course=course, driver="autopilot", kind="session"))
    rec.begin_lap(1, initial_state=car.initial_state(gear=1))
    _seconds(car, rec, 1.2)
    monkeypatch.setattr(R, "write_lap_mdf", full)
    rec.end_lap({"number": 1, "time": 1.2, "valid": True, "finished": True, "reason": "finished"})
    assert str(rec.error).startswith(f"recording stopped: {tmp_path}: cannot write lap_01.mf4 "
                                     "(No space left on device); its journal lap_01.partial is kept, complete")
    assert rec.close() == []
    assert sorted(p.name for p in tmp_path.iterdir()) == ["lap_01.partial", "session.json"]  # no half file
    monkeypatch.undo()
    (lap, what), = recover_folder(tmp_path)  # the journal's end record: the lap as it finished
    assert what.endswith("completed lap") and read_lap(lap).meta["valid"] is True


def test_a_session_file_that_cannot_be_written_is_one_line_at_the_start(tmp_path, car, course, monkeypatch):
    def full(path, text):
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))

    monkeypatch.setattr(R, "atomic_write_text", full)
    with pytest.raises(RecordingError, match=r"session.json: cannot write: No space left on device$"):
        Recorder(tmp_path, run_metadata(car=car, course=course, driver="autopilot", kind="session"))


@pytest.mark.slow
def test_autopilot_on_a_full_disk_stops_with_one_line_and_prints_only_durable_laps(tmp_path, monkeypatch, capsys):
    """In process, the CLI: lap 2's journal fills the disk; the session ends there, exit 2, one line."""
    from dil_app import cli

    _full_after(monkeypatch, "lap_02.partial", writes=3)
    rc = cli.main(["autopilot", "--laps", "4", "--record", str(tmp_path)])
    out, err = capsys.readouterr()
    assert rc == 2, (out, err)
    (folder,) = tmp_path.iterdir()
    assert err.splitlines() == [err.strip()] and "Traceback" not in err
    assert err.startswith(f"dil: error: recording stopped: {folder}: No space left on device; laps 1 kept; "
                          "lap 2 is in lap_02.partial")
    laps = [ln for ln in out.splitlines() if ln.startswith("lap ")]
    assert len(laps) == 1 and laps[0].startswith("lap  1 ")  # lap 2 was not recorded: not reported
    assert read_lap(folder / "lap_01.mf4").meta["finished"] is True
    assert not (folder / "lap_03.partial").exists()


@pytest.mark.slow
def test_sim_to_dev_full_is_one_line_and_exit_2(tmp_path):
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    r = subprocess.run([sys.executable, "-m", "dil_app.cli", "sim", "--out", "/dev/full", "--force", "--no-record"],
                       cwd=tmp_path, env=env, capture_output=True, text=True, timeout=600)
    assert r.returncode == 2, (r.stdout, r.stderr)
    assert r.stderr.strip().splitlines() == ["dil: error: /dev/full: cannot write output: No space left on device"]


@pytest.mark.slow
def test_drive_on_a_full_disk_says_so_once_and_drives_on_unrecorded(tmp_path, monkeypatch, capsys):
    """dil drive keeps the session (a person may be driving): one message, laps go on, stats written.

    Unpaced, the loop runs a few hundred times real time while the journal is written by a thread
    of its own: beside other jobs the failed write of lap 2 may be seen only after lap 3 (seen once
    in a fresh-check run). Both are right and both lose nothing but lap 2's unflushed end: seen while
    driving, laps after it are unrecorded; seen at the end, lap 3 is kept as well, and it says so."""
    from dil_app import cli

    _full_after(monkeypatch, "lap_02.partial", writes=1)
    rc = cli.main(["drive", "--unpaced", "--track", "acceleration", "--no-viewer", "--no-sound", "--no-wheel",
                   "--laps", "3", "--record", str(tmp_path)])
    out, err = capsys.readouterr()
    assert rc == 0, (out, err)
    (folder,) = tmp_path.iterdir()
    stopped = [ln for ln in out.splitlines() if ln.startswith("recording stopped:")]
    tail = (f"lap 2 is in lap_02.partial up to its last flushed second: dil recover {folder}")
    seen_while_driving = [f"recording stopped: {folder}: No space left on device; laps 1 kept; {tail}; "
                          "driving on unrecorded"]
    seen_at_the_end = [f"recording stopped: {folder}: No space left on device; laps 1, 3 kept; {tail}"]
    assert stopped in (seen_while_driving, seen_at_the_end), stopped
    assert sum(ln.startswith("lap ") for ln in out.splitlines()) == 3  # the session went on
    assert (folder / "lap_01.mf4").exists() and not (folder / "lap_03.partial").exists()
    assert (folder / "lap_03.mf4").exists() == (stopped == seen_at_the_end)
    assert (folder / "stats.json").exists() and len((folder / "laps.csv").read_text().splitlines()) == 4
    assert "Traceback" not in err
