"""``dil train-data``: the slip-angle-velocity network's training data (thesis 3.6.6.2), collected."""

from __future__ import annotations

import argparse
import time
from pathlib import Path

from dil_app.commands.options import add_vehicle_option, controller_option
from dil_app.commands.outputs import add_force_option, check_output, vehicle_inputs
from dil_app.commands.train import TRAINING_RUNS
from dil_app.errors import DilError


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """The options of ``dil train-data``."""
    add_vehicle_option(parser)
    parser.add_argument("--controller", default="ytdc", type=controller_option,
                        help="AWD controller in the loop while collecting "
                             "(default ytdc: it completes all six maneuvers)")
    parser.add_argument("--seed", type=int, default=0,
                        help="sensor-noise seed of the first run (run i: seed + i; default 0)")
    parser.add_argument("--laps", nargs="+", default=None, metavar="CSV",
                        help="recorded autopilot lap CSV files with ECU columns, added as more runs")
    parser.add_argument("--laps-only", action="store_true",
                        help="only the --laps files, no maneuvers (a held-out set for dil net-study)")
    parser.add_argument("--out", default=None,
                        help=f"output .npz (default {TRAINING_RUNS}/<vehicle>_slip_data.npz; an existing one needs "
                             "--force)")
    parser.add_argument("--ship", action="store_true",
                        help="write the shipped data set vehicles/training/<vehicle>_slip_data.npz instead "
                             "(with --force: it exists)")
    add_force_option(parser)


def run(args: argparse.Namespace) -> int:
    """Collect the slip-angle-velocity network's training data (thesis 3.6.6.2) into an .npz."""
    from dil_app.config.vehicle_file import VEHICLES_DIR, load_vehicle
    from dil_app.training.dataset import describe, make_training_data, save_dataset

    vehicle = load_vehicle(args.vehicle)
    stem = Path(vehicle.path).stem
    if args.ship and args.out:
        raise DilError("--ship writes the shipped data set; give --ship or --out, not both")
    name = f"{stem}_slip_data.npz"
    out = Path(args.out) if args.out else (VEHICLES_DIR / "training" if args.ship else TRAINING_RUNS) / name
    check_output(out, inputs=(*vehicle_inputs(vehicle), *(args.laps or ())), force=args.force, ship=args.ship)
    command = " ".join(["dil train-data", f"--vehicle {args.vehicle or 'fs_racecar'}",
                        f"--controller {args.controller}", f"--seed {args.seed}",
                        *([f"--laps {' '.join(args.laps)}"] if args.laps else []),
                        *([f"--out {args.out}"] if args.out else []), *(["--ship"] if args.ship else [])])
    print(f"train-data: {vehicle.params.name} ({vehicle.path}), ECU controller {args.controller}, "
          f"seed {args.seed}" + (f", {len(args.laps)} lap files" if args.laps else ""), flush=True)
    t0 = time.perf_counter()

    def progress(name: str, n: int) -> None:
        print(f"  {name}: {n} samples [{time.perf_counter() - t0:5.1f} s]", flush=True)

    if args.laps_only:  # a held-out set: recorded laps only, no maneuvers
        from dil_app.training.dataset import dataset_from_laps

        if not args.laps:
            raise DilError("--laps-only needs --laps FILE...")
        ds = dataset_from_laps(args.laps)
    else:
        ds = make_training_data(vehicle, controller=args.controller, seed=args.seed,
                                laps=tuple(args.laps or ()), command=command, progress=progress)
    save_dataset(ds, out)
    wall = time.perf_counter() - t0
    print("\n".join(describe(ds)))
    print(f"{len(ds)} samples -> {out} ({out.stat().st_size / 1024:.0f} kB) in {wall:.1f} s wall")
    return 0
