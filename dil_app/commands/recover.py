"""``dil recover FOLDER``: the crash journals (lap_NN.partial) of a run folder turned into lap files."""

from __future__ import annotations

import argparse


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """The arguments of ``dil recover``."""
    parser.add_argument("folder", help="a run folder holding lap_NN.partial files")


def run(args: argparse.Namespace) -> int:
    """Turn the crash journals (lap_NN.partial) of a run folder into lap files."""
    from dil_app.record.recording import recover_folder

    done = recover_folder(args.folder)
    if not done:
        print(f"{args.folder}: nothing to recover")
        return 0
    for path, what in done:
        print(f"{path}: {what}")
    return 0
