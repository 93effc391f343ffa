"""Training of the slip-angle-velocity network (thesis 3.6.6.2); torch is imported here only.

:func:`train_network` ``(X, y, ...) -> TrainResult`` fits the network of 3.6.6.1 --
``len(inputs)`` inputs, tanh hidden layers (default 20, 20), one linear output -- to the
simulated slip-angle velocity, as the thesis did with Matlab's ``trainbfg``:

* error: the mean square error. Eq. 3.5 writes the per-sample error as
  E = 1/2 (t - y)^2 (the 1/2 only tidies the gradient of eq. 3.6); the stopping goal
  (1e-3) and the reported "MSE" are Matlab's ``mse`` = mean((t - y)^2) without the
  1/2, in the target's own units [(rad/s)^2] (the C.3.1 script gives input ranges only,
  no output scaling), the quantity on the axis of figure 5.11. The optimiser minimises
  mean((t/y_scale - y_n)^2), the same function times 1/y_scale^2.
* optimiser: full-batch L-BFGS (``torch.optim.LBFGS``, strong-Wolfe line search,
  history 100), float64. One **epoch** = one L-BFGS iteration: one quasi-Newton
  direction and its line search over the whole data set, which is what one epoch of
  ``trainbfg`` is (one BFGS update per pass). ``iters_per_step`` L-BFGS iterations run
  per ``optimizer.step`` (default 1: the goal is checked after every epoch; more saves
  the one gradient evaluation each step repeats, and checks the goal less often).
* stop: MSE <= goal, ``max_epochs`` epochs, ``time_cap`` seconds of wall time, or no
  progress (the loss unchanged to 1e-13 relative over 20 epochs, or a zero gradient).
* inputs normalised to [-1, 1] with the ranges of appendix C.3.1 (the ``newff`` call:
  steer [-0.4, 0.4] rad, speed [0, 40] m/s, yaw rate [-2, 2] rad/s, the two
  accelerations [-20, 20] m/s^2, the two axle torques [-2000, 2000] N m), or the data's
  min/max (``ranges="data"``), or given ``{name: (lo, hi)}``; the target divided by
  ``y_scale`` (default max |y|, so it lies in [-1, 1]).
* initialisation: Nguyen-Widrow for the tanh layers (Matlab ``initnw``, newff's
  default: random row directions of length 0.7 S^(1/R), biases spread over
  [-0.7 S^(1/R), +0.7 S^(1/R)]), uniform +-1/sqrt(fan-in) for the linear output layer;
  from ``torch.Generator().manual_seed(seed)``, so a seed gives the same network.

:func:`export_network` writes the ``.npz`` that :func:`dil_app.config.network_file.load_slip_net`
loads; :func:`plot_training_curve` draws figure 5.11 (log MSE against epoch).
"""

from __future__ import annotations

import hashlib
import json
import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import torch

from dil_app.config.network_file import save_slip_net
from dil_app.ecu.slipnet import NET_INPUTS, SlipNet, ranges_to_scaling
from dil_app.errors import ConfigError

# appendix C.3.1: newff([-0.4 0.4; 0 40; -2 2; -20 20; -20 20; -2000 2000; -2000 2000], ...) over
# dtindata = [steer vel yawrate accel xaccel axlTorqFrt axlTorqRr]; here by NET_INPUTS name
C31_RANGES: dict[str, tuple[float, float]] = {
    "road_wheel_angle": (-0.4, 0.4),  # steer [rad]
    "axle_torque_front": (-2000.0, 2000.0),  # axlTorqFrt [N m]
    "axle_torque_rear": (-2000.0, 2000.0),  # axlTorqRr [N m]
    "ax": (-20.0, 20.0),  # xaccel [m/s^2]
    "ay": (-20.0, 20.0),  # accel [m/s^2]
    "yaw_rate": (-2.0, 2.0),  # yawrate [rad/s]
    "speed": (0.0, 40.0),  # vel [m/s]
}

Progress = Callable[[int, float, float], None]


