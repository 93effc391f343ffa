"""dil_app/proc.py's hosts: each OS's facility or its stated fallback, run here by forcing the host.

Every test picks a host with ``proc.host(name)`` (or ``Pacer(host=...)``), the module's seam;
Windows' DLLs are a fake at ``proc._windll``, the one boundary to them, that records the calls
and answers as Windows documents. Nothing here changes this process's scheduling: the Linux
calls are recorded by a fake ``os.sched_setscheduler`` (the conftest guard checks).
"""

from __future__ import annotations

import ctypes
import os
import signal
import subprocess
import sys
import textwrap
import types
from pathlib import Path

import pytest

from dil_app import proc
from dil_app.runtime.pacer import FakeClock, Pacer, WallClock

ROOT = Path(__file__).resolve().parents[1]
ENV = {**os.environ, "PYTHONPATH": os.pathsep.join(filter(None, [str(ROOT), os.environ.get("PYTHONPATH")]))}
HOSTS = ["linux", "win32", "darwin"]

PROCESS, THREAD = 0x1111, 0x2222  # the handles the fake kernel32 hands out


class FakeKernel32:
    """kernel32 as far as proc uses it: every call recorded as (name, args); answers configurable."""

    def __init__(self, *, allow_class=True, allow_thread=True, thread_handle=THREAD, parent_handle=0x3333,
                 parent_alive=(True,), peak=123_456_789):
        self.calls: list[tuple] = []
        self.priority_class, self.thread_priority = 0x20, 0  # NORMAL_PRIORITY_CLASS, THREAD_PRIORITY_NORMAL
        self.allow_class, self.allow_thread = allow_class, allow_thread
        self.thread_handle, self.parent_handle = thread_handle, parent_handle
        self.parent_alive = list(parent_alive)
        self.peak = peak

        def fn(name, body):
            def call(*args):
                self.calls.append((name, *args))
                return body(*args)
            call.__name__ = name
            return call  # restype/argtypes may be set on it, as on a ctypes function

        self.GetCurrentProcess = fn("GetCurrentProcess", lambda: PROCESS)
        self.GetCurrentThreadId = fn("GetCurrentThreadId", lambda: 4242)
        self.OpenThread = fn("OpenThread", lambda access, inherit, tid: self.thread_handle)
        self.CloseHandle = fn("CloseHandle", lambda h: 1)
        self.GetPriorityClass = fn("GetPriorityClass", lambda h: self.priority_class)
        self.SetPriorityClass = fn("SetPriorityClass", self._set_class)
        self.GetThreadPriority = fn("GetThreadPriority", lambda h: self.thread_priority)
        self.SetThreadPriority = fn("SetThreadPriority", self._set_thread)
        self.K32GetProcessMemoryInfo = fn("K32GetProcessMemoryInfo", self._memory)
        self.OpenProcess = fn("OpenProcess", lambda access, inherit, pid: self.parent_handle)
        self.WaitForSingleObject = fn("WaitForSingleObject",
                                      lambda h, ms: 0x102 if self.parent_alive.pop(0) else 0)

    def _set_class(self, h, cls):
        if not self.allow_class:
            return 0
        self.priority_class = cls
        return 1

    def _set_thread(self, h, prio):
        if not self.allow_thread:
            return 0
        self.thread_priority = prio
        return 1

    def _memory(self, h, counters, cb):
        counters._obj.PeakWorkingSetSize = self.peak  # byref(struct): the struct is ._obj
        return 1

    def named(self, *names):
        return [c for c in self.calls if c[0] in names]


class FakeWinmm:
    def __init__(self, result=0):
        self.calls: list[tuple] = []
        self.result = result

    def timeBeginPeriod(self, ms):  # noqa: N802 - the DLL's name
        self.calls.append(("timeBeginPeriod", ms))
        return self.result

    def timeEndPeriod(self, ms):  # noqa: N802
        self.calls.append(("timeEndPeriod", ms))
        return 0


@pytest.fixture
def windll(monkeypatch):
    """A fake ``ctypes.windll`` at proc's seam."""
    dll = types.SimpleNamespace(kernel32=FakeKernel32(), winmm=FakeWinmm())
    monkeypatch.setattr(proc, "_windll", lambda: dll)
    return dll


