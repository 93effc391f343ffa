"""Slip-network benchmark: ``python -m dil_app.training.bench [--data FILE | --synthetic] [--goal G]``.

1. Training time of the thesis's 7-20-20-1 network to MSE 1e-3 (thesis 5.2: 327 epochs,
   624 s for 72 000 samples on a quad-core PC) on a data set of the thesis's size:
   the shipped training data tiled (whole copies, then the first rows again) to
   72 000 samples -- tiling keeps the data's MSE landscape, so the epochs are those of
   the shipped data and the seconds those of 72 000 samples -- or, with
   ``--synthetic`` or without a shipped file, 72 000 samples of a smooth made-up
   slip-velocity function of the seven inputs.
2. Microseconds per network evaluation (:func:`dil_app.training.train.time_call`):
   ``SlipNet.__call__`` alone, through ``NetSlip.estimate``, and inside the ECU loop (a
   ``step_steer_left`` maneuver with the ``svc`` controller and the ``net`` estimator, each
   ``estimate`` call timed in place; ``--no-loop`` skips it), against the ECU's 10 ms period.
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time
from pathlib import Path

import numpy as np

from dil_app.config.network_file import load_slip_net
from dil_app.config.vehicle_file import VEHICLES_DIR
from dil_app.ecu.slipnet import NET_INPUTS

THESIS_SAMPLES = 72000
DEFAULT_DATA = VEHICLES_DIR / "training" / "fs_racecar_slip_data.npz"


def synthetic(n: int = THESIS_SAMPLES, seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """Draw ``n`` samples over the C.3.1 ranges and a smooth target of the size of the slip velocity."""
    rng = np.random.default_rng(seed)
    lo = np.array([-0.25, -300.0, -300.0, -10.0, -15.0, -1.3, 5.0])
    hi = np.array([0.25, 1100.0, 1100.0, 12.0, 15.0, 1.3, 40.0])
    X = lo + (hi - lo) * rng.random((n, len(NET_INPUTS)))
    d, tf, tr, ax, ay, r, v = X.T
    y = (0.25 * np.tanh(3.0 * (d * v / 1.6 - r)) + 0.05 * np.tanh((tr - tf) / 600.0) * np.sign(ay)
         - 0.01 * ax * np.tanh(ay / 5.0) + 0.02 * np.sin(v / 6.0))
    return X, y


def tiled(X: np.ndarray, y: np.ndarray, n: int = THESIS_SAMPLES) -> tuple[np.ndarray, np.ndarray]:
    """Return ``X``, ``y`` tiled to ``n`` samples (whole copies, then the first rows again)."""
    idx = np.resize(np.arange(len(y)), n)
    return X[idx], y[idx]


def loop_us(net_path: Path) -> tuple[float, int, float]:
    """Mean / max us of the net's estimate calls in a real ECU loop, and the ticks."""
    from dil_app.config.ecu_calibration import load_ecu
    from dil_app.config.maneuver_file import load_maneuver
    from dil_app.config.vehicle_file import load_vehicle
    from dil_app.driver.maneuver_driver import run_maneuver
    from dil_app.ecu.ecu import EcuConfig
    from dil_app.vehicle.pack import Car

    car = Car.from_vehicle(load_vehicle(None))
    ecu = load_ecu(car, EcuConfig(controller="svc", estimator="net", net_path=str(net_path)))
    times: list[float] = []

    def wrap(slip):
        inner = slip.estimate

        def estimate(x, truth_row):
            t0 = time.perf_counter()
            out = inner(x, truth_row)
            times.append(time.perf_counter() - t0)
            return out
        slip.estimate = estimate

    orig_reset = ecu.reset

    def reset():  # run_maneuver may power the ECU up afresh: wrap the new estimator too
        orig_reset()
        wrap(ecu.estimator.slip)
    ecu.reset = reset
    wrap(ecu.estimator.slip)
    t0 = time.perf_counter()
    run_maneuver(car, load_maneuver("step_steer_left"), ecu)
    wall = time.perf_counter() - t0
    a = np.array(times[5:]) * 1e6  # the first calls load the kernel
    return float(np.median(a)), len(times), wall


def main(argv: list[str] | None = None) -> int:
    """Run the slip-network benchmark (``python -m dil_app.training.bench``); return the exit status."""
    ap = argparse.ArgumentParser(prog="python -m dil_app.training.bench", description=__doc__.splitlines()[0])
    ap.add_argument("--data", default=str(DEFAULT_DATA), help="training data .npz (default the shipped one)")
    ap.add_argument("--synthetic", action="store_true", help="use 72 000 synthetic samples instead")
    ap.add_argument("--goal", type=float, default=1e-3, help="MSE goal [(rad/s)^2] (default 1e-3)")
    ap.add_argument("--time-cap", type=float, default=600.0, help="training time cap [s] (default 600)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--no-loop", action="store_true", help="skip the ECU-loop measurement")
    args = ap.parse_args(argv)

    from dil_app.training.train import time_call, train_network  # torch: imported only here

    if not args.synthetic and Path(args.data).is_file():
        from dil_app.training.train import load_arrays

        d = load_arrays(args.data)
        X, y = tiled(d.X, d.y)
        what = (f"{args.data}: {len(d.y)} samples tiled to {len(y)} "
                f"({len(y) / len(d.y):.2f} copies)")
    else:
        X, y = synthetic()
        what = f"synthetic, {len(y)} samples" + ("" if args.synthetic else f" ({args.data} not found)")
    print(f"training data: {what}; target variance {np.var(y):.3e} (rad/s)^2")
    print(f"torch threads 2, {os.cpu_count()} cpus; 7-20-20-1, L-BFGS float64 full batch, "
          f"goal MSE {args.goal:g}, seed {args.seed}", flush=True)
    r = train_network(X, y, goal=args.goal, max_epochs=3000, time_cap=args.time_cap, seed=args.seed)
    print(f"training: {r.stop_reason} after {r.epochs} epochs, MSE {r.mse:.4e}, {r.seconds:.2f} s "
          f"({1000 * r.seconds / max(r.epochs, 1):.1f} ms/epoch)  [thesis: 327 epochs, 624 s, 1.9 s/epoch]")

    with tempfile.TemporaryDirectory() as tmp:
        from dil_app.ecu.estimators import NetSlip
        from dil_app.training.train import export_network

        p = export_network(r, Path(tmp) / "bench_slip_net.npz", {"data": what})
        net = load_slip_net(p)
        x = np.ascontiguousarray(X[len(X) // 2])
        t0 = time.perf_counter()
        load_slip_net(p)(x)
        print(f"load + first call {1000 * (time.perf_counter() - t0):.1f} ms")
        est = NetSlip(load_slip_net(p))
        us_call = time_call(net, x)
        us_est = time_call(lambda v: est.estimate(v, None), x)
        Xb = X[:1000]
        t0 = time.perf_counter()
        net.batch(Xb)
        us_batch = (time.perf_counter() - t0) / len(Xb) * 1e6
        c = net.cost()
        print(f"evaluation: SlipNet() {us_call:.2f} us, NetSlip.estimate {us_est:.2f} us, "
              f"batch {us_batch:.3f} us/row; cost {c.mults} mults / {c.adds} adds / {c.activations} "
              f"activations / {c.bytes} bytes")
        if not args.no_loop:
            med, n, wall = loop_us(p)
            print(f"in the ECU loop (step_steer_left, svc + net): {med:.2f} us median per estimate over "
                  f"{n} ticks = {100 * med / 10000:.3f} % of the 10 ms ECU period "
                  f"(maneuver wall {wall:.1f} s)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
