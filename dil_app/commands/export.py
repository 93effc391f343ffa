"""``dil export LAP --csv OUT``: a recorded lap as CSV (MoTeC i2 layout, or one header row)."""

from __future__ import annotations

import argparse
import math
from pathlib import Path

from dil_app.commands.lap_text import lap_line
from dil_app.commands.outputs import add_force_option, check_output


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """The arguments of ``dil export``."""
    parser.add_argument("lap", help="a lap file (lap_NN.mf4) or crash journal (lap_NN.partial)")
    parser.add_argument("--csv", required=True, metavar="OUT",
                        help="CSV file to write (not the lap, a recording or a shipped file; an existing one "
                             "needs --force)")
    parser.add_argument("--rate", type=_positive, default=None, metavar="HZ",
                        help="sample rate of the CSV (default: the model rate, 1000 Hz)")
    parser.add_argument("--plain", action="store_true",
                        help="one header row 'name [unit]' instead of MoTeC's layout")
    add_force_option(parser)


def _positive(x: str) -> float:
    """``--rate``: a positive finite number, else argparse's one-line usage error."""
    try:
        v = float(x)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a number: {x!r}") from None
    if not (v > 0 and math.isfinite(v)):
        raise argparse.ArgumentTypeError(f"must be positive, got {x}")
    return v


def run(args: argparse.Namespace) -> int:
    """Export a recorded lap as CSV (MoTeC i2 layout, or --plain for one header row)."""
    from dil_app.record.recording import export_csv, read_lap

    lap = read_lap(args.lap)  # a bad lap says so first
    check_output(args.csv, inputs=(args.lap,), force=args.force, what="--csv")
    out = export_csv(lap, Path(args.csv), args.rate, style="plain" if args.plain else "motec")
    rate = f"{args.rate:g} Hz" if args.rate else "the model rate"
    print(f"{lap.path} ({lap_line(lap.meta)}) -> {out} at {rate}")
    return 0
