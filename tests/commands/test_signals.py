"""SIGINT, SIGTERM and SIGHUP end every command keeping what it completed (commands/stopping.py).

In process: the stop mechanism itself (first signal asks, second interrupts at once, handlers
restored, exit status 128 + signum, the one line) and a learning session stopped in a lap.
Subprocesses (slow): ``dil autopilot`` signalled right after its first lap line, with SIGTERM
(a polite stop: exit 143, lap 1 complete, lap 2 "interrupted") and with SIGKILL (no clean-up
at all: lap 1 must already be durable, so ``dil recover`` gives it back finished and valid);
``dil sweep`` signalled after its first row (the rows stay, the same command resumes).
"""

from __future__ import annotations

import os
import re
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest

from dil_app.commands.stopping import STOP_SIGNALS, SignalInterrupt, StopOnSignal
from dil_app.errors import Interrupted

ROOT = Path(__file__).resolve().parents[2]
ENV = {**os.environ, "PYTHONPATH": str(ROOT)}


def _deliver(sig: int) -> None:
    """Send ``sig`` to this process and let the main thread run its handler."""
    os.kill(os.getpid(), sig)
    for _ in range(200):  # Python runs the handler at the next bytecode boundary of the main thread
        time.sleep(0.001)


@pytest.mark.parametrize("sig, status", [(signal.SIGINT, 130), (signal.SIGTERM, 143), (signal.SIGHUP, 129)])
def test_the_first_signal_asks_and_leaving_is_one_line_with_128_plus_signum(tmp_path, sig, status):
    before = {s: signal.getsignal(s) for s in STOP_SIGNALS}
    with pytest.raises(Interrupted) as ei, StopOnSignal("a run", where=tmp_path) as stop:
        assert not stop()
        _deliver(sig)
        assert stop() and stop.signum == sig  # asked, not interrupted: the run goes on to its next check
        stop.at = "in lap 3"
        stop.kept = "2 completed laps kept"
    assert ei.value.exit_status == status
    name = signal.Signals(sig).name
    assert str(ei.value) == f"interrupted by {name}: a run stopped in lap 3; 2 completed laps kept -> {tmp_path}"
    assert {s: signal.getsignal(s) for s in STOP_SIGNALS} == before  # the previous handlers are back


def test_a_second_signal_interrupts_at_once_and_names_the_journals_left(tmp_path):
    (tmp_path / "lap_02.partial").write_bytes(b"")
    reached = []
    with pytest.raises(Interrupted) as ei, StopOnSignal("autopilot session", where=tmp_path):
        _deliver(signal.SIGINT)
        with pytest.raises(SignalInterrupt):  # raised where the program is
            _deliver(signal.SIGTERM)
        reached.append(True)
        raise SignalInterrupt(signal.SIGTERM)
    assert reached == [True]
    assert ei.value.exit_status == 143  # the signal that interrupted
    assert str(ei.value) == (f"interrupted by SIGTERM: autopilot session stopped at once; output written so far "
                             f"kept -> {tmp_path}; lap journals left (lap_02.partial): dil recover {tmp_path}")


def test_impolite_interrupts_at_the_first_signal_and_a_normal_end_raises_nothing():
    with pytest.raises(Interrupted) as ei, StopOnSignal("dil check", polite=False):
        _deliver(signal.SIGHUP)
        pytest.fail("not interrupted")
    assert ei.value.exit_status == 129 and str(ei.value) == ("interrupted by SIGHUP: dil check stopped; "
                                                            "output written so far kept")
    with StopOnSignal("nothing") as stop:
        pass
    assert not stop() and stop.exit_status == 0
    with StopOnSignal("drive", stop_is_error=False) as stop:  # dil drive: a signal is its normal end
        _deliver(signal.SIGTERM)
    assert stop.signum == signal.SIGTERM


def test_every_command_ends_on_a_signal_with_one_line(monkeypatch, capsys):
    """The CLI wraps every command: one without checks of its own is interrupted where it is."""
    from dil_app import cli
    from dil_app.commands import check

    def run(args):
        _deliver(signal.SIGTERM)
        pytest.fail("not interrupted")

    monkeypatch.setattr(check, "run", run)
    assert cli.main(["check"]) == 143
    err = capsys.readouterr().err
    assert err == "dil: interrupted by SIGTERM: dil check stopped; output written so far kept\n"


