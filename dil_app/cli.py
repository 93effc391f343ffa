"""The ``dil`` command: one function per subcommand; user errors become one line and exit 2."""

from __future__ import annotations

import argparse
import math
import sys
import time
from collections.abc import Callable
from pathlib import Path

from dil_app import __version__
from dil_app.errors import DilError

ROOT = Path(__file__).resolve().parents[1]
DEFAULT_INPUTS = ROOT / "tracks" / "inputs" / "demo.yaml"
SHIPPED_VEHICLES = ("fs_racecar", "fs_racecar_passive", "fs_racecar_rwd")


def cmd_sim(args: argparse.Namespace) -> int:
    """Run the model headless from a scripted input file and write a CSV time series."""
    import numpy as np

    from dil_app.config.inputs_file import load_inputs
    from dil_app.config.vehicle_file import load_vehicle
    from dil_app.record.csv_writer import read_csv
    from dil_app.runtime.headless import simulate_script
    from dil_app.vehicle.pack import Car

    from dil_app.record.wiring import open_recorder
    from dil_app.runtime.headless import sim_metadata

    vehicle = load_vehicle(args.vehicle)  # validated before anything runs
    script = load_inputs(args.inputs)
    car = Car.from_vehicle(vehicle)
    rec = open_recorder(args, sim_metadata(car, args.inputs), "sim", car, name=Path(args.inputs).stem)
    t0 = time.perf_counter()
    try:
        summary = simulate_script(car, script, args.out, str(args.inputs), recorder=rec)
    finally:
        if rec is not None:
            rec.close()
    wall = time.perf_counter() - t0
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
        print(f"recorded (MDF4, 1 kHz) -> {rec.folder}/")
    return 0


def cmd_check(args: argparse.Namespace) -> int:
    """Validate vehicle files and print their derived mass properties."""
    from dil_app.config.vehicle_file import load_vehicle
    from dil_app.vehicle import layout as L
    from dil_app.vehicle.pack import Car, sprung_body

    for name in args.vehicles or SHIPPED_VEHICLES:
        v = load_vehicle(name)
        car = Car.from_vehicle(v)
        ms, cg, inertia = sprung_body(v.params)
        P = car.P
        fz = [P[L.P_F0 + i] + P[L.P_MU + i] * P[L.P_G] for i in range(4)]
        tot = sum(fz)
        print(f"{v.path}: ok - {v.params.name}")
        print(f"  total {tot / P[L.P_G]:.1f} kg, sprung {ms:.1f} kg at x {cg[0]:.3f} y {cg[1]:+.4f} "
              f"z {cg[2]:.3f} m; front {100 * (fz[0] + fz[1]) / tot:.1f} %, left {100 * (fz[0] + fz[2]) / tot:.1f} %")
        print(f"  coupling {v.params.coupling.type}; tire {v.tire.path}; sha256 {v.sha256[:16]}")
    return 0


def cmd_events(args: argparse.Namespace) -> int:
    """FSAE sanity events: 75 m acceleration and skidpad for each shipped car."""
    from dil_app.config.vehicle_file import load_vehicle
    from dil_app.runtime.events import acceleration, skidpad
    from dil_app.vehicle.pack import Car

    cars = [Car.from_vehicle(load_vehicle(n)) for n in (args.vehicles or SHIPPED_VEHICLES)]
    print(f"FSAE events on the {args.mu} road, Haldex command {args.coupling:.0f} MBengt "
          "(published 75 m winners 3.7-4.0 s; skidpad without aero 1.2-1.6 g)")
    print(f"{'vehicle':34s} {'75 m [s]':>9s} {'trap [km/h]':>11s} {'skidpad [g]':>11s} "
          f"{'lap [s]':>8s} {'steer [deg]':>11s} {'beta [deg]':>10s}  skidpad limit")
    for car in cars:
        a = acceleration(car, coupling_command=args.coupling, mu=args.mu)
        k = skidpad(car, coupling_command=args.coupling, mu=args.mu)
        acc = f"{a.time_s:9.3f}" if a.finished else f"{'DNF':>9s}"
        print(f"{car.vehicle.params.name:34s} {acc} {a.trap_speed_kmh:11.1f} {k.lateral_g:11.3f} "
              f"{k.lap_time_s:8.3f} {k.steer_wheel_deg:11.1f} {k.beta_deg:10.2f}  {k.reason}")
    return 0


