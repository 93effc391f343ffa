"""``dil check``: vehicle files validated, with their derived mass properties."""

from __future__ import annotations

import argparse

from dil_app.commands.options import add_vehicles_argument, vehicle_names


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """The arguments of ``dil check``."""
    add_vehicles_argument(parser)


def run(args: argparse.Namespace) -> int:
    """Validate vehicle files and print their derived mass properties."""
    from dil_app.config.vehicle_file import load_vehicle
    from dil_app.vehicle import layout as L
    from dil_app.vehicle.pack import Car, sprung_body

    for name in vehicle_names(args):
        v = load_vehicle(name)
        car = Car.from_vehicle(v)
        ms, cg, _inertia = sprung_body(v.params)
        P = car.P
        fz = [P[L.P_F0 + i] + P[L.P_MU + i] * P[L.P_G] for i in range(4)]
        tot = sum(fz)
        print(f"{v.path}: ok - {v.params.name}")
        print(f"  total {tot / P[L.P_G]:.1f} kg, sprung {ms:.1f} kg at x {cg[0]:.3f} y {cg[1]:+.4f} "
              f"z {cg[2]:.3f} m; front {100 * (fz[0] + fz[1]) / tot:.1f} %, left {100 * (fz[0] + fz[2]) / tot:.1f} %")
        print(f"  coupling {v.params.coupling.type}; tire {v.tire.path}; sha256 {v.sha256[:16]}")
    return 0