@pytest.fixture
def sched(monkeypatch):
    """Linux's scheduler calls recorded, not made."""
    calls: list[tuple] = []
    monkeypatch.setattr(os, "sched_setscheduler", lambda tid, pol, par: calls.append((tid, pol, par.sched_priority)),
                        raising=False)
    return calls


def test_the_registry_picks_the_host_by_sys_platform(monkeypatch):
    assert isinstance(proc.host("linux"), proc.Linux) and isinstance(proc.host("win32"), proc.Windows)
    assert isinstance(proc.host("darwin"), proc.MacOS)
    assert type(proc.host("freebsd14")) is proc.Host  # any other POSIX: probes only
    monkeypatch.setattr(sys, "platform", "win32")
    assert isinstance(proc.host(), proc.Windows)  # read at the call, not at import


# ----------------------------------------------------------------------------- priority


def test_linux_priority_is_fifo_with_reset_on_fork_and_given_back(sched):
    if not hasattr(os, "SCHED_FIFO"):
        pytest.skip("this Python has no SCHED_FIFO constant to ask for")
    p = proc.realtime(10, "linux")
    assert p.granted and p.text == "SCHED_FIFO 10" and p.notice == ""
    assert sched[0] == (0, os.SCHED_FIFO | proc.RESET_ON_FORK, 10)
    p.close()
    assert sched[-1][0] == 0 and not proc.is_realtime(sched[-1][1])  # the old policy back


def test_linux_priority_refused_is_one_notice(monkeypatch):
    def refuse(*a):
        raise PermissionError(1, "Operation not permitted")

    monkeypatch.setattr(os, "sched_setscheduler", refuse, raising=False)
    p = proc.realtime(10, "linux")
    assert not p.granted and p.text.startswith("normal (real-time scheduling not allowed: Operation not permitted")
    assert "late steps likely" in p.notice and "\n" not in p.notice
    p.close()  # nothing to give back, no error


def test_windows_priority_is_the_high_class_and_a_time_critical_loop_thread_given_back(windll, sched):
    k = windll.kernel32
    k.thread_priority = 1  # THREAD_PRIORITY_ABOVE_NORMAL before: it is what comes back
    p = proc.realtime(10, "win32")
    assert p.granted and p.text == "HIGH_PRIORITY_CLASS, loop thread THREAD_PRIORITY_TIME_CRITICAL" and not p.notice
    assert k.named("SetPriorityClass", "SetThreadPriority") == [("SetPriorityClass", PROCESS, 0x80),
                                                               ("SetThreadPriority", THREAD, 15)]
    assert k.priority_class == 0x80 and k.thread_priority == 15
    assert sched == []  # no POSIX call on Windows
    p.close()
    assert k.priority_class == 0x20 and k.thread_priority == 1
    assert k.calls[-3:] == [("SetThreadPriority", THREAD, 1), ("SetPriorityClass", PROCESS, 0x20),
                            ("CloseHandle", THREAD)]
    p.close()
    assert k.calls[-1] == ("CloseHandle", THREAD)  # closing twice does nothing more


def test_windows_priority_refused_or_without_dlls_is_normal_and_one_notice(windll, monkeypatch):
    windll.kernel32.allow_class = False
    p = proc.realtime(10, "win32")
    assert not p.granted and "refused HIGH_PRIORITY_CLASS" in p.text
    assert p.notice.startswith(proc.NOT_AVAILABLE)
    assert windll.kernel32.thread_priority == 0 and windll.kernel32.named("CloseHandle") == [("CloseHandle", THREAD)]

    def no_windll():
        raise AttributeError("module 'ctypes' has no attribute 'windll'")  # any Python not on Windows

    monkeypatch.setattr(proc, "_windll", no_windll)
    p = proc.realtime(10, "win32")
    assert not p.granted and p.notice.startswith(proc.NOT_AVAILABLE)


def test_macos_priority_is_normal_with_its_reason_and_asks_nothing(sched):
    p = proc.realtime(10, "darwin")
    assert not p.granted and p.text == "normal (macOS: no SCHED_FIFO in Python's os)"
    assert p.notice == "real-time priority not available on this OS: late steps likely (macOS: no SCHED_FIFO in Python's os)"
    assert sched == []
    p.rescan()
    p.close()
    assert sched == []