def _coupling_source(args: argparse.Namespace, car, folder: Path | None = None):
    """A fixed command, or the ECU in the loop when ``--controller`` names one.

    ``--can-log`` without a file logs the CAN traffic as ``can.blf`` in the run's recording
    ``folder`` (beside the laps).
    """
    from dil_app.runtime.coupling_source import FixedCoupling

    if not getattr(args, "controller", None):
        return FixedCoupling(args.coupling), f"Haldex command {args.coupling:.0f} MBengt"
    from dil_app.ecu.can_link import CanConfig
    from dil_app.ecu.ecu import Ecu, EcuConfig

    can = None
    if args.can_log == "beside":
        if folder is None:
            raise DilError("--can-log without a file logs beside the recording: drop --no-record or name a file")
        from dil_app.record.recorder import can_log_path

        folder.mkdir(parents=True, exist_ok=True)
        args.can_log = str(can_log_path(folder))
    if args.can or args.can_log:
        can = CanConfig.load(args.can) if args.can else CanConfig.load()
        if args.can_log:
            can = CanConfig.load(args.can, log_file=args.can_log) if args.can else CanConfig.load(log_file=args.can_log)
    ecu = Ecu(car, EcuConfig(controller=args.controller, estimator=args.estimator, can=can, net_path=args.net))
    return ecu, f"ECU controller {args.controller} (slip estimator {args.estimator})"


def _add_ecu_options(p: argparse.ArgumentParser) -> None:
    p.add_argument("--controller", default=None,
                   help="AWD controller in the loop: ytc, ydc, ytdc, svc, legacy-map, fuzzy, open, locked, "
                        "or module:Class (default: none, a fixed --coupling command)")
    p.add_argument("--estimator", default="oracle", choices=("net", "oracle"),
                   help="slip-angle-velocity estimator for svc (default oracle)")
    p.add_argument("--net", default=None, help="slip-velocity network file for --estimator net "
                                               "(default vehicles/<car>_slip_net.npz)")
    p.add_argument("--can", default=None, help="CAN configuration YAML (default: in-process link)")
    p.add_argument("--can-log", nargs="?", const="beside", default=None, metavar="FILE",
                   help="log the CAN traffic to this .blf or .asc file; without FILE, as can.blf beside the "
                        "recorded laps")


def cmd_autopilot(args: argparse.Namespace) -> int:
    """Headless learning session: the autopilot drives laps of a course and gets faster."""
    import math

    from dil_app.config.vehicle_file import load_vehicle
    from dil_app.record.recorder import run_metadata
    from dil_app.record.wiring import choose_folder, open_recorder
    from dil_app.runtime.session import best_lap, learning_session
    from dil_app.track.course import load_course
    from dil_app.vehicle.pack import Car

    vehicle = load_vehicle(args.vehicle)
    course = load_course(args.track)
    if args.laps < 1:
        raise DilError("--laps: must be at least 1")
    car = Car.from_vehicle(vehicle)
    folder = choose_folder(args, "autopilot", car, course)
    source, what = _coupling_source(args, car, folder)
    rec = None
    if folder is not None:  # every lap to MDF4 at the model rate, written by a background thread
        meta = run_metadata(car=car, course=course, coupling=source, driver="autopilot", kind="session")
        rec = open_recorder(args, meta, "autopilot", car, course, folder=folder, background=True)
    print(f"autopilot: {vehicle.params.name} on {course.name} ({course.length:.0f} m), "
          f"{args.laps} laps, {what}", flush=True)
    t0 = time.perf_counter()

    def on_lap(lap) -> None:
        if lap.finished:
            sectors = "  ".join(f"{x:6.2f}" for x in lap.sectors)
            flags = "" if lap.valid else "  INVALID"
            cones = f"  cones {lap.cones} (+{lap.penalty:.0f} s)" if lap.cones else ""
            print(f"lap {lap.number:2d}  {lap.time:7.3f} s   sectors {sectors}   "
                  f"max slip {math.degrees(lap.max_beta):4.1f} deg{cones}{flags}"
                  f"   [{time.perf_counter() - t0:5.1f} s]", flush=True)
        else:
            print(f"lap {lap.number:2d}  DNF ({lap.reason})   [{time.perf_counter() - t0:5.1f} s]", flush=True)

    try:
        laps, _pilot = learning_session(car, course, args.laps, source, on_lap=on_lap,
                                        record=False, recorder=rec)
    finally:
        getattr(source, "close", lambda: None)()
        if rec is not None:
            rec.close()  # waits for the last lap's file; a lap cut short is kept, marked aborted
    best = best_lap(laps)
    wall = time.perf_counter() - t0
    if best is None:
        print(f"no valid lap in {args.laps}; wall {wall:.1f} s")
        return 1
    first = laps[0]
    print(f"best lap {best.total:.3f} s on lap {best.number} (first {first.time:.3f} s); "
          f"{sum(x.time for x in laps if x.finished):.0f} s driven in {wall:.1f} s wall")
    if rec is not None:
        print(f"{len(rec.paths)} laps recorded (MDF4, 1 kHz; `dil compare`, `dil export --csv`) -> {rec.folder}/")
    return 0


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


