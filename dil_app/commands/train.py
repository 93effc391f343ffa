"""``dil train``: the slip-angle-velocity network (thesis 3.6.6.2) trained and written for the ECU.

Training is an optional extra (torch); :func:`need_torch` turns its absence into one line.
:func:`net_paths` gives the default data and network files (``dil net-study`` too): the
shipped car's data in, a new network under ``runs/training/`` out. The shipped network
(``vehicles/fs_racecar_slip_net.npz``) is replaced only with ``--ship --force``.
"""

from __future__ import annotations

import argparse
from pathlib import Path
from types import ModuleType

from dil_app.commands.outputs import add_force_option, check_output
from dil_app.errors import DilError

TRAINING_RUNS = Path("runs") / "training"  # where a trained network goes unless told (relative to the cwd)
NET_NAME = "fs_racecar_slip_net.npz"  # the shipped car's network, in vehicles/ when shipped


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """The options of ``dil train``."""
    parser.add_argument("--data", default=None,
                        help="training data .npz (default vehicles/training/fs_racecar_slip_data.npz)")
    parser.add_argument("--out", default=None,
                        help=f"network file to write (default {TRAINING_RUNS / NET_NAME}; an existing one needs "
                             "--force)")
    parser.add_argument("--ship", action="store_true",
                        help=f"write the shipped network vehicles/{NET_NAME} instead (with --force: it exists); "
                             "--plot may then go to vehicles/training/ too")
    add_force_option(parser)
    parser.add_argument("--hidden", default="20,20", help="hidden layer sizes (default 20,20)")
    parser.add_argument("--drop-input", action="append", default=None, metavar="NAME",
                        help="leave an input out of the network, e.g. ax (repeatable)")
    parser.add_argument("--goal", type=float, default=1e-3, help="stop at this MSE [(rad/s)^2] (default 1e-3)")
    parser.add_argument("--epochs", type=int, default=3000, help="at most this many epochs (default 3000)")
    parser.add_argument("--time-cap", type=float, default=60.0, help="at most this many seconds (default 60)")
    parser.add_argument("--seed", type=int, default=0, help="initial-weight seed (default 0)")
    parser.add_argument("--ranges", choices=("c31", "data"), default="c31",
                        help="input normalisation: appendix C.3.1 ranges (default) or the data's min/max")
    parser.add_argument("--show", type=int, default=10, help="progress line every N epochs (default 10)")
    parser.add_argument("--plot", default=None, metavar="PNG", help="write the training curve (figure 5.11)")


def need_torch(command: str) -> ModuleType:
    """torch, or the one-line error: training is an optional extra; the ECU runs without it.

    Args:
        command: The command that needs it, named in the error.

    Raises:
        DilError: torch is not installed.
    """
    try:
        import torch
    except ImportError:
        raise DilError(f"dil {command} needs torch: pip install 'dil-app[train]'") from None
    return torch


def _train_inputs(drop: list[str] | None) -> tuple[str, ...]:
    """The network's inputs without those ``--drop-input`` names (comma lists allowed)."""
    from dil_app.ecu.slipnet import NET_INPUTS

    names = [n.strip() for d in (drop or []) for n in d.split(",") if n.strip()]
    bad = [n for n in names if n not in NET_INPUTS]
    if bad:
        raise DilError(f"--drop-input: unknown input {bad[0]!r}; inputs: {', '.join(NET_INPUTS)}")
    inputs = tuple(n for n in NET_INPUTS if n not in names)
    if not inputs:
        raise DilError("--drop-input: no inputs left")
    return inputs


def net_paths(data: str | None, out: str | None, ship: bool = False) -> tuple[str, str]:
    """Default data and network files, shown relative to the working directory.

    Args:
        data: The training data file asked for, or None for the shipped car's.
        out: The network file asked for, or None: a new file under ``runs/training/``, or with
            ``ship`` the shipped car's network in ``vehicles/``.
        ship: Write the shipped network (``--ship``).
    """
    from dil_app.config.vehicle_file import VEHICLES_DIR

    def show(p: Path) -> str:
        try:
            return str(p.relative_to(Path.cwd()))
        except ValueError:
            return str(p)

    default_out = show(VEHICLES_DIR / NET_NAME) if ship else str(TRAINING_RUNS / NET_NAME)
    return (data or show(VEHICLES_DIR / "training" / "fs_racecar_slip_data.npz"), out or default_out)


def run(args: argparse.Namespace) -> int:
    """Train the slip-angle-velocity network (thesis 3.6.6.2) and write it for the ECU."""
    need_torch("train")
    import hashlib
    from datetime import datetime, timezone

    import numpy as np

    from dil_app.training.train import (
        C31_RANGES,
        export_network,
        file_sha256,
        load_arrays,
        plot_training_curve,
        train_network,
    )

    try:
        hidden = tuple(int(h) for h in str(args.hidden).split(",") if h.strip())
    except ValueError:
        raise DilError(f"--hidden {args.hidden!r}: expected sizes like 20,20") from None
    if not hidden or min(hidden) < 1:
        raise DilError(f"--hidden {args.hidden!r}: expected positive sizes like 20,20")
    inputs = _train_inputs(args.drop_input)
    if args.ship and args.out:
        raise DilError("--ship writes the shipped network; give --ship or --out, not both")
    args.data, args.out = net_paths(args.data, args.out, args.ship)
    data = load_arrays(args.data)  # bad data says so first; then the outputs, before training
    check_output(args.out, inputs=(args.data,), force=args.force, ship=args.ship)
    if args.plot:
        check_output(args.plot, inputs=(args.data,), others=(args.out,), force=args.force, what="--plot",
                     ship=args.ship)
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
    command = " ".join(["dil train", f"--data {args.data}", "--ship" if args.ship else f"--out {args.out}",
                        f"--hidden {args.hidden}",
                        *[f"--drop-input {d}" for d in args.drop_input or []], f"--goal {args.goal:g}",
                        f"--epochs {args.epochs}", f"--time-cap {args.time_cap:g}", f"--seed {args.seed}",
                        *([f"--ranges {args.ranges}"] if args.ranges != "c31" else [])])
    meta = {"data": str(args.data), "data_sha256": file_sha256(data.path), "command": command,
            "created_utc": datetime.now(timezone.utc).isoformat(timespec="seconds"),
            "ranges": args.ranges, "samples": int(len(y)), "y_scale": result.y_scale}
    export_network(result, out, meta)
    from dil_app.config.network_file import load_slip_net

    net = load_slip_net(out)  # what the ECU will read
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

