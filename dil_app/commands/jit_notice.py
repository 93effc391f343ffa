"""Say so when a run compiles the simulator's kernels (a fresh machine, or changed code).

numba compiles each kernel the first time it runs and keeps it in the on-disk cache
(``dil_app/__init__.py`` keys the cache to the compiled sources), so only the first run on a
machine, or the first after an update, pays for it: about a minute on two idle cores for the
car, the ECU and the block loop, several minutes under load (``dil warmup`` pays it ahead of
time). Without a word that first run looks hung. :func:`install` registers a listener for
numba's ``numba:compile`` event, which numba fires only on a cache miss (a cache load is
silent), and prints a header (what is compiled, how long it took on this machine last time,
where it is kept), one line per kernel with its part of the simulator, a count ``k of n`` and
its time, and when the process ends the total. ``n`` is the number of the command's kernels
(:data:`KERNELS`: what each command compiles from a cold cache, measured) whose cache index is
not on disk yet; a kernel outside that list still counts (``n`` grows). Each kernel's compile
time is kept beside the cache (:data:`TIMES_FILE`) so the next header (after an update, say)
says how long it took here.

The notice goes to stderr when stderr is a terminal (a progress report, like a download's: a
pipe, a log or a test's captured stderr keeps only the run's own lines, so "one line for bad
input" stays one line); ``DIL_COMPILE_NOTICE=1`` asks for it anyway.
"""

from __future__ import annotations

import atexit
import json
import os
import sys
import time
from collections import Counter
from pathlib import Path
from typing import Callable, TextIO

EXPECTED = "about a minute on two idle cores, several under load"  # measured, 2-core VM: 54 s idle
TIMES_FILE = "dil_compile_times.json"  # beside numba's cache: kernel -> seconds of its last compile here

# the parts of the simulator, by the module a kernel is in (first match), as the notice names them
PARTS = (("vehicle.", "the car"), ("ecu.", "the ECU"), ("driver.", "the autopilot"),
         ("track.timer_kernel", "the lap timer"), ("track.", "the course"),
         ("runtime.fastloop", "the block loop"), ("", "helpers"))

# what each command compiles from a cold cache with its defaults, outermost kernels in the order
# numba compiles them (measured on the 2-core VM with DIL_COMPILE_NOTICE=1 and an empty
# NUMBA_CACHE_DIR); the count a command's notice starts from. A kernel missing here still shows
# (the count grows); tests/commands/test_warmup.py checks the maneuver's list against a cold run.
_CAR = ("vehicle.tire.rolling_radius", "vehicle.model.engine_torque", "vehicle.model.drivetrain_masses",
        "vehicle.model.run", "vehicle.tire._sweep")
_COURSE = ("track.kernels._seg_pose", "track.kernels._seg_pose", "track.kernels.crossings_kernel",  # two signatures
           "track.kernels.pose_many")
_AUTOPILOT = ("driver.autopilot_kernel.racing_band", "driver.autopilot_kernel.profile_passes")
KERNELS: dict[str, tuple[str, ...]] = {
    # the default maneuver runs the shipped controller (YTDC) on the Haldex car: the ECU's two
    # kernels between the car's (7; 5 with --coupling, as the sweep's and study's fixed runs)
    "maneuver": (*_CAR[:3], "ecu.kernel.ecu_tick", "ecu.kernel.command_profile", *_CAR[3:]),
    "sim": ("vehicle.tire.rolling_radius", "vehicle.model.run"),  # the rest nested in run or not called
    "autopilot": (*_COURSE, *_AUTOPILOT, "vehicle.tire.mf_forces", *_CAR, "runtime.fastloop.run_blocks"),
    # the viewer's process draws the course (pose_many) beside it, unseen by this notice
    "drive": (*_COURSE[:-1], *_AUTOPILOT, "vehicle.tire.mf_forces", *_CAR, "track.kernels.project_kernel",
              "ecu.kernel.ecu_tick", "ecu.kernel.command_profile"),
}

_installed = False