def test_a_stopped_learning_session_ends_its_lap_interrupted(car, course):
    """The session asks between laps and every 10 s simulated; the lap in progress ends "interrupted"."""
    from dil_app.runtime.session import learning_session

    class StopInLap2:
        armed, calls = False, 0

        def __call__(self) -> bool:
            if not self.armed:
                return False
            self.calls += 1
            return self.calls > 2  # lap 2's start, its check at 10 s, then at 20 s: stop

    stop = StopInLap2()
    seen = []

    def on_lap(lap):
        seen.append(lap)
        stop.armed = True

    laps, _ = learning_session(car, course, 3, on_lap=on_lap, record=False, stop=stop)
    assert seen == laps and [lap.number for lap in laps] == [1, 2]
    assert laps[0].finished and laps[0].reason == "finished"
    assert laps[1].reason == "interrupted" and not laps[1].finished and not laps[1].valid
    ref, _ = learning_session(car, course, 1, record=False)  # asking does not change the physics
    assert laps[0].time == ref[0].time and laps[0].max_beta == ref[0].max_beta


def _autopilot(tmp_path: Path, laps: int = 3) -> subprocess.Popen:
    return subprocess.Popen([sys.executable, "-m", "dil_app.cli", "autopilot", "--laps", str(laps),
                             "--record", str(tmp_path)], cwd=ROOT, env=ENV, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, start_new_session=True)


def _first_lap_line(p: subprocess.Popen) -> str:
    for line in p.stdout:
        if line.startswith("lap  1 "):
            return line
    raise AssertionError(f"no lap line; stderr: {p.stderr.read()}")


def _alive_in_group(pgid: int) -> list[int]:
    """The processes (not zombies) of process group ``pgid``."""
    pids = []
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
        except (OSError, IndexError):
            continue
        if fields[0] != "Z" and int(fields[2]) == pgid:
            pids.append(int(stat.parent.name))
    return pids


def _kill_group(p: subprocess.Popen) -> None:
    """The test's own child and its children (the conversion worker), by the group it made."""
    try:
        os.killpg(p.pid, signal.SIGKILL)
    except ProcessLookupError:
        pass


@pytest.mark.slow
def test_autopilot_sigterm_after_the_first_lap_line_keeps_it_and_exits_143(tmp_path):
    """Lap lines follow the journal writer (durable first), so the loop may be a lap or more
    ahead when the signal comes: whichever lap it stops in ends "interrupted", every one before
    is complete."""
    from dil_app.record.recording import read_lap, read_session

    for k in range(3):
        where = tmp_path / f"try{k}"
        p = _autopilot(where, laps=30)
        try:
            line = _first_lap_line(p)
            p.send_signal(signal.SIGTERM)
            rest, err = p.communicate(timeout=120)
        finally:
            _kill_group(p)
        assert p.returncode == 143, (rest, err)
        (folder,) = where.iterdir()
        m = re.fullmatch(r"dil: interrupted by SIGTERM: autopilot session stopped (in lap (\d+) \(kept as "
                         r"interrupted\)|after lap (\d+)); (\d+) completed laps? kept -> " + re.escape(str(folder)),
                         err.strip())
        assert m, err
        done = int(m.group(4))
        assert done == (int(m.group(2)) - 1 if m.group(2) else int(m.group(3))) and 1 <= done < 30
        printed = [ln for ln in (line + rest).splitlines() if ln.startswith("lap ")]
        assert len(printed) == done + bool(m.group(2)) and all("DNF" not in ln for ln in printed[:done])
        lap1 = read_lap(folder / "lap_01.mf4").meta
        assert lap1["finished"] is True and lap1["valid"] is ("INVALID" not in line)
        assert f"{lap1['time']:7.3f} s" in line
        entries = [(e["number"], e["reason"]) for e in read_session(folder)["laps"]]
        assert entries == [(n, "finished") for n in range(1, done + 1)] + (
            [(done + 1, "interrupted")] if m.group(2) else [])
        assert all(read_lap(folder / f"lap_{n:02d}.mf4").meta["finished"] for n in range(1, done + 1))
        assert not list(folder.glob("*.partial"))


