"""``dil export LAP --csv OUT [--ld OUT.ld]``: a recorded lap as CSV (MoTeC i2 layout, or one header row) and/or MoTeC's native ``.ld``."""

from __future__ import annotations

import argparse
import math
from pathlib import Path

from dil_app.commands.lap_text import lap_line
from dil_app.commands.outputs import add_force_option, check_output
from dil_app.errors import DilError


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """The arguments of ``dil export``."""
    parser.add_argument("lap", help="a lap file (lap_NN.mf4) or crash journal (lap_NN.partial)")
    parser.add_argument("--csv", default=None, metavar="OUT",
                        help="CSV file to write (not the lap, a recording or a shipped file; an existing one "
                             "needs --force)")
    parser.add_argument("--ld", default=None, metavar="OUT.ld",
                        help="MoTeC i2 log file to write (.ld, the reverse-engineered layout of "
                             "dil_app/record/motec_ld.py): every channel as float32, the vehicle's at --rate, "
                             "the ECU's at its 100 Hz; the same rules as --csv")
    parser.add_argument("--rate", type=_positive, default=None, metavar="HZ",
                        help="sample rate of the CSV and of the .ld's vehicle channels (default: the model "
                             "rate, 1000 Hz; a whole number of Hz for --ld)")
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
    """Export a recorded lap as CSV (MoTeC i2 layout, or --plain for one header row) and/or as a MoTeC .ld file."""
    from dil_app.record.motec_ld import check_rate, ld_bytes, write_ld
    from dil_app.record.recording import export_csv, read_lap

    if args.csv is None and args.ld is None:
        raise DilError("dil export: give --csv OUT, --ld OUT.ld or both")
    if args.ld is not None:
        check_rate(args.rate)  # before anything is read or written
    lap = read_lap(args.lap)  # a bad lap says so first
    for what, out, other in (("--csv", args.csv, args.ld), ("--ld", args.ld, args.csv)):
        if out is not None:
            check_output(out, inputs=(args.lap,), force=args.force, what=what, others=(other,))
    ld = ld_bytes(lap, args.rate) if args.ld is not None else None  # a lap .ld cannot hold: before any write
    rate = f"{args.rate:g} Hz" if args.rate else "the model rate"
    if args.csv is not None:
        out = export_csv(lap, Path(args.csv), args.rate, style="plain" if args.plain else "motec")
        print(f"{lap.path} ({lap_line(lap.meta)}) -> {out} at {rate}")
    if ld is not None:
        out = write_ld(lap, Path(args.ld), args.rate, data=ld)
        print(f"{lap.path} ({lap_line(lap.meta)}) -> {out} (MoTeC .ld, vehicle channels at {rate}, "
              f"{out.stat().st_size / 1e6:.1f} MB)")
    return 0