def _name(dispatcher: object) -> str:
    """``module.function`` of a numba dispatcher, without the package prefix."""
    fn = getattr(dispatcher, "py_func", None)
    mod = getattr(fn, "__module__", "") or ""
    return f"{mod.removeprefix('dil_app.')}.{getattr(fn, '__qualname__', '?')}"


def all_kernels() -> list[str]:
    """Every command's kernels of :data:`KERNELS` once (a kernel compiled for two signatures twice)."""
    most: Counter[str] = Counter()
    for names in KERNELS.values():
        most |= Counter(names)
    return list(most.elements())


def part(kernel: str) -> str:
    """The part of the simulator kernel ``module.function`` belongs to ("the car")."""
    return next(p for prefix, p in PARTS if kernel.startswith(prefix))


def _isatty(stream: object) -> bool:
    """Whether ``stream`` is a terminal (False for anything without a working ``isatty``)."""
    try:
        return bool(stream.isatty())  # type: ignore[attr-defined]
    except (AttributeError, OSError, ValueError):
        return False


def cache_dir() -> Path | None:
    """Numba's cache folder for this process (``NUMBA_CACHE_DIR``, set by ``dil_app``), or None."""
    where = os.environ.get("NUMBA_CACHE_DIR")
    return Path(where) if where else None


def is_cached(kernel: str, where: Path | None = None) -> bool:
    """Whether numba's cache holds an index for kernel ``module.function`` (``vehicle.model.run``).

    numba names a cached function's index ``<module>.<qualname>-<line>.py<ver>.nbi`` in a
    folder named after the source's package folder (``vehicle_<hash>``); that is looked for.
    """
    where = where if where is not None else cache_dir()
    if where is None or not where.is_dir():
        return False
    parts = kernel.split(".")
    package, rest = (parts[0], ".".join(parts[1:])) if len(parts) > 2 else ("dil_app", kernel)
    return any(where.glob(f"{package}_*/{rest}-*.nbi"))


def _times_path(where: Path | None) -> Path | None:
    """Where compile times are kept: beside the per-source cache folders (they survive an update)."""
    if where is None:
        return None
    import dil_app

    base = getattr(dil_app, "CACHE_BASE", None)
    return (Path(base) if base is not None and where.parent == Path(base) else where) / TIMES_FILE


def read_times(where: Path | None = None) -> dict[str, float]:
    """Each kernel's compile seconds as last measured on this machine ({} when none kept)."""
    path = _times_path(where if where is not None else cache_dir())
    try:
        data = json.loads(path.read_text()) if path is not None else {}
    except (OSError, ValueError):
        return {}
    return {str(k): float(v) for k, v in data.items() if isinstance(v, (int, float))} if isinstance(data, dict) else {}


def _write_times(where: Path | None, times: dict[str, float]) -> None:
    """Merge ``times`` into the kept compile times (a failure to write only loses the estimate)."""
    path = _times_path(where)
    if path is None or not times:
        return
    try:
        old = read_times(where)
        old.update({k: round(v, 2) for k, v in times.items()})
        tmp = path.with_suffix(".tmp")
        tmp.write_text(json.dumps(old, indent=1, sort_keys=True))
        os.replace(tmp, path)
    except OSError:
        pass


def _parts_of(kernels: list[str] | tuple[str, ...]) -> str:
    """``the car, the ECU and the autopilot``: the parts of ``kernels`` in order, in words."""
    names: list[str] = []
    for k in kernels:
        if part(k) not in names:
            names.append(part(k))
    return names[0] if len(names) == 1 else ", ".join(names[:-1]) + " and " + names[-1]


