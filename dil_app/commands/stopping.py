"""SIGINT, SIGTERM and SIGHUP end a command the way ``dil drive`` ends on Ctrl-C: keeping what is done.

(Those are POSIX's; on Windows the stop signals are SIGINT, Ctrl-C, and SIGBREAK, Ctrl-Break or
the console window closed, exit status 149: :func:`dil_app.proc.stop_signals`.)

One mechanism for every ``dil`` command::

    with StopOnSignal("autopilot session", where=folder) as stop:   # handlers in, old ones kept
        for lap in laps:
            if stop():              # a signal came: stop between blocks, laps or runs
                break               # (the lap in progress ends "interrupted", the recorder closes)
            ...
    # leaving the block after a signal raises Interrupted: one line, exit status 128 + signum

The first signal only asks (:meth:`StopOnSignal.__call__` turns True); the command stops at
its next check, ends the lap or run in progress as "interrupted", closes its recorder and
leaves the ``with`` block, which raises :class:`~dil_app.errors.Interrupted` (the CLI prints
``dil: interrupted by SIGTERM: ...`` and exits 128 + the signal's number: 130 for Ctrl-C, 143
for SIGTERM, 129 for SIGHUP). A second signal interrupts at once (:class:`SignalInterrupt`, a
``KeyboardInterrupt``, raised where the program is): what is completed is already on disk (a
lap is printed only once its journal's end record is fsync'd), and the message names any lap
journal left for ``dil recover``. ``polite=False`` interrupts at the first signal: the CLI
wraps every command in one of those, so a command without checks of its own still ends
with one line, its ``finally`` blocks run, instead of dying with the signal.

Handlers are installed only in the main thread (Python delivers signals there) and the
previous ones are restored on leaving.
"""

from __future__ import annotations

import signal
import threading
from pathlib import Path
from types import FrameType, TracebackType

from dil_app.errors import Interrupted
from dil_app.proc import stop_signals

STOP_SIGNALS = stop_signals()  # this OS's: SIGINT, SIGTERM, SIGHUP (Windows: SIGINT, SIGBREAK)


class SignalInterrupt(KeyboardInterrupt):
    """Raised by the handler where the program is: a second signal, or the first one with ``polite=False``."""

    def __init__(self, signum: int):
        super().__init__(signal_name(signum))
        self.signum = int(signum)


def signal_name(signum: int) -> str:
    """``SIGTERM`` for 15, and so on."""
    try:
        return signal.Signals(signum).name
    except ValueError:
        return f"signal {signum}"


class StopOnSignal:
    """Turns SIGINT, SIGTERM and SIGHUP (Windows: SIGINT, SIGBREAK) into a request to stop; see the module doc.

    Attributes:
        what: What is stopped, for the message ("autopilot session").
        where: Where its data is (a run folder, a CSV file), or None.
        at: What the command was doing when it stopped ("in lap 3"), set by the command.
        kept: What is kept ("2 completed laps kept"), set by the command; default "output written so far kept".
        signum: The first signal received, or None.
    """

    def __init__(self, what: str, *, where: str | Path | None = None, polite: bool = True,
                 stop_is_error: bool = True) -> None:
        """Prepare the handlers (installed by ``with``).

        Args:
            what: What is stopped, for the message.
            where: Where its data is, or None.
            polite: Only ask at the first signal (the command checks); False: interrupt at once.
            stop_is_error: Leaving after a polite stop raises :class:`Interrupted`; False where a
                signal is the command's normal end (``dil drive`` runs until Ctrl-C: exit 0).
        """
        self.what = what
        self.where = where
        self.polite = polite
        self.stop_is_error = stop_is_error
        self.at = ""
        self.kept = ""
        self.signum: int | None = None
        self._prev: dict[int, object] = {}

    def __call__(self) -> bool:
        """Whether a signal asked the command to stop."""
        return self.signum is not None

    @property
    def exit_status(self) -> int:
        """128 + the signal's number (0 while none came)."""
        return 128 + self.signum if self.signum is not None else 0

    def _on_signal(self, signum: int, frame: FrameType | None) -> None:
        first = self.signum is None
        if first:
            self.signum = signum
        if not first or not self.polite:
            raise SignalInterrupt(signum)

    def __enter__(self) -> StopOnSignal:
        if threading.current_thread() is threading.main_thread():
            for s in stop_signals():
                self._prev[s] = signal.signal(s, self._on_signal)
        return self

    def __exit__(self, exc_type: type[BaseException] | None, exc: BaseException | None,
                 tb: TracebackType | None) -> None:
        for s, handler in self._prev.items():
            signal.signal(s, handler)  # type: ignore[arg-type]
        self._prev = {}
        if isinstance(exc, SignalInterrupt):  # the signal that interrupted is the one reported
            raise Interrupted(exc.signum, self.message(exc.signum, at_once=True)) from None
        if exc is None and self.signum is not None and self.stop_is_error:
            raise Interrupted(self.signum, self.message(self.signum, at_once=False))

    def message(self, signum: int, *, at_once: bool) -> str:
        """The one line: which signal, what stopped and where, what is kept and where it is."""
        sig = signal_name(signum)
        how = "at once" if at_once and self.polite else ""
        text = f"interrupted by {sig}: {' '.join(x for x in (self.what, 'stopped', how, self.at) if x)}"
        text += f"; {self.kept or 'output written so far kept'}" + (f" -> {self.where}" if self.where is not None else "")
        folder = Path(self.where) if self.where is not None else None
        if folder is not None and folder.is_dir():
            left = sorted(p.name for p in folder.glob("*.partial"))
            if left:
                text += f"; lap journals left ({', '.join(left)}): dil recover {folder}"
        return text


__all__ = ["STOP_SIGNALS", "SignalInterrupt", "StopOnSignal", "signal_name"]
