"""Recording benchmark: ``python -m dil_app.bench --recording [--seconds S]``.

Writes ``S`` seconds (default 10) of the full model's 1 kHz outputs and inputs as a lap's MDF4
file (:func:`~dil_app.record.recording.write_lap_mdf`, the recorder's own writer) and reads it
back (:func:`~dil_app.record.recording.read_lap`), and prints the file size, the CPU time of
the write and of the read, and the same figures scaled to a 70 s autocross lap (the length of
a lap of the shipped course). Figures only: the round trip's exactness is a test's job.
"""

from __future__ import annotations

import tempfile
import time
from pathlib import Path

import numpy as np

from dil_app.config.vehicle_file import load_vehicle
from dil_app.record.recording import read_lap, write_lap_mdf
from dil_app.vehicle import layout as L
from dil_app.vehicle.pack import Car

LAP_S = 70.0  # [s] an autocross lap of the shipped course (66-75 s in dil study)


def run(seconds: float = 10.0, vehicle: str | None = None) -> None:
    """Print size, write and read CPU time of ``seconds`` of 1 kHz rows, and per 70 s lap."""
    car = Car.from_vehicle(load_vehicle(vehicle))
    n = int(round(seconds / car.dt))
    S = car.initial_state(gear=1)
    U = car.inputs(n)
    U[:, L.U_THROTTLE] = 0.6
    U[:, L.U_GEAR] = 1
    U[:, L.U_STEER] = 0.5 * np.sin(np.arange(n) / 700)
    O = car.run(S, U, 1)
    rows = np.hstack([O, U])
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "bench.mf4"
        c0 = time.process_time()
        write_lap_mdf(path, {"format": "dil-lap/1"}, {"number": 1}, rows, None)
        c_write = time.process_time() - c0
        size = path.stat().st_size
        c0 = time.process_time()
        back = read_lap(path).outputs()
        c_read = time.process_time() - c0
    assert back.shape == O.shape
    k = LAP_S / seconds
    print(f"{seconds:.0f} s at 1 kHz, {rows.shape[1]} channels: {size / 1e6:.2f} MB, "
          f"write {c_write:.2f} CPU-s, read {c_read:.2f} CPU-s")
    print(f"per {LAP_S:.0f} s lap (scaled): {size * k / 1e6:.1f} MB, write {c_write * k:.2f} CPU-s, "
          f"read {c_read * k:.2f} CPU-s")
