"""The operating system, in one place: real-time priority that never leaks, children that never
outlive us, and every other facility that differs between Linux, Windows and macOS.

Nothing else in dil-app calls a POSIX-only or Windows-only facility (``resource``,
``os.getloadavg``, ``os.sched_*``, ``/proc``, ``prctl``, ``SIGHUP``, ``ctypes.windll``): it asks
:func:`host`, which picks the :class:`Host` of ``sys.platform`` from :data:`HOSTS` (a registry,
not a chain of ifs). Each facility has the equivalent where the OS has one and a stated fallback
where it has none; a fallback is silent where nothing is lost and one line (``notice``) where
the user loses something.

=========================  =============================  ==============================  =============================
facility                   Linux                          Windows                         macOS
=========================  =============================  ==============================  =============================
paced loop's priority      ``SCHED_FIFO 10`` with         ``HIGH_PRIORITY_CLASS``, the    normal (Python's ``os`` has no
(:func:`realtime`)         ``SCHED_RESET_ON_FORK``,       loop thread                     ``SCHED_FIFO`` there): one
                           other threads one below        ``THREAD_PRIORITY_TIME_CRITICAL``  line, late steps likely
timer resolution           nothing to do (hrtimers)       ``timeBeginPeriod(1)`` for the  nothing to do
(:func:`fine_timer`)                                      run, ``timeEndPeriod(1)`` after
load average               ``os.getloadavg``              not available (None)            ``os.getloadavg``
peak memory                ``ru_maxrss`` [KiB]            ``K32GetProcessMemoryInfo``     ``ru_maxrss`` [bytes]
stop signals               SIGINT, SIGTERM, SIGHUP        SIGINT, SIGBREAK                SIGINT, SIGTERM, SIGHUP
parent's death             ``PR_SET_PDEATHSIG`` and the   the watcher thread only (on a   the watcher thread only
                           watcher thread (``getppid``)   handle to the parent)           (``getppid``)
native threads, steal      ``/proc``                      not available                   not available
=========================  =============================  ==============================  =============================

Real-time priority (Linux). The paced loop (:mod:`dil_app.runtime.pacer`, :func:`realtime`) and
the sound child (:func:`realtime_helper`: its own thread, and the SDL threads it names, at 9, one
below the loop, its other threads left ordinary; on Windows the high class alone) raise
themselves to ``SCHED_FIFO``; they ask for it with ``SCHED_RESET_ON_FORK``
(:func:`fifo_policy`), so that whatever a raised thread creates starts at ``SCHED_OTHER``.
Without the flag a Chromium launched by the viewer's browser test while the loop ran got
``SCHED_FIFO 10`` and ran at full CPU for 10-20 minutes on the 2-core machine (issue 15).
The kernel applies the flag to every task a raised thread creates, threads as well as
processes (``sched_fork``): a thread that should be real-time too is raised explicitly (the
pacer's helper threads, SDL's audio thread in the sound child).

Raised priority (Windows). ``HIGH_PRIORITY_CLASS`` puts every thread of the process above
the normal processes (base priority 13 against 8), which is what Linux gets by raising the
helper threads one below the loop; the loop's thread at ``THREAD_PRIORITY_TIME_CRITICAL``
(15) stays above them. ``REALTIME_PRIORITY_CLASS`` is not asked for: it would sit above the
system's input and disk threads, and Windows has no RT throttling to keep them alive. A
child process does not inherit the high class (Windows gives a child ``NORMAL_PRIORITY_CLASS``
unless its parent is below normal): nothing leaks, as with the reset-on-fork flag. The
timer resolution is raised to 1 ms for the run only (``timeBeginPeriod`` is machine-wide
and costs power; ``timeEndPeriod`` gives it back on close).

Children. Every process the project spawns (the recorder's MDF converter, the sweep and
study pool workers, the study's queue manager, the viewer and the sound processes) calls
:func:`child_start` first thing. It sets ordinary scheduling (a second line of defence: a
child of a thread raised without the flag would otherwise keep ``SCHED_FIFO``) and makes the
child exit when its parent goes. Measured before this (kill -9 of ``dil autopilot``,
``dil sweep --workers 2``, ``dil study --workers 2``): the recorder worker, the pool workers
and the study's manager stayed alive for good, and so did multiprocessing's resource
tracker, which holds no process of its own to watch but exits when the last holder of its
pipe closes it, and its holders are those children. Two mechanisms:

* Linux: ``prctl(PR_SET_PDEATHSIG, SIGTERM)``. The kernel signals the child when the
  *thread* that created it ends, not the process, so it is asked for only when the parent's
  main thread created the child (``by_main_thread``, from :func:`child_args`), whose end is
  the process's end.
* Everywhere: a daemon thread that looks at the parent every :data:`POLL_S` and ends the
  child with ``os._exit`` when it is gone (:meth:`Host.parent_watch`). On POSIX it compares
  ``os.getppid()`` with the parent's pid (an orphan is re-parented); Windows never
  re-parents (``os.getppid`` keeps a dead parent's pid), so there the thread waits, without
  blocking, on a handle to the parent process.

Signals. SIGINT (Ctrl-C), SIGTERM and SIGHUP (the terminal gone) stop a command politely on
POSIX. Windows has no SIGHUP, and a SIGTERM handler there is never called from outside
(``os.kill``/``taskkill /F`` end the process with ``TerminateProcess``); its C runtime turns
Ctrl-C into SIGINT and Ctrl-Break, a closed console window, log-off and shut-down into
SIGBREAK, so those two are the stop signals (after a closed window, log-off or shut-down
Windows ends the process soon after the handler returns: a lap's journal may be left for
``dil recover``; not verified on Windows).

Only ``os``, ``signal``, ``sys``, ``threading`` and ``ctypes`` (``resource`` where the OS has
it, imported when asked): this module sits in the lowest layer, so that any room that starts
a process or reads the machine may import it. The tests force each host on any machine
(:func:`host` takes the platform; :func:`_windll` is the one seam to Windows' DLLs).
"""

