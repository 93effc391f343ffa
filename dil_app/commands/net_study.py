"""``dil net-study``: accuracy against cost of smaller slip networks, and one recommended for the ECU."""

from __future__ import annotations

import argparse

from dil_app.commands.train import need_torch, net_paths
from dil_app.errors import DilError


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """The options of ``dil net-study``."""
    parser.add_argument("--data", default=None,
                        help="training data .npz (default vehicles/training/fs_racecar_slip_data.npz)")
    parser.add_argument("--heldout", default=None, help="score on this data file (default: hold one run out)")
    parser.add_argument("--holdout-run", default=None, help="run held out when no --heldout (default the last)")
    parser.add_argument("--goal", type=float, default=1e-3, help="MSE whose epoch is reported (default 1e-3)")
    parser.add_argument("--epochs", type=int, default=3000, help="epochs per network (default 3000)")
    parser.add_argument("--time-cap", type=float, default=30.0, help="seconds per network (default 30)")
    parser.add_argument("--seed", type=int, default=0, help="initial-weight seed (default 0)")


def run(args: argparse.Namespace) -> int:
    """Accuracy against cost of smaller slip networks and one without ax; recommends one for the ECU."""
    need_torch("net-study")
    import numpy as np

    from dil_app.training.train import format_study, load_arrays, net_study, recommend

    args.data, _ = net_paths(args.data, None)
    data = load_arrays(args.data)
    if args.heldout:
        test = load_arrays(args.heldout)
        Xtr, ytr, Xte, yte = data.X, data.y, test.X, test.y
        where = f"held-out file {test.path} ({len(yte)} samples)"
    else:
        runs = list(data.runs) or [str(k) for k in sorted(set(data.run.tolist()))]
        name = args.holdout_run or runs[-1]
        if name not in runs:
            raise DilError(f"--holdout-run {name!r}: not a run of {data.path}; runs: {', '.join(runs)}")
        k = runs.index(name)
        m = data.run == k
        if m.all() or not m.any():
            raise DilError(f"{data.path}: holding out run {name!r} leaves no training or no test data")
        Xtr, ytr, Xte, yte = data.X[~m], data.y[~m], data.X[m], data.y[m]
        where = f"run {name} held out of {data.path} ({int(m.sum())} of {len(m)} samples)"
    print(f"net-study: training on {len(ytr)} samples, scoring on {where}")
    print(f"  each network: {args.epochs} epochs or {args.time_cap:g} s (no early stop), seed {args.seed}; "
          f"MSE = mean((t - y)^2) [(rad/s)^2]; held-out variance {np.var(yte):.3e}", flush=True)
    lines = format_study([], args.goal)
    print(lines[0], flush=True)
    rows = net_study(Xtr, ytr, Xte, yte, goal=args.goal, max_epochs=args.epochs, time_cap=args.time_cap,
                     seed=args.seed, on_row=lambda r: print(format_study([r], args.goal)[1], flush=True))
    print("cost: the thesis's counting (6.6): mults = products into hidden neurons, adds = weights incl. "
          "biases, activations = all nodes, bytes = 8 per weight (float64)")
    print("\n".join(recommend(rows, args.goal)))
    return 0