@dataclass
class TrainResult:
    """A trained network (numpy weights) and how the training went."""

    weights: list[np.ndarray]  # layer k: (out, in + 1), column 0 the bias
    inputs: tuple[str, ...]
    x_mean: np.ndarray
    x_scale: np.ndarray
    y_scale: float
    history: list[tuple[int, float, float]]  # (epoch, MSE [(rad/s)^2], seconds)
    stop_reason: str  # goal | epochs | time | stalled | diverged
    goal: float
    seed: int
    init: str = "nguyen-widrow"
    module: object = field(default=None, repr=False)  # the torch network (normalised in, normalised out)

    @property
    def epochs(self) -> int:
        """The epochs trained."""
        return self.history[-1][0] if self.history else 0

    @property
    def mse(self) -> float:
        """The final training MSE [(rad/s)^2] (nan before the first epoch)."""
        return self.history[-1][1] if self.history else math.nan

    @property
    def seconds(self) -> float:
        """The training's wall time [s]."""
        return self.history[-1][2] if self.history else 0.0

    @property
    def topology(self) -> tuple[int, ...]:
        """The layer sizes, inputs first: (7, 20, 20, 1) for the thesis's network."""
        return (len(self.inputs), *(w.shape[0] for w in self.weights))

    def network(self, meta: dict | None = None) -> SlipNet:
        """Return the trained network as the ECU's :class:`SlipNet` (``meta``: its record of the training)."""
        return SlipNet(self.weights, self.x_mean, self.x_scale, self.y_scale, self.inputs, meta or {})

    def torch_predict(self, X: np.ndarray) -> np.ndarray:
        """The trained torch network on rows of X (its own input columns) -> (N,) [rad/s]."""
        Z = torch.as_tensor((np.asarray(X, np.float64) - self.x_mean) / self.x_scale)
        with torch.no_grad():
            return self.module(Z).numpy()[:, 0] * self.y_scale


class _Mlp(torch.nn.Module):
    def __init__(self, sizes: Sequence[int]):
        super().__init__()
        self.layers = torch.nn.ModuleList(
            torch.nn.Linear(a, b, dtype=torch.float64) for a, b in zip(sizes[:-1], sizes[1:]))

    def forward(self, z):
        n = len(self.layers)
        for k, layer in enumerate(self.layers):
            z = layer(z)
            if k < n - 1:
                z = torch.tanh(z)
        return z


def _init_nguyen_widrow(net: _Mlp, gen: torch.Generator) -> None:
    with torch.no_grad():
        n = len(net.layers)
        for k, layer in enumerate(net.layers):
            S, R = layer.weight.shape
            if k < n - 1:  # tanh layer, inputs in [-1, 1]
                beta = 0.7 * S ** (1.0 / R)
                w = torch.rand(S, R, generator=gen, dtype=torch.float64) * 2.0 - 1.0
                w = beta * w / w.norm(dim=1, keepdim=True).clamp_min(1e-12)
                b = beta * torch.linspace(-1.0, 1.0, S, dtype=torch.float64) * torch.sign(w[:, 0])
                if S == 1:
                    b = torch.zeros(1, dtype=torch.float64)
            else:  # linear output
                lim = 1.0 / math.sqrt(R)
                w = (torch.rand(S, R, generator=gen, dtype=torch.float64) * 2.0 - 1.0) * lim
                b = (torch.rand(S, generator=gen, dtype=torch.float64) * 2.0 - 1.0) * lim
            layer.weight.copy_(w)
            layer.bias.copy_(b)


def input_scaling(X: np.ndarray, inputs: Sequence[str], ranges=None) -> tuple[np.ndarray, np.ndarray]:
    """x_mean, x_scale for the columns of X (named ``inputs``): C.3.1 ranges by default."""
    if isinstance(ranges, str) and ranges == "data":
        lo, hi = X.min(axis=0), X.max(axis=0)
    elif ranges is None or isinstance(ranges, dict):
        table = {**C31_RANGES, **(ranges or {})}
        lo = np.array([table[n][0] for n in inputs], float)
        hi = np.array([table[n][1] for n in inputs], float)
    else:
        r = np.asarray(ranges, float)
        lo, hi = r[:, 0], r[:, 1]
    return ranges_to_scaling(lo, hi)


