"""Options several commands share, and what they build: vehicles, recording, the ECU in the loop.

Each ``add_*`` function adds the options to a command's parser; the function beside it reads
them back from the parsed arguments.
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import TYPE_CHECKING

from dil_app.errors import DilError

if TYPE_CHECKING:
    from dil_app.track.course import Course
    from dil_app.vehicle.coupling_source import CouplingSource
    from dil_app.vehicle.pack import Car

SHIPPED_VEHICLES = ("fs_racecar", "fs_racecar_passive", "fs_racecar_rwd")


def add_vehicle_option(parser: argparse.ArgumentParser) -> None:
    """``--vehicle FILE|NAME`` (default: fs_racecar)."""
    parser.add_argument("--vehicle", default=None,
                        help="vehicle YAML file or shipped name (default: fs_racecar)")


def add_vehicles_argument(parser: argparse.ArgumentParser) -> None:
    """Positional vehicle files or names; read back with :func:`vehicle_names`."""
    parser.add_argument("vehicles", nargs="*", help="vehicle files or shipped names (default: the three shipped)")


def vehicle_names(args: argparse.Namespace) -> tuple[str, ...]:
    """The vehicles named on the command line, else the three shipped ones."""
    return tuple(args.vehicles) or SHIPPED_VEHICLES


def add_record_options(parser: argparse.ArgumentParser, default: str = "runs") -> None:
    """``--record DIR`` (a new run folder under DIR) and ``--no-record``."""
    parser.add_argument("--record", default=default, metavar="DIR",
                        help="record the run (MDF4 per lap, session.json) in a new folder under DIR "
                             f"(default {default}/)")
    parser.add_argument("--no-record", action="store_true", help="do not record the run")


def record_folder(args: argparse.Namespace, kind: str, car: Car, course: Course | None = None,
                  name: str | None = None) -> Path | None:
    """The run folder the recording options ask for (not created yet), or None with ``--no-record``.

    Args:
        args: Parsed arguments with the options of :func:`add_record_options`.
        kind: The run's kind, the first part of the folder's name (``sim``, ``maneuver``, ...).
        car: The car, named in the folder's name.
        course: The course, named in the folder's name, if any.
        name: What the folder is named after when there is no course (a maneuver, an input file).
    """
    if getattr(args, "no_record", False) or not getattr(args, "record", None):
        return None
    from dil_app.commands.outputs import check_output_folder
    from dil_app.record.recorder import run_folder

    check_output_folder(args.record, files=(), what="--record")  # a new run folder, never in a shipped one

    return run_folder(args.record, kind, car, course, name)


def controller_option(text: str) -> str:
    """The argparse ``type`` of every ``--controller``: a name as is, ``module:Class`` a trusted plug-in.

    The command line is where a plug-in may come from (the user names the code to run; its
    module's top level runs when the ECU is built): see :mod:`dil_app.config.controller_plugin`.
    """
    from dil_app.config.controller_plugin import trusted_controller

    return trusted_controller(text) or text


def add_ecu_options(parser: argparse.ArgumentParser) -> None:
    """``--controller``, ``--estimator``, ``--net``, ``--can``, ``--can-log``: the ECU in the loop.

    The command adds its own ``--coupling`` (the fixed command without a controller).
    """
    parser.add_argument("--controller", default=None, type=controller_option,
                        help="AWD controller in the loop: ytc, ydc, ytdc, svc, legacy-map, fuzzy, open, locked, "
                             "or module:Class (default: with no --coupling either, the car's default: ytdc on the "
                             "Haldex car, as dil drive; none on the passive and RWD cars)")
    parser.add_argument("--estimator", default="oracle", choices=("net", "oracle"),
                        help="slip-angle-velocity estimator for svc (default oracle)")
    parser.add_argument("--net", default=None, help="slip-velocity network file for --estimator net "
                                                    "(default vehicles/<car>_slip_net.npz)")
    parser.add_argument("--can", default=None,
                        help="CAN configuration YAML or INTERFACE:CHANNEL, e.g. serial:/dev/pts/3 "
                             "(default: in-process link; with --ecu external: vehicles/ecu/can.yaml)")
    parser.add_argument("--ecu", default="internal", choices=("internal", "external"),
                        help="internal: the ECU in this process (--controller); external: hardware in the loop, "
                             "sensor frames out and the Haldex command in over --can (run `dil ecu` on the other end)")
    parser.add_argument("--can-log", nargs="?", const="beside", default=None, metavar="FILE",
                        help="log the CAN traffic to this .blf or .asc file; without FILE, as can.blf beside the "
                             "recorded laps")


def coupling_source(args: argparse.Namespace, car: Car, folder: Path | None = None,
                    lockstep: bool = True) -> tuple[CouplingSource, str]:
    """A fixed ``--coupling`` command, or the ECU in the loop when ``--controller`` names one.

    ``--can-log`` without a file logs the CAN traffic as ``can.blf`` in the run's recording
    ``folder`` (beside the laps; created here).

    Args:
        args: Parsed arguments with ``--coupling`` and the options of :func:`add_ecu_options`.
        car: The car the ECU is built for.
        folder: The run's recording folder, None when not recording.
        lockstep: With ``--ecu external``: wait for each command (headless runs); False: real time.

    Returns:
        The source and a few words saying what it is.

    Raises:
        DilError: ``--can-log`` without a file and no recording folder, or an unusable ECU option.
        OutputError: ``--can-log FILE`` names an input, a shipped file or an existing file (a CAN log
            is a recording: never replaced).
    """
    from dil_app.commands.outputs import check_output
    from dil_app.runtime.coupling_builder import build_coupling_source

    can_log = args.can_log
    external = getattr(args, "ecu", "internal") == "external"
    if external:
        if args.controller:
            raise DilError("--controller: with --ecu external the external ECU runs its own controller "
                           "(dil ecu --controller C)")
        if getattr(args, "coupling", 0.0):
            raise DilError("--coupling: with --ecu external the command comes from the external ECU")
    if (args.controller or external) and can_log not in (None, "beside"):
        check_output(can_log, inputs=(args.can, args.net, car.vehicle.path), what="--can-log",
                     force=getattr(args, "force", False))
    if (args.controller or external) and can_log == "beside":
        if folder is None:
            raise DilError("--can-log without a file logs beside the recording: drop --no-record or name a file")
        from dil_app.record.recorder import can_log_path

        folder.mkdir(parents=True, exist_ok=True)
        can_log = str(can_log_path(folder))
    if external:
        import sys

        def notice(text: str) -> None:
            print(f"dil: {text}", file=sys.stderr, flush=True)

        return build_coupling_source(car, can=args.can, can_log=can_log, ecu="external", lockstep=lockstep,
                                     notice=notice)
    return build_coupling_source(car, coupling=args.coupling, controller=args.controller, estimator=args.estimator,
                                 net=args.net, can=args.can, can_log=can_log)


def default_coupling_source(args: argparse.Namespace, car: Car, folder: Path | None = None,
                            lockstep: bool = True) -> tuple[CouplingSource, str]:
    """:func:`coupling_source` with the car's default when neither ``--controller`` nor ``--coupling`` is named.

    The one place the headless commands (``dil autopilot``, ``dil maneuver``) pick that default, as
    ``dil drive`` does: the Haldex car drives with the shipped controller (YTDC), a car whose
    coupling takes no command (passive viscous, RWD) with none
    (:func:`dil_app.analysis.driver_eval.default_coupling`). With ``--ecu external`` the external
    ECU runs its own controller, so no default is chosen here. ``args.controller`` and
    ``args.coupling`` are set to what runs (``--coupling`` 0 without one).

    Returns:
        The source and a few words saying what drives the coupling, and why when it is the default.
    """
    why = ""
    external = getattr(args, "ecu", "internal") == "external"
    if not args.controller and args.coupling is None and not external:  # neither named: the car's default
        from dil_app.analysis.driver_eval import default_coupling

        args.controller, why = default_coupling(car)
    if args.coupling is None:
        args.coupling = 0.0
    source, what = coupling_source(args, car, folder, lockstep=lockstep)
    if why:
        what = f"{what} ({why})" if args.controller else why
    return source, what