def cmd_maneuver(args: argparse.Namespace) -> int:
    """Run one scripted maneuver (thesis 4.3) and print its figures."""
    import numpy as np

    from dil_app.config.vehicle_file import load_vehicle
    from dil_app.driver.maneuver_driver import format_result, run_maneuver
    from dil_app.record.csv_writer import CsvWriter
    from dil_app.track.maneuver import load_maneuver
    from dil_app.vehicle.pack import Car

    from dil_app.driver.maneuver_driver import maneuver_metadata
    from dil_app.record.wiring import choose_folder, open_recorder

    window = _balance_window(args.balance)
    vehicle = load_vehicle(args.vehicle)
    maneuver = load_maneuver(args.maneuver)
    car = Car.from_vehicle(vehicle)
    folder = choose_folder(args, "maneuver", car, name=maneuver.name)
    source, _what = _coupling_source(args, car, folder)
    rec = None
    try:
        rec = open_recorder(args, maneuver_metadata(car, maneuver, source), "maneuver", car,
                            name=maneuver.name, folder=folder)
        result = run_maneuver(car, maneuver, source, recorder=rec)
    finally:
        getattr(source, "close", lambda: None)()
        if rec is not None:
            rec.close()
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
        print(f"recorded (MDF4, 1 kHz) -> {rec.folder}/")
    if args.out:
        extra, data = None, result.rows
        if result.ecu is not None:
            from dil_app.ecu.ecu import ecu_columns

            extra, data = ecu_columns(), np.hstack([result.rows, result.ecu])
        with CsvWriter(args.out, extra) as w:
            w.write(data)
        print(f"{len(data)} rows -> {args.out}")
    return 0


def cmd_sweep(args: argparse.Namespace) -> int:
    """Run a parameter sweep file (tracks/sweeps/*.yaml): a table of runs, a scatter plot and slopes."""
    from dil_app.analysis import sweep as SW

    sweep = SW.load_sweep(args.file)  # format, distributions and parameter paths checked here
    if args.samples is not None:
        sweep = sweep.with_samples(args.samples)
    if args.workers is not None and args.workers < 1:
        raise DilError(f"--workers: must be at least 1, got {args.workers}")
    out = Path(args.out or sweep.out)
    result = SW.run_sweep(sweep, out, workers=args.workers, cluster=args.cluster)
    print(f"{result.ran} runs in {result.wall:.1f} s wall"
          + (f" ({60 * result.ran / result.wall:.2f} runs/min)" if result.ran and result.wall > 0 else "")
          + f", {result.failed} failed, {result.skipped} already done -> {out}")
    if not result.complete:
        print("sweep incomplete: run the same command again to resume")
        return 1
    for f in SW.fits(sweep, out):
        print(f"slope of {f.y} against {f.x}: {f.slope:.5g} +- {f.stderr:.2g} {f.unit} "
              f"(r {f.r:.3f}, {f.n} ok runs; intercept {f.intercept:.4g})")
    if not args.no_plot:
        try:
            print(f"plot -> {SW.plot(sweep, out, args.plot or out.with_suffix('.png'))}")
        except ImportError:
            print("plot skipped: it needs matplotlib (pip install 'dil-app[sweep]')")
    return 0


