"""The processes dil-app starts: real-time priority that never leaks, and children that never outlive us.

Real-time priority. The paced loop (:mod:`dil_app.runtime.pacer`) and the sound child raise
themselves to ``SCHED_FIFO``; they ask for it with ``SCHED_RESET_ON_FORK``
(:func:`fifo_policy`), so that whatever a raised thread creates starts at ``SCHED_OTHER``.
Without the flag a Chromium launched by the viewer's browser test while the loop ran got
``SCHED_FIFO 10`` and ran at full CPU for 10-20 minutes on the 2-core machine (issue 15).
The kernel applies the flag to every task a raised thread creates, threads as well as
processes (``sched_fork``): a thread that should be real-time too is raised explicitly (the
pacer's helper threads, SDL's audio thread in the sound child).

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
* Everywhere: a daemon thread that compares ``os.getppid()`` with the parent's pid every
  :data:`POLL_S` and ends the child with ``os._exit`` when they differ (the child was
  re-parented: its parent is gone).

Only ``os``, ``signal``, ``threading`` and ``ctypes``: this module sits in the lowest layer, so
that any room that starts a process may import it.
"""

from __future__ import annotations

import os
import signal
import sys
import threading

POLL_S = 0.5  # [s] how often the fallback watcher looks at its parent (an orphan lives at most this long)
ORPHAN_EXIT = 70  # the exit status of a child that ended because its parent had gone (EX_SOFTWARE)
RESET_ON_FORK: int = getattr(os, "SCHED_RESET_ON_FORK", 0)  # 0x40000000 on Linux, absent elsewhere
_PR_SET_PDEATHSIG = 1  # <linux/prctl.h>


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
    try:
        return sorted(int(t) for t in os.listdir("/proc/self/task"))
    except OSError:
        return []


def ordinary_scheduling() -> bool:
    """Put the calling thread at ``SCHED_OTHER`` priority 0; returns whether the OS did (False: no such call)."""
    try:
        os.sched_setscheduler(0, os.SCHED_OTHER, os.sched_param(0))
    except (AttributeError, OSError):
        return False
    return True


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
        nice: Added to the child's nice value (0: none).
    """
    ordinary_scheduling()
    if nice:
        try:
            os.nice(int(nice))
        except OSError:
            pass
    watch_parent(parent, pdeathsig=by_main_thread)


def watch_parent(parent: int, *, pdeathsig: bool = False, poll: float = POLL_S) -> threading.Thread:
    """End this process when ``parent`` is no longer its parent (see the module doc); returns the watcher thread.

    Args:
        parent: The pid the parent had.
        pdeathsig: Also ask Linux for ``SIGTERM`` at the parent's death.
        poll: [s] the watcher thread's period.
    """
    if pdeathsig and sys.platform.startswith("linux"):
        _set_pdeathsig(signal.SIGTERM)
    if os.getppid() != parent:  # gone before the signal was asked for: it will not come
        os._exit(ORPHAN_EXIT)
    t = threading.Thread(target=_watch, args=(parent, float(poll)), name="dil-parent-watch", daemon=True)
    t.start()
    return t


def _set_pdeathsig(signum: int) -> bool:
    try:
        import ctypes

        libc = ctypes.CDLL(None, use_errno=True)
        return libc.prctl(_PR_SET_PDEATHSIG, int(signum), 0, 0, 0) == 0
    except (OSError, AttributeError):  # no libc prctl: the watcher thread alone
        return False


def _watch(parent: int, poll: float) -> None:
    import time

    while os.getppid() == parent:
        time.sleep(poll)
    os._exit(ORPHAN_EXIT)  # no clean-up: the parent that would read our results is gone


__all__ = ["POLL_S", "ORPHAN_EXIT", "RESET_ON_FORK", "fifo_policy", "base_policy", "is_realtime", "set_fifo",
           "native_threads", "ordinary_scheduling", "child_args", "child_start", "watch_parent"]
