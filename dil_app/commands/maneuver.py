"""``dil maneuver``: one scripted maneuver (thesis 4.3), its figures and, if asked, the car's balance."""

from __future__ import annotations

import argparse
import math

from dil_app.commands.options import (
    add_ecu_options,
    add_record_options,
    add_vehicle_option,
    default_coupling_source,
    record_folder,
)
from dil_app.commands.outputs import add_force_option, check_output, vehicle_inputs
from dil_app.commands.recorded_run import RecordedRun
from dil_app.commands.stopping import StopOnSignal
from dil_app.errors import DilError


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """The arguments of ``dil maneuver``."""
    parser.add_argument("maneuver", help="maneuver file or shipped name, e.g. corner_exit_left")
    add_vehicle_option(parser)
    parser.add_argument("--coupling", type=float, default=None,
                        help="fixed Haldex command [MBengt] instead of a controller (default: none; with neither "
                             "this nor --controller the Haldex car drives with the shipped controller, ytdc, "
                             "as dil drive and dil autopilot)")
    parser.add_argument("--out", default=None,
                        help="write the run's 100 Hz time series (and ECU signals) to this CSV "
                             "(an existing one needs --force)")
    add_force_option(parser)
    parser.add_argument("--balance", nargs="?", const="peak", default=None, metavar="T0:T1",
                        help="print the car's balance: each wheel's load, forces, grip used and slip, and the yaw "
                             "moments by source, over T0:T1 [s] (default: where |ay| is within 10 %% of its peak)")
    add_record_options(parser)
    add_ecu_options(parser)


def _balance_window(text: str | None) -> tuple[float | None, float | None] | None:
    """``--balance``: None (not asked), (None, None) for the samples near peak |ay|, or (t0, t1)."""
    if text is None:
        return None
    if text == "peak":
        return None, None
    try:
        a, b = (float(v) for v in text.split(":"))
    except ValueError:
        raise DilError(f"--balance: expected T0:T1 in seconds, e.g. 2:4, got {text!r}") from None
    if not (math.isfinite(a) and math.isfinite(b) and 0.0 <= a < b):
        raise DilError(f"--balance: need 0 <= T0 < T1, got {text!r}")
    return a, b


def run(args: argparse.Namespace) -> int:
    """Run one scripted maneuver (thesis 4.3) and print its figures."""
    from dil_app.config.maneuver_file import load_maneuver
    from dil_app.config.vehicle_file import load_vehicle
    from dil_app.vehicle.pack import Car

    window = _balance_window(args.balance)
    vehicle = load_vehicle(args.vehicle)
    maneuver = load_maneuver(args.maneuver)
    if args.out:
        check_output(args.out, inputs=(*vehicle_inputs(vehicle), args.maneuver, args.net, args.can), force=args.force)
    car = Car.from_vehicle(vehicle)
    folder = record_folder(args, "maneuver", car, name=maneuver.name)
    source, what = default_coupling_source(args, car, folder)  # neither named: the car's default (as dil drive)
    print(f"maneuver {maneuver.name}: {what}", flush=True)
    try:
        return _run(args, car, maneuver, source, folder, window)
    finally:
        source.close()


def _run(args, car, maneuver, source, folder, window) -> int:
    """The run inside the signal handlers, its figures (and the external ECU's)."""
    from dil_app.driver.maneuver_driver import run_maneuver
    from dil_app.runtime.headless import maneuver_metadata

    # a maneuver is seconds of simulation, well under a second of wall time: a signal lets it
    # finish, its figures print and its recording closes, then one line and exit 128 + signum
    with StopOnSignal(f"maneuver {maneuver.name}", where=folder or args.out) as stop:
        stop.at = "after the run"
        with RecordedRun(folder, lambda: maneuver_metadata(car, maneuver, source), source=source) as rec:
            result = run_maneuver(car, maneuver, source, recorder=rec)
        status = _report(args, car, result, rec, window)
        if hasattr(source, "summary_line"):  # the external ECU's latency, watchdog and bus load
            print(source.summary_line())
        return status


def _report(args, car, result, rec, window) -> int:
    """The maneuver's figures (and balance), the recording, the CSV."""
    import numpy as np

    from dil_app.driver.maneuver_driver import format_result
    from dil_app.record.csv_writer import CsvWriter

    print(format_result(result))
    if window is not None:
        from dil_app.analysis.balance import balance, format_balance
        from dil_app.vehicle import layout as L

        P = car.P
        try:
            b = balance(result.rows, P[L.P_HPX:L.P_HPX + 4], P[L.P_HPY:L.P_HPY + 4], float(P[L.P_I + 8]), *window)
        except ValueError as e:
            raise DilError(f"--balance: {e} (the run is {result.rows[-1, L.O_TIME]:.2f} s long)") from None
        print(format_balance(b))
    if rec is not None:
        print(f"recorded (MDF4) -> {rec.folder}/")
    if args.out:
        extra, data = None, result.rows
        if result.ecu is not None:
            from dil_app.ecu.ecu import ecu_columns

            extra, data = ecu_columns(), np.hstack([result.rows, result.ecu])
        with CsvWriter(args.out, extra) as w:
            w.write(data)
        print(f"{len(data)} rows -> {args.out}")
    return 0
