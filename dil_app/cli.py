"""The ``dil`` command: a table of subcommands, each run by its module in :mod:`dil_app.commands`.

A command's module is imported only when that command is parsed (``dil --help`` imports none);
our errors (:class:`~dil_app.errors.DilError`) become one line on stderr and their exit status.
SIGINT, SIGTERM and SIGHUP end every command with one line and exit status 128 + the signal's
number (:mod:`dil_app.commands.stopping`: the long-running commands stop between blocks, laps or
runs and keep what they completed; the others are interrupted where they are, their ``finally``
blocks run).
"""

from __future__ import annotations

import argparse
import importlib
import sys
from typing import TYPE_CHECKING, Any, NamedTuple, cast

from dil_app import __version__
from dil_app.errors import DilError, Interrupted

if TYPE_CHECKING:
    from dil_app.commands import CommandModule


class Command(NamedTuple):
    """One row of the table."""

    name: str  # what the user types
    module: str  # under dil_app.commands
    help: str  # the line in ``dil --help``
    compiles: bool = True  # runs compiled code: say so when it compiles (commands.jit_notice)


COMMANDS = (  # in the order of ``dil --help``
    Command("sim", "sim", "Run the model headless from a scripted input file and write a CSV time series."),
    Command("check", "check", "Validate vehicle files and print their derived mass properties.", compiles=False),
    Command("autopilot", "autopilot",
            "Headless learning session: the autopilot drives laps of a course and gets faster."),
    Command("evaluate-driver", "evaluate_driver",
            "How close the learning autopilot gets to each car's QSS bound: a table of laps, gaps, cones and the goal."),
    Command("laptime", "laptime", "Quasi-steady-state lap time on the car's own g-g-v envelope, centre or min-curvature line."),
    Command("import-course", "import_course",
            "A course file from a cone map (CSV) or a GPS track (GPX): straights and arcs within a tolerance."),
    Command("maneuver", "maneuver", "Run one scripted maneuver (thesis 4.3) and print its figures."),
    Command("sweep", "sweep",
            "Run a parameter sweep file (tracks/sweeps/*.yaml): a table of runs, a scatter plot and slopes."),
    Command("train-data", "train_data",
            "Collect the slip-angle-velocity network's training data (thesis 3.6.6.2) into an .npz."),
    Command("evaluate-estimator", "evaluate_estimator",
            "Evaluate the slip-velocity network in the ECU (thesis 5.2) and compare SVC net vs oracle."),
    Command("events", "events", "FSAE sanity events: 75 m acceleration and skidpad for each shipped car."),
    Command("train", "train", "Train the slip-angle-velocity network (thesis 3.6.6.2) and write it for the ECU.", compiles=False),
    Command("net-study", "net_study",
            "Accuracy against cost of smaller slip networks and one without ax; recommends one for the ECU.", compiles=False),
    Command("calibrate", "calibrate", "walk through a wheel's / gamepad's axes and buttons and write a preset", compiles=False),
    Command("compare", "compare", "Align laps by distance along the course; one offline HTML report with zoomable "
                                  "overlaid plots on a linked cursor, a track map, delta time, lap/sector times.", compiles=False),
    Command("drive", "drive", "real-time driving: wheel or keys, browser view, engine sound, "
                              "live controller switching, blind comparison"),
    Command("ecu", "ecu", "Our AWD ECU as a process of its own on a CAN bus (hardware in the loop): sensor frames "
                          "in, the Haldex command out."),
    Command("latency", "latency",
            "how late this machine wakes a real-time loop (the floor under dil drive's figures)"),
    Command("replay", "replay",
            "Replay a recorded lap's driver inputs; exact with the same car, or what a change does."),
    Command("view", "view", "Show recorded laps in the browser view: play, pause, speed, scrub; ghosts by distance."),
    Command("export", "export", "Export a recorded lap as CSV (MoTeC i2 layout, or --plain for one header row) and/or a MoTeC .ld file.", compiles=False),
    Command("info", "info", "Print a recording's metadata and channels (a lap file, a .partial journal, "
                            "or a run folder).", compiles=False),
    Command("recover", "recover", "Turn the crash journals (lap_NN.partial) of a run folder into lap files.", compiles=False),
    Command("study", "study", "The thesis's study: maneuvers of 4.3 and autocross learning for each "
                              "configuration, one HTML report."),
    Command("validate", "validate", "Score the thesis's chapter-5 claims on our car: maneuvers in a minute, "
                                    "--sessions for the autocross."),
    Command("warmup", "warmup", "Compile every kernel the commands reach, ahead of time (a rig before an event), "
                                "with progress; a second run says all is compiled.", compiles=False),
)
_BY_NAME = {c.name: c for c in COMMANDS}


def command_module(name: str) -> CommandModule:
    """The module of command ``name`` (imported on first use)."""
    return cast("CommandModule", importlib.import_module(f"dil_app.commands.{_BY_NAME[name].module}"))


class _LazySubcommands(argparse._SubParsersAction):
    """Subparsers that get their arguments from the command's module when that command is parsed."""

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        self._filled: set[str] = set()

    def __call__(self, parser: Any, namespace: Any, values: Any, option_string: Any = None) -> None:
        name = values[0]
        if name in _BY_NAME and name not in self._filled:  # an unknown name: argparse's usage error
            command_module(name).add_arguments(self._name_parser_map[name])
            self._filled.add(name)
        super().__call__(parser, namespace, values, option_string)


def build_parser() -> argparse.ArgumentParser:
    """The ``dil`` parser: one subparser a command of :data:`COMMANDS`, filled in when chosen."""
    ap = argparse.ArgumentParser(prog="dil", description="Driver-in-the-loop simulator of an AWD FSAE car.")
    ap.add_argument("--version", action="version", version=f"dil-app {__version__}")
    sub = ap.add_subparsers(dest="command", metavar="COMMAND", action=_LazySubcommands)
    for c in COMMANDS:
        sub.add_parser(c.name, help=c.help)
    return ap


def main(argv: list[str] | None = None) -> int:
    """Run ``dil`` on ``argv`` (default: the command line) and return its exit status.

    Our errors are one line on stderr and their status (2; 3 for a diverged simulation);
    SIGINT (Ctrl-C), SIGTERM and SIGHUP are one line and 128 + the signal's number (130, 143,
    129), output written so far kept; a reader gone from the pipe (``| head``) is 0.
    """
    ap = build_parser()
    args = ap.parse_args(argv)
    if args.command is None:
        ap.print_help()
        return 0
    from dil_app.commands.stopping import StopOnSignal

    try:
        with StopOnSignal(f"dil {args.command}", polite=False):  # a command's own checks nest inside
            module = command_module(args.command)
            if _BY_NAME[args.command].compiles:
                from dil_app.commands import jit_notice

                jit_notice.install(command=args.command)
            return module.run(args)
    except Interrupted as e:
        print(f"dil: {e}", file=sys.stderr)
        return e.exit_status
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
