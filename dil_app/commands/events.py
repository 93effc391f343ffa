"""``dil events``: the FSAE sanity events, 75 m acceleration and skidpad, for each car."""

from __future__ import annotations

import argparse

from dil_app.commands.options import add_vehicles_argument, vehicle_names


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """The arguments of ``dil events``."""
    add_vehicles_argument(parser)
    parser.add_argument("--coupling", type=float, default=5000.0, help="fixed Haldex command [MBengt] (default 5000)")
    parser.add_argument("--mu", type=float, default=0.8, help="road friction (default 0.8, thesis 4.3.0.5)")


def run(args: argparse.Namespace) -> int:
    """FSAE sanity events: 75 m acceleration and skidpad for each shipped car."""
    from dil_app.config.vehicle_file import load_vehicle
    from dil_app.runtime.events import acceleration, skidpad
    from dil_app.vehicle.pack import Car

    cars = [Car.from_vehicle(load_vehicle(n)) for n in vehicle_names(args)]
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
