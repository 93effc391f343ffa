"""Where a command may write: the one guard every command runs on the outputs it is told to write.

A command checks each named output before it does any work (:func:`check_output` for a
file, :func:`check_output_folder` for a report folder); the rules, in order:

* never one of the command's inputs: the same file after symlinks, or the same inode (a
  hard link), whatever the spelling;
* never a shipped file: nothing under ``vehicles/``, ``tracks/``, ``sounds/`` or the package
  (``dil_app/``, its device presets included) is written, new or existing, unless the command
  ships on purpose (``dil train --ship`` and ``dil train-data --ship``), and then an existing
  file still needs ``--force``;
* never a recording: a lap file (``.mf4``), a crash journal (``.partial``, ``.partial.bad``),
  a CAN log (``.blf``, ``.asc``) or anything already in a run folder (one holding
  ``session.json``): nothing recorded is overwritten, ``--force`` or not;
* an existing file only with ``--force`` (or when the command resumes it by design, as
  ``dil sweep`` appends to its own table).

Every refusal is one line naming the option and the path (:class:`OutputError`, exit status 2).
"""

from __future__ import annotations

import argparse
import os
from collections.abc import Iterable
from pathlib import Path

from dil_app import shipped
from dil_app.errors import DilError

PathLike = str | os.PathLike
RECORDING_SUFFIXES = (".mf4", ".partial", ".bad", ".blf", ".asc")  # laps, journals (kept ones too), CAN logs
SESSION_FILE = "session.json"  # the file that makes a folder a run folder (record.recording.SESSION_FILE)


class OutputError(DilError):
    """A command was asked to write where it must not: one line ``<option> <path>: <why>``."""


def add_force_option(parser: argparse.ArgumentParser) -> None:
    """``--force``: replace an existing output file (never an input, a recording or a shipped file)."""
    parser.add_argument("--force", action="store_true",
                        help="replace existing output files (never an input, a recording or a shipped file)")


def shipped_roots() -> tuple[Path, ...]:
    """The folders dil-app ships, resolved: ``vehicles/``, ``tracks/``, ``sounds/`` and the package.

    Where :mod:`dil_app.config` reads them from (:mod:`dil_app.shipped`): beside the package in a
    checkout, inside it (``dil_app/_shipped/``) when installed from a wheel.
    """
    return shipped.shipped_roots()


def _shipped_root(p: Path) -> Path | None:
    """The shipped folder ``p`` (resolved) lies in, or None."""
    return next((r for r in shipped_roots() if p == r or p.is_relative_to(r)), None)


def _same(a: Path, b: Path) -> bool:
    """True when ``a`` and ``b`` (``a`` resolved) name one file: equal after symlinks, or one inode."""
    try:
        if a == b.resolve():
            return True
        return a.exists() and b.exists() and os.path.samefile(a, b)
    except OSError:
        return False


def _recording(p: Path) -> str | None:
    """What recording the existing file ``p`` is, or None."""
    if not p.is_file():
        return None
    if p.suffix in RECORDING_SUFFIXES:
        return {".mf4": "a lap file", ".partial": "a crash journal", ".bad": "a kept crash journal",
                ".blf": "a CAN log", ".asc": "a CAN log"}[p.suffix]
    if p.name == SESSION_FILE:
        return "a run's session file"
    if (p.parent / SESSION_FILE).is_file():
        return "a file of a recorded run folder"
    return None


def _show(path: PathLike) -> str:
    return os.fspath(path)


def check_output(path: PathLike, *, inputs: Iterable[PathLike | None] = (), force: bool = False,
                 what: str = "--out", ship: bool = False, resume: bool = False,
                 others: Iterable[PathLike | None] = ()) -> Path:
    """Return ``path`` as a Path if the command may write it there, else raise :class:`OutputError`.

    Args:
        path: The output file as the user gave it.
        inputs: The command's input files (None and names of files that do not exist are ignored).
        force: ``--force`` was given: an existing file may be replaced.
        what: The option named in the error (``--csv``, ``--out``, ``--plot``, ...).
        ship: The command writes a shipped file on purpose (``--ship``): shipped folders are allowed.
        resume: The command appends to its own existing output by design (``dil sweep``'s table).
        others: The command's other outputs: two outputs may not be one file.

    Raises:
        OutputError: ``path`` is an input, another output, a folder, a recording, a shipped file
            (without ``ship``), or exists (without ``force`` or ``resume``).
    """
    p = Path(path)
    r = p.resolve()
    shown = f"{what} {_show(path)}"
    for i in inputs:
        if i is not None and _same(r, Path(i)):
            raise OutputError(f"{shown}: is an input of this command ({_show(i)}); write elsewhere")
    for o in others:
        if o is not None and _same(r, Path(o)):
            raise OutputError(f"{shown}: is also another output of this command; give them different names")
    if r.is_dir():
        raise OutputError(f"{shown}: is a folder; give a file name")
    kind = _recording(r)
    if kind is not None:
        raise OutputError(f"{shown}: is {kind}; nothing recorded is overwritten, write elsewhere")
    root = _shipped_root(r)
    if root is not None and not ship:
        raise OutputError(f"{shown}: is inside the shipped {root.name}/ folder; write elsewhere")
    if r.exists() and not (force or resume):
        raise OutputError(f"{shown}: exists; add --force to replace it")
    return p


def check_output_folder(folder: PathLike, *, files: Iterable[str], inputs: Iterable[PathLike | None] = (),
                        force: bool = False, what: str = "--out") -> Path:
    """Return ``folder`` as a Path if a report may be written into it, else raise :class:`OutputError`.

    Args:
        folder: The report folder as the user gave it (created later by the report).
        files: The names the report writes into it whose presence means a report is there
            (``index.html``, ``results.pkl``, ...): each is checked as :func:`check_output` checks a file.
        inputs: The command's input files or folders: the report folder may not be one.
        force: ``--force`` was given: the report's existing files may be replaced.
        what: The option named in the error.

    Raises:
        OutputError: The folder is a file, an input, inside a shipped folder, or one of
            ``files`` is refused by :func:`check_output`.
    """
    p = Path(folder)
    r = p.resolve()
    shown = f"{what} {_show(folder)}"
    if r.exists() and not r.is_dir():
        raise OutputError(f"{shown}: is a file, not a folder")
    root = _shipped_root(r)
    if root is not None:
        raise OutputError(f"{shown}: is inside the shipped {root.name}/ folder; write elsewhere")
    ins = [Path(i) for i in inputs if i is not None]
    for i in ins:
        if i.is_dir() and _same(r, i):
            raise OutputError(f"{shown}: is an input of this command; write the report elsewhere")
    for name in files:
        try:
            check_output(p / name, inputs=ins, force=force, what=what)
        except OutputError as e:
            raise OutputError(str(e).replace(f"{what} {_show(p / name)}:", f"{shown}: {name}", 1)) from None
    return p


def vehicle_inputs(vehicle: object) -> tuple[str, ...]:
    """The files a loaded vehicle was read from that a command must not write: the vehicle file and its ``.tir``.

    (A ``base:`` file the vehicle inherits from is not recorded by the loader; a shipped base is
    protected as a shipped file.)
    """
    files = [str(getattr(vehicle, "path", "") or "")]
    params = getattr(vehicle, "params", None)
    tires = getattr(params, "tires", None)
    files.append(str(getattr(tires, "file", "") or ""))
    return tuple(f for f in files if f)
