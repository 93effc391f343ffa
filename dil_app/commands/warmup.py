"""``dil warmup``: compile every kernel the commands reach, ahead of time, with progress.

For a rig before an event: the first ``dil drive`` (or maneuver, autopilot, sim) on a machine
compiles the simulator's numba kernels, about a minute on two idle cores and minutes under load;
after ``dil warmup`` none of them compiles anything. Warming up runs the commands themselves, in
this process, on tiny jobs (:data:`JOBS`: a maneuver with a fixed coupling and with each compiled
controller and estimator, a one-lap autopilot session with and without the ECU, a few seconds
of ``dil drive``'s loop unpaced with no viewer, sound or wheel, a scripted ``dil sim``), so every
kernel is compiled with the types the commands really call it with; their output is dropped.
Each job prints its progress line, the kernels it compiled and their times (commands/jit_notice.py),
and the last line the total.

When it has run to the end it leaves a stamp in numba's cache folder (:data:`STAMP`: the
compiled sources' hash and every cache index with its size and time); a second ``dil warmup``
finds every index as stamped and says so in a second or two, without running the jobs
(``--force`` runs them anyway: nothing compiles, and the jobs' time is the warm start-up).
"""

from __future__ import annotations

import argparse
import contextlib
import importlib
import io
import json
import os
import sys
import tempfile
import time
from pathlib import Path
from typing import NamedTuple

from dil_app.errors import DilError

STAMP = "dil_warmup.json"  # in numba's cache folder


class Job(NamedTuple):
    """One tiny run of a command whose kernels it compiles."""

    what: str  # the progress line's words
    command: str  # the module under dil_app.commands
    argv: tuple[str, ...]  # its arguments ({tmp}: a scratch folder)


_MANEUVER = ("step_steer_left", "--no-record")
# the controllers the ECU kernel runs (ecu/kernel_host.py _CONTROLLERS) and both estimators of SVC;
# fuzzy and plug-ins run in Python and compile nothing
JOBS = (
    # first: dil maneuver as it runs by default (the shipped car with YTDC), so the first job's
    # kernels are those its compile notice counts (jit_notice.KERNELS["maneuver"])
    Job("the car and the ECU with ytdc (a maneuver, the default)", "maneuver", _MANEUVER),
    Job("the car (a maneuver, fixed coupling)", "maneuver", (*_MANEUVER, "--coupling", "0")),
    *(Job(f"the ECU with {c} (a maneuver)", "maneuver", (*_MANEUVER, "--controller", c))
      for c in ("ytc", "ydc", "legacy-map", "open", "locked")),
    Job("the ECU with svc, oracle estimator (a maneuver)", "maneuver", (*_MANEUVER, "--controller", "svc")),
    Job("the ECU with svc, network estimator (a maneuver)", "maneuver",
        (*_MANEUVER, "--controller", "svc", "--estimator", "net")),
    Job("the autopilot, the lap timer and the block loop (1 lap, fixed coupling)", "autopilot",
        ("--laps", "1", "--no-record", "--coupling", "0")),
    Job("the block loop with the ECU (1 lap, ytdc)", "autopilot", ("--laps", "1", "--no-record", "--controller", "ytdc")),
    Job("the block loop with the network (1 lap, svc net)", "autopilot",
        ("--laps", "1", "--no-record", "--controller", "svc", "--estimator", "net")),
    Job("dil drive's loop (5 s unpaced, no viewer, sound or wheel)", "drive",
        ("--no-viewer", "--no-sound", "--no-wheel", "--unpaced", "--duration", "5", "--no-record",
         "--record", "{tmp}")),
    Job("dil sim (the demo inputs)", "sim", ("--no-record", "--out", "{tmp}/sim.csv")),
)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """The options of ``dil warmup``."""
    parser.description = ("Compile every kernel the commands reach (the car, the ECU for each controller and "
                          "estimator, the autopilot, the lap timer, the block loop, dil drive's loop) ahead of "
                          "time, with progress and the total time; a second run says everything is compiled.")
    parser.add_argument("--force", action="store_true", help="run the jobs even when everything is already compiled")