from __future__ import annotations

import os
import signal
import sys
import threading
import time
from collections.abc import Callable

POLL_S = 0.5  # [s] how often the fallback watcher looks at its parent (an orphan lives at most this long)
ORPHAN_EXIT = 70  # the exit status of a child that ended because its parent had gone (EX_SOFTWARE)
RESET_ON_FORK: int = getattr(os, "SCHED_RESET_ON_FORK", 0)  # 0x40000000 on Linux, absent elsewhere
_PR_SET_PDEATHSIG = 1  # <linux/prctl.h>

# Windows (winbase.h, processthreadsapi.h, signal.h of the C runtime)
WIN_SIGBREAK = 21  # SIGBREAK's number in the Windows C runtime (``signal.SIGBREAK`` exists only there)
_NORMAL_PRIORITY_CLASS = 0x20
_HIGH_PRIORITY_CLASS = 0x80
_BELOW_NORMAL_PRIORITY_CLASS = 0x4000
_THREAD_PRIORITY_TIME_CRITICAL = 15
_THREAD_SET_QUERY = 0x0020 | 0x0040  # THREAD_SET_INFORMATION | THREAD_QUERY_INFORMATION
_TIMERR_NOERROR = 0
_SYNCHRONIZE = 0x00100000  # the access right to wait on a process
_WAIT_TIMEOUT = 0x102  # WaitForSingleObject: the object is not signalled (the process runs)

NOT_AVAILABLE = "real-time priority not available on this OS: late steps likely"


# ----------------------------------------------------------------------------- what a host hands out


class Priority:
    """A priority request for the paced loop's thread, held until :meth:`close`.

    Attributes:
        granted: Whether the OS raised the loop above ordinary processes.
        text: The scheduling the loop runs with ("SCHED_FIFO 10", "normal (...)"), for stats.json.
        notice: One line for the user when they lose something (not granted), else "".
    """

    def __init__(self, granted: bool, text: str, notice: str = "") -> None:
        self.granted = bool(granted)
        self.text = text
        self.notice = notice

    def rescan(self) -> None:
        """Raise threads started since (once a second; nothing to do unless the OS needs it)."""

    def include(self, threads: list[int]) -> None:
        """Raise these native threads (kernel ids, e.g. SDL's audio thread) with the calling
        thread, until :meth:`close`; nothing to do where the OS raises the whole process."""

    def close(self) -> None:
        """Give back what the thread (and its helpers) had before."""


def _refused(reason: str) -> tuple[bool, str, str]:
    """A :class:`Priority`'s fields when the OS has or gives no raised priority: normal, and why."""
    return False, f"normal ({reason})", f"{NOT_AVAILABLE} ({reason})"


class TimerResolution:
    """The system timer's resolution as raised for a run (``text``: what was done; "" for nothing)."""

    def __init__(self, text: str = "", undo: Callable[[], None] | None = None) -> None:
        self.text = text
        self._undo = undo

    def close(self) -> None:
        """Give the timer resolution back (once)."""
        undo, self._undo = self._undo, None
        if undo is not None:
            undo()


# ----------------------------------------------------------------------------- the hosts


