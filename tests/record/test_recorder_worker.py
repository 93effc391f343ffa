"""The recorder's conversion worker: started by the recorder, ended by it (never by a Ctrl-C meant for the parent)."""

from __future__ import annotations

import os
import signal
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from dil_app.record.recorder import Recorder, run_metadata
from dil_app.record.recording import read_lap
from dil_app.vehicle import layout as L
from recording_helpers import holds


@pytest.mark.slow  # a spawned worker that imports asammdf: ~5 s
@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads the worker's signal mask from /proc")
def test_a_ctrl_c_at_the_terminal_does_not_kill_the_worker_or_lose_the_lap(tmp_path, car, course):
    """A Ctrl-C at a terminal reaches the whole process group: the worker ignores it (it printed a
    KeyboardInterrupt traceback and died, and the next lap was left in its journal as "the
    conversion process died"); the parent finishes the lap and closes the worker."""
    rec = Recorder(tmp_path, run_metadata(car=car, course=course, driver="autopilot", kind="session"),
                   background=True)
    try:
        rec._warm.result(timeout=120)
        (pid,) = rec._procs._processes.keys()
        status = dict(line.split(":\t", 1) for line in Path(f"/proc/{pid}/status").read_text().splitlines()
                      if ":\t" in line)
        assert int(status["SigIgn"], 16) & (1 << (signal.SIGINT - 1)), "the worker does not ignore SIGINT"
        os.kill(pid, signal.SIGINT)
        time.sleep(0.5)  # a dying worker would be gone (or a zombie) by now
        assert rec._procs._processes[pid].is_alive()
        S = car.initial_state(gear=1)
        rec.begin_lap(1, initial_state=S.copy())
        U = car.inputs(10, mu=0.8)
        U[:, L.U_THROTTLE] = 0.5
        U[:, L.U_GEAR] = 1
        rows = []
        for _ in range(50):
            o = car.run(S, U, 1)
            rec.add(o, U)
            rows.append(o.copy())
        rec.end_lap({"number": 1, "time": 0.5, "valid": True, "finished": True})
    finally:
        paths = rec.close()
    assert [p.name for p in paths] == ["lap_01.mf4"]
    assert holds(read_lap(paths[0]), np.vstack(rows))