class Notice:
    """The listener's state: what is expected, what compiled, and the lines it says.

    Args:
        say: Prints one line.
        expected: The kernels the command is expected to compile (not cached yet).
        where: numba's cache folder (for the header and the kept times).
    """

    def __init__(self, say: Callable[[str], None], expected: list[str], where: Path | None) -> None:
        self.say = say
        self.expected = expected
        self.where = where
        self.compiled: list[tuple[str, float]] = []  # (kernel, seconds) in order
        self._left = Counter(expected)  # expected kernels not compiled yet
        self._extra = 0  # compiled kernels that were not expected
        self.depth = 0
        self.t0 = 0.0
        self.first = 0.0  # when the first compile started
        self.quiet_header = False  # dil warmup prints its own
        self.listener: object = None  # numba's event listener, once registered

    @property
    def seconds(self) -> float:
        """Seconds spent compiling so far (outermost compiles)."""
        return sum(s for _, s in self.compiled)

    def estimate(self) -> str:
        """About how long: the expected kernels' last compile times here, else :data:`EXPECTED`."""
        times = read_times(self.where)
        known = [times[k] for k in self.expected if k in times]
        if self.expected and len(known) == len(self.expected):
            return f"about {sum(known):.0f} s on this machine last time"
        return EXPECTED

    def header(self) -> str:
        """The first line: what is compiled, once, about how long, where it is kept."""
        how = self.estimate()
        what = _parts_of(self.expected) if self.expected else "the simulator's kernels"
        n = f"{len(self.expected)} kernels, " if self.expected else ""
        where = self.where if self.where is not None else "numba's cache"
        return f"compiling {what} for this machine, once ({n}{how}; kept in {where}) ..."

    def start(self) -> None:
        """An outermost compile begins."""
        if not self.compiled and not self.first:
            self.first = time.perf_counter()
            if not self.quiet_header:
                self.say(self.header())
                atexit.register(self.total)
        self.t0 = time.perf_counter()

    def end(self, kernel: str) -> None:
        """An outermost compile of ``kernel`` ended: one line ``k of n``, its part, its time."""
        dt = time.perf_counter() - self.t0
        self.compiled.append((kernel, dt))
        if self._left[kernel] > 0:
            self._left[kernel] -= 1
        else:
            self._extra += 1
        k, n = len(self.compiled), len(self.expected) + self._extra
        self.say(f"  {k:2d} of {n}  {part(kernel)}: {kernel} {dt:.1f} s")
        _write_times(self.where, {kernel: dt})

    def total(self) -> None:
        """The last line (at exit): how many kernels, how long; the next run loads them."""
        if self.compiled:
            wall = time.perf_counter() - self.first
            self.say(f"compiled {len(self.compiled)} kernels in {self.seconds:.0f} s ({wall:.0f} s wall); "
                     "kept: the next run starts without compiling")


def install(out: TextIO | None = None, command: str | None = None, *, force: bool = False) -> Notice | None:
    """Print to ``out`` (default: the stderr of the moment) what numba compiles from now on.

    Once per process; returns the notice (None when one already was, or when nobody would see
    it). A notice never breaks a compile: a closed or failing stream only silences it.

    Args:
        out: The stream (default: stderr, only when a terminal or ``DIL_COMPILE_NOTICE=1``).
        command: The ``dil`` command that runs: its :data:`KERNELS` not in the cache yet are the ``n``
            (``warmup``: every command's).
        force: Install even without a terminal (``dil warmup``, which reports its own progress).
    """
    global _installed
    if _installed:
        return None
    if out is None and not force and not (_isatty(sys.stderr) or os.environ.get("DIL_COMPILE_NOTICE") == "1"):
        return None
    from numba.core import event

    def say(text: str) -> None:
        try:
            print(text, file=out if out is not None else sys.stderr, flush=True)
        except (OSError, ValueError):  # a closed stream (a test's captured stderr): say nothing
            pass

    where = cache_dir()
    kernels = all_kernels() if command == "warmup" else KERNELS.get(command or "", ())
    expected = [k for k in kernels if not is_cached(k, where)]
    notice = Notice(say, expected, where)

    class Listener(event.Listener):
        """Counts nested compiles; reports each outermost one when it ends."""

        def on_start(self, ev: event.Event) -> None:
            if notice.depth == 0:
                notice.start()
            notice.depth += 1

        def on_end(self, ev: event.Event) -> None:
            notice.depth -= 1
            if notice.depth == 0:
                notice.end(_name((ev.data or {}).get("dispatcher")))

    listener = Listener()
    event.register("numba:compile", listener)
    notice.listener = listener
    _installed = True
    return notice
