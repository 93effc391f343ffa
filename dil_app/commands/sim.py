"""``dil sim``: the model headless from a scripted input file, written as a CSV time series."""

from __future__ import annotations

import argparse
import time
from pathlib import Path

from dil_app import shipped
from dil_app.commands.options import add_record_options, add_vehicle_option, record_folder
from dil_app.commands.outputs import add_force_option, check_output, vehicle_inputs
from dil_app.commands.recorded_run import RecordedRun
from dil_app.commands.stopping import StopOnSignal

DEFAULT_INPUTS = shipped.folder("tracks/inputs") / "demo.yaml"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """The options of ``dil sim``."""
    add_vehicle_option(parser)
    parser.add_argument("--inputs", default=str(DEFAULT_INPUTS),
                        help="scripted driver inputs YAML (default: the demo)")
    parser.add_argument("--out", default="runs/sim.csv",
                        help="CSV output file (default: runs/sim.csv; an existing one needs --force)")
    add_force_option(parser)
    add_record_options(parser)


def run(args: argparse.Namespace) -> int:
    """Run the model headless from a scripted input file and write a CSV time series."""
    from dil_app.config.inputs_file import load_inputs
    from dil_app.config.vehicle_file import load_vehicle
    from dil_app.runtime.headless import sim_metadata, simulate_script
    from dil_app.vehicle.pack import Car

    vehicle = load_vehicle(args.vehicle)  # validated before anything runs
    script = load_inputs(args.inputs)
    check_output(args.out, inputs=(*vehicle_inputs(vehicle), args.inputs), force=args.force)
    car = Car.from_vehicle(vehicle)
    folder = record_folder(args, "sim", car, name=Path(args.inputs).stem)
    # a signal ends the run after the current second of it: the rows so far stay in the CSV
    # (and in the recording, lap 1 "interrupted"); one line and exit 128 + signum at the end
    with StopOnSignal("sim", where=args.out) as stop:
        with RecordedRun(folder, lambda: sim_metadata(car, args.inputs)) as rec:
            t0 = time.perf_counter()
            summary = simulate_script(car, script, args.out, str(args.inputs), recorder=rec, stop=stop)
        stop.at = f"at t = {summary.sim_time:.1f} s"
        stop.kept = f"{summary.rows} rows kept" + (f" (recording in {rec.folder})" if rec is not None else "")
        return _report(args, vehicle, script, summary, rec, time.perf_counter() - t0)


def _report(args, vehicle, script, summary, rec, wall: float) -> int:
    """What the run was, wrote and did."""
    import numpy as np

    from dil_app.record.csv_writer import read_csv

    names, data = read_csv(args.out)
    col = {n: i for i, n in enumerate(names)}
    xy = data[:, [col["x"], col["y"]]]
    dist = float(np.hypot(*np.diff(xy, axis=0).T).sum()) if len(xy) > 1 else 0.0
    print(f"vehicle {vehicle.params.name} ({vehicle.path})")
    print(f"inputs  {args.inputs}: {script.description or 'scripted run'}")
    print(f"simulated {summary.sim_time:.2f} s ({summary.steps} steps) in {wall:.2f} s wall "
          f"incl. compilation; {summary.rows} rows -> {summary.out}")
    print(f"distance {dist:.1f} m, top speed {data[:, col['speed']].max() * 3.6:.1f} km/h, "
          f"peak |ay| {abs(data[:, col['ay']]).max() / 9.81:.2f} g, "
          f"peak braking {-data[:, col['ax']].min() / 9.81:.2f} g")
    if rec is not None:
        print(f"recorded (MDF4) -> {rec.folder}/")
    return 0
