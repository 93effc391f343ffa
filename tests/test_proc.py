"""dil_app/proc.py: the real-time policy that no child inherits, and children that end with their parent."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest

from dil_app import proc

ROOT = Path(__file__).resolve().parents[1]
ENV = {**os.environ, "PYTHONPATH": os.pathsep.join(filter(None, [str(ROOT), os.environ.get("PYTHONPATH")]))}
linux = pytest.mark.skipif(not sys.platform.startswith("linux"), reason="Linux scheduling and prctl")


def gone(pid: int) -> bool:
    """No such process, or a zombie nobody has reaped yet (an orphan's reaper may be slow or absent)."""
    try:
        stat = Path(f"/proc/{pid}/stat").read_text()
    except OSError:
        return True
    return stat.rsplit(")", 1)[1].split()[0] in ("Z", "X")


def wait_gone(pids, timeout: float) -> list[int]:
    end = time.monotonic() + timeout
    left = list(pids)
    while left and time.monotonic() < end:
        left = [p for p in left if not gone(p)]
        time.sleep(0.05)
    return left


@linux
def test_the_real_time_policy_asked_for_resets_on_fork():
    assert proc.fifo_policy() == os.SCHED_FIFO | os.SCHED_RESET_ON_FORK
    # sched_getscheduler reports the flag inside the policy: both read as real-time, FIFO
    assert proc.is_realtime(os.SCHED_FIFO | os.SCHED_RESET_ON_FORK) and proc.is_realtime(os.SCHED_RR)
    assert not proc.is_realtime(os.SCHED_OTHER) and not proc.is_realtime(os.SCHED_OTHER | os.SCHED_RESET_ON_FORK)
    assert proc.base_policy(proc.fifo_policy()) == os.SCHED_FIFO


def test_ordinary_scheduling_asks_for_sched_other(monkeypatch):
    calls = []
    monkeypatch.setattr(os, "sched_setscheduler", lambda *a: calls.append((a[0], a[1], a[2].sched_priority)),
                        raising=False)
    assert proc.ordinary_scheduling()
    assert calls == [(0, os.SCHED_OTHER, 0)]


# a child of the process that runs MIDDLE; MIDDLE prints the child's pid and waits to be killed
MIDDLE = textwrap.dedent("""
    import os, subprocess, sys, time
    child = subprocess.Popen([sys.executable, "-c", sys.argv[1], str(os.getpid())], stdout=subprocess.PIPE, text=True)
    print(child.stdout.readline().strip(), flush=True)  # "<pid> <what the child says>", once it is set up
    time.sleep(120)
""")


def start_orphanable(child_code: str) -> tuple[subprocess.Popen, int, str]:
    """MIDDLE with a child running ``child_code``: (MIDDLE, the child's pid, the child's line)."""
    mid = subprocess.Popen([sys.executable, "-c", MIDDLE, child_code], env=ENV, stdout=subprocess.PIPE, text=True,
                           start_new_session=True)
    line = mid.stdout.readline().split(maxsplit=1)
    assert line, "the child did not start"
    return mid, int(line[0]), line[1] if len(line) > 1 else ""


WATCH = textwrap.dedent("""
    import os, sys, time
    from dil_app.proc import watch_parent
    watch_parent(int(sys.argv[1]), pdeathsig={pdeathsig}, poll={poll})
    print(os.getpid(), "watching", flush=True)
    time.sleep(120)
""")


@pytest.mark.parametrize("pdeathsig, poll", [
    pytest.param(True, 3600.0, id="prctl-pdeathsig", marks=linux),  # the watcher would wait an hour: the signal
    pytest.param(False, 0.1, id="getppid-watcher"),  # no signal asked for: the portable watcher thread
])
def test_a_child_ends_when_its_parent_is_killed(pdeathsig, poll):
    mid, child, _ = start_orphanable(WATCH.format(pdeathsig=pdeathsig, poll=poll))
    try:
        assert not gone(child)
        time.sleep(0.5)
        assert not gone(child), "the child ended while its parent was alive"
        mid.kill()
        mid.wait()
        assert wait_gone([child], 10.0) == [], "the child outlived its parent"
    finally:
        mid.kill()
        mid.wait()
        if not gone(child):
            os.kill(child, signal.SIGKILL)


def test_an_orphan_at_start_ends_at_once():
    """A parent gone before the child asked to watch it: the death signal will not come, so the
    child ends there (it is re-parented already: its parent pid is not the one handed to it)."""
    r = subprocess.run([sys.executable, "-c", "from dil_app.proc import watch_parent; watch_parent(1 << 30);"
                        "print('still here')"], env=ENV, capture_output=True, text=True, timeout=60)
    assert r.returncode == proc.ORPHAN_EXIT and "still here" not in r.stdout


@linux
def test_child_start_drops_an_inherited_real_time_policy():
    """A child of a thread raised *without* the reset-on-fork flag inherits SCHED_FIFO; its
    start-up gives it ordinary scheduling (the defence in depth every child has)."""
    code = ("import os, sys; from dil_app.proc import child_start; before = os.sched_getscheduler(0);"
            "child_start(int(sys.argv[1])); print(os.getpid(), before, os.sched_getscheduler(0), flush=True);"
            "sys.stdin.read()")
    old = (os.sched_getscheduler(0), os.sched_getparam(0).sched_priority)
    try:
        os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(3))  # no flag: the child inherits it
    except OSError as e:
        pytest.skip(f"real-time scheduling not allowed here ({e.strerror}): nothing to inherit")
    try:
        p = subprocess.Popen([sys.executable, "-c", code, str(os.getpid())], env=ENV, stdin=subprocess.PIPE,
                             stdout=subprocess.PIPE, text=True)
    finally:
        os.sched_setscheduler(0, old[0], os.sched_param(old[1]))
    try:
        pid, before, after = (int(v) for v in p.stdout.readline().split())
        assert before == os.SCHED_FIFO  # it did inherit: the test shows what child_start undoes
        assert after == os.SCHED_OTHER and os.sched_getscheduler(pid) == os.SCHED_OTHER
    finally:
        p.stdin.close()
        p.wait(timeout=30)