@pytest.mark.slow
def test_autopilot_killed_right_after_the_first_lap_line_has_that_lap_on_disk(tmp_path):
    """SIGKILL: no handler, no clean-up. What was printed as done must already be durable."""
    from dil_app.record.recording import read_lap, recover_folder

    for k in range(3):
        where = tmp_path / f"try{k}"
        p = _autopilot(where)
        try:
            line = _first_lap_line(p)
            _kill_group(p)
            p.communicate(timeout=60)
        finally:
            _kill_group(p)
        (folder,) = where.iterdir()
        if not (folder / "lap_01.mf4").exists():  # killed before its conversion: the journal has it whole
            recover_folder(folder)
        lap1 = read_lap(folder / "lap_01.mf4").meta
        assert lap1["finished"] is True and lap1["reason"] == "finished", lap1
        assert lap1["valid"] is ("INVALID" not in line) and f"{lap1['time']:7.3f} s" in line


@pytest.mark.slow
def test_autopilot_signalled_twice_stops_at_once_and_loses_no_completed_lap(tmp_path):
    from dil_app.record.recording import read_lap, recover_folder

    p = _autopilot(tmp_path, laps=30)
    try:
        line = _first_lap_line(p)
        p.send_signal(signal.SIGINT)
        p.send_signal(signal.SIGTERM)  # at once
        out, err = p.communicate(timeout=120)
    finally:
        _kill_group(p)
    (folder,) = tmp_path.iterdir()
    assert p.returncode == 143, (out, err)
    lines = err.splitlines()
    assert len(lines) == 1 and lines[0].startswith("dil: interrupted by SIGTERM: autopilot session stopped at once"), err
    if not (folder / "lap_01.mf4").exists():
        recover_folder(folder)
    lap1 = read_lap(folder / "lap_01.mf4").meta
    assert lap1["finished"] is True and f"{lap1['time']:7.3f} s" in line


TINY = """\
name: tiny
vehicle: fs_racecar
run:
  session: {course: acceleration, laps: 2}
parameters:
  body.mass: {normal: {mean: 207.0, sd: 25.0}}
samples: 8
seed: 11
"""


def _ended(p: subprocess.Popen, timeout: float) -> tuple[str, str, list[int]]:
    """The process's remaining stdout and its stderr once it ends, and what of its group is still
    alive 10 s after (its pool's workers must end with it)."""
    rest, err = p.communicate(timeout=timeout)
    deadline = time.monotonic() + 10.0
    while _alive_in_group(p.pid) and time.monotonic() < deadline:
        time.sleep(0.1)
    return rest, err, _alive_in_group(p.pid)


def _tiny_sweep_started(tmp_path):
    """``dil sweep`` of TINY on 2 workers in its own session, once its first row is written:
    (the process, the spec, the table). The caller ends it (``_kill_group`` in a finally)."""
    spec = tmp_path / "tiny.yaml"
    spec.write_text(textwrap.dedent(TINY))
    out = tmp_path / "tiny.csv"
    cmd = [sys.executable, "-m", "dil_app.cli", "sweep", str(spec), "--out", str(out), "--workers", "2",
           "--no-plot"]
    p = subprocess.Popen(cmd, cwd=ROOT, env=ENV, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                         start_new_session=True)
    try:
        for line in p.stdout:
            if line.startswith("["):  # the first row is written: the workers are in their next runs
                break
    except BaseException:
        _kill_group(p)
        raise
    return p, spec, out