class Host:
    """A POSIX system with nothing known about it: every facility probed, none assumed.

    The subclasses are the OS families of :data:`HOSTS`; each method is one facility.
    """

    name = "posix"
    ru_maxrss_unit = 1024  # [bytes] per ru_maxrss unit: KiB on Linux and the BSDs, bytes on macOS

    def realtime(self, priority: int) -> Priority:
        """Raise the calling thread for a paced loop at ``priority``; a fallback says why not."""
        return Priority(*_refused(f"{sys.platform}: no real-time scheduling known for this OS"))

    def realtime_helper(self, priority: int) -> Priority:
        """Raise a process that serves the paced loop (the sound child) at the loop's helpers'
        level: the calling thread at ``priority``, the process's other threads left as they
        are (:meth:`Priority.include` names those to raise with it); where the OS has no raised
        priority, the same fallback as :meth:`realtime`."""
        return self.realtime(priority)

    def fine_timer(self) -> TimerResolution:
        """The timer resolution a 1 ms pacer needs: POSIX kernels sleep to tens of us already."""
        return TimerResolution()

    def load_average(self) -> tuple[float, float, float] | None:
        """The 1, 5 and 15 min load averages, or None where the OS has none."""
        f = getattr(os, "getloadavg", None)
        try:
            return tuple(f()) if f is not None else None  # type: ignore[return-value]
        except OSError:
            return None

    def peak_memory(self, children: bool = False) -> int | None:
        """[bytes] the peak resident memory of this process (``children``: of its largest waited-for child)."""
        try:
            import resource
        except ImportError:
            return None
        who = resource.RUSAGE_CHILDREN if children else resource.RUSAGE_SELF
        return int(resource.getrusage(who).ru_maxrss) * self.ru_maxrss_unit

    def cpu_seconds(self) -> tuple[float, bool]:
        """[s] CPU time of this process and its waited-for children; whether the children are counted."""
        t = os.times()
        return t.user + t.system + t.children_user + t.children_system, True

    def stop_signals(self) -> tuple[int, ...]:
        """The signals that stop a command politely (StopOnSignal, in the commands room)."""
        return _signals("SIGINT", "SIGTERM", "SIGHUP")

    def terminal_signals(self) -> tuple[int, ...]:
        """The signals the terminal sends the whole process group (Ctrl-C, hang-up)."""
        return _signals("SIGINT", "SIGHUP")

    def parent_death_signal(self, signum: int) -> bool:
        """Ask the kernel for ``signum`` when the parent dies; False: not on this OS (the watcher alone)."""
        return False

    def parent_watch(self, parent: int) -> Callable[[], bool]:
        """A probe the watcher thread calls: whether ``parent`` is still this process's parent
        (POSIX re-parents an orphan, so its ``os.getppid()`` changes)."""
        return lambda: os.getppid() == parent

    def native_threads(self) -> list[int]:
        """The kernel's thread ids of this process; [] where unknown."""
        return []

    def ordinary_scheduling(self) -> bool:
        """Put the calling thread at ordinary priority; whether the OS did."""
        try:
            os.sched_setscheduler(0, os.SCHED_OTHER, os.sched_param(0))
        except (AttributeError, OSError):
            return False
        return True

    def lower_priority(self, nice: int) -> bool:
        """Lower this process by ``nice`` (a background worker); whether the OS did."""
        try:
            os.nice(int(nice))
        except (AttributeError, OSError):
            return False
        return True

    def steal_seconds(self) -> float | None:
        """[s] CPU time the hypervisor gave to others while this machine wanted it, since boot; None: unknown."""
        return None

    def virtual_machine(self) -> bool | None:
        """Whether the CPU says it runs under a hypervisor; None: unknown."""
        return None

    def read_flags(self) -> int:
        """``os.open`` flags to read an input file: never blocking on a FIFO, not inherited."""
        return os.O_RDONLY | getattr(os, "O_NONBLOCK", 0) | getattr(os, "O_CLOEXEC", 0)


class Linux(Host):
    """Linux: ``SCHED_FIFO`` with reset-on-fork, ``prctl``, ``/proc``."""

    name = "linux"

    def realtime(self, priority: int) -> Priority:
        """``SCHED_FIFO | SCHED_RESET_ON_FORK`` at ``priority``, the other threads one below."""
        return _FifoPriority(priority)

    def realtime_helper(self, priority: int) -> Priority:
        """``SCHED_FIFO | SCHED_RESET_ON_FORK`` at ``priority`` for the calling thread alone (and
        the threads :meth:`Priority.include` names, at the same priority)."""
        return _FifoPriority(priority, others=False)

    def parent_death_signal(self, signum: int) -> bool:
        """``prctl(PR_SET_PDEATHSIG, signum)``; False where libc has no prctl."""
        try:
            import ctypes

            libc = ctypes.CDLL(None, use_errno=True)
            return libc.prctl(_PR_SET_PDEATHSIG, int(signum), 0, 0, 0) == 0
        except (OSError, AttributeError):  # no libc prctl: the watcher thread alone
            return False

    def native_threads(self) -> list[int]:
        """``/proc/self/task``."""
        try:
            return sorted(int(t) for t in os.listdir("/proc/self/task"))
        except OSError:
            return []

    def steal_seconds(self) -> float | None:
        """The steal column of ``/proc/stat`` over ``SC_CLK_TCK``."""
        try:
            with open("/proc/stat", encoding="ascii") as f:
                ticks = int(f.readline().split()[8])
            return ticks / os.sysconf("SC_CLK_TCK")
        except (OSError, IndexError, ValueError, AttributeError):
            return None

    def virtual_machine(self) -> bool | None:
        """The ``hypervisor`` flag of ``/proc/cpuinfo``."""
        try:
            with open("/proc/cpuinfo", encoding="utf-8", errors="replace") as f:
                return " hypervisor" in f.read()
        except OSError:
            return None


