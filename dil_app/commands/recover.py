"""``dil recover FOLDER``: the crash journals (lap_NN.partial) of a run folder turned into lap files."""

from __future__ import annotations

import argparse


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """The arguments of ``dil recover``."""
    parser.add_argument("folder", help="a run folder holding lap_NN.partial files")


def run(args: argparse.Namespace) -> int:
    """Turn the crash journals (lap_NN.partial) of a run folder into lap files.

    One line per journal: the lap written (rows, what it is, what was skipped and where the
    journal was kept) or why the journal was left as it is. Exit status 1 when a journal was
    left unconverted, else 0.
    """
    from dil_app.record.recording import PARTIAL_SUFFIX, recover_folder

    done = recover_folder(args.folder)
    if not done:
        print(f"{args.folder}: nothing to recover")
        return 0
    for path, what in done:
        print(f"{path}: {what}")
    return 1 if any(path.suffix == PARTIAL_SUFFIX for path, _ in done) else 0