def test_linux_helper_priority_raises_the_caller_and_the_named_threads_alone_and_gives_them_back(sched):
    """The sound child's priority (proc.realtime_helper): this thread at SCHED_FIFO 9 with the
    reset-on-fork flag, a thread that was already running left alone (the loop's realtime()
    would raise it one below), the threads include() names at 9 too; close() gives each back."""
    import threading

    if not hasattr(os, "SCHED_FIFO"):
        pytest.skip("this Python has no SCHED_FIFO constant to ask for")
    fifo = os.SCHED_FIFO | proc.RESET_ON_FORK
    go = threading.Event()
    other = threading.Thread(target=go.wait, args=(30,))
    other.start()
    try:
        p = proc.realtime_helper(9, "linux")
        assert p.granted and p.text == "SCHED_FIFO 9" and p.notice == ""
        assert sched == [(0, fifo, 9)]
        p.rescan()  # the pacer's once-a-second call: nothing for a helper
        assert sched == [(0, fifo, 9)]
        p.include([other.native_id])  # as the sound child names SDL's audio thread
        p.include([other.native_id])  # once only
        assert sched == [(0, fifo, 9), (other.native_id, fifo, 9)]
        p.close()
        assert [c[0] for c in sched[2:]] == [other.native_id, 0]
        assert not any(proc.is_realtime(c[1]) for c in sched[2:])  # the old policies back
    finally:
        go.set()
        other.join()


def test_linux_helper_priority_refused_raises_nothing_it_is_told_to_include(monkeypatch):
    import threading

    calls = []

    def refuse(*a):
        calls.append(a)
        raise PermissionError(1, "Operation not permitted")

    monkeypatch.setattr(os, "sched_setscheduler", refuse, raising=False)
    p = proc.realtime_helper(9, "linux")
    assert not p.granted and p.text.startswith("normal (real-time scheduling not allowed")
    p.include([threading.get_native_id()])
    p.close()
    assert len(calls) == 1  # the one refused request for this thread, nothing after


def test_windows_helper_priority_is_the_high_class_alone_and_given_back(windll, sched):
    k = windll.kernel32
    p = proc.realtime_helper(9, "win32")
    assert p.granted and p.text == "HIGH_PRIORITY_CLASS" and not p.notice
    assert k.named("SetPriorityClass", "SetThreadPriority", "OpenThread") == [("SetPriorityClass", PROCESS, 0x80)]
    p.include([1234])  # the class covers every thread already: nothing more to call
    assert k.named("SetThreadPriority") == [] and sched == []
    p.close()
    assert k.priority_class == 0x20 and k.calls[-1] == ("SetPriorityClass", PROCESS, 0x20)


def test_macos_helper_priority_is_normal_and_asks_nothing(sched):
    p = proc.realtime_helper(9, "darwin")
    assert not p.granted and p.text == "normal (macOS: no SCHED_FIFO in Python's os)"
    p.include([1234])
    p.close()
    assert sched == []


def test_the_pacer_asks_the_host_it_is_given(windll, sched):
    pacer = Pacer(0.001, clock=WallClock(), host=proc.host("win32"))
    pacer.start()
    try:
        assert pacer.realtime_granted and pacer.realtime.startswith("HIGH_PRIORITY_CLASS") and pacer.notice == ""
        assert windll.winmm.calls == [("timeBeginPeriod", 1)]
        pacer.cpu_percent()  # the once-a-second rescan: nothing to raise on Windows
    finally:
        pacer.close()
    assert windll.winmm.calls == [("timeBeginPeriod", 1), ("timeEndPeriod", 1)]
    assert windll.kernel32.priority_class == 0x20 and sched == []
    assert pacer.figures().realtime.startswith("HIGH_PRIORITY_CLASS")  # what the run had, for stats.json

    mac = Pacer(0.001, clock=WallClock(), host=proc.host("darwin"))
    mac.start()
    mac.close()
    assert not mac.realtime_granted and mac.notice.startswith(proc.NOT_AVAILABLE) and sched == []
    fake = Pacer(0.001, clock=FakeClock(), host=proc.host("win32"))  # a fake clock never asks
    fake.start()
    fake.close()
    assert fake.notice == "" and windll.winmm.calls[2:] == []


# ----------------------------------------------------------------------------- timer resolution


