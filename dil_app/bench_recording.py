"""Recording benchmark: ``python -m dil_app.bench --recording [--seconds S] [--lap FILE]``.

Writes a lap's rows as its MDF4 file (:func:`~dil_app.record.recording.write_lap_mdf`, the
recorder's own writer, format ``dil-lap/2``) and reads it back
(:func:`~dil_app.record.recording.read_lap`), and prints the file size and the CPU time
(``time.process_time``: this process's CPU seconds, not wall time, so a loaded machine
shows less in it) of the write and of the read, each the best of three after a first
round printed apart (asammdf imported before, as the recorder's conversion worker has it). The rows are a
recorded lap's (``--lap FILE``: a lap file of either format, its rows written again) or, by
default, ``S`` seconds (70: a lap of the shipped autocross) of the full model driven with
sweeping steering, throttle, brake and gear changes, with the YTDC ECU in the loop.

Then what each choice of the layout saves (``recording.py``'s module docstring and
``channels.OUTPUT_RATE_DIVISOR`` give the layout): the same rows written step by step from
the first format's layout (every channel float64 at the model rate, transposed deflate) to
``dil-lap/2``. Figures only: the round trip's exactness is a test's job
(tests/record/test_recording.py).
"""

from __future__ import annotations

import math
import tempfile
import time
from pathlib import Path

import numpy as np

from dil_app.record import channels as CH
from dil_app.record.recording import read_lap, sample_index, write_lap_mdf
from dil_app.vehicle import layout as L

LAP_S = 70.0  # [s] an autocross lap of the shipped course (66-75 s in dil study)


def driven_rows(seconds: float, vehicle: str | None = None) -> tuple[np.ndarray, np.ndarray, dict]:
    """``seconds`` of the model driven hard with the YTDC ECU in the loop: (rows, ECU rows, metadata)."""
    from dil_app.config.ecu_calibration import load_ecu
    from dil_app.config.vehicle_file import load_vehicle
    from dil_app.ecu.ecu import EcuConfig
    from dil_app.vehicle.coupling_source import coupling_inputs
    from dil_app.vehicle.pack import Car

    car = Car.from_vehicle(load_vehicle(vehicle))
    ecu = load_ecu(car, EcuConfig(controller="ytdc", seed=0))
    ecu.reset()
    S = car.initial_state(gear=1, x=120.0, y=-40.0, yaw=0.5)
    U = car.inputs(10, mu=1.0)
    blocks = [car.run(S, U[:1], 1)]
    inputs = [U[:1].copy()]
    rows_e = []
    steps = (np.arange(10) + 1) * car.dt
    rng = np.random.default_rng(0)
    for k in range(int(round(seconds * 100))):
        s = k / 100.0
        phase = math.sin(2 * math.pi * s / 9.0)  # 9 s: a straight's acceleration, a corner's braking
        U[:, L.U_THROTTLE] = max(0.0, phase)
        U[:, L.U_BRAKE] = max(0.0, -phase) * 0.6
        U[:, L.U_GEAR] = 1 + min(3, int(blocks[-1][-1, L.O_SPEED] / 7.0))
        U[:, L.U_STEER] = 0.9 * math.sin(2 * math.pi * s / 5.3) + 0.01 * rng.standard_normal()
        t = float(blocks[-1][-1, L.O_TIME])
        U[:, L.U_CC_CMD] = coupling_inputs(ecu, t, blocks[-1], t + steps)
        blocks.append(car.run(S, U, 1))
        inputs.append(U.copy())
        rows_e.append(ecu.signal_row())
    rows = np.hstack([np.vstack(blocks), np.vstack(inputs)])
    return rows, np.vstack(rows_e), {"format": "dil-lap/2", "vehicle": {"dt": float(car.dt)}}


def _timed(fn, repeat: int = 3) -> float:
    """Best CPU seconds of ``repeat`` calls of ``fn`` (after the caller's untimed first one)."""
    best = math.inf
    for _ in range(repeat):
        c0 = time.process_time()
        fn()
        best = min(best, time.process_time() - c0)
    return best