def cmd_evaluate_estimator(args: argparse.Namespace) -> int:
    """Evaluate the slip-velocity network in the ECU (thesis 5.2) and compare SVC net vs oracle."""

    from dil_app.analysis import estimator_eval as EV
    from dil_app.config.vehicle_file import load_vehicle
    from dil_app.driver.maneuver_driver import run_maneuver
    from dil_app.ecu.ecu import SIGNALS, Ecu, EcuConfig
    from dil_app.runtime.session import best_lap, learning_session
    from dil_app.track.course import load_course
    from dil_app.track.maneuver import load_maneuver
    from dil_app.training.dataset import TRAINING_MANEUVERS
    from dil_app.vehicle import layout as L
    from dil_app.vehicle.pack import Car

    vehicle = load_vehicle(args.vehicle)
    car = Car.from_vehicle(vehicle)
    out = Path(args.out)
    net = args.net

    def ecu(controller: str, estimator: str = "net") -> Ecu:
        return Ecu(car, EcuConfig(controller=controller, estimator=estimator, net_path=net))

    ecu(args.controller)  # a missing or broken network file stops here, before any run
    rows = []
    t0 = time.perf_counter()
    print(f"network {net or 'vehicles/<car>_slip_net.npz'} in the ECU; driving with {args.controller}")
    for name in TRAINING_MANEUVERS:
        r = run_maneuver(car, load_maneuver(name), ecu(args.controller))
        t, est, truth, gear = EV.series(r.rows, r.ecu)
        rows.append(EV.figures(name, t, est, truth, gear))
        EV.plot_run(out / f"{name}.png", name, t, est, truth)
    course = load_course("autocross_2007")
    laps, _ = learning_session(car, course, args.laps, ecu(args.controller))
    lap = laps[-1]
    s, _d = course.project(lap.outputs[:, L.O_X], lap.outputs[:, L.O_Y])
    sel = (s >= EV.HELDOUT_CORNER[0]) & (s <= EV.HELDOUT_CORNER[1])
    t, est, truth, gear = EV.series(lap.outputs[sel], lap.ecu[sel])
    name = f"autocross s {EV.HELDOUT_CORNER[0]:.0f}-{EV.HELDOUT_CORNER[1]:.0f} m"
    rows.append(EV.figures(name + " (held out)", t, est, truth, gear))
    EV.plot_run(out / "autocross_corner.png", name + " (held out)", t, est, truth)
    print(EV.format_table(rows))
    print(f"plots -> {out}/ ({time.perf_counter() - t0:.1f} s)")
    if args.no_svc:
        return 0
    print("\nSVC with the network against SVC with the oracle (true slip-angle velocity):")
    print(f"{'run':22s} {'estimator':9s} {'status':13s} {'peak beta':>9s} {'peak dbeta':>10s} "
          f"{'lat dev':>8s} {'cmd peak':>8s}")
    for name in TRAINING_MANEUVERS:
        for est_name in ("net", "oracle"):
            r = run_maneuver(car, load_maneuver(name), ecu("svc", est_name))
            f = r.figures
            cmd = r.ecu[:, SIGNALS.index("cmd_shaped")].max()
            print(f"{name:22s} {est_name:9s} {r.status[:13]:13s} {f.peak_beta:9.3f} {f.peak_beta_rate:10.3f} "
                  f"{f.lateral_deviation:8.2f} {cmd:8.0f}")
    for est_name in ("net", "oracle"):
        laps, _ = learning_session(car, course, args.laps, ecu("svc", est_name), record=False)
        b = best_lap(laps)
        times = " ".join(f"{x.time:.2f}" for x in laps)
        print(f"autocross, SVC {est_name:6s}: laps {times}; best {b.total if b else float('nan'):.3f} s")
    return 0


def cmd_train_data(args: argparse.Namespace) -> int:
    """Collect the slip-angle-velocity network's training data (thesis 3.6.6.2) into an .npz."""
    from dil_app.config.vehicle_file import VEHICLES_DIR, load_vehicle
    from dil_app.training.dataset import describe, make_training_data, save_dataset

    vehicle = load_vehicle(args.vehicle)
    stem = Path(vehicle.path).stem
    out = Path(args.out) if args.out else VEHICLES_DIR / "training" / f"{stem}_slip_data.npz"
    command = " ".join(["dil train-data", f"--vehicle {args.vehicle or 'fs_racecar'}",
                        f"--controller {args.controller}", f"--seed {args.seed}",
                        *([f"--laps {' '.join(args.laps)}"] if args.laps else []),
                        *([f"--out {args.out}"] if args.out else [])])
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