@pytest.mark.parametrize("signals", [1, 2], ids=["polite", "twice"])
@pytest.mark.slow
def test_sweep_sigterm_keeps_the_rows_done_and_the_same_command_resumes(tmp_path, signals):
    """Once: no run starts, the running ones finish and are written. Twice: at once, the workers
    killed; either way the rows written stay and the same command resumes."""
    from dil_app.analysis import sweep as SW

    p, spec, out = _tiny_sweep_started(tmp_path)
    try:
        p.send_signal(signal.SIGTERM)
        if signals == 2:
            time.sleep(0.3)
            p.send_signal(signal.SIGTERM)
        rest, err, left = _ended(p, 180)
    finally:
        _kill_group(p)
    assert p.returncode == 143, (rest, err)
    assert not left, f"processes of the sweep outlived it: {left}"  # the pool's workers ended with it
    lines = err.splitlines()
    assert len(lines) == 1, err
    rows = SW.read_table(out)[1]  # its complete rows (a line torn at once is dropped)
    assert 1 <= len(rows) < 8 and all(r["status"] == "ok" for r in rows)
    if signals == 1:
        assert lines[0] == (f"dil: interrupted by SIGTERM: sweep tiny stopped between runs (the same command "
                            f"resumes it); {len(rows)} of 8 runs' rows kept -> {out}")
    else:
        assert lines[0] == f"dil: interrupted by SIGTERM: sweep tiny stopped at once; output written so far kept -> {out}"
    again = SW.run_sweep(SW.load_sweep(spec), out, workers=1, progress=None)
    assert again.complete and again.skipped == len(rows) and again.ran == 8 - len(rows)


def _pool_workers(pid: int) -> list[int]:
    """The multiprocessing spawn children of ``pid`` (not its resource tracker)."""
    out = []
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
            cmd = (stat.parent / "cmdline").read_bytes().replace(b"\0", b" ").decode(errors="replace")
        except (OSError, IndexError):
            continue
        if fields[0] != "Z" and int(fields[1]) == pid and "multiprocessing.spawn" in cmd and "resource_tracker" not in cmd:
            out.append(int(stat.parent.name))
    return out


@pytest.mark.slow
@pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="reads the process tree from /proc")
def test_sweep_worker_ended_by_sigterm_stops_the_sweep_keeping_its_rows(tmp_path):
    """SIGTERM to one of the sweep's pool workers (not to the sweep): the worker ends (status 143,
    its run unwound, no result), the sweep stops in one line naming it, exit 1, every row written
    before stays whole and ok, no process of it is left, and the same command resumes the table."""
    from dil_app.analysis import sweep as SW

    p, spec, out = _tiny_sweep_started(tmp_path)
    try:
        workers = _pool_workers(p.pid)
        assert len(workers) == 2, workers
        os.kill(workers[0], signal.SIGTERM)
        deadline = time.monotonic() + 120.0  # generous: the worker ends at once, its unwinding is quick
        while workers[0] in _alive_in_group(p.pid) and time.monotonic() < deadline:
            time.sleep(0.1)
        ended = workers[0] not in _alive_in_group(p.pid)
        rest, err, left = _ended(p, 300)
    finally:
        _kill_group(p)
    assert ended, "the worker did not end on SIGTERM"
    assert p.returncode == 1, (rest, err)
    assert not left, f"processes of the sweep outlived it: {left}"
    rows = SW.read_table(out)[1]
    assert 1 <= len(rows) < 8 and all(r["status"] == "ok" for r in rows)
    lines = err.splitlines()
    assert len(lines) == 1 and "Traceback" not in err, err
    assert lines[0].startswith("dil: error: sweep tiny: a worker process ended under a run (")
    assert f"pid {workers[0]}: status 143 (SIGTERM)" in lines[0]
    assert lines[0].endswith(f"stopped; {len(rows)} of 8 runs' rows kept -> {out} (the same command resumes it)")
    again = SW.run_sweep(SW.load_sweep(spec), out, workers=1, progress=None)
    assert again.complete and again.skipped == len(rows) and again.ran == 8 - len(rows)


@pytest.mark.slow
def test_a_stopped_sim_keeps_its_rows_and_records_the_run_as_interrupted(tmp_path, car):
    from dil_app.config.inputs_file import load_inputs
    from dil_app.record.csv_writer import read_csv
    from dil_app.record.recorder import Recorder
    from dil_app.record.recording import read_lap
    from dil_app.runtime.headless import BLOCK_S, sim_metadata, simulate_script

    demo = ROOT / "tracks" / "inputs" / "demo.yaml"
    script = load_inputs(demo)
    asked = []

    def stop() -> bool:
        asked.append(True)
        return len(asked) >= 2  # after the second block

    rec = Recorder(tmp_path / "run", sim_metadata(car, demo))
    s = simulate_script(car, script, tmp_path / "sim.csv", str(demo), recorder=rec, stop=stop)
    rec.close()
    assert s.sim_time == pytest.approx(2 * BLOCK_S) and s.sim_time < script.duration
    _names, data = read_csv(tmp_path / "sim.csv")
    assert len(data) == s.rows > 0 and s.steps == int(round(2 * BLOCK_S / car.dt))
    lap = read_lap(tmp_path / "run" / "lap_01.mf4")
    assert lap.meta["reason"] == "interrupted" and lap.meta["valid"] is False and len(lap.t) == s.steps


