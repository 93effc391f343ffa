"""Speed benchmark: ``python -m dil_app.bench [--vehicle FILE] [--inputs FILE] [--repeat N]``.

Prints the real-time factor of a headless run of the full model at its full
rate (1 kHz) on one core: simulated seconds per wall-clock second over 60 s of
demanding driving (launches, shifts, limit cornering that slides, hard braking),
with start-up and JIT compilation reported separately. The last line reads
``real-time factor: NNNx`` (the best of ``--repeat`` runs, as timing noise only
ever slows a run down). ``--session [--laps N]``: the session benchmark instead (physics
alone against sessions without and with the ECU, and where a tick goes; ``bench_session``).
``--recording [--seconds S] [--lap FILE]``: the recording benchmark instead (a lap file's size, write and
read CPU time; ``bench_recording``).
``--can``: the ECU's CAN link instead, microseconds per 10 ms tick of its traffic (2 IMU
frames, command, feedback) on the in-process fast path, python-can's virtual bus, and the
virtual bus logging to ``.blf``.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np

from dil_app import shipped
from dil_app.config.inputs_file import load_inputs
from dil_app.config.vehicle_file import load_vehicle
from dil_app.vehicle import layout as L
from dil_app.vehicle.pack import Car

BENCH_INPUTS = shipped.folder("tracks/inputs") / "bench_60s.yaml"


def bench_can() -> None:
    """Print microseconds per ECU tick for the CAN link's fast path and its virtual-bus path."""
    import tempfile

    from dil_app.config.can_file import load_can_codecs
    from dil_app.ecu.can_link import CanConfig, CanLink, bench_tick

    codecs = load_can_codecs()
    rows = [("fast path (in-process mailboxes, compiled codecs)", CanConfig(), 20000)]
    rows.append(("virtual bus (python-can, 2 bus objects)", CanConfig(fast=False), 5000))
    tmp = tempfile.TemporaryDirectory()
    rows.append(("virtual bus + .blf logging", CanConfig(log_file=str(Path(tmp.name) / "bench.blf")), 5000))
    for label, cfg, n in rows:
        with CanLink(cfg, codecs) as link:
            bench_tick(link, 200)  # warm up
            us = min(bench_tick(link, n) for _ in range(3))
        print(f"{label:55s} {us:8.2f} us/tick  (2 IMU frames + command + feedback)")
    tmp.cleanup()


def main(argv: list[str] | None = None) -> int:
    """Run the benchmark the options choose (``python -m dil_app.bench``); return the exit status."""
    ap = argparse.ArgumentParser(prog="python -m dil_app.bench", description=__doc__.splitlines()[0])
    ap.add_argument("--vehicle", default=None, help="vehicle file (default: the shipped AWD car)")
    ap.add_argument("--inputs", default=str(BENCH_INPUTS), help="input script (default: 60 s bench drive)")
    ap.add_argument("--repeat", type=int, default=3, help="timed runs; the best is reported")
    ap.add_argument("--session", action="store_true",
                    help="instead: what a learning session costs beside its physics (dil_app/bench_session.py)")
    ap.add_argument("--laps", type=int, default=5, help="with --session: learning laps a session (default 5)")
    ap.add_argument("--recording", action="store_true",
                    help="instead: size, write and read time of a lap's MDF4 file (dil_app/bench_recording.py)")
    ap.add_argument("--seconds", type=float, default=None, help="with --recording: seconds of 1 kHz rows (70)")
    ap.add_argument("--lap", default=None, metavar="FILE",
                    help="with --recording: a recorded lap's rows instead (a dil-lap/1 file or a journal)")
    ap.add_argument("--can", action="store_true",
                    help="instead: microseconds per 10 ms tick of the ECU's CAN link (fast path, virtual bus)")
    args = ap.parse_args(argv)
    if args.recording:
        from dil_app.bench_recording import run as run_recording

        run_recording(seconds=None if args.seconds is None else max(0.1, args.seconds), vehicle=args.vehicle,
                      lap=args.lap)
        return 0
    if args.can:
        bench_can()
        return 0
    if args.session:
        from dil_app.bench_session import run

        run(laps=max(1, args.laps), repeat=max(1, args.repeat), vehicle=args.vehicle)
        return 0

    t0 = time.perf_counter()
    car = Car.from_vehicle(load_vehicle(args.vehicle))
    script = load_inputs(args.inputs)
    U = script.to_inputs(car.dt, int(car.P[L.P_NGEARS]), args.inputs)
    t_load = time.perf_counter() - t0
    t0 = time.perf_counter()
    car.run(car.initial_state(gear=script.start.gear), U[:10])  # compiles, or loads the cache
    t_jit = time.perf_counter() - t0
    print(f"vehicle: {car.vehicle.params.name}  inputs: {args.inputs}")
    print(f"start-up (load files, pack params): {t_load:.3f} s")
    print(f"JIT compile or cache load: {t_jit:.3f} s")
    sim_s = len(U) * car.dt
    best = float("inf")
    for k in range(max(1, args.repeat)):
        S = car.initial_state(speed=script.start.speed, gear=script.start.gear)
        t0 = time.perf_counter()
        out = car.run(S, U, every=10)  # outputs at 100 Hz, as a recorder would take them
        wall = time.perf_counter() - t0
        best = min(best, wall)
        print(f"run {k + 1}: {sim_s:.0f} s simulated in {wall:.3f} s wall "
              f"({wall / len(U) * 1e6:.2f} us/step, {sim_s / wall:.0f}x)")
    peak_ay = float(np.abs(out[:, L.O_AY]).max()) / 9.81
    peak_ax = float(out[:, L.O_AX].max()) / 9.81
    min_ax = float(out[:, L.O_AX].min()) / 9.81
    print(f"drive covered: {np.hypot(*np.diff(out[:, [L.O_X, L.O_Y]], axis=0).T).sum():.0f} m, "
          f"peak |ay| {peak_ay:.2f} g, peak ax {peak_ax:.2f} g, peak braking {min_ax:.2f} g, "
          f"top speed {out[:, L.O_SPEED].max() * 3.6:.0f} km/h")
    print(f"real-time factor: {sim_s / best:.0f}x")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