def test_child_args_say_whether_the_main_thread_starts_the_child():
    import threading

    assert proc.child_args() == (os.getpid(), True)
    seen = []
    t = threading.Thread(target=lambda: seen.append(proc.child_args()))
    t.start()
    t.join()
    assert seen == [(os.getpid(), False)]  # the kernel's death signal would follow that thread, not us


LEAK = textwrap.dedent("""
    import os
    from dil_app.proc import set_fifo

    def test_leaves_the_loop_raised():
        set_fifo(0, 4)  # as a paced loop that is never closed would

    def test_after_it():
        assert os.sched_getscheduler(0) == os.SCHED_OTHER  # the guard gave the old policy back
""")


@linux
def test_the_suite_s_guard_fails_a_test_that_leaves_a_thread_raised_and_restores_it(tmp_path):
    """tests/conftest.py's guard, run on a test that leaves its thread at SCHED_FIFO |
    SCHED_RESET_ON_FORK (which sched_getscheduler reports as one number: the old guard missed it)."""
    try:
        proc.set_fifo(0, 4)
    except OSError as e:
        pytest.skip(f"real-time scheduling not allowed here ({e.strerror}): nothing can leak")
    finally:
        os.sched_setscheduler(0, os.SCHED_OTHER, os.sched_param(0))
    (tmp_path / "conftest.py").write_text((ROOT / "tests" / "conftest.py").read_text())
    (tmp_path / "test_leak.py").write_text(LEAK)
    r = subprocess.run([sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", "-p", "no:randomly",
                        "--rootdir", str(tmp_path), "-c", os.devnull, str(tmp_path)],
                       cwd=tmp_path, env=ENV, capture_output=True, text=True, timeout=240)
    out = r.stdout + r.stderr
    assert r.returncode != 0, out
    assert "left threads at real-time scheduling" in out and "SCHED_FIFO | SCHED_RESET_ON_FORK 4" in out, out[-3000:]
    # the leaking test errs at its teardown; the next one found SCHED_OTHER (both calls pass)
    assert "2 passed, 1 error" in out and "ERROR at teardown of test_leaves_the_loop_raised" in out, out[-3000:]


