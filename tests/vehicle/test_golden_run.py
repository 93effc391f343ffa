"""Bit-for-bit pin of the compiled model: a short, busy run of each shipped car against
checked-in outputs (``tests/data/golden_run.npz``).

Each car starts rolling at 12 m/s in 2nd and gets 2 s of everything at once: steering past the
limit and back, throttle, a brake pulse that locks wheels, a clutch dip, an upshift (flat-shift
cut), a swinging Haldex command and a different road friction under each tire. Every 20th output
row (50 Hz) and the final state must equal the stored arrays exactly (``np.array_equal``): a
refactoring of the model may not move a single bit.

The arrays belong to the machine's floating point (numba/LLVM version, libm): after a deliberate
physics change, or a toolchain upgrade that moves the last bits, regenerate them with
``python tests/vehicle/test_golden_run.py --write`` and say why in the commit.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

from dil_app.config.vehicle_file import load_vehicle
from dil_app.vehicle import layout as L
from dil_app.vehicle.pack import Car

DATA = Path(__file__).resolve().parents[1] / "data" / "golden_run.npz"
VEHICLES = ("fs_racecar", "fs_racecar_passive", "fs_racecar_rwd")
SECONDS = 2.0
EVERY = 20


def golden_inputs(car: Car) -> np.ndarray:
    """The 2 s input rows: a deterministic mix of every driver input and the road friction."""
    n = round(SECONDS / car.dt)
    t = np.arange(n) * car.dt
    U = car.inputs(n)
    U[:, L.U_STEER] = 2.5 * np.sin(2.0 * np.pi * 0.9 * t)  # past the steering stop at its peaks
    U[:, L.U_THROTTLE] = np.clip(1.2 * np.sin(2.0 * np.pi * 0.6 * t) + 0.4, -0.1, 1.1)
    U[:, L.U_BRAKE] = np.where((t > 0.9) & (t < 1.25), 1.0, 0.0)  # locks the wheels
    U[:, L.U_CLUTCH] = np.where((t > 0.4) & (t < 0.55), 0.8, 0.0)
    U[:, L.U_GEAR] = np.where(t < 0.3, 2, 3)  # an upshift with its ignition cut
    U[:, L.U_CC_CMD] = 2500.0 + 2500.0 * np.sin(2.0 * np.pi * 1.7 * t)
    U[:, L.U_MU:L.U_MU + 4] = (0.8, 0.7, 0.75, 0.8)
    return U


def golden_run(vehicle: str) -> tuple[np.ndarray, np.ndarray]:
    """(outputs every EVERY-th step, final state) of the golden run of ``vehicle``."""
    car = Car.from_vehicle(load_vehicle(vehicle))
    S = car.initial_state(speed=12.0, gear=2)
    O = car.run(S, golden_inputs(car), every=EVERY)
    return O, S


@pytest.mark.parametrize("vehicle", VEHICLES)
def test_golden_run_is_bit_for_bit(vehicle):
    ref = np.load(DATA)
    O, S = golden_run(vehicle)
    O_ref, S_ref = ref[f"{vehicle}_O"], ref[f"{vehicle}_S"]
    assert O.shape == O_ref.shape and S.shape == S_ref.shape
    if not np.array_equal(O, O_ref):
        row, col = np.argwhere(O != O_ref)[0]
        name = L.OUTPUTS.names()[col]
        pytest.fail(f"{vehicle}: output {name} first differs at row {row}: {O[row, col]!r} "
                    f"vs stored {O_ref[row, col]!r} ({int((O != O_ref).sum())} values differ)")
    if not np.array_equal(S, S_ref):
        k = int(np.argwhere(S != S_ref)[0, 0])
        pytest.fail(f"{vehicle}: final state {L.STATE.names()[k]} {S[k]!r} vs stored {S_ref[k]!r}")


def test_golden_run_exercises_the_model():
    """The run is not a quiet one: it slides, locks a wheel, shifts and passes coupling torque."""
    ref = np.load(DATA)
    O = ref["fs_racecar_O"]
    assert np.abs(O[:, L.O_KAPPA:L.O_KAPPA + 4]).max() > 0.5  # a locked or spinning wheel
    assert np.abs(O[:, L.O_ALPHA:L.O_ALPHA + 4]).max() > 0.05
    assert set(np.unique(O[:, L.O_GEAR])) >= {0.0, 2.0, 3.0}
    assert np.abs(O[:, L.O_CPL_TORQUE]).max() > 10.0
    assert np.abs(ref["fs_racecar_passive_O"][:, L.O_CPL_TORQUE]).max() > 1.0


def _write() -> None:
    DATA.parent.mkdir(parents=True, exist_ok=True)
    arrays = {}
    for v in VEHICLES:
        arrays[f"{v}_O"], arrays[f"{v}_S"] = golden_run(v)
    np.savez_compressed(DATA, **arrays)
    print(f"wrote {DATA} ({DATA.stat().st_size} bytes)")


if __name__ == "__main__":
    if sys.argv[1:] != ["--write"]:
        raise SystemExit("usage: python tests/vehicle/test_golden_run.py --write")
    _write()