def _layout_file(path: Path, rows: np.ndarray, ecu: np.ndarray | None, *, out32: bool, rates: bool,
                 once: bool, ecu32: bool, compression: int = 2) -> int:
    """Bytes of a file with the lap's rows in a layout between the first format's and dil-lap/2's."""
    from asammdf import MDF, Signal

    n = len(rows)
    t = rows[:, L.O_TIME]
    names = [c[0] for c in CH.output_channels()] + [c[0] for c in CH.input_channels()]
    div = CH.output_rate_divisors()
    first = rows[0]
    groups: dict[int, list] = {}
    seen: set[bytes] = set()
    for i in list(range(L.O_SIZE, len(names))) + list(range(1, L.O_SIZE)):  # inputs first, as the writer
        name = names[i]
        col = rows[:, i]
        is_out = i < L.O_SIZE
        if once:  # constants stored once; an output equal to an input or an output before it too
            key = col.tobytes()
            if np.all(col == first[i]) or (is_out and key in seen):
                continue
            seen.add(key)
        d = div[name] if (rates and is_out) else 1
        idx = sample_index(n, d)
        v = col[idx] - (first[i] if (is_out and out32 and name in CH.RELATIVE_OUTPUTS) else 0.0)
        v = v.astype(np.float32) if (is_out and out32) else v
        groups.setdefault(d, []).append(Signal(v, t[idx], name=name))
    mdf = MDF(version="4.10")
    for d in sorted(groups):
        mdf.append(groups[d], common_timebase=True)
    if ecu is not None:
        es = [Signal(ecu[:, k].astype(np.float32) if ecu32 else ecu[:, k].copy(), ecu[:, 0], name=f"e{k}")
              for k in range(1, ecu.shape[1]) if not (once and np.all(ecu[:, k] == ecu[0, k]))]
        mdf.append(es, common_timebase=True)
    with open(path, "wb") as f:
        mdf.save(f, overwrite=True, compression=compression)
    mdf.close()
    return path.stat().st_size


def run(seconds: float | None = None, vehicle: str | None = None, lap: str | None = None) -> None:
    """Print size, write and read CPU time of a lap file, then what each layout choice saves."""
    import asammdf  # noqa: F401 - its import is not the write's cost

    if lap is not None:
        src = read_lap(lap)
        if src.stored:
            raise SystemExit(f"{lap}: a dil-lap/2 file holds its outputs rounded; give a dil-lap/1 "
                             "file or a journal (lap_NN.partial) for the full rows")
        rows = np.hstack([src.outputs(), src.inputs()])
        ecu = src.ecu_rows()
        meta = {k: v for k, v in src.meta.items() if k not in ("storage", "lap")}
        what = f"{lap}: {len(rows) / 1000:.1f} s"
    else:
        seconds = LAP_S if seconds is None else seconds
        rows, ecu, meta = driven_rows(seconds, vehicle)
        what = f"{seconds:.0f} s driven (YTDC in the loop)"
    n_s = len(rows) / 1000.0
    k = LAP_S / n_s
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "bench.mf4"
        c0 = time.process_time()
        write_lap_mdf(path, meta, {"number": 1}, rows, ecu)
        first_write = time.process_time() - c0
        c0 = time.process_time()
        read_lap(path)
        first_read = time.process_time() - c0
        c_write = _timed(lambda: write_lap_mdf(path, meta, {"number": 1}, rows, ecu))
        c_read = _timed(lambda: read_lap(path))
        size = path.stat().st_size
        print(f"{what}, {rows.shape[1]} channels at 1 kHz + {0 if ecu is None else ecu.shape[1]} ECU "
              f"signals at 100 Hz: dil-lap/2 file {size / 1e6:.2f} MB, write {c_write:.3f} CPU-s, "
              f"read {c_read:.3f} CPU-s (best of 3; the first of each, with asammdf's warm-up: "
              f"{first_write:.2f} / {first_read:.2f} CPU-s)")
        print(f"per {LAP_S:.0f} s lap (scaled): {size * k / 1e6:.2f} MB, write {c_write * k:.3f} CPU-s, "
              f"read {c_read * k:.3f} CPU-s")
        steps = [
            ("dil-lap/1 layout: every channel float64 at 1 kHz, no compression",
             dict(out32=False, rates=False, once=False, ecu32=False, compression=0)),
            ("... deflate without transposition",
             dict(out32=False, rates=False, once=False, ecu32=False, compression=1)),
            ("... transposed deflate (the dil-lap/1 file)", dict(out32=False, rates=False, once=False, ecu32=False)),
            ("+ outputs float32 (x, y from the lap's first position)",
             dict(out32=True, rates=False, once=False, ecu32=False)),
            ("+ outputs at their rates (1 kHz / 200 Hz / 100 Hz)",
             dict(out32=True, rates=True, once=False, ecu32=False)),
            ("+ constants and duplicates stored once", dict(out32=True, rates=True, once=True, ecu32=False)),
            ("+ ECU signals float32 (= dil-lap/2 but its metadata)", dict(out32=True, rates=True, once=True,
                                                                          ecu32=True)),
        ]
        print(f"what each choice saves, per {LAP_S:.0f} s lap (scaled):")
        prev = None
        for label, kw in steps:
            b = _layout_file(Path(tmp) / "step.mf4", rows, ecu, **kw) * k
            saved = f"  (-{(prev - b) / 1e6:.2f} MB)" if prev is not None else ""
            print(f"  {b / 1e6:7.2f} MB  {label}{saved}")
            prev = b
        print(f"  {size * k / 1e6:7.2f} MB  dil-lap/2 as written (with its metadata, units and comments)")
