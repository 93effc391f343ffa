"""``dil ecu``: our ECU as a process of its own on the far end of a CAN bus (hardware in the loop).

It reads the sensor sets a car sends (``dil maneuver|autopilot|drive --ecu external``), runs
sensors -> estimators -> controller -> shaping on each (:class:`dil_app.ecu.hil.EcuNode`) and
sends the command frame that answers it, until SIGINT, SIGTERM or SIGHUP: that is its normal
end (exit 0), with one summary line (frames in and out, sets answered, commands sent).
"""

from __future__ import annotations

import argparse


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """The arguments of ``dil ecu``."""
    from dil_app.commands.options import add_vehicle_option, controller_option

    parser.add_argument("--can", required=True, metavar="FILE_OR_SPEC",
                        help="the bus: a CAN YAML file or INTERFACE:CHANNEL, e.g. serial:/dev/pts/4 "
                             "(the other end of the car's pseudo-terminal), socketcan:can0")
    parser.add_argument("--controller", default="ytdc", type=controller_option,
                        help="AWD controller: ytc, ydc, ytdc, svc, legacy-map, fuzzy, open, locked, or module:Class "
                             "(default ytdc)")
    parser.add_argument("--estimator", default="net", choices=("net",),
                        help="slip-angle-velocity estimator (net: the oracle reads the simulator's state, which "
                             "an ECU across a bus does not have)")
    parser.add_argument("--net", default=None, help="slip-velocity network file (default vehicles/<car>_slip_net.npz)")
    add_vehicle_option(parser)
    parser.add_argument("--can-log", default=None, metavar="FILE",
                        help="log the ECU's side of the bus to this .blf or .asc file (never replaced)")
    parser.add_argument("--with-parent", action="store_true",
                        help="end when the process that started this one ends (a test or a launcher)")


def run(args: argparse.Namespace) -> int:
    """Serve sensor sets until a signal; print the summary line."""
    import os

    from dil_app.commands.outputs import check_output
    from dil_app.commands.stopping import StopOnSignal
    from dil_app.config.can_file import dbc_of, load_can_codecs, load_can_target
    from dil_app.config.ecu_calibration import load_ecu_calibration
    from dil_app.config.vehicle_file import load_vehicle
    from dil_app.ecu.ecu import EcuConfig
    from dil_app.ecu.hil import EcuNode, open_port, serve
    from dil_app.vehicle.pack import Car

    if args.with_parent:
        from dil_app.proc import child_start

        child_start(os.getppid(), by_main_thread=True)
    vehicle = load_vehicle(args.vehicle)
    if args.can_log:
        check_output(args.can_log, inputs=(args.can, args.net, vehicle.path), what="--can-log", force=False)
    cfg = load_can_target(args.can, **({"log_file": args.can_log} if args.can_log else {}))
    source = getattr(cfg, "_file", args.can)
    car = Car.from_vehicle(vehicle)
    vname = vehicle.path.rsplit("/", 1)[-1].removesuffix(".yaml")
    config = EcuConfig(controller=args.controller, estimator=args.estimator, net_path=args.net)
    cal = load_ecu_calibration(config, vname)
    node = EcuNode(car.P, cal, args.controller, args.estimator)
    node.warm_up()  # compiled and loaded before it says it is waiting: the first set is answered in time
    dbc = dbc_of(cfg)
    port = open_port(cfg, load_can_codecs(dbc), source, str(dbc))
    try:
        print(f"dil ecu: controller {args.controller} (slip estimator {args.estimator}) on {cfg.interface} "
              f"{cfg.channel}; waiting for sensor sets (Ctrl-C ends)", flush=True)
        with StopOnSignal("dil ecu", stop_is_error=False) as stop:
            serve(port, node, stop,
                  on_run=lambda run: print(f"dil ecu: run {run}: first sensor set answered", flush=True))
    finally:
        c = port.counter
        port.close()
        print(f"dil ecu: frames in {c.frames_in}, out {c.frames_out}; sets answered {node.ticks}, "
              f"commands sent {node.commands}, power-ups {node.resets + (1 if node.ticks else 0)}, "
              f"bus errors {port.bus_errors}", flush=True)
    return 0
