"""Where the shipped data is: the cars, courses, maneuvers, sounds, ECU calibration, network.

The repository keeps the data beside the package (``vehicles/``, ``tracks/``, ``sounds/`` at the
top level, the user's design); a wheel carries the same folders inside the package, as
``dil_app/_shipped/vehicles`` etc. (``[tool.setuptools]`` in ``pyproject.toml`` maps them there at
build time). :func:`root` answers for both: the folder that holds ``vehicles/``, ``tracks/`` and
``sounds/``, found through :mod:`importlib.resources` from the package itself:

* an installed wheel (or sdist): ``<site-packages>/dil_app/_shipped``;
* a checkout (editable install, or the package on ``PYTHONPATH``): the folder above ``dil_app/``.

The lookup goes from the ``dil_app`` that is running, never through an import of the mapped
data packages: an editable install's import finder of another checkout would answer those with
its own folders. Shipped files are read where they lie (relative paths inside them, a vehicle's
``tires:`` file and ``base:``, resolve as in the repository); nothing writes there (see
:func:`is_shipped`, the outputs check of the commands).
"""

from __future__ import annotations

import os
from functools import cache
from importlib.resources import files
from pathlib import Path

PACKAGE = "dil_app"
IN_PACKAGE = "_shipped"  # the data's folder inside an installed package
FOLDERS = ("vehicles", "tracks", "sounds")


@cache
def package_dir() -> Path:
    """The running ``dil_app`` package's folder (resolved)."""
    return Path(os.fspath(files(PACKAGE))).resolve()


@cache
def root() -> Path:
    """The folder holding the shipped ``vehicles/``, ``tracks/`` and ``sounds/`` (resolved).

    Returns:
        ``dil_app/_shipped`` of an installed package when it is there, else the checkout's top
        level (the folder above ``dil_app/``). Neither is created or checked further: a missing
        file is reported, naming it, by whoever reads it.
    """
    pkg = package_dir()
    inside = pkg / IN_PACKAGE
    if inside.is_dir():
        return inside
    return pkg.parent


def folder(name: str) -> Path:
    """One shipped folder: ``vehicles``, ``tracks`` or ``sounds``, or a path below one.

    Args:
        name: ``vehicles``, ``tracks``, ``sounds`` or a relative path inside one
            (``tracks/maneuvers``, ``vehicles/ecu``).

    Returns:
        Its path (resolved).

    Raises:
        ValueError: ``name`` is not inside one of the shipped folders (a programming error).
    """
    parts = Path(name).parts
    if not parts or parts[0] not in FOLDERS or ".." in parts:
        raise ValueError(f"not a shipped folder: {name!r} (one of {', '.join(FOLDERS)}, or below one)")
    return root().joinpath(*parts)


def shipped_roots() -> tuple[Path, ...]:
    """Every folder dil-app ships, resolved: ``vehicles/``, ``tracks/``, ``sounds/`` and the package."""
    return (*(folder(f) for f in FOLDERS), package_dir())


def is_shipped(path: str | os.PathLike) -> bool:
    """True when ``path`` (after symlinks) lies in a shipped folder or in the package."""
    p = Path(path).resolve()
    return any(p == r or p.is_relative_to(r) for r in shipped_roots())


def relative(path: str | os.PathLike) -> str:
    """A shipped file's path as the repository spells it (``vehicles/fs_racecar.yaml``); others as given.

    The same file gets the same name in a checkout and in an installed package (provenance
    in data files, a sweep's identity); a file outside the shipped folders keeps its full path.
    """
    p = Path(path).resolve()
    try:
        rel = p.relative_to(root())
    except ValueError:
        return str(p)
    return rel.as_posix() if rel.parts and rel.parts[0] in FOLDERS else str(p)


__all__ = ["FOLDERS", "IN_PACKAGE", "folder", "is_shipped", "package_dir", "relative", "root", "shipped_roots"]