def _need_torch(command: str):
    """torch, or the one-line error: training is an optional extra; the ECU runs without it."""
    try:
        import torch
    except ImportError:
        raise DilError(f"dil {command} needs torch: pip install 'dil-app[train]'") from None
    return torch


def _train_inputs(drop: list[str] | None) -> tuple[str, ...]:
    from dil_app.ecu.slipnet import NET_INPUTS

    names = [n.strip() for d in (drop or []) for n in d.split(",") if n.strip()]
    bad = [n for n in names if n not in NET_INPUTS]
    if bad:
        raise DilError(f"--drop-input: unknown input {bad[0]!r}; inputs: {', '.join(NET_INPUTS)}")
    inputs = tuple(n for n in NET_INPUTS if n not in names)
    if not inputs:
        raise DilError("--drop-input: no inputs left")
    return inputs


def _net_paths(data: str | None, out: str | None) -> tuple[str, str]:
    """Default data and network files of the shipped car, shown relative to the repository."""
    from dil_app.config.vehicle_file import VEHICLES_DIR

    def show(p: Path) -> str:
        try:
            return str(p.relative_to(Path.cwd()))
        except ValueError:
            return str(p)

    return (data or show(VEHICLES_DIR / "training" / "fs_racecar_slip_data.npz"),
            out or show(VEHICLES_DIR / "fs_racecar_slip_net.npz"))


def cmd_train(args: argparse.Namespace) -> int:
    """Train the slip-angle-velocity network (thesis 3.6.6.2) and write it for the ECU."""
    _need_torch("train")
    import hashlib
    from datetime import datetime, timezone

    import numpy as np

    from dil_app.training.train import (C31_RANGES, export_network, file_sha256, load_arrays,
                                        plot_training_curve, train_network)

    try:
        hidden = tuple(int(h) for h in str(args.hidden).split(",") if h.strip())
    except ValueError:
        raise DilError(f"--hidden {args.hidden!r}: expected sizes like 20,20") from None
    if not hidden or min(hidden) < 1:
        raise DilError(f"--hidden {args.hidden!r}: expected positive sizes like 20,20")
    inputs = _train_inputs(args.drop_input)
    args.data, args.out = _net_paths(args.data, args.out)
    data = load_arrays(args.data)
    X, y = data.X, data.y
    out = Path(args.out)
    topo = "-".join(str(n) for n in (len(inputs), *hidden, 1))
    print(f"train: {len(y)} samples, {len(data.runs) or len(set(data.run.tolist()))} runs from {data.path}")
    print(f"  network {topo} (tanh hidden, linear output), inputs {', '.join(inputs)}")
    print(f"  L-BFGS float64 full batch; goal MSE {args.goal:g} (rad/s)^2, {args.epochs} epochs, "
          f"{args.time_cap:g} s cap, seed {args.seed}; inputs scaled by "
          + ("the data's min/max" if args.ranges == "data" else "the C.3.1 ranges"), flush=True)
    if args.ranges != "data":
        from dil_app.ecu.slipnet import NET_INPUTS

        outside = [f"{n} {100 * np.mean((X[:, k] < C31_RANGES[n][0]) | (X[:, k] > C31_RANGES[n][1])):.1f} %"
                   for k, n in enumerate(NET_INPUTS) if n in inputs
                   and np.any((X[:, k] < C31_RANGES[n][0]) | (X[:, k] > C31_RANGES[n][1]))]
        if outside:
            print(f"  outside the C.3.1 range (scaled past +-1, not clipped): {', '.join(outside)}")

    def progress(epoch: int, mse: float, seconds: float) -> None:
        if epoch % args.show == 0:
            print(f"  epoch {epoch:5d}  MSE {mse:.4e}  [{seconds:6.1f} s]", flush=True)

    result = train_network(X, y, hidden=hidden, inputs=inputs, goal=args.goal, max_epochs=args.epochs,
                           time_cap=args.time_cap, seed=args.seed,
                           ranges="data" if args.ranges == "data" else None, progress=progress)
    command = " ".join(["dil train", f"--data {args.data}", f"--out {args.out}", f"--hidden {args.hidden}",
                        *[f"--drop-input {d}" for d in args.drop_input or []], f"--goal {args.goal:g}",
                        f"--epochs {args.epochs}", f"--time-cap {args.time_cap:g}", f"--seed {args.seed}",
                        *([f"--ranges {args.ranges}"] if args.ranges != "c31" else [])])
    meta = {"data": str(args.data), "data_sha256": file_sha256(data.path), "command": command,
            "created_utc": datetime.now(timezone.utc).isoformat(timespec="seconds"),
            "ranges": args.ranges, "samples": int(len(y)), "y_scale": result.y_scale}
    export_network(result, out, meta)
    from dil_app.ecu.slipnet import SlipNet

    net = SlipNet.load(out)  # what the ECU will read
    err = net.batch(X) - y
    c = net.cost()
    print(f"stopped: {result.stop_reason} after {result.epochs} epochs, MSE {result.mse:.4e} (rad/s)^2 "
          f"(RMS {np.sqrt(np.mean(err ** 2)):.4f}, max |err| {np.max(np.abs(err)):.3f} rad/s) "
          f"in {result.seconds:.1f} s")
    sha = hashlib.sha256(out.read_bytes()).hexdigest()[:16]
    print(f"  {out} ({out.stat().st_size / 1024:.0f} kB, sha256 {sha}): "
          f"{c.mults} mults, {c.adds} adds, {c.activations} activations, {c.bytes} bytes per evaluation")
    if args.plot:
        print(f"  training curve -> {plot_training_curve(result.history, args.plot, goal=args.goal)}")
    return 0