def _columns(X: np.ndarray, inputs: Sequence[str]) -> np.ndarray:
    X = np.asarray(X, np.float64)
    if X.ndim != 2:
        raise ValueError(f"X must be (N, n_inputs), got {X.shape}")
    if X.shape[1] == len(NET_INPUTS) and tuple(inputs) != NET_INPUTS:
        return X[:, [NET_INPUTS.index(n) for n in inputs]]
    if X.shape[1] != len(inputs):
        raise ValueError(f"X has {X.shape[1]} columns for {len(inputs)} inputs")
    return X


def train_network(X: np.ndarray, y: np.ndarray, hidden: Sequence[int] = (20, 20),
                  inputs: Sequence[str] = NET_INPUTS, goal: float = 1e-3, max_epochs: int = 3000,
                  time_cap: float = 30.0, seed: int = 0, ranges=None, progress: Progress | None = None,
                  y_scale: float | None = None, iters_per_step: int = 1, threads: int = 2) -> TrainResult:
    """Fit the network; X is (N, 7) in NET_INPUTS order (the ``inputs`` columns are used) or
    (N, len(inputs)) already; y (N,) the target slip-angle velocity [rad/s]."""
    inputs = tuple(inputs)
    unknown = [n for n in inputs if n not in NET_INPUTS]
    if unknown:
        raise ValueError(f"unknown inputs {unknown}; known: {', '.join(NET_INPUTS)}")
    Xs = _columns(X, inputs)
    y = np.asarray(y, np.float64).ravel()
    if len(y) != len(Xs) or len(y) == 0:
        raise ValueError(f"X has {len(Xs)} rows, y {len(y)}")
    x_mean, x_scale = input_scaling(Xs, inputs, ranges)
    ys = float(y_scale) if y_scale else float(np.max(np.abs(y))) or 1.0

    torch.set_num_threads(threads)
    torch.manual_seed(seed)
    gen = torch.Generator().manual_seed(seed)
    sizes = (len(inputs), *[int(h) for h in hidden], 1)
    net = _Mlp(sizes)
    _init_nguyen_widrow(net, gen)
    Z = torch.as_tensor((Xs - x_mean) / x_scale)
    T = torch.as_tensor(y / ys)[:, None]
    # max_eval explicitly: its default (max_iter * 5 // 4 = 1 for one iteration) leaves the line search none
    opt = torch.optim.LBFGS(net.parameters(), lr=1.0, max_iter=iters_per_step,
                            max_eval=1 + 25 * iters_per_step, history_size=100, line_search_fn="strong_wolfe",
                            tolerance_grad=1e-12, tolerance_change=1e-15)

    def closure():
        opt.zero_grad()
        loss = torch.mean((net(Z) - T) ** 2)
        loss.backward()
        return loss

    def mse_now() -> float:
        with torch.no_grad():
            return float(torch.mean((net(Z) - T) ** 2)) * ys * ys

    t0 = time.perf_counter()
    history: list[tuple[int, float, float]] = [(0, mse_now(), 0.0)]
    if progress:
        progress(*history[0])
    reason = "goal" if history[0][1] <= goal else ""
    state = opt.state[next(net.parameters())]
    while not reason:
        opt.step(closure)
        epoch = int(state.get("n_iter", 0))
        m = mse_now()
        s = time.perf_counter() - t0
        history.append((epoch, m, s))
        if progress:
            progress(epoch, m, s)
        if not math.isfinite(m):
            reason = "diverged"
        elif m <= goal:
            reason = "goal"
        elif epoch >= max_epochs:
            reason = "epochs"
        elif s >= time_cap:
            reason = "time"
        elif len(history) > 20 and history[-21][1] - m <= 1e-13 * max(m, 1e-300):
            reason = "stalled"
        elif history[-2][0] == epoch:  # the optimiser returned without iterating: zero gradient
            reason = "stalled"
    weights = [np.hstack([layer.bias.detach().numpy()[:, None], layer.weight.detach().numpy()])
               for layer in net.layers]
    return TrainResult(weights, inputs, x_mean, x_scale, ys, history, reason, goal, seed, module=net)


