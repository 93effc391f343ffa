"""The subcommands of ``dil``: one module a command, named after it (``train-data``: ``train_data.py``).

Every command module exposes the same two functions::

    def add_arguments(parser: argparse.ArgumentParser) -> None: ...   # its options (and description)
    def run(args: argparse.Namespace) -> int: ...                      # the command; the exit status

and keeps its heavy imports (numba physics, torch, viser, pygame) inside ``run``.
:mod:`dil_app.cli` lists the commands in a table and imports a module only when its command
is chosen; the one-line help of each command is in that table. What several commands share
lives beside them: :mod:`~dil_app.commands.options` (vehicle, recording and ECU options),
:mod:`~dil_app.commands.recorded_run` (a run's recorder, closed with its coupling source),
:mod:`~dil_app.commands.stopping` (SIGINT, SIGTERM and SIGHUP as a polite stop) and
:mod:`~dil_app.commands.lap_text` (a recorded lap in a line).

Nothing outside this package imports it.
"""

from __future__ import annotations

import argparse
from typing import Protocol


class CommandModule(Protocol):
    """What :mod:`dil_app.cli` needs of a command's module."""

    def add_arguments(self, parser: argparse.ArgumentParser) -> None:
        """Add the command's arguments to its subparser."""
        ...

    def run(self, args: argparse.Namespace) -> int:
        """Run the command; the exit status (0 ok, 1 a result that is not)."""
        ...