def _cache() -> Path:
    """Numba's cache folder (``NUMBA_CACHE_DIR``, chosen by ``dil_app`` unless the user did)."""
    where = os.environ.get("NUMBA_CACHE_DIR")
    if not where:
        raise DilError("warmup: no numba cache folder (NUMBA_CACHE_DIR unset and ~/.cache not writable): "
                       "nothing compiled would be kept")
    return Path(where)


def _sources_hash() -> str:
    """The compiled sources' hash (what ``dil_app`` keys its cache folder by), numba's and Python's versions."""
    import numba

    import dil_app

    return f"{dil_app.compiled_sources_hash()} numba {numba.__version__} python {sys.version.split()[0]}"


def _indexes(where: Path) -> dict[str, list[int]]:
    """Every numba cache index under ``where``: relative path -> [size, mtime in ns]."""
    out = {}
    for p in sorted(where.glob("*/*.nbi")):
        st = p.stat()
        out[p.relative_to(where).as_posix()] = [st.st_size, st.st_mtime_ns]
    return out


def warm(where: Path) -> bool:
    """Whether a finished warm-up's stamp in ``where`` still holds: same sources, every index unchanged."""
    try:
        stamp = json.loads((where / STAMP).read_text())
    except (OSError, ValueError):
        return False
    if not isinstance(stamp, dict) or stamp.get("sources") != _sources_hash():
        return False
    now = _indexes(where)
    indexes = stamp.get("indexes")
    return bool(indexes) and isinstance(indexes, dict) and all(now.get(k) == v for k, v in indexes.items())


def _run_job(job: Job, tmp: str) -> None:
    """Run ``job``'s command in this process with its output dropped; its errors as ours."""
    module = importlib.import_module(f"dil_app.commands.{job.command}")
    parser = argparse.ArgumentParser(prog=f"dil {job.command}")
    module.add_arguments(parser)
    args = parser.parse_args([a.replace("{tmp}", tmp) for a in job.argv])
    with contextlib.redirect_stdout(io.StringIO()):
        status = module.run(args)
    if status not in (0, None):
        raise DilError(f"warmup: dil {job.command} {' '.join(job.argv)} ended with status {status}")


def run(args: argparse.Namespace) -> int:
    """Compile what every command reaches, with progress; a no-op (one line) when already done."""
    t0 = time.perf_counter()
    where = _cache()
    if not args.force and warm(where):
        n = len(_indexes(where))
        print(f"warmup: everything is already compiled ({n} compiled functions in {where}); "
              f"checked in {time.perf_counter() - t0:.1f} s")
        return 0
    from dil_app.commands import jit_notice

    out = sys.stdout
    notice = jit_notice.install(out, "warmup", force=True)
    if notice is None:
        raise DilError("warmup: the compile notice is already installed in this process")
    notice.quiet_header = True  # the kernels' lines under each job; this header instead:
    todo = (f"{len(notice.expected)} kernels not compiled yet ({notice.estimate()}" if notice.expected
            else "the known kernels are cached (each job checks the rest")
    print(f"warmup: compiling every kernel the commands reach: {len(JOBS)} jobs, {todo}; kept in {where}) ...",
          flush=True)
    with tempfile.TemporaryDirectory(prefix="dil_warmup_") as tmp:
        for i, job in enumerate(JOBS, 1):
            before, t = len(notice.compiled), time.perf_counter()
            print(f"[{i:2d} of {len(JOBS)}] {job.what}", flush=True)
            _run_job(job, tmp)
            k = len(notice.compiled) - before
            took = f"{k} kernels compiled" if k else "nothing new to compile"
            print(f"         {took}, {time.perf_counter() - t:.1f} s", flush=True)
    stamp = {"sources": _sources_hash(), "indexes": _indexes(where)}
    try:
        (where / STAMP).write_text(json.dumps(stamp, indent=1))
    except OSError as e:
        raise DilError(f"warmup: {where / STAMP}: cannot write the stamp ({e.strerror})") from None
    print(f"warmup: done: {len(notice.compiled)} kernels compiled in {notice.seconds:.0f} s, "
          f"{time.perf_counter() - t0:.0f} s in all; {len(stamp['indexes'])} compiled functions in the cache "
          "(kernels and what they call)", flush=True)
    return 0
