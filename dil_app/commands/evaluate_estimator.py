"""``dil evaluate-estimator``: the slip-velocity network in the ECU (thesis 5.2), and SVC net vs oracle."""

from __future__ import annotations

import argparse
import time

from dil_app.commands.options import add_vehicle_option, controller_option
from dil_app.commands.outputs import add_force_option, check_output_folder, vehicle_inputs


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """The options of ``dil evaluate-estimator``."""
    parser.add_argument("--net", default=None, help="network file (default vehicles/<car>_slip_net.npz)")
    add_vehicle_option(parser)
    parser.add_argument("--controller", default="ytdc", type=controller_option,
                        help="controller driving the runs (default ytdc, as the data)")
    parser.add_argument("--laps", type=int, default=3, help="autopilot laps before the held-out corner (default 3)")
    parser.add_argument("--out", default="runs/estimator",
                        help="folder for the PNG plots (default runs/estimator; replacing them needs --force)")
    add_force_option(parser)
    parser.add_argument("--no-svc", action="store_true", help="skip the SVC net-vs-oracle comparison")


def run(args: argparse.Namespace) -> int:
    """Evaluate the slip-velocity network in the ECU (thesis 5.2) and compare SVC net vs oracle."""
    from dil_app.analysis import estimator_eval as EV
    from dil_app.config.course_file import load_course
    from dil_app.config.ecu_calibration import load_ecu
    from dil_app.config.maneuver_file import load_maneuver
    from dil_app.config.vehicle_file import load_vehicle
    from dil_app.driver.maneuver_driver import run_maneuver
    from dil_app.ecu.ecu import SIGNALS, Ecu, EcuConfig
    from dil_app.runtime.session import best_lap, learning_session
    from dil_app.training.dataset import TRAINING_MANEUVERS
    from dil_app.vehicle import layout as L
    from dil_app.vehicle.pack import Car

    vehicle = load_vehicle(args.vehicle)
    car = Car.from_vehicle(vehicle)
    net = args.net

    def ecu(controller: str, estimator: str = "net") -> Ecu:
        return load_ecu(car, EcuConfig(controller=controller, estimator=estimator, net_path=net))

    ecu(args.controller)  # a missing or broken network file stops here, before any run
    out = check_output_folder(args.out, files=(*(f"{n}.png" for n in TRAINING_MANEUVERS), "autocross_corner.png"),
                              inputs=(args.net, *vehicle_inputs(vehicle)), force=args.force)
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