def file_sha256(path: str | Path) -> str:
    """Return the SHA-256 hex digest of the file at ``path``."""
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for chunk in iter(lambda: f.read(1 << 20), b""):
            h.update(chunk)
    return h.hexdigest()


def export_network(result: TrainResult, path: str | Path, meta: dict | None = None) -> Path:
    """Write ``result`` as the ECU's ``.npz`` network file; ``meta`` is merged into its record
    of the training (topology, seed, epochs, final MSE, goal, stop reason, seconds, init)."""
    info = {"topology": list(result.topology), "inputs": list(result.inputs), "seed": result.seed,
            "epochs": result.epochs, "final_mse": result.mse, "goal": result.goal,
            "stop_reason": result.stop_reason, "seconds": round(result.seconds, 3), "init": result.init,
            "mse_convention": "mean((t - y)^2) [(rad/s)^2]",
            "optimiser": "torch LBFGS strong_wolfe float64, full batch, epoch = 1 iteration",
            "torch": torch.__version__}
    info.update(meta or {})
    return save_slip_net(result.network(info), path)


def plot_training_curve(history: Sequence[tuple[int, float, float]], png: str | Path,
                        goal: float | None = None, title: str | None = None) -> Path:
    """Figure 5.11: MSE (log) against epoch, with the goal as a dashed line."""
    from dil_app.errors import require_extra

    require_extra("matplotlib", "dil train --plot", "plot").use("Agg")
    import matplotlib.pyplot as plt

    h = np.asarray(history, float)
    fig, ax = plt.subplots(figsize=(6.0, 4.0), dpi=120)
    ax.semilogy(h[:, 0], h[:, 1], "b-", label="training")
    if goal:
        ax.axhline(goal, color="k", ls="--", lw=0.8, label=f"goal {goal:g}")
    ax.set_xlabel("Epoch")
    ax.set_ylabel("Performance (mse)")
    ax.set_title(title or f"{int(h[-1, 0])} epochs, final MSE {h[-1, 1]:.3g} in {h[-1, 2]:.1f} s")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend()
    fig.tight_layout()
    p = Path(png)
    p.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(p)
    plt.close(fig)
    return p


# ------------------------------------------------------------------------ data files

@dataclass
class Arrays:
    """A training-data file's arrays: inputs, targets, each sample's run index, run names, metadata, path."""

    X: np.ndarray
    y: np.ndarray
    run: np.ndarray
    runs: list[str]
    meta: dict
    path: str