@pytest.mark.parametrize("name", ["linux", "darwin"])
def test_posix_timer_resolution_needs_nothing(name, windll):
    t = proc.fine_timer(name)
    assert t.text == ""
    t.close()
    assert windll.winmm.calls == []


def test_windows_timer_resolution_is_raised_for_the_run_and_given_back_once(windll):
    t = proc.fine_timer("win32")
    assert t.text == "1 ms timer (timeBeginPeriod)" and windll.winmm.calls == [("timeBeginPeriod", 1)]
    t.close()
    t.close()
    assert windll.winmm.calls == [("timeBeginPeriod", 1), ("timeEndPeriod", 1)]  # paired, once
    windll.winmm.result = 97  # TIMERR_NOCANDO
    t = proc.fine_timer("win32")
    t.close()
    assert "not raised" in t.text and windll.winmm.calls[-1] == ("timeBeginPeriod", 1)  # nothing to end


# ----------------------------------------------------------------------------- load, memory, CPU


@pytest.mark.parametrize("name", HOSTS)
def test_load_average(name, monkeypatch):
    monkeypatch.setattr(os, "getloadavg", lambda: (1.5, 2.5, 3.5), raising=False)
    la = proc.host(name).load_average()
    assert la == (None if name == "win32" else (1.5, 2.5, 3.5))  # Windows keeps none: "not available"
    monkeypatch.delattr(os, "getloadavg")
    assert proc.host(name).load_average() is None


def test_the_study_says_n_a_for_a_load_average_windows_does_not_keep(monkeypatch):
    from dil_app.analysis import study

    monkeypatch.setattr(os, "getloadavg", lambda: (1.5, 2.5, 3.5), raising=False)
    monkeypatch.setattr(sys, "platform", "linux")
    assert study._load() == "1.5 2.5 3.5"
    monkeypatch.setattr(sys, "platform", "win32")
    assert study._load() == "n/a"


class FakeResource:
    RUSAGE_SELF, RUSAGE_CHILDREN = 0, -1

    @staticmethod
    def getrusage(who):
        return types.SimpleNamespace(ru_maxrss=5000 if who == 0 else 7000)


@pytest.mark.parametrize("name, self_bytes, child_bytes", [
    ("linux", 5000 * 1024, 7000 * 1024),  # Linux: ru_maxrss in KiB
    ("darwin", 5000, 7000),  # macOS: in bytes
])
def test_posix_peak_memory_reads_ru_maxrss_in_the_os_s_unit(name, self_bytes, child_bytes, monkeypatch):
    monkeypatch.setitem(sys.modules, "resource", FakeResource)
    assert proc.host(name).peak_memory() == self_bytes
    assert proc.host(name).peak_memory(children=True) == child_bytes
    monkeypatch.setitem(sys.modules, "resource", None)  # no resource module: "not available"
    assert proc.host(name).peak_memory() is None


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="this machine's own ru_maxrss")
def test_linux_peak_memory_is_this_process_s():
    import resource

    assert proc.peak_memory() == resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024 > 10 * 2**20


def test_windows_peak_memory_is_the_peak_working_set(windll):
    assert proc.host("win32").peak_memory() == 123_456_789
    assert windll.kernel32.named("K32GetProcessMemoryInfo")[0][1] == PROCESS
    assert proc.host("win32").peak_memory(children=True) is None  # Windows keeps no children's peak


def test_cpu_seconds_count_the_children_except_on_windows(monkeypatch):
    monkeypatch.setattr(os, "times", lambda: os.times_result((1.0, 2.0, 4.0, 8.0, 0.0)))
    assert proc.host("linux").cpu_seconds() == (15.0, True)
    assert proc.host("darwin").cpu_seconds() == (15.0, True)
    assert proc.host("win32").cpu_seconds() == (3.0, False)


# ----------------------------------------------------------------------------- signals


SIGBREAK = getattr(signal, "SIGBREAK", proc.WIN_SIGBREAK)


@pytest.mark.parametrize("name, stop, terminal", [
    ("linux", (signal.SIGINT, signal.SIGTERM, getattr(signal, "SIGHUP", None)), (signal.SIGINT, getattr(signal, "SIGHUP", None))),
    ("darwin", (signal.SIGINT, signal.SIGTERM, getattr(signal, "SIGHUP", None)), (signal.SIGINT, getattr(signal, "SIGHUP", None))),
    ("win32", (signal.SIGINT, SIGBREAK), (signal.SIGINT, SIGBREAK)),
])
def test_stop_and_terminal_signals(name, stop, terminal):
    h = proc.host(name)
    assert h.stop_signals() == tuple(s for s in stop if s is not None)
    assert h.terminal_signals() == tuple(s for s in terminal if s is not None)


