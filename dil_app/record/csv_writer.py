"""Time-series CSV output: one header row ``name [unit]``, one row per recorded sample.

Rows are appended and flushed block by block, so a run that stops (diverges, is
interrupted) keeps everything recorded until then.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from dil_app.errors import ConfigError
from dil_app.vehicle.layout import output_columns


class CsvWriter:
    """Append blocks of model output rows (``layout.OUTPUTS`` order) to a CSV file."""

    def __init__(self, path: str | Path, extra_columns: list[tuple[str, str]] | None = None):
        self.path = Path(path)
        try:
            self.path.parent.mkdir(parents=True, exist_ok=True)
            self._f = open(self.path, "w", encoding="utf-8", newline="")  # noqa: SIM115 - closed in close()
        except OSError as e:
            raise ConfigError(str(path), None, f"cannot write output: {e.strerror}") from None
        cols = output_columns() + list(extra_columns or [])
        header = ",".join(f"{name} [{unit}]" if unit else name for name, unit in cols)
        self._f.write(header + "\n")
        self.rows = 0

    def write(self, block: np.ndarray) -> None:
        """Append the rows of ``block`` and flush them to the file.

        Raises:
            ConfigError: The write failed (disk full, I/O error): the file keeps the rows before.
        """
        if len(block):
            try:
                np.savetxt(self._f, block, delimiter=",", fmt="%.9g")
                self._f.flush()
            except OSError as e:
                raise self._cannot(e) from None
            self.rows += len(block)

    def close(self) -> None:
        """Close the file (a failed last write is a :class:`ConfigError` too)."""
        try:
            self._f.close()
        except OSError as e:
            raise self._cannot(e) from None

    def _cannot(self, e: OSError) -> ConfigError:
        return ConfigError(str(self.path), None, f"cannot write output: {e.strerror or e}")

    def __enter__(self) -> CsvWriter:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def read_csv(path: str | Path) -> tuple[list[str], np.ndarray]:
    """Column names (without units) and data of a file written by :class:`CsvWriter`."""
    path = Path(path)
    with open(path, encoding="utf-8") as f:
        header = f.readline().strip().split(",")
    names = [h.split(" [")[0] for h in header]
    data = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
    return names, data
