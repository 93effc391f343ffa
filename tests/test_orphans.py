"""No orphans: kill -9 of a dil command takes its children with it (issue 15: after kill -9 of
``dil autopilot``, ``dil drive`` or ``dil sweep`` the recorder worker, the pool workers and
multiprocessing's resource tracker never exited, 150-180 MB each).

Each command runs in a session of its own; only the command's process is killed (never its
group, which would kill the children directly), and every process below it must be gone
within a few seconds: the children by their parent watch (dil_app/proc.py), the resource
tracker when its last client has closed its pipe.
"""

from __future__ import annotations

import os
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
ENV = {**os.environ, "PYTHONPATH": os.pathsep.join(filter(None, [str(ROOT), os.environ.get("PYTHONPATH")])),
       "SDL_AUDIODRIVER": "disk", "SDL_DISKAUDIOFILE": os.devnull, "PYGAME_HIDE_SUPPORT_PROMPT": "1"}
GONE_WITHIN = 10.0  # [s] the watcher looks every 0.5 s; the kernel's death signal is at once


def _stat(pid: int) -> list[str] | None:
    try:
        s = Path(f"/proc/{pid}/stat").read_text()
    except OSError:
        return None
    return s.rsplit(")", 1)[1].split()  # [state, ppid, ...]: the name may hold spaces and brackets


def alive(pid: int) -> bool:
    st = _stat(pid)
    return st is not None and st[0] not in ("Z", "X")  # a zombie is gone, whoever reaps it


def descendants(pid: int) -> list[int]:
    kids: dict[int, list[int]] = {}
    for d in os.listdir("/proc"):
        if d.isdigit():
            st = _stat(int(d))
            if st is not None:
                kids.setdefault(int(st[1]), []).append(int(d))
    out, todo = [], [pid]
    while todo:
        for c in kids.get(todo.pop(), []):
            out.append(c)
            todo.append(c)
    return out


def cmdline(pid: int) -> str:
    try:
        return Path(f"/proc/{pid}/cmdline").read_bytes().replace(b"\0", b" ").decode(errors="replace")
    except OSError:
        return ""


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


COMMANDS = {  # command line, how many multiprocessing children it has while it runs
    "autopilot": (lambda tmp: ["autopilot", "--laps", "500", "--record", str(tmp)], 1),  # the recorder's worker
    "sweep": (lambda tmp: ["sweep", "mass_sensitivity", "--samples", "40", "--workers", "2",
                           "--out", str(tmp / "s.csv"), "--no-plot"], 2),  # two pool workers
    "evaluate-driver": (lambda tmp: ["evaluate-driver", "--laps", "30", "--workers", "2"], 2),  # two pool workers
    "study": (lambda tmp: ["study", "--quick", "--no-maneuvers", "--workers", "2", "--out", str(tmp / "study")],
              3),  # the progress queue's manager, two pool workers
    "drive": (lambda tmp: ["drive", "--unpaced", "--track", "acceleration", "--no-wheel", "--port", str(free_port()),
                           "--record", str(tmp)], 3),  # viewer, sound, recorder's worker
}


@pytest.mark.slow
@pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="reads the process tree from /proc")
@pytest.mark.parametrize("name", list(COMMANDS))
def test_kill_9_of_a_command_leaves_no_child_behind(tmp_path, name):
    argv, n_workers = COMMANDS[name]
    p = subprocess.Popen([sys.executable, "-m", "dil_app.cli", *argv(tmp_path)], cwd=tmp_path, env=ENV,
                         stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, start_new_session=True)
    kids: list[int] = []
    try:
        deadline = time.monotonic() + 240.0  # a cold numba cache compiles first
        while time.monotonic() < deadline:
            kids = descendants(p.pid)
            workers = [k for k in kids if "multiprocessing.spawn" in cmdline(k)]
            if len(workers) >= n_workers:
                break
            assert p.poll() is None, p.communicate()[1].decode()[-2000:]
            time.sleep(0.2)
        else:
            pytest.fail(f"dil {name} did not start its {n_workers} worker(s) in time: {[cmdline(k) for k in kids]}")
        time.sleep(1.0)  # the workers' start-up (their parent watch) under way, the tracker's pipe shared
        kids = descendants(p.pid)
        assert any("resource_tracker" in cmdline(k) for k in kids), [cmdline(k) for k in kids]
        assert p.poll() is None, f"dil {name} ended before it was killed"
        os.kill(p.pid, signal.SIGKILL)  # the command only: its children must notice by themselves
        p.wait(30)
        end = time.monotonic() + GONE_WITHIN
        left = kids
        while left and time.monotonic() < end:
            left = [k for k in left if alive(k)]
            time.sleep(0.1)
        assert not left, f"outlived dil {name}: {[cmdline(k)[:120] for k in left]}"
    finally:
        if p.poll() is None:
            p.kill()
            p.wait(30)
        for k in kids:  # never leave one behind for the rest of the suite, whatever failed
            if alive(k):
                try:
                    os.kill(k, signal.SIGKILL)
                except ProcessLookupError:
                    pass