POOL = textwrap.dedent("""
    import json, multiprocessing, os, signal, sys, time
    from concurrent.futures import ProcessPoolExecutor
    from concurrent.futures.process import BrokenProcessPool

    from dil_app.proc import child_args, child_start, lost_workers, pool_worker_signals, worker_job

    def init(parent, by_main_thread):
        child_start(parent, by_main_thread)
        pool_worker_signals()

    def square(i):
        return i * i

    def forever(path):
        try:
            with open(path + ".pid", "w") as f:
                f.write(str(os.getpid()))
            while True:  # until a signal ends it
                time.sleep(0.01)
        finally:  # unwound by SIGTERM: the job's clean-up runs
            with open(path + ".unwound", "w") as f:
                f.write("yes")

    def wait_for(test, limit=120.0):
        end = time.monotonic() + limit
        while not test():
            if time.monotonic() > end:
                raise SystemExit("timed out")
            time.sleep(0.02)

    def main():
        tmp = sys.argv[1]
        ex = ProcessPoolExecutor(2, mp_context=multiprocessing.get_context("spawn"), initializer=init,
                                 initargs=child_args())
        before = [f.result() for f in [ex.submit(worker_job, square, i) for i in range(6)]]
        procs = dict(ex._processes)
        job = ex.submit(worker_job, forever, os.path.join(tmp, "job"))
        wait_for(lambda: os.path.exists(os.path.join(tmp, "job.pid")))
        pid = int(open(os.path.join(tmp, "job.pid")).read())
        os.kill(pid, signal.SIGINT)  # the terminal's: the parent's, not the worker's
        os.kill(pid, signal.SIGHUP)
        time.sleep(0.5)
        alive_after_int = procs[pid].exitcode is None and not job.done()
        os.kill(pid, signal.SIGTERM)
        try:
            job.result(timeout=120)
            outcome = "a result"
        except BrokenProcessPool:
            outcome = "BrokenProcessPool"
        wait_for(lambda: all(p.exitcode is not None for p in procs.values()))
        ex.shutdown()
        print(json.dumps({"before": before, "pid": pid, "alive_after_int": alive_after_int, "outcome": outcome,
                          "codes": {str(k): p.exitcode for k, p in procs.items()},
                          "unwound": os.path.exists(os.path.join(tmp, "job.unwound")),
                          "lost": lost_workers(procs)}))

    if __name__ == "__main__":
        main()
""")


@linux
def test_sigterm_ends_a_pool_worker_cleanly_and_the_parent_keeps_its_results(tmp_path):
    """proc.pool_worker_signals/worker_job in a spawn pool (the sweep's and the study's): SIGINT and
    SIGHUP leave the worker running (they are the parent's); SIGTERM unwinds the job (its finally
    ran) and ends the worker with 143 sending no result; the pool breaks (BrokenProcessPool, not a
    hang) and its other worker, idle, ends too (the pool's own terminate: SIGTERM); the results
    the parent had stay as they were."""
    import json

    script = tmp_path / "pool.py"  # spawn re-imports the main module: it must be a file
    script.write_text(POOL)
    r = subprocess.run([sys.executable, str(script), str(tmp_path)], cwd=ROOT, env=ENV, capture_output=True,
                       text=True, timeout=300)
    assert r.returncode == 0, r.stderr[-3000:]
    info = json.loads(r.stdout.strip().splitlines()[-1])
    assert info["before"] == [0, 1, 4, 9, 16, 25]
    assert info["alive_after_int"] is True
    assert info["outcome"] == "BrokenProcessPool" and info["unwound"] is True
    assert info["codes"][str(info["pid"])] == 128 + signal.SIGTERM
    assert set(info["codes"].values()) == {128 + signal.SIGTERM}, info  # the idle one ended by SIGTERM too
    assert f"pid {info['pid']}: status 143 (SIGTERM)" in info["lost"]
    assert "Traceback" not in r.stderr, r.stderr[-3000:]


def test_exit_descriptions_name_the_signal():
    assert proc.exit_description(143) == "status 143 (SIGTERM)"
    assert proc.exit_description(-9) == "killed by SIGKILL"
    assert proc.exit_description(1) == "status 1" and proc.exit_description(None) == "still running"


def test_a_worker_knows_when_it_is_sending_a_result():
    """What pool_worker_signals' handler asks before it exits between jobs: whether the interrupted
    frame is within the pool's result send (then it waits for the send to finish)."""
    import sys as _sys
    from multiprocessing import Pipe

    def _sendback_result():  # the name of concurrent.futures' send of a result
        return _sys._getframe()

    def idle():
        return _sys._getframe()

    assert proc._sending(_sendback_result()) and not proc._sending(idle())
    a, b = Pipe()
    seen = []

    class Spy:  # its pickling runs within Connection.send: that frame is seen as a send
        def __reduce__(self):
            seen.append(proc._sending(_sys._getframe()))
            return (int, (0,))

    a.send(Spy())
    assert b.recv() == 0 and seen == [True]
    a.close()
    b.close()
