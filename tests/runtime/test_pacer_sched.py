"""The pacer's real-time scheduling never reaches a process started while the loop runs (issue 15:
a Chromium started beside the paced loop ran at SCHED_FIFO 10 for 10-20 minutes at full CPU)."""

from __future__ import annotations

import multiprocessing as mp
import os
import subprocess
import sys
import threading

import pytest

from dil_app.driver.autopilot import Autopilot, AutopilotParams
from dil_app.proc import is_realtime
from dil_app.runtime.loop import Loop, observer
from dil_app.runtime.pacer import Pacer, WallClock
from dil_app.vehicle.coupling_source import FixedCoupling

pytestmark = pytest.mark.skipif(not sys.platform.startswith("linux"), reason="Linux scheduling")


def _fake_scheduler(monkeypatch):
    """os.sched_setscheduler recorded, not done: what the pacer asks for, with or without the privilege."""
    calls = []
    monkeypatch.setattr(os, "sched_setscheduler", lambda tid, pol, par: calls.append((tid, pol, par.sched_priority)))
    return calls


def test_the_pacer_asks_for_fifo_with_reset_on_fork_for_the_loop_and_its_helpers(monkeypatch):
    calls = _fake_scheduler(monkeypatch)
    stop = threading.Event()
    helper = threading.Thread(target=stop.wait, name="helper")
    helper.start()
    try:
        pacer = Pacer(0.001, clock=WallClock())
        pacer.start()
        assert pacer.realtime == "SCHED_FIFO 10"
        fifo = os.SCHED_FIFO | os.SCHED_RESET_ON_FORK
        assert calls[0] == (0, fifo, 10)  # the loop's thread
        assert (helper.native_id, fifo, 9) in calls  # the helpers, one below
        assert all(pol == fifo for _tid, pol, _prio in calls)  # never SCHED_FIFO alone
        pacer.close()
        assert calls[-1][0] == 0 and not is_realtime(calls[-1][1])  # the loop's old policy back
    finally:
        stop.set()
        helper.join()


def _policy_of_children(out: dict, where: str) -> None:
    """Start a subprocess and a multiprocessing spawn child from this thread; record their policies
    while they live (and this thread's own, which they would have inherited without the flag)."""
    out[f"{where} thread"] = os.sched_getscheduler(0)
    p = subprocess.Popen([sys.executable, "-c", "import sys; sys.stdin.read()"], stdin=subprocess.PIPE)
    ctx = mp.get_context("spawn")
    ev = ctx.Event()
    q = ctx.Process(target=ev.wait, args=(60.0,), daemon=True)
    q.start()
    try:
        out[f"{where} subprocess"] = os.sched_getscheduler(p.pid)
        out[f"{where} spawn"] = os.sched_getscheduler(q.pid)
    finally:
        p.stdin.close()
        p.wait(30)
        ev.set()
        q.join(30)


@pytest.mark.realtime
def test_a_child_started_while_the_paced_loop_runs_is_at_sched_other(car, autocross):
    """While the paced loop runs raised, a child started from the loop's thread (an observer) and
    one from another thread of the process (raised by the pacer as a helper) are SCHED_OTHER."""
    pacer = Pacer(car.dt, clock=WallClock())
    pilot = Autopilot(car, autocross, AutopilotParams())
    pilot.name = "autopilot"
    seen: dict[str, int] = {}
    raised = threading.Event()
    done = threading.Event()

    def from_the_loop(loop):
        if "loop thread" not in seen and loop.k >= 500:
            pacer.cpu_percent()  # the once-a-second call that raises the helper threads
            raised.set()
            _policy_of_children(seen, "loop")

    loop = Loop(car, autocross, pilot, FixedCoupling(0.0), block=2, pacer=pacer,
                observers=[observer("children", 100, False, from_the_loop)])
    errors: list[BaseException] = []

    def run():
        try:
            loop.begin_lap(1)
            pacer.start(loop.k)
            while not done.is_set() and loop.k < 60000:
                assert loop.tick(), loop.reason
        except BaseException as e:  # noqa: BLE001 - reported by the test's thread
            errors.append(e)
            raised.set()
        finally:
            pacer.close()

    t = threading.Thread(target=run, name="paced-loop")
    t.start()
    try:
        assert raised.wait(120), "the paced loop did not reach step 500"
        if not pacer.realtime.startswith("SCHED_FIFO"):
            pytest.skip(f"the pacer could not raise the loop here ({pacer.realtime}): nothing to inherit")
        _policy_of_children(seen, "helper")
    finally:
        done.set()
        t.join(60)
    assert not errors, errors
    # both threads were at real-time priority when they started the children ...
    assert is_realtime(seen["loop thread"]) and is_realtime(seen["helper thread"]), seen
    # ... and no child got it
    for what in ("loop subprocess", "loop spawn", "helper subprocess", "helper spawn"):
        assert seen[what] == os.SCHED_OTHER, (what, seen)
    assert not is_realtime(os.sched_getscheduler(0))  # the helper (this thread) given its policy back