def load_arrays(path: str | Path) -> Arrays:
    """A training-data file through ``dil_app.training.dataset.load_dataset``, or, where that
    module is absent, the same ``.npz`` keys read directly (X, y, run, runs, meta)."""
    p = Path(path)
    try:
        from dil_app.training.dataset import load_dataset
    except ModuleNotFoundError as e:
        if e.name != "dil_app.training.dataset":
            raise
        load_dataset = None
    if load_dataset is not None:
        ds = load_dataset(p)
        inputs = getattr(ds, "inputs", None)
        if inputs is not None and tuple(str(s) for s in inputs) != NET_INPUTS:
            raise ConfigError(str(p), "inputs", f"{list(inputs)}; expected {list(NET_INPUTS)}")
        run = np.asarray(getattr(ds, "run", np.zeros(len(ds.y), int)))
        return Arrays(np.asarray(ds.X, float), np.asarray(ds.y, float), run,
                      [str(s) for s in getattr(ds, "runs", [])], dict(getattr(ds, "meta", {}) or {}), str(p))
    if not p.is_file():
        raise ConfigError(str(p), None, "no training data; make it with dil train-data")
    try:
        with np.load(p, allow_pickle=False) as z:
            d = {k: z[k] for k in z.files}
    except Exception as e:  # noqa: BLE001 -- any unreadable file is one line
        raise ConfigError(str(p), None, f"not a training-data .npz file: {e}") from None
    for k in ("X", "y"):
        if k not in d:
            raise ConfigError(str(p), k, "missing from the training-data file")
    X, y = np.asarray(d["X"], float), np.asarray(d["y"], float).ravel()
    if X.ndim != 2 or X.shape[1] != len(NET_INPUTS) or len(y) != len(X):
        raise ConfigError(str(p), "X", f"shape {X.shape} with y {y.shape}; expected (N, 7) and (N,)")
    if "inputs" in d and tuple(str(s) for s in d["inputs"]) != NET_INPUTS:
        raise ConfigError(str(p), "inputs", f"{list(d['inputs'])}; expected {list(NET_INPUTS)}")
    meta = {}
    if "meta" in d:
        try:
            meta = json.loads(str(d["meta"]))
        except ValueError:
            meta = {}
    run = np.asarray(d.get("run", np.zeros(len(y), int))).astype(int)
    runs = [str(s) for s in d.get("runs", [])]
    return Arrays(X, y, run, runs, meta, str(p))


# ------------------------------------------------------------------------ network study

# (label, hidden sizes, inputs): the thesis's network, the smaller ones of 6.7.2, and without ax
STUDY_NETS: tuple[tuple[str, tuple[int, ...], tuple[str, ...]], ...] = (
    ("20-20 (thesis)", (20, 20), NET_INPUTS),
    ("15-15", (15, 15), NET_INPUTS),
    ("15-10", (15, 10), NET_INPUTS),
    ("10-10", (10, 10), NET_INPUTS),
    ("20", (20,), NET_INPUTS),
    ("10", (10,), NET_INPUTS),
    ("20-20 no ax", (20, 20), tuple(n for n in NET_INPUTS if n != "ax")),
    ("10-10 no ax", (10, 10), tuple(n for n in NET_INPUTS if n != "ax")),
)


@dataclass
class StudyRow:
    """One network of the network study: its training, errors, ECU cost and evaluation time."""

    label: str
    result: TrainResult
    train_mse: float
    heldout_mse: float
    heldout_max: float  # max |error| on the held-out set [rad/s]
    cost: object  # NetCost, thesis rule
    exact: object  # NetCost, kernel's own operations
    us: float  # one evaluation [us]
    to_goal: tuple[int, float] | None  # (epoch, seconds) when the training MSE first reached the goal


def time_call(f: Callable, arg, n: int = 20000, repeat: int = 5) -> float:
    """Best-of-``repeat`` wall time of one ``f(arg)`` call [us], each the mean over ``n`` calls.

    Args:
        f: The callable (called once first, to warm up).
        arg: Its one argument.
        n: Calls per timing.
        repeat: Timings; the fastest is kept (noise only ever slows a call down).

    Returns:
        Microseconds per call.
    """
    f(arg)
    best = math.inf
    for _ in range(repeat):
        t0 = time.perf_counter()
        for _ in range(n):
            f(arg)
        best = min(best, (time.perf_counter() - t0) / n)
    return best * 1e6


def eval_us(net: SlipNet, x7: np.ndarray, n: int = 20000, repeat: int = 5) -> float:
    """Best-of-``repeat`` wall time of one ``net(x7)`` call [us]."""
    return time_call(net, x7, n, repeat)


