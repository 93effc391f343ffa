"""The two recording options every running subcommand takes, and the Recorder they open.

For ``cli.py`` (sim, maneuver, autopilot) and ``commands/drive.py``::

    add_record_options(p)                       # --record DIR (default runs/), --no-record
    rec = open_recorder(args, meta, "maneuver", car, name=maneuver.name)   # None with --no-record
    try:
        result = run_maneuver(car, maneuver, source, recorder=rec)
    finally:
        if rec is not None:
            rec.close()                         # a lap in progress is kept, marked aborted
            print(f"recorded -> {rec.folder}/")

CAN traffic beside the laps: build the folder first (:func:`choose_folder`), then the ECU
with ``CanConfig.load(log_file=str(can_log_path(folder)))``, then the metadata from that ECU
(:func:`~dil_app.record.recorder.run_metadata` records the log's path) and the Recorder.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from dil_app.record.recorder import Recorder, run_folder


def add_record_options(p: argparse.ArgumentParser, default: str = "runs") -> None:
    p.add_argument("--record", default=default, metavar="DIR",
                   help="record the run (MDF4 per lap, session.json) in a new folder under DIR "
                        f"(default {default}/)")
    p.add_argument("--no-record", action="store_true", help="do not record the run")


def choose_folder(args: argparse.Namespace, kind: str, car, course=None,
                  name: str | None = None) -> Path | None:
    """The run folder the options ask for (not created yet), or None with ``--no-record``."""
    if getattr(args, "no_record", False) or not getattr(args, "record", None):
        return None
    return run_folder(args.record, kind, car, course, name)


def open_recorder(args: argparse.Namespace, meta: dict, kind: str, car, course=None, name: str | None = None,
                  folder: Path | None = None, background: bool = False) -> Recorder | None:
    """A Recorder in a new run folder under ``--record`` (or ``folder``), None with ``--no-record``."""
    folder = folder or choose_folder(args, kind, car, course, name)
    return None if folder is None else Recorder(folder, meta, background=background)