def test_posix_stop_signals_skip_a_signal_the_os_lacks(monkeypatch):
    monkeypatch.delattr(signal, "SIGHUP", raising=False)
    assert proc.host("linux").stop_signals() == (signal.SIGINT, signal.SIGTERM)


@pytest.mark.skipif(not hasattr(signal, "SIGHUP"), reason="POSIX: SIGHUP is what Windows lacks")
def test_stop_on_signal_installs_the_host_s_signals(monkeypatch):
    from dil_app.commands.stopping import StopOnSignal

    before = {s: signal.getsignal(s) for s in (signal.SIGINT, signal.SIGHUP, SIGBREAK)}
    monkeypatch.setattr(sys, "platform", "win32")
    stop = StopOnSignal("test")
    with stop:
        monkeypatch.setattr(sys, "platform", "linux")
        assert signal.getsignal(signal.SIGINT) == stop._on_signal and signal.getsignal(SIGBREAK) == stop._on_signal
        assert signal.getsignal(signal.SIGHUP) == before[signal.SIGHUP]  # Windows has none: not asked for
    assert {s: signal.getsignal(s) for s in before} == before  # all given back


# ----------------------------------------------------------------------------- parent's death


def test_linux_asks_prctl_for_the_death_signal(monkeypatch):
    seen = []

    class Libc:
        def prctl(self, *args):
            seen.append(args)
            return 0

    monkeypatch.setattr(ctypes, "CDLL", lambda *a, **k: Libc())
    assert proc.host("linux").parent_death_signal(signal.SIGTERM) is True
    assert seen == [(1, int(signal.SIGTERM), 0, 0, 0)]  # PR_SET_PDEATHSIG


@pytest.mark.parametrize("name", ["win32", "darwin"])
def test_no_death_signal_off_linux_the_watcher_alone(name, monkeypatch):
    monkeypatch.setattr(ctypes, "CDLL", lambda *a, **k: pytest.fail("prctl asked for off Linux"))
    assert proc.host(name).parent_death_signal(signal.SIGTERM) is False
    alive = proc.host("darwin").parent_watch(os.getppid())  # POSIX: the parent pid, as an orphan is re-parented
    assert alive() and not proc.host("darwin").parent_watch(os.getppid() + 1)()


def test_windows_watches_a_handle_to_the_parent(windll):
    k = windll.kernel32
    k.parent_alive = [True, True, False]
    alive = proc.host("win32").parent_watch(999)
    assert [alive(), alive(), alive()] == [True, True, False]
    assert k.named("OpenProcess") == [("OpenProcess", 0x00100000, 0, 999)]  # SYNCHRONIZE
    assert k.named("WaitForSingleObject") == [("WaitForSingleObject", 0x3333, 0)] * 3  # never blocks
    k.parent_handle = 0  # the parent already gone (or no access): getppid, as on POSIX
    assert not proc.host("win32").parent_watch(os.getppid() + 1)()


def test_watch_parent_uses_the_host_s_probe():
    """An orphan at start ends at once whatever the probe (here Windows', in a child process)."""
    code = textwrap.dedent("""
        import types, sys
        from dil_app import proc
        k = types.SimpleNamespace(OpenProcess=lambda *a: 7, WaitForSingleObject=lambda h, ms: 0)  # signalled: gone
        proc._windll = lambda: types.SimpleNamespace(kernel32=k)
        proc._kernel32 = lambda: k
        sys.platform = "win32"
        proc.watch_parent(12345)
        print("still here")
    """)
    r = subprocess.run([sys.executable, "-c", code], env=ENV, capture_output=True, text=True, timeout=60)
    assert r.returncode == proc.ORPHAN_EXIT and "still here" not in r.stdout, r.stderr


# ----------------------------------------------------------------------------- the rest