def net_study(Xtr: np.ndarray, ytr: np.ndarray, Xte: np.ndarray, yte: np.ndarray, nets=STUDY_NETS,
              goal: float = 1e-3, max_epochs: int = 3000, time_cap: float = 30.0, seed: int = 0,
              on_row: Callable[[StudyRow], None] | None = None) -> list[StudyRow]:
    """Train each network of ``nets`` on (Xtr, ytr) for the full budget (``max_epochs`` /
    ``time_cap``, no early stop at the goal, so the sizes are compared at equal effort) and
    score it on (Xte, yte). ``goal`` is only where ``to_goal`` is read off the history."""
    rows = []
    for label, hidden, inputs in nets:
        r = train_network(Xtr, ytr, hidden=hidden, inputs=inputs, goal=0.0, max_epochs=max_epochs,
                          time_cap=time_cap, seed=seed)
        net = r.network()
        err = net.batch(Xte) - yte
        hit = next(((e, s) for e, m, s in r.history if m <= goal), None)
        row = StudyRow(label, r, r.mse, float(np.mean(err ** 2)), float(np.max(np.abs(err))),
                       net.cost(), net.cost("exact"), eval_us(net, np.ascontiguousarray(Xte[0])), hit)
        rows.append(row)
        if on_row:
            on_row(row)
    return rows


def format_study(rows: Sequence[StudyRow], goal: float = 1e-3) -> list[str]:
    """Return the network study as text lines, one row per network (``goal``: the MSE goal [(rad/s)^2])."""
    head = (f"{'network':15s} {'topology':>12s} {'epochs':>6s} {'train MSE':>10s} {'held-out MSE':>12s} "
            f"{'max|err|':>8s} {'to ' + format(goal, 'g'):>12s} {'mults':>5s} {'adds':>5s} {'act':>4s} "
            f"{'bytes':>6s} {'us/eval':>7s}")
    out = [head]
    for w in rows:
        topo = "-".join(str(n) for n in w.result.topology)
        hit = f"{w.to_goal[0]:d} / {w.to_goal[1]:.1f}s" if w.to_goal else "never"
        out.append(f"{w.label:15s} {topo:>12s} {w.result.epochs:6d} {w.train_mse:10.3e} "
                   f"{w.heldout_mse:12.3e} {w.heldout_max:8.3f} {hit:>12s} {w.cost.mults:5d} "
                   f"{w.cost.adds:5d} {w.cost.activations:4d} "
                   f"{w.cost.bytes:6d} {w.us:7.2f}")
    return out


def recommend(rows: Sequence[StudyRow], goal: float = 1e-3, tolerance: float = 1.5) -> list[str]:
    """The cheapest network (thesis multiplications) whose held-out MSE is within ``tolerance``
    times the best one and no worse than the goal, with the reasons."""
    best = min(rows, key=lambda w: w.heldout_mse)
    ok = [w for w in rows
          if w.heldout_mse <= tolerance * best.heldout_mse and w.heldout_mse <= max(goal, best.heldout_mse)]
    pick = min(ok, key=lambda w: (w.cost.mults + w.cost.adds, w.heldout_mse))
    thesis = rows[0]
    lines = [f"best held-out MSE: {best.label} {best.heldout_mse:.3e}; networks within {tolerance:g}x of it: "
             + ", ".join(w.label for w in ok)]
    lines.append(
        f"recommended for an embedded ECU: {pick.label} ({'-'.join(map(str, pick.result.topology))}): "
        f"held-out MSE "
        f"{pick.heldout_mse:.3e} ({pick.heldout_mse / best.heldout_mse:.2f}x the best), "
        f"{pick.cost.mults} mults / {pick.cost.adds} adds / {pick.cost.activations} activations / "
        f"{pick.cost.bytes} bytes per evaluation = {100 * pick.cost.adds / thesis.cost.adds:.0f} % of the "
        f"thesis network's {thesis.cost.mults} / {thesis.cost.adds} / {thesis.cost.activations} / "
        f"{thesis.cost.bytes}; the cheapest that keeps the accuracy")
    if "ax" not in pick.result.inputs:
        lines.append("  it also drops the ax input, whose gear-change spikes make phantom slip (thesis 5.2)")
    lines.append("  (float32 weights would halve the bytes; one seed and one held-out set: rerun with "
                 "--seed/--heldout before committing to a size)")
    return lines
