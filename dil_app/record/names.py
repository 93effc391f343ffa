"""Names that become paths: one sanitiser, and the check that a run folder stays under its root.

A maneuver's ``name:``, a course's name or a vehicle file's stem end up in a run folder's
name (:func:`dil_app.record.recorder.run_folder`); a name from a data file must never put
the folder elsewhere (``name: x/../../..``), hide it (a leading dot) or make an unwieldy path.
"""

from __future__ import annotations

import re
from pathlib import Path

from dil_app.record.recording import RecordingError

MAX_NAME = 64  # [characters] a name part's longest form (a run folder joins four of them)
_UNSAFE = re.compile(r"[^A-Za-z0-9._-]+")


def safe_name(text: object, default: str = "run", limit: int = MAX_NAME) -> str:
    """``text`` as one safe path component: ``[A-Za-z0-9._-]`` only, no leading dot, never ``..``.

    Every run of other characters (slashes, backslashes, spaces, ...) becomes one ``_``; runs of dots
    become one dot; leading dots and ``_`` and trailing ``_`` go; at most ``limit`` characters.

    Args:
        text: The name (from a file, a course, a vehicle, the command line).
        default: What an empty result becomes.
        limit: The longest result [characters].

    Returns:
        The safe name (``default`` when nothing is left).
    """
    s = _UNSAFE.sub("_", str(text))
    s = re.sub(r"\.{2,}", ".", s)
    s = s.lstrip("._").rstrip("_")[:limit].rstrip("_")
    return s or default


def inside(root: str | Path, path: str | Path) -> Path:
    """``path`` if it resolves to a place under ``root``; else a one-line RecordingError.

    Args:
        root: The folder the user chose (``--record``).
        path: A folder to be created in it.

    Returns:
        ``path`` unchanged.

    Raises:
        RecordingError: ``path`` resolves outside ``root``.
    """
    r, p = Path(root).resolve(), Path(path).resolve()
    if r not in p.parents:
        raise RecordingError(path, f"resolves outside the recording folder {root} (not written)")
    return Path(path)


__all__ = ["MAX_NAME", "inside", "safe_name"]