class MacOS(Host):
    """macOS: POSIX without ``SCHED_FIFO`` in Python's ``os``, without ``/proc`` and ``prctl``."""

    name = "darwin"
    ru_maxrss_unit = 1  # macOS reports ru_maxrss in bytes

    def realtime(self, priority: int) -> Priority:
        """Not available: Python's ``os`` has no ``sched_setscheduler`` on macOS (the Mach
        time-constraint policy would need a native call, not done), and a negative nice needs root."""
        return Priority(*_refused("macOS: no SCHED_FIFO in Python's os"))

    def ordinary_scheduling(self) -> bool:
        """Nothing to reset: a macOS thread is never raised by dil-app."""
        return False


class Windows(Host):
    """Windows: priority classes and the multimedia timer through ``ctypes.windll``; no ``resource``,
    load average, SIGHUP or parent-death signal."""

    name = "win32"

    def realtime(self, priority: int) -> Priority:
        """``HIGH_PRIORITY_CLASS`` and ``THREAD_PRIORITY_TIME_CRITICAL`` (``priority`` is Linux's scale: unused)."""
        return _WindowsPriority()

    def realtime_helper(self, priority: int) -> Priority:
        """``HIGH_PRIORITY_CLASS`` alone: every thread of the process (SDL's too) at the level of
        the loop's helpers, below the loop's time-critical thread (``priority``: unused)."""
        return _WindowsPriority(loop_thread=False)

    def fine_timer(self) -> TimerResolution:
        """``timeBeginPeriod(1)``: Python 3.10's ``time.sleep`` otherwise wakes on the default 15.6 ms
        tick (3.11 and later sleep on a high-resolution waitable timer; asked anyway, 3.10 is supported)."""
        try:
            winmm = _windll().winmm
            if winmm.timeBeginPeriod(1) != _TIMERR_NOERROR:
                return TimerResolution("timer resolution not raised (timeBeginPeriod(1) refused)")
        except (AttributeError, OSError):
            return TimerResolution("timer resolution not raised (no winmm)")
        return TimerResolution("1 ms timer (timeBeginPeriod)", lambda: winmm.timeEndPeriod(1))

    def load_average(self) -> tuple[float, float, float] | None:
        """Not available: Windows keeps no load average."""
        return None

    def peak_memory(self, children: bool = False) -> int | None:
        """``PeakWorkingSetSize`` of ``K32GetProcessMemoryInfo``; None for the children (not kept)."""
        if children:
            return None
        import ctypes

        class Counters(ctypes.Structure):  # PROCESS_MEMORY_COUNTERS (psapi.h)
            _fields_ = [("cb", ctypes.c_uint32), ("PageFaultCount", ctypes.c_uint32)] + [
                (n, ctypes.c_size_t) for n in ("PeakWorkingSetSize", "WorkingSetSize", "QuotaPeakPagedPoolUsage",
                                               "QuotaPagedPoolUsage", "QuotaPeakNonPagedPoolUsage",
                                               "QuotaNonPagedPoolUsage", "PagefileUsage", "PeakPagefileUsage")]

        try:
            k = _kernel32()
            c = Counters()
            c.cb = ctypes.sizeof(c)
            if not k.K32GetProcessMemoryInfo(k.GetCurrentProcess(), ctypes.byref(c), c.cb):
                return None
        except (AttributeError, OSError):
            return None
        return int(c.PeakWorkingSetSize)

    def cpu_seconds(self) -> tuple[float, bool]:
        """This process only: Windows keeps no children's CPU time (``os.times`` gives 0 for them)."""
        t = os.times()
        return t.user + t.system, False

    def stop_signals(self) -> tuple[int, ...]:
        """SIGINT (Ctrl-C) and SIGBREAK (Ctrl-Break, the console closed, log-off, shut-down)."""
        return int(signal.SIGINT), int(getattr(signal, "SIGBREAK", WIN_SIGBREAK))

    def terminal_signals(self) -> tuple[int, ...]:
        """The console sends Ctrl-C and Ctrl-Break to every process attached to it."""
        return self.stop_signals()

    def parent_watch(self, parent: int) -> Callable[[], bool]:
        """Whether the parent process still runs: a handle to it, waited on without blocking.

        Windows never re-parents (``os.getppid`` keeps the dead parent's pid), so the POSIX probe
        would never fire; the handle also keeps the pid from being reused while we watch. No
        handle (the parent already gone, or no kernel32): the POSIX probe."""
        try:
            k = _kernel32()
            h = k.OpenProcess(_SYNCHRONIZE, 0, int(parent))
        except (AttributeError, OSError):
            h = None
        if not h:
            return super().parent_watch(parent)
        return lambda: k.WaitForSingleObject(h, 0) == _WAIT_TIMEOUT  # signalled (0): the parent ended

    def ordinary_scheduling(self) -> bool:
        """``NORMAL_PRIORITY_CLASS`` for this process."""
        try:
            k = _kernel32()
            return bool(k.SetPriorityClass(k.GetCurrentProcess(), _NORMAL_PRIORITY_CLASS))
        except (AttributeError, OSError):
            return False

    def lower_priority(self, nice: int) -> bool:
        """``BELOW_NORMAL_PRIORITY_CLASS`` for any ``nice`` > 0 (Windows has no finer scale)."""
        if int(nice) <= 0:
            return False
        try:
            k = _kernel32()
            return bool(k.SetPriorityClass(k.GetCurrentProcess(), _BELOW_NORMAL_PRIORITY_CLASS))
        except (AttributeError, OSError):
            return False

    def read_flags(self) -> int:
        """Binary (no CR-LF translation, no Ctrl-Z end) and not inherited; FIFOs are refused by ``stat`` first."""
        return os.O_RDONLY | getattr(os, "O_BINARY", 0) | getattr(os, "O_NOINHERIT", 0)


