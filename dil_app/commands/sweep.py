"""``dil sweep FILE``: a parameter sweep's runs, a table, a scatter plot and fitted slopes."""

from __future__ import annotations

import argparse

from dil_app.commands.outputs import add_force_option, check_output
from dil_app.commands.stopping import StopOnSignal
from dil_app.errors import DilError, MissingExtra, WorkerLost


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """The arguments of ``dil sweep``."""
    parser.add_argument("file", help="sweep YAML file or shipped name (tracks/sweeps/), e.g. mass_sensitivity")
    parser.add_argument("--samples", type=int, default=None, help="run only the first N runs (a sub-study; "
                        "run i's parameters do not depend on N, so a later full run resumes it)")
    parser.add_argument("--workers", type=int, default=None, help="local worker processes (default: the cores)")
    parser.add_argument("--cluster", default=None, metavar="tcp://HOST:PORT",
                        help="send the runs to this Dask distributed scheduler instead of the local pool")
    parser.add_argument("--out", default=None,
                        help="results CSV (default: the file's out:, runs/sweeps/<name>.csv); an existing table of "
                             "the same sweep is resumed (appended to), never replaced")
    parser.add_argument("--plot", default=None,
                        help="scatter plot PNG (default: the table's name with .png, redrawn with the table; an "
                             "existing --plot file needs --force)")
    add_force_option(parser)
    parser.add_argument("--no-plot", action="store_true", help="no plot")
    parser.add_argument("--trust-plugins", action="store_true",
                        help="run the plug-in controller (module:Class) the file names: it runs that code "
                             "(without this flag a sweep file may name only built-in controllers)")


def run(args: argparse.Namespace) -> int:
    """Run a parameter sweep file (tracks/sweeps/*.yaml): a table of runs, a scatter plot and slopes."""
    from dil_app.analysis import sweep as SW

    sweep = SW.load_sweep(args.file, trust_plugins=args.trust_plugins)  # format, distributions and parameter paths checked here
    if args.samples is not None:
        sweep = sweep.with_samples(args.samples)
    if args.workers is not None and args.workers < 1:
        raise DilError(f"--workers: must be at least 1, got {args.workers}")
    ins = (sweep.file, sweep.vehicle, sweep.course)
    out = check_output(args.out or sweep.out, inputs=ins, resume=True)  # its own table: resumed by design
    if not args.no_plot:  # the default plot belongs to the table; one named with --plot is the user's file
        check_output(args.plot or out.with_suffix(".png"), inputs=ins, others=(out,), what="--plot",
                     force=args.force, resume=args.plot is None)
    # a signal: no run is started, the running ones finish and their rows are written (a
    # second one stops at once: the rows written stay, a torn last line is dropped on resuming)
    with StopOnSignal(f"sweep {sweep.name}", where=out) as stop:
        result = SW.run_sweep(sweep, out, workers=args.workers, cluster=args.cluster, stop=stop)
        stop.at = "between runs (the same command resumes it)"
        stop.kept = f"{result.skipped + result.ran} of {sweep.samples} runs' rows kept"
        print(f"{result.ran} runs in {result.wall:.1f} s wall"
              + (f" ({60 * result.ran / result.wall:.2f} runs/min)" if result.ran and result.wall > 0 else "")
              + f", {result.failed} failed, {result.skipped} already done -> {out}")
        if stop():
            return 1
    if result.lost:  # a worker ended (SIGTERM): stopped there, the rows written stay
        raise WorkerLost(f"sweep {sweep.name}: {result.lost}: stopped; {result.skipped + result.ran} of "
                         f"{sweep.samples} runs' rows kept -> {out} (the same command resumes it)")
    if not result.complete:
        print("sweep incomplete: run the same command again to resume")
        return 1
    for f in SW.fits(sweep, out):
        print(f"slope of {f.y} against {f.x}: {f.slope:.5g} +- {f.stderr:.2g} {f.unit} "
              f"(r {f.r:.3f}, {f.n} ok runs; intercept {f.intercept:.4g})")
    if not args.no_plot:
        try:
            print(f"plot -> {SW.plot(sweep, out, args.plot or out.with_suffix('.png'))}")
        except MissingExtra as e:  # the table and the fits are done: the plot alone is skipped
            print(f"plot skipped: {e}")
    return 0
