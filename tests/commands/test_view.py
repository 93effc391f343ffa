"""``dil view`` / ``dil replay --view``: recorded laps in the browser view, read-only (issue 17)."""

from __future__ import annotations

import hashlib
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from dil_app.cli import main
from dil_app.record.recording import read_lap

ROOT = Path(__file__).resolve().parents[2]
GOLDEN = ROOT / "tests" / "data" / "golden_step.mf4"


def _stamp(p: Path) -> tuple[str, int]:
    return hashlib.sha256(p.read_bytes()).hexdigest(), p.stat().st_mtime_ns


class FakeClock:
    def __init__(self) -> None:
        self.now = 1000.0

    def __call__(self) -> float:
        return self.now


@pytest.fixture
def two_laps(tmp_path):
    a, b = tmp_path / "run" / "lap_01.mf4", tmp_path / "run" / "lap_02.mf4"
    a.parent.mkdir()
    shutil.copy2(GOLDEN, a)
    shutil.copy2(GOLDEN, b)
    return a, b


def test_the_browser_controls_drive_the_replay_and_the_recordings_stay_untouched(two_laps):
    from dil_app.commands.view import ViewSession

    a, b = two_laps
    before = [_stamp(p) for p in two_laps]
    rec = read_lap(a)
    clock = FakeClock()
    s = ViewSession.open([a.parent], port=0, clock=clock)  # a run folder: its laps in order
    try:
        v, p = s.viewer, s.player
        assert [lp.label for lp in p.laps] == ["run/lap_01", "run/lap_02"] and p.ghost is p.laps[1]
        s.step()
        assert np.allclose(v._car.position[:2], [rec.channels["x"][0], rec.channels["y"][0]])
        v.gui_event("Play")  # paused at the start: Play plays
        s.step()
        clock.now += 0.5
        s.step()
        assert p.clock.playing and p.frame(clock.now).t == pytest.approx(0.5, abs=0.0011)
        v.gui_event("speed", "update", "4x")
        s.step()
        clock.now += 0.25
        s.step()
        assert s.player.frame(clock.now).t == pytest.approx(1.5, abs=0.0011)  # 0.5 s + 0.25 s x 4
        v.gui_event("time [s]", "update", 0.8)  # the scrub: the car goes to the recorded pose at 0.8 s
        s.step()
        i = int(np.searchsorted(rec.t - rec.t[0], 0.8, side="right") - 1)
        assert np.allclose(v._car.position[:2], [rec.channels["x"][i], rec.channels["y"][i]], atol=1e-9)
        assert v._ghost_node.visible  # the same lap as ghost: where the lead is
        assert np.allclose(v._ghost_node.position[:2], v._car.position[:2], atol=1e-6)
        assert "ghost - lead" in v._dash.content and "+0.00" in v._dash.content
        v.gui_event("distance [m]", "update", 8.0)
        s.step()
        d = np.hypot(np.diff(rec.channels["x"][:i + 1]), np.diff(rec.channels["y"][:i + 1]))
        assert s.player.frame(clock.now).lap.distance_m == pytest.approx(8.0, abs=0.02) and d.sum() > 8.0
        v.gui_event("ghost", "update", "(none)")
        s.step()
        assert not v._ghost_node.visible
        assert not p.clock.playing and v._pause.label == "Play"  # it stopped at the end, 4x ago
        at = p.frame(clock.now).t
        v.gui_event("Play")  # plays from the scrubbed place ...
        s.step()
        clock.now += 0.1
        s.step()
        assert p.clock.playing and v._pause.label == "Pause"
        assert p.frame(clock.now).t == pytest.approx(at + 0.4, abs=0.0011)
        v.gui_event("Play")  # ... and pauses (one button, named Play: its label says what it does)
        s.step()
        held = p.frame(clock.now).t
        clock.now += 5.0
        s.step()
        assert p.frame(clock.now).t == held and v._pause.label == "Play"
        assert s.frames == 12 and v.publish_calls == 12
    finally:
        s.close()
    assert [_stamp(p) for p in two_laps] == before  # read only


def test_replay_view_refuses_simulation_options_and_several_laps_without_view(two_laps, capsys):
    a, b = two_laps
    assert main(["replay", str(a), str(b)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err == ["dil: error: replay: one lap at a time (2 given); several only with --view"]
    assert main(["replay", str(a), "--view", "--controller", "ytdc", "--record", "x"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--controller, --record not used" in err[0]
    assert main(["view", str(a), "--speed", "8"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "speed 8 is outside 0.25..4 (--speed)" in err[0]
    assert main(["view", str(a.parent / "missing.mf4")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "missing.mf4" in err[0]


@pytest.mark.slow
def test_dil_view_prints_the_url_ends_cleanly_on_ctrl_c_and_writes_nothing(two_laps):
    a, _ = two_laps
    before = sorted((p.name, _stamp(p)) for p in a.parent.iterdir())
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    proc = subprocess.Popen([sys.executable, "-m", "dil_app.cli", "replay", str(a), "--view", "--port", "0"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=a.parent, env=env)
    try:
        first = proc.stdout.readline()  # blocks until the viewer serves (a few seconds, more when loaded)
        assert first.startswith("view: http://127.0.0.1:"), first + proc.stderr.read()
        assert proc.stdout.readline().startswith("  lead  run/lap_01: 1.500 s")
        assert "Ctrl-C" in proc.stdout.readline()
        time.sleep(1.0)
        proc.send_signal(signal.SIGINT)
        out, err = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 0, err
    assert err == ""
    assert sorted((p.name, _stamp(p)) for p in a.parent.iterdir()) == before  # nothing written, nothing changed


def test_a_file_that_is_no_lap_is_skipped_with_its_reason_and_the_lead_still_shown(two_laps, tmp_path):
    from dil_app.commands.view import ViewSession

    a, _ = two_laps
    junk = tmp_path / "notes.mf4"
    junk.write_text("not a recording\n")
    s = ViewSession.open([a, junk], port=0)
    try:
        lines = s.describe()
        assert lines[0].startswith("lead  run/lap_01: 1.500 s, 16 m, svc")
        assert lines[1:] == [f"skipped {junk}: not an MDF4 file (no MDF identification block)"]
        assert s.player.ghost is None and s.player.ghost_names == ["(none)"]
    finally:
        s.close()