HOSTS: dict[str, Host] = {"linux": Linux(), "win32": Windows(), "darwin": MacOS()}  # by sys.platform's prefix
_OTHER = Host()


def host(platform: str | None = None) -> Host:
    """The :class:`Host` of ``platform`` (default ``sys.platform``, read at the call); any other POSIX: probes only."""
    p = sys.platform if platform is None else platform
    for prefix, h in HOSTS.items():
        if p.startswith(prefix):
            return h
    return _OTHER


def _windll():
    """``ctypes.windll``: the one seam to Windows' DLLs (the tests put a fake here). AttributeError elsewhere."""
    import ctypes

    return ctypes.windll  # type: ignore[attr-defined]


def _kernel32():
    """kernel32 with the prototypes of the calls used (handles are pointers on 64-bit Windows)."""
    import ctypes

    k = _windll().kernel32
    handle, dword, boolean = ctypes.c_void_p, ctypes.c_uint32, ctypes.c_int
    for fn, res, args in (("GetCurrentProcess", handle, ()), ("GetCurrentThreadId", dword, ()),
                          ("OpenThread", handle, (dword, boolean, dword)), ("CloseHandle", boolean, (handle,)),
                          ("GetPriorityClass", dword, (handle,)), ("SetPriorityClass", boolean, (handle, dword)),
                          ("GetThreadPriority", ctypes.c_int, (handle,)),
                          ("SetThreadPriority", boolean, (handle, ctypes.c_int)),
                          ("K32GetProcessMemoryInfo", boolean, (handle, ctypes.c_void_p, dword)),
                          ("OpenProcess", handle, (dword, boolean, dword)),
                          ("WaitForSingleObject", dword, (handle, dword))):
        f = getattr(k, fn)
        f.restype, f.argtypes = res, list(args)
    return k


def _signals(*names: str) -> tuple[int, ...]:
    return tuple(int(getattr(signal, n)) for n in names if hasattr(signal, n))


class _FifoPriority(Priority):
    """Linux: the loop's thread at ``SCHED_FIFO priority``, every other thread one below (see the pacer's doc);
    ``others=False`` (a helper process): the calling thread alone, and the threads :meth:`include` names."""

    def __init__(self, priority: int, others: bool = True) -> None:
        self.priority = int(priority)
        self.others = bool(others)
        self._helpers: dict[int, tuple[int, int]] = {}  # native thread id -> its old (policy, priority)
        try:
            old = (os.sched_getscheduler(0), os.sched_getparam(0).sched_priority)
            set_fifo(0, self.priority)  # SCHED_FIFO | SCHED_RESET_ON_FORK: no child inherits it
        except (AttributeError, OSError) as e:  # not allowed: normal priority, said so
            why = getattr(e, "strerror", None) or str(e)
            super().__init__(False, f"normal (real-time scheduling not allowed: {why})",
                             f"real-time priority not allowed here ({why}; root, CAP_SYS_NICE or an rtprio "
                             "limit grants it): late steps likely")
            self._old: tuple[int, int] | None = None
            return
        super().__init__(True, f"SCHED_FIFO {self.priority}")
        self._old = old
        self.rescan()

    def rescan(self) -> None:
        """Every other thread of the process one priority below the loop (threads started since included);
        nothing for a helper process (``others=False``)."""
        if self._old is None or not self.others:
            return
        me = threading.get_native_id()
        self._raise([t.native_id for t in threading.enumerate() if t.native_id not in (None, me)],
                    max(self.priority - 1, 1))

    def include(self, threads: list[int]) -> None:
        """These native threads at the calling thread's priority (none if it was not raised)."""
        if self._old is not None:
            self._raise(threads, self.priority)

    def _raise(self, threads: list[int], priority: int) -> None:
        for tid in threads:
            if tid in self._helpers:
                continue
            try:
                old = (os.sched_getscheduler(tid), os.sched_getparam(tid).sched_priority)
                set_fifo(tid, priority)
                self._helpers[tid] = old
            except OSError:
                self._helpers[tid] = (-1, 0)  # the thread ended meanwhile: nothing to raise or give back

    def close(self) -> None:
        """The helpers' and the loop's old policies back."""
        for tid, (pol, prio) in self._helpers.items():
            if pol >= 0:
                try:
                    os.sched_setscheduler(tid, pol, os.sched_param(prio))
                except OSError:
                    pass  # the thread ended meanwhile
        self._helpers.clear()
        if self._old is not None:
            try:
                os.sched_setscheduler(0, self._old[0], os.sched_param(self._old[1]))
            except OSError:
                pass
        self._old = None


