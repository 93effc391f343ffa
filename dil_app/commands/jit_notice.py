"""Say so when a run compiles the simulator's kernels (a fresh machine, or changed code).

numba compiles each kernel the first time it runs and keeps it in the on-disk cache
(``dil_app/__init__.py`` keys the cache to the compiled sources), so only the first run on a
machine, or the first after an update, pays for it: about a minute on two idle cores for the
car, the ECU and the block loop, several minutes under load. Without a word that first run
looks hung. :func:`install` registers a listener for numba's ``numba:compile`` event, which
numba fires only on a cache miss (a cache load is silent), and prints one header line, then
one line per kernel compiled with its time, on stderr when stderr is a terminal (a progress
report, like a download's: a pipe, a log or a test's captured stderr keeps only the run's own
lines, so "one line for bad input" stays one line); ``DIL_COMPILE_NOTICE=1`` asks for it anyway.
"""

from __future__ import annotations

import os
import sys
import time
from typing import TextIO

EXPECTED = "about a minute on two idle cores, several under load"  # measured, 2-core VM: 54 s idle

_installed = False


def _name(dispatcher: object) -> str:
    """``module.function`` of a numba dispatcher, without the package prefix."""
    fn = getattr(dispatcher, "py_func", None)
    mod = getattr(fn, "__module__", "") or ""
    return f"{mod.removeprefix('dil_app.')}.{getattr(fn, '__qualname__', '?')}"


def _isatty(stream: object) -> bool:
    """Whether ``stream`` is a terminal (False for anything without a working ``isatty``)."""
    try:
        return bool(stream.isatty())  # type: ignore[attr-defined]
    except (AttributeError, OSError, ValueError):
        return False


def install(out: TextIO | None = None) -> object | None:
    """Print to ``out`` (default: the stderr of the moment) what numba compiles from now on.

    Once per process; returns the listener registered (None when one already was). A notice
    never breaks a compile: a closed or failing stream only silences it.
    """
    global _installed
    if _installed:
        return None
    if out is None and not (_isatty(sys.stderr) or os.environ.get("DIL_COMPILE_NOTICE") == "1"):
        return None
    from numba.core import event

    def say(text: str) -> None:
        try:
            print(text, file=out if out is not None else sys.stderr, flush=True)
        except (OSError, ValueError):  # a closed stream (a test's captured stderr): say nothing
            pass

    class Notice(event.Listener):
        """Counts nested compiles; reports each outermost one when it ends."""

        def __init__(self) -> None:
            self.depth = 0
            self.said = False
            self.t0 = 0.0

        def on_start(self, ev: event.Event) -> None:
            if self.depth == 0:
                if not self.said:
                    where = os.environ.get("NUMBA_CACHE_DIR", "numba's cache")
                    say(f"compiling the simulator's kernels for this machine, once ({EXPECTED}; "
                        f"kept in {where})")
                    self.said = True
                self.t0 = time.perf_counter()
            self.depth += 1

        def on_end(self, ev: event.Event) -> None:
            self.depth -= 1
            if self.depth == 0:
                name = _name((ev.data or {}).get("dispatcher"))
                say(f"  compiled {name} in {time.perf_counter() - self.t0:.1f} s")

    listener = Notice()
    event.register("numba:compile", listener)
    _installed = True
    return listener
