"""Where a run's inputs came from: a file's path and the hash of what it held.

The recorder stores it for the course, the inputs script and the maneuver file; the ECU's
calibration (:func:`dil_app.config.ecu_calibration.load_ecu_calibration`) for its files
(the controllers, sensors and faults files, the slip network), taken when they are read and
given by :meth:`~dil_app.vehicle.coupling_source.CouplingSource.describe`, so that a replay
can tell whether they changed since.
"""

from __future__ import annotations

import hashlib
from pathlib import Path


def file_info(path: str | Path | None) -> dict | None:
    """``{"path", "sha256"}`` of a file (sha256 None when it cannot be read); None for no path.

    Args:
        path: The file.

    Returns:
        Its path (as given) and the SHA-256 of its bytes, or None when ``path`` is None.
    """
    if path is None:
        return None
    p = Path(path)
    try:
        digest = hashlib.sha256(p.read_bytes()).hexdigest()
    except OSError:
        digest = None
    return {"path": str(p), "sha256": digest}


__all__ = ["file_info"]