class _WindowsPriority(Priority):
    """Windows: the process at ``HIGH_PRIORITY_CLASS``, the calling thread at ``THREAD_PRIORITY_TIME_CRITICAL``
    (``loop_thread=False``, a helper process: the class alone)."""

    def __init__(self, loop_thread: bool = True) -> None:
        self._undo: list[Callable[[], object]] = []
        try:
            k = _kernel32()
            me = k.GetCurrentProcess()
            # a real handle: close() may run in another thread
            thread = k.OpenThread(_THREAD_SET_QUERY, 0, k.GetCurrentThreadId()) if loop_thread else None
            old_class = k.GetPriorityClass(me)
            if not k.SetPriorityClass(me, _HIGH_PRIORITY_CLASS):
                super().__init__(*_refused("Windows refused HIGH_PRIORITY_CLASS"))
                if thread:
                    k.CloseHandle(thread)
                return
            self._undo.append(lambda: k.SetPriorityClass(me, old_class))  # run in this order by close()
            loop = ""
            if thread:
                old_thread = k.GetThreadPriority(thread)
                if k.SetThreadPriority(thread, _THREAD_PRIORITY_TIME_CRITICAL):
                    loop = ", loop thread THREAD_PRIORITY_TIME_CRITICAL"
                    self._undo.insert(0, lambda: k.SetThreadPriority(thread, old_thread))  # the thread first
                self._undo.append(lambda: k.CloseHandle(thread))  # the handle last
        except (AttributeError, OSError) as e:
            super().__init__(*_refused(f"Windows priority calls failed: {e}"))
            return
        super().__init__(True, "HIGH_PRIORITY_CLASS" + loop)

    def close(self) -> None:
        """The thread's priority, then the process's class back; the thread handle closed."""
        undo, self._undo = self._undo, []
        for f in undo:
            f()


# ----------------------------------------------------------------------------- the facilities


def realtime(priority: int, platform: str | None = None) -> Priority:
    """Raise the calling thread for a paced loop (:meth:`Host.realtime`); hold the result and close it."""
    return host(platform).realtime(priority)


def realtime_helper(priority: int, platform: str | None = None) -> Priority:
    """Raise a process that serves the paced loop, the sound child (:meth:`Host.realtime_helper`); close it after."""
    return host(platform).realtime_helper(priority)


def fine_timer(platform: str | None = None) -> TimerResolution:
    """The timer resolution a 1 ms pacer needs, for the run (:meth:`Host.fine_timer`); close it after."""
    return host(platform).fine_timer()


def load_average() -> tuple[float, float, float] | None:
    """The 1, 5, 15 min load averages; None where the OS keeps none (Windows)."""
    return host().load_average()


def peak_memory(children: bool = False) -> int | None:
    """[bytes] this process's peak resident memory (``children``: its largest waited-for child's); None: unknown."""
    return host().peak_memory(children)


def cpu_seconds() -> tuple[float, bool]:
    """[s] CPU time of this process and its waited-for children, and whether the children are in it."""
    return host().cpu_seconds()


def stop_signals() -> tuple[int, ...]:
    """The signals that stop a command politely on this OS."""
    return host().stop_signals()


def terminal_signals() -> tuple[int, ...]:
    """The signals a terminal or console sends to every process attached to it."""
    return host().terminal_signals()


def ignore_signals(signals: tuple[int, ...]) -> None:
    """Ignore ``signals`` in this process (a child that leaves them to its parent)."""
    for s in signals:
        signal.signal(s, signal.SIG_IGN)