def test_other_facilities_per_host(windll, sched):
    win, mac, lin = proc.host("win32"), proc.host("darwin"), proc.host("linux")
    assert win.native_threads() == [] and mac.native_threads() == []
    assert win.steal_seconds() is None and mac.steal_seconds() is None and win.virtual_machine() is None
    assert not win.read_flags() & getattr(os, "O_NONBLOCK", 0)  # Windows has no O_NONBLOCK
    if hasattr(os, "O_NONBLOCK"):
        assert lin.read_flags() & os.O_NONBLOCK  # a FIFO swapped in after the stat never blocks the read
    assert win.ordinary_scheduling() and windll.kernel32.priority_class == 0x20
    assert win.lower_priority(10) and windll.kernel32.priority_class == 0x4000  # BELOW_NORMAL_PRIORITY_CLASS
    assert not mac.ordinary_scheduling() and sched == []
    if sys.platform.startswith("linux"):
        assert os.getpid() in [int(t) for t in os.listdir("/proc/self/task")]
        assert proc.native_threads() == lin.native_threads() and lin.native_threads()


@pytest.mark.realtime
@pytest.mark.parametrize("name, reason", [("darwin", "macOS: no SCHED_FIFO in Python's os"),
                                          ("win32", "Windows priority calls failed")])
def test_dil_latency_on_a_host_without_raised_priority_says_so_in_one_line(name, reason):
    """The whole command on the forced host (Windows with no DLLs to call: what a broken install
    would see): exit 0, the figures, the notice once, no traceback."""
    code = f"import sys; sys.platform = {name!r}; from dil_app.cli import main; sys.exit(main(['latency', '--duration', '0.2']))"
    r = subprocess.run([sys.executable, "-c", code], cwd=ROOT, env=ENV, capture_output=True, text=True, timeout=120)
    assert r.returncode == 0 and "Traceback" not in r.stdout + r.stderr, r.stderr
    notices = [ln for ln in r.stdout.splitlines() if ln.strip().startswith(proc.NOT_AVAILABLE)]
    assert len(notices) == 1 and reason in notices[0], r.stdout
    assert "steps late" in r.stdout and f"scheduling normal ({reason}" in r.stdout


# ----------------------------------------------------------------------------- the import graph

PORTABLE = textwrap.dedent("""
    import builtins, importlib, os, pkgutil, signal, sys
    BLOCKED = {"resource", "fcntl", "termios", "pwd", "grp", "pty", "tty", "posix_ipc"}
    real_import = builtins.__import__

    def guarded(name, globals=None, locals=None, fromlist=(), level=0):
        who = (globals or {}).get("__name__", "")
        if level == 0 and name.split(".")[0] in BLOCKED and (who == "dil_app" or who.startswith("dil_app.")):
            raise ImportError(f"{who} imports {name}: no such module on Windows")
        return real_import(name, globals, locals, fromlist, level)

    builtins.__import__ = guarded
    for attr in ("getloadavg", "sched_setscheduler", "sched_getscheduler", "sched_getparam", "nice",
                 "O_NONBLOCK", "SCHED_FIFO", "SCHED_RESET_ON_FORK"):
        if hasattr(os, attr):
            delattr(os, attr)
    del signal.SIGHUP
    import dil_app
    names = sorted(m.name for m in pkgutil.walk_packages(dil_app.__path__, "dil_app."))
    for n in names:
        importlib.import_module(n)
    # and the facilities answer with their fallbacks, no exception
    from dil_app import proc
    from dil_app.commands.stopping import StopOnSignal
    from dil_app.config.text_file import read_bytes
    from dil_app.runtime.pacer import Pacer
    assert proc.load_average() is None and proc.stop_signals() == (signal.SIGINT, signal.SIGTERM)
    p = Pacer(0.001)
    p.start(); p.close()
    assert not p.realtime_granted and p.notice, p.realtime
    with StopOnSignal("x"):
        pass
    assert read_bytes("pyproject.toml").startswith(b"[")
    proc.child_start(os.getppid(), nice=1)
    print("imported", len(names))
""")


@pytest.mark.slow
def test_every_module_imports_without_the_posix_only_facilities():
    r = subprocess.run([sys.executable, "-c", PORTABLE], cwd=ROOT, env=ENV, capture_output=True, text=True,
                       timeout=300)
    assert r.returncode == 0, r.stderr[-3000:]
    n = int(r.stdout.split()[-1])
    assert n > 100  # every module of the package, not an empty walk