def cmd_net_study(args: argparse.Namespace) -> int:
    """Accuracy against cost of smaller slip networks and one without ax; recommends one for the ECU."""
    _need_torch("net-study")
    import numpy as np

    from dil_app.training.train import format_study, load_arrays, net_study, recommend

    args.data, _ = _net_paths(args.data, None)
    data = load_arrays(args.data)
    if args.heldout:
        test = load_arrays(args.heldout)
        Xtr, ytr, Xte, yte = data.X, data.y, test.X, test.y
        where = f"held-out file {test.path} ({len(yte)} samples)"
    else:
        runs = list(data.runs) or [str(k) for k in sorted(set(data.run.tolist()))]
        name = args.holdout_run or runs[-1]
        if name not in runs:
            raise DilError(f"--holdout-run {name!r}: not a run of {data.path}; runs: {', '.join(runs)}")
        k = runs.index(name)
        m = data.run == k
        if m.all() or not m.any():
            raise DilError(f"{data.path}: holding out run {name!r} leaves no training or no test data")
        Xtr, ytr, Xte, yte = data.X[~m], data.y[~m], data.X[m], data.y[m]
        where = f"run {name} held out of {data.path} ({int(m.sum())} of {len(m)} samples)"
    print(f"net-study: training on {len(ytr)} samples, scoring on {where}")
    print(f"  each network: {args.epochs} epochs or {args.time_cap:g} s (no early stop), seed {args.seed}; "
          f"MSE = mean((t - y)^2) [(rad/s)^2]; held-out variance {np.var(yte):.3e}", flush=True)
    lines = format_study([], args.goal)
    print(lines[0], flush=True)
    rows = net_study(Xtr, ytr, Xte, yte, goal=args.goal, max_epochs=args.epochs, time_cap=args.time_cap,
                     seed=args.seed, on_row=lambda r: print(format_study([r], args.goal)[1], flush=True))
    print("cost: the thesis's counting (6.6): mults = products into hidden neurons, adds = weights incl. "
          "biases, activations = all nodes, bytes = 8 per weight (float64)")
    print("\n".join(recommend(rows, args.goal)))
    return 0