@pytest.mark.slow
def test_a_stopped_study_starts_no_run_and_lets_the_running_ones_finish(monkeypatch):
    from dil_app.analysis import study as S

    plan = S.StudyPlan(maneuvers=("step_steer",), sides=("left", "right"),
                       maneuver_configs=("rwd", "passive", "ytc", "ydc"), session_configs=())
    seen: list = []
    orig = S.Progress.finished

    def finished(self, r):
        seen.append(r)
        return orig(self, r)

    monkeypatch.setattr(S.Progress, "finished", finished)
    res = S.run_study(plan, workers=2, say=None, stop=lambda: bool(seen))  # a signal after the first run
    n = len(plan.jobs())
    assert n == 8 and 1 <= len(res.maneuvers) < n  # the ones running (and queued) finish, none after
    assert not any(r.error for r in res.maneuvers.values())


@pytest.mark.slow
def test_a_study_worker_ended_by_sigterm_stops_the_study_keeping_the_runs_done(monkeypatch):
    """SIGTERM to one of the study's pool workers after the first run: the worker ends (143), the
    study stops there and says why, and every run finished before it is in the result, whole."""
    import multiprocessing

    from dil_app.analysis import study as S

    plan = S.StudyPlan(maneuvers=("step_steer",), sides=("left", "right"),
                       maneuver_configs=("rwd", "passive", "ytc", "ydc"), session_configs=())
    seen: list = []
    killed: list = []
    orig = S.Progress.finished

    def finished(self, r):
        seen.append(r)
        if not killed:  # a pool worker, not the progress queue's manager (SyncManager-N)
            worker = next(c for c in multiprocessing.active_children() if not c.name.startswith("SyncManager"))
            os.kill(worker.pid, signal.SIGTERM)
            killed.append(worker)
        return orig(self, r)

    said: list[str] = []
    monkeypatch.setattr(S.Progress, "finished", finished)
    res = S.run_study(plan, workers=2, say=said.append)
    (worker,) = killed
    worker.join(120)  # generous: it ends at once, its run unwound
    assert worker.exitcode == 128 + signal.SIGTERM
    assert res.lost.startswith("a worker process ended under a run (") and f"pid {worker.pid}: status 143" in res.lost
    assert any(s == f"study stopped: {res.lost}" for s in said)
    n = len(plan.jobs())
    assert 1 <= len(res.maneuvers) < n and len(res.maneuvers) == len(seen)  # the runs done, each kept
    assert all(not r.error and r.result.figures is not None for r in res.maneuvers.values())


def test_dil_study_says_a_lost_worker_in_one_line_and_writes_no_report(tmp_path, monkeypatch, capsys):
    """What ``dil study`` makes of a study its pool lost a worker in (run_study's ``lost``): one
    line naming it and the runs done, exit 1, no report."""
    from dil_app.analysis import study as S
    from dil_app.cli import main

    plans = []

    def run_study(plan, workers=None, say=print, stop=None):
        plans.append(plan)
        return S.StudyResult(plan=plan, maneuvers={}, sessions={}, wall=1.0, workers=2,
                             lost="a worker process ended under a run (pid 7: status 143 (SIGTERM))")

    monkeypatch.setattr(S, "run_study", run_study)
    out = tmp_path / "study"
    status = main(["study", "--quick", "--no-sessions", "--maneuvers", "step_steer", "--out", str(out)])
    err = capsys.readouterr().err
    assert status == 1 and not (out / "index.html").exists()
    assert err.strip() == ("dil: error: study: a worker process ended under a run (pid 7: status 143 (SIGTERM)): "
                           f"stopped after 0 of {len(plans[0].jobs())} runs; no report written (a study does not "
                           "resume yet: run it again)")