class WorkerTerminated(BaseException):
    """SIGTERM reached a pool worker in its job (:func:`worker_job`): the job unwinds, then the worker exits.

    A ``BaseException``, so that no ``except Exception`` of a job takes it for the job's failure.
    """

    def __init__(self, signum: int) -> None:
        super().__init__(signum)
        self.signum = int(signum)


_IN_JOB = False  # this pool worker's main thread is in a job's own code (worker_job)
_TERM: int | None = None  # a SIGTERM came while the worker was sending a result: exit once it is sent


def pool_worker_signals() -> None:
    """A process pool worker's signals (the sweep's and the study's workers, from their initializer).

    The terminal's signals (:func:`terminal_signals`: Ctrl-C and a hang-up reach the whole process
    group) are ignored: they are the parent's, which stops between runs and lets the running ones
    finish. SIGTERM, sent to the worker itself (``kill``, the pool shutting down, or the kernel when
    the parent dies: :func:`child_start`), ends the worker with status 128 + SIGTERM (143) and
    nothing half-written: in a job (:func:`worker_job`) it unwinds the job (its ``finally`` blocks
    run) and the worker exits sending no result; waiting for a job, at once; while it sends a
    result to the parent, once that is sent (a result cut short in the pool's pipe would leave the
    parent's reader waiting for the rest for good). The parent's pool then counts the worker lost
    (``BrokenProcessPool``): the runs finished before are the parent's as ever. Windows delivers no
    SIGTERM from outside (``TerminateProcess`` ends a process at once), so there only the terminal's
    signals are set.
    """
    ignore_signals(terminal_signals())
    term = getattr(signal, "SIGTERM", None)
    if term is not None and int(term) in stop_signals() and int(term) not in terminal_signals():
        signal.signal(term, _on_worker_term)


def _on_worker_term(signum: int, frame) -> None:
    global _TERM
    if _IN_JOB:
        raise WorkerTerminated(signum)
    if _sending(frame):
        if _TERM is None:
            _TERM = int(signum)
            threading.Thread(target=_exit_when_sent, args=(128 + int(signum),), name="dil-term", daemon=True).start()
        return
    os._exit(128 + int(signum))  # between jobs, nothing of ours in flight


def _sending(frame) -> bool:
    """Whether ``frame`` (the main thread's) is within a send to the pool's pipes (a result, a frame of it)."""
    while frame is not None:
        code = frame.f_code
        if code.co_name == "_sendback_result" or (
                code.co_name in ("send", "send_bytes", "_send_bytes", "_send")
                and code.co_filename.replace("\\", "/").endswith("multiprocessing/connection.py")):
            return True
        frame = frame.f_back
    return False


def _exit_when_sent(status: int) -> None:
    import time

    main = threading.main_thread().ident
    while not _IN_JOB and _sending(sys._current_frames().get(main)):
        time.sleep(0.001)
    os._exit(status)  # the result is sent (or a new job began: it sees _TERM and ends first)


def worker_job(fn: Callable, *args, **kwargs):
    """Run ``fn(*args, **kwargs)`` as one job of a pool worker (submit ``worker_job, fn, ...``).

    A SIGTERM meanwhile (:func:`pool_worker_signals`) unwinds the job and ends the worker, status
    143, without a result; one that came while the worker was between jobs ends it here, before
    the job starts.
    """
    global _IN_JOB
    if _TERM is not None:
        os._exit(128 + _TERM)
    try:  # the outer try: a SIGTERM anywhere from here to the flag's reset is caught below
        _IN_JOB = True
        try:
            return fn(*args, **kwargs)
        finally:
            _IN_JOB = False
    except WorkerTerminated as e:
        _IN_JOB = False  # a second SIGTERM now ends the worker at once as well
        os._exit(128 + e.signum)  # the job's finally blocks have run; no result is sent


def exit_description(status: int | None) -> str:
    """A child's exit status in words: ``status 143 (SIGTERM)``, ``killed by SIGKILL`` (a negative
    ``Process.exitcode``), ``still running`` (None)."""
    if status is None:
        return "still running"

    def name(n: int) -> str:
        try:
            return signal.Signals(n).name
        except ValueError:
            return f"signal {n}"

    if status < 0:
        return f"killed by {name(-status)}"
    return f"status {status}" + (f" ({name(status - 128)})" if 128 < status < 128 + 65 else "")


def lost_workers(processes: dict) -> str:
    """What became of a broken pool's workers (``{pid: multiprocessing.Process}``), for a one-line message.

    The pool's own thread is reaping them as this is asked: a worker already dead can read as
    running (its ``exitcode`` None while the other thread's wait holds it; the suite once saw a message naming
    none), so each is given up to 5 s in all to be seen ended.
    """
    deadline = time.monotonic() + 5.0
    for p in processes.values():
        while p.exitcode is None and time.monotonic() < deadline:
            p.join(0.05)
    ended = [f"pid {pid}: {exit_description(p.exitcode)}" for pid, p in sorted(processes.items())
             if p.exitcode is not None]
    return "a worker process ended under a run" + (f" ({'; '.join(ended)})" if ended else "")