def build_parser() -> argparse.ArgumentParser:
    from dil_app.record.wiring import add_record_options

    ap = argparse.ArgumentParser(prog="dil", description="Driver-in-the-loop simulator of an AWD FSAE car.")
    ap.add_argument("--version", action="version", version=f"dil-app {__version__}")
    sub = ap.add_subparsers(dest="command", metavar="COMMAND")

    p = sub.add_parser("sim", help=cmd_sim.__doc__)
    p.add_argument("--vehicle", default=None, help="vehicle YAML file or shipped name (default: fs_racecar)")
    p.add_argument("--inputs", default=str(DEFAULT_INPUTS), help="scripted driver inputs YAML (default: the demo)")
    p.add_argument("--out", default="runs/sim.csv", help="CSV output file (default: runs/sim.csv)")
    add_record_options(p)
    p.set_defaults(func=cmd_sim)

    p = sub.add_parser("check", help=cmd_check.__doc__)
    p.add_argument("vehicles", nargs="*", help="vehicle files or shipped names (default: the three shipped)")
    p.set_defaults(func=cmd_check)

    p = sub.add_parser("autopilot", help=cmd_autopilot.__doc__)
    p.add_argument("--vehicle", default=None, help="vehicle YAML file or shipped name (default: fs_racecar)")
    p.add_argument("--track", default="autocross_2007", help="course file or shipped name (default: autocross_2007)")
    p.add_argument("--laps", type=int, default=30, help="learning laps (default 30)")
    p.add_argument("--coupling", type=float, default=0.0, help="fixed Haldex command [MBengt] until the ECU (default 0)")
    add_record_options(p)
    _add_ecu_options(p)
    p.set_defaults(func=cmd_autopilot)

    p = sub.add_parser("maneuver", help=cmd_maneuver.__doc__)
    p.add_argument("maneuver", help="maneuver file or shipped name, e.g. corner_exit_left")
    p.add_argument("--vehicle", default=None, help="vehicle YAML file or shipped name (default: fs_racecar)")
    p.add_argument("--coupling", type=float, default=0.0, help="fixed Haldex command [MBengt] (default 0)")
    p.add_argument("--out", default=None, help="write the run's 100 Hz time series (and ECU signals) to this CSV")
    p.add_argument("--balance", nargs="?", const="peak", default=None, metavar="T0:T1",
                   help="print the car's balance: each wheel's load, forces, grip used and slip, and the yaw "
                        "moments by source, over T0:T1 [s] (default: where |ay| is within 10 %% of its peak)")
    add_record_options(p)
    _add_ecu_options(p)
    p.set_defaults(func=cmd_maneuver)

    p = sub.add_parser("sweep", help=cmd_sweep.__doc__)
    p.add_argument("file", help="sweep YAML file or shipped name (tracks/sweeps/), e.g. mass_sensitivity")
    p.add_argument("--samples", type=int, default=None, help="run only the first N runs (a sub-study; "
                   "run i's parameters do not depend on N, so a later full run resumes it)")
    p.add_argument("--workers", type=int, default=None, help="local worker processes (default: the cores)")
    p.add_argument("--cluster", default=None, metavar="tcp://HOST:PORT",
                   help="send the runs to this Dask distributed scheduler instead of the local pool")
    p.add_argument("--out", default=None, help="results CSV (default: the file's out:, runs/sweeps/<name>.csv)")
    p.add_argument("--plot", default=None, help="scatter plot PNG (default: the table's name with .png)")
    p.add_argument("--no-plot", action="store_true", help="no plot")
    p.set_defaults(func=cmd_sweep)

    p = sub.add_parser("train-data", help=cmd_train_data.__doc__)
    p.add_argument("--vehicle", default=None, help="vehicle YAML file or shipped name (default: fs_racecar)")
    p.add_argument("--controller", default="ytdc",
                   help="AWD controller in the loop while collecting "
                        "(default ytdc: it completes all six maneuvers)")
    p.add_argument("--seed", type=int, default=0,
                   help="sensor-noise seed of the first run (run i: seed + i; default 0)")
    p.add_argument("--laps", nargs="+", default=None, metavar="CSV",
                   help="recorded autopilot lap CSV files with ECU columns, added as more runs")
    p.add_argument("--laps-only", action="store_true",
                   help="only the --laps files, no maneuvers (a held-out set for dil net-study)")
    p.add_argument("--out", default=None,
                   help="output .npz (default vehicles/training/<vehicle>_slip_data.npz)")
    p.set_defaults(func=cmd_train_data)

    p = sub.add_parser("evaluate-estimator", help=cmd_evaluate_estimator.__doc__)
    p.add_argument("--net", default=None, help="network file (default vehicles/<car>_slip_net.npz)")
    p.add_argument("--vehicle", default=None, help="vehicle YAML file or shipped name (default: fs_racecar)")
    p.add_argument("--controller", default="ytdc", help="controller driving the runs (default ytdc, as the data)")
    p.add_argument("--laps", type=int, default=3, help="autopilot laps before the held-out corner (default 3)")
    p.add_argument("--out", default="runs/estimator", help="folder for the PNG plots (default runs/estimator)")
    p.add_argument("--no-svc", action="store_true", help="skip the SVC net-vs-oracle comparison")
    p.set_defaults(func=cmd_evaluate_estimator)

    p = sub.add_parser("events", help=cmd_events.__doc__)
    p.add_argument("vehicles", nargs="*", help="vehicle files or shipped names (default: the three shipped)")
    p.add_argument("--coupling", type=float, default=5000.0, help="fixed Haldex command [MBengt] (default 5000)")
    p.add_argument("--mu", type=float, default=0.8, help="road friction (default 0.8, thesis 4.3.0.5)")
    p.set_defaults(func=cmd_events)
    p = sub.add_parser("train", help=cmd_train.__doc__)
    p.add_argument("--data", default=None,
                   help="training data .npz (default vehicles/training/fs_racecar_slip_data.npz)")
    p.add_argument("--out", default=None,
                   help="network file to write (default vehicles/fs_racecar_slip_net.npz)")
    p.add_argument("--hidden", default="20,20", help="hidden layer sizes (default 20,20)")
    p.add_argument("--drop-input", action="append", default=None, metavar="NAME",
                   help="leave an input out of the network, e.g. ax (repeatable)")
    p.add_argument("--goal", type=float, default=1e-3, help="stop at this MSE [(rad/s)^2] (default 1e-3)")
    p.add_argument("--epochs", type=int, default=3000, help="at most this many epochs (default 3000)")
    p.add_argument("--time-cap", type=float, default=60.0, help="at most this many seconds (default 60)")
    p.add_argument("--seed", type=int, default=0, help="initial-weight seed (default 0)")
    p.add_argument("--ranges", choices=("c31", "data"), default="c31",
                   help="input normalisation: appendix C.3.1 ranges (default) or the data's min/max")
    p.add_argument("--show", type=int, default=10, help="progress line every N epochs (default 10)")
    p.add_argument("--plot", default=None, metavar="PNG", help="write the training curve (figure 5.11)")
    p.set_defaults(func=cmd_train)

    p = sub.add_parser("net-study", help=cmd_net_study.__doc__)
    p.add_argument("--data", default=None,
                   help="training data .npz (default vehicles/training/fs_racecar_slip_data.npz)")
    p.add_argument("--heldout", default=None, help="score on this data file (default: hold one run out)")
    p.add_argument("--holdout-run", default=None, help="run held out when no --heldout (default the last)")
    p.add_argument("--goal", type=float, default=1e-3, help="MSE whose epoch is reported (default 1e-3)")
    p.add_argument("--epochs", type=int, default=3000, help="epochs per network (default 3000)")
    p.add_argument("--time-cap", type=float, default=30.0, help="seconds per network (default 30)")
    p.add_argument("--seed", type=int, default=0, help="initial-weight seed (default 0)")
    p.set_defaults(func=cmd_net_study)

    from dil_app.commands import register_all

    register_all(sub)  # drive, calibrate, compare, study, replay, ...: one module each
    return ap


def main(argv: list[str] | None = None) -> int:
    ap = build_parser()
    args = ap.parse_args(argv)
    func: Callable[[argparse.Namespace], int] | None = getattr(args, "func", None)
    if func is None:
        ap.print_help()
        return 0
    try:
        return func(args)
    except DilError as e:
        print(f"dil: error: {e}", file=sys.stderr)
        return e.exit_status
    except KeyboardInterrupt:
        print("dil: interrupted; output written so far is kept", file=sys.stderr)
        return 130
    except BrokenPipeError:  # the reader (| head) went away: not an error of ours
        import os

        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 0


if __name__ == "__main__":
    raise SystemExit(main())
