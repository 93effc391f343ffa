"""The few errors a user sees. The CLI turns each into one line and exit status 2."""

from __future__ import annotations

import importlib
from types import ModuleType


class DilError(Exception):
    """Base of every error the CLI reports as one line (no traceback)."""

    exit_status = 2


class ConfigError(DilError):
    """A file, or one field in it, is missing, misspelled or out of range."""

    def __init__(self, file: str, field: str | None, message: str):
        self.file = str(file)
        self.field = field
        self.message = message
        where = f"{self.file}: {field}" if field else self.file
        # one line whatever the file held: a key or a file name with a line break in it
        super().__init__(f"{where}: {message}".replace("\r", "\\r").replace("\n", "\\n"))


class SimulationError(DilError):
    """The simulation produced a non-finite state; names the step and the quantity."""

    exit_status = 3

    def __init__(self, step: int, time: float, quantity: str):
        self.step = step
        self.time = time
        self.quantity = quantity
        super().__init__(
            f"simulation diverged at step {step} (t = {time:.3f} s): {quantity} is not finite"
        )


class Interrupted(DilError):
    """A signal (SIGINT, SIGTERM, SIGHUP) stopped a command after it kept what it had completed.

    The exit status is 128 + the signal's number, the shell's convention for a process a signal
    ended (Ctrl-C 130, SIGTERM 143, SIGHUP 129), so a supervisor or script still sees which.
    """

    def __init__(self, signum: int, message: str):
        self.signum = int(signum)
        self.exit_status = 128 + self.signum
        super().__init__(message)


class WorkerLost(DilError):
    """A worker process of a command's pool ended under a run (SIGTERM, the OOM killer): the
    command stopped there, keeping the runs finished before (a sweep's rows resume). Exit status 1,
    as for an incomplete sweep."""

    exit_status = 1


class MissingExtra(DilError):
    """An optional package a command needs (one of the install's extras) is not installed."""

    def __init__(self, what: str, package: str, extra: str):
        self.package = package
        self.extra = extra
        super().__init__(f"{what} needs {package}: pip install 'dil-app[{extra}]'")


def require_extra(module: str, what: str, extra: str) -> ModuleType:
    """Import ``module`` from an optional extra, or raise the one line that says how to install it.

    ``pip install -e .`` installs what driving needs; plots (matplotlib), training (torch) and
    Dask sweeps come with the extras ``plot``, ``train`` and ``sweep``.

    Args:
        module: The module to import (``matplotlib.figure``).
        what: Who needs it, the start of the error (``dil train --plot``).
        extra: The extra that installs it (``plot``).

    Raises:
        MissingExtra: The module cannot be imported.
    """
    try:
        return importlib.import_module(module)
    except ImportError:
        raise MissingExtra(what, module.split(".")[0], extra) from None