def steal_seconds() -> float | None:
    """[s] the hypervisor's steal time since boot; None where unknown."""
    return host().steal_seconds()


def virtual_machine() -> bool | None:
    """Whether the CPU reports a hypervisor; None where unknown."""
    return host().virtual_machine()


def read_flags() -> int:
    """``os.open`` flags to read an input file on this OS (:meth:`Host.read_flags`)."""
    return host().read_flags()


def fifo_policy() -> int:
    """The real-time policy the project asks for: ``SCHED_FIFO | SCHED_RESET_ON_FORK`` (the flag where the OS has it).

    Raises:
        AttributeError: The OS has no ``SCHED_FIFO`` (not Linux or another POSIX with it).
    """
    return os.SCHED_FIFO | RESET_ON_FORK


def base_policy(policy: int) -> int:
    """``policy`` as ``os.sched_getscheduler`` reports it, without the reset-on-fork flag."""
    return policy & ~RESET_ON_FORK


def is_realtime(policy: int) -> bool:
    """Whether ``policy`` (with or without the reset-on-fork flag) is ``SCHED_FIFO`` or ``SCHED_RR``."""
    return base_policy(policy) in {getattr(os, "SCHED_FIFO", -1), getattr(os, "SCHED_RR", -1)}


def set_fifo(tid: int, priority: int) -> None:
    """Put thread ``tid`` (0: the calling thread) at :func:`fifo_policy` ``priority``.

    Raises:
        OSError: Not allowed (no CAP_SYS_NICE, no RLIMIT_RTPRIO) or no such thread.
        AttributeError: The OS has no real-time scheduling.
    """
    os.sched_setscheduler(tid, fifo_policy(), os.sched_param(int(priority)))


def native_threads() -> list[int]:
    """The kernel's thread ids of this process (Python's and native ones, e.g. SDL's); [] where unknown."""
    return host().native_threads()


def ordinary_scheduling() -> bool:
    """Put the calling thread at ordinary priority; returns whether the OS did (False: no such call)."""
    return host().ordinary_scheduling()


def child_args() -> tuple[int, bool]:
    """What the parent hands to :func:`child_start`: its pid, and whether the calling thread is its main thread.

    Call it in the thread that starts the child (a pool's first ``submit``, ``Process.start``).
    """
    return os.getpid(), threading.current_thread() is threading.main_thread()


def child_start(parent: int, by_main_thread: bool = False, nice: int = 0) -> None:
    """First thing in every child process: ordinary scheduling, ``nice``, and exit when ``parent`` goes.

    Args:
        parent: The parent's pid (:func:`child_args`, read in the parent: the child's own
            ``os.getppid()`` may already be a re-parented one).
        by_main_thread: The parent's main thread created this child: the kernel's parent-death
            signal may be used (see the module doc).
        nice: Added to the child's nice value (0: none; Windows: below-normal class).
    """
    ordinary_scheduling()
    if nice:
        host().lower_priority(nice)
    watch_parent(parent, pdeathsig=by_main_thread)


def watch_parent(parent: int, *, pdeathsig: bool = False, poll: float = POLL_S) -> threading.Thread:
    """End this process when ``parent`` is no longer its parent (see the module doc); returns the watcher thread.

    Args:
        parent: The pid the parent had.
        pdeathsig: Also ask the kernel for ``SIGTERM`` at the parent's death, where it has that (Linux).
        poll: [s] the watcher thread's period.
    """
    if pdeathsig:
        host().parent_death_signal(signal.SIGTERM)
    alive = host().parent_watch(parent)
    if not alive():  # gone before the signal was asked for: it will not come
        os._exit(ORPHAN_EXIT)
    t = threading.Thread(target=_watch, args=(alive, float(poll)), name="dil-parent-watch", daemon=True)
    t.start()
    return t


def _watch(alive: Callable[[], bool], poll: float) -> None:
    import time

    while alive():
        time.sleep(poll)
    os._exit(ORPHAN_EXIT)  # no clean-up: the parent that would read our results is gone


__all__ = ["POLL_S", "ORPHAN_EXIT", "RESET_ON_FORK", "WIN_SIGBREAK", "NOT_AVAILABLE", "Priority", "TimerResolution",
           "Host", "Linux", "MacOS", "Windows", "HOSTS", "host", "realtime", "realtime_helper", "fine_timer", "load_average",
           "peak_memory", "cpu_seconds", "stop_signals", "terminal_signals", "ignore_signals", "WorkerTerminated",
           "pool_worker_signals", "worker_job", "exit_description", "lost_workers",
           "steal_seconds",
           "virtual_machine", "read_flags", "fifo_policy", "base_policy", "is_realtime", "set_fifo",
           "native_threads", "ordinary_scheduling", "child_args", "child_start", "watch_parent"]
