"""How well the slip-angle-velocity network estimates the truth (thesis 5.2, figures 5.12-5.15).

Each run drives the car with the ECU in the loop and the network as its slip
estimator, and compares the network's estimate (the ECU's ``slip_rate_est``)
with the simulator's true slip-angle velocity (``O_BETA_RATE``) tick by tick:

* MSE and mean bias (estimate - truth) [rad/s];
* phase lag [s]: the shift of the estimate that maximises its cross-correlation
  with the truth, within +-0.3 s (positive: the estimate lags);
* peak error [rad/s];
* phantom spikes: ticks within 0.2 s of a gear change whose error exceeds four
  times the error's RMS away from gear changes (the thesis saw them in 5.2).

The held-out run is a corner of the 2007 autocross driven by the autopilot, which
is not in the training data (figure 5.15).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from dil_app.ecu.ecu import SIGNALS
from dil_app.vehicle import layout as L

TICK = 0.01  # [s]
MAX_LAG = 0.3  # [s]
SPIKE_WINDOW = 0.2  # [s] around a gear change
SPIKE_FACTOR = 4.0  # [-] error above this many RMS (away from shifts) is a spike
HELDOUT_CORNER = (80.0, 140.0)  # [m] along the autocross centreline: the first hairpin pair


@dataclass(frozen=True)
class EstimatorFigures:
    """The estimate-against-truth figures of one run (see the module doc)."""

    run: str
    n: int
    mse: float  # [(rad/s)^2]
    bias: float  # [rad/s]
    phase_lag: float  # [s]
    peak_error: float  # [rad/s]
    phantom_spikes: int
    phantom_peak: float  # [rad/s] largest error near a gear change
    zero_mse: float  # [(rad/s)^2] MSE of the zero estimate, for scale


def figures(run: str, t: np.ndarray, est: np.ndarray, truth: np.ndarray, gear: np.ndarray) -> EstimatorFigures:
    """The figures of one run from its estimate, truth and gear per tick."""
    err = est - truth
    n = len(err)
    lag = phase_lag(est, truth)
    shift = np.zeros(n, bool)
    changes = np.nonzero(np.diff(gear) != 0)[0] + 1
    for k in changes:
        shift |= np.abs(t - t[k]) <= SPIKE_WINDOW
    rest = err[~shift] if (~shift).any() else err
    rms = float(np.sqrt(np.mean(rest**2))) if len(rest) else 0.0
    spikes = int(np.sum(np.abs(err[shift]) > SPIKE_FACTOR * max(rms, 1e-6)))
    return EstimatorFigures(run=run, n=n, mse=float(np.mean(err**2)), bias=float(np.mean(err)), phase_lag=lag,
                            peak_error=float(np.abs(err).max()) if n else 0.0, phantom_spikes=spikes,
                            phantom_peak=float(np.abs(err[shift]).max()) if shift.any() else 0.0,
                            zero_mse=float(np.mean(truth**2)))


def phase_lag(est: np.ndarray, truth: np.ndarray, dt: float = TICK, max_lag: float = MAX_LAG) -> float:
    """Delay [s] of ``est`` behind ``truth`` maximising their cross-correlation."""
    a = est - est.mean()
    b = truth - truth.mean()
    m = int(round(max_lag / dt))
    n = len(a)
    if n < 2 * m + 2 or not np.any(b) or not np.any(a):
        return math.nan
    best, best_k = -math.inf, 0
    for k in range(-m, m + 1):  # est[i] ~ truth[i - k]
        if k >= 0:
            c = float(np.dot(a[k:], b[: n - k]))
        else:
            c = float(np.dot(a[: n + k], b[-k:]))
        if c > best:
            best, best_k = c, k
    return best_k * dt


def series(rows: np.ndarray, ecu: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Time, estimate, truth and gear per tick from a run's output rows and ECU rows."""
    return (ecu[:, SIGNALS.index("ecu_time")], ecu[:, SIGNALS.index("slip_rate_est")],
            rows[:, L.O_BETA_RATE], rows[:, L.O_GEAR])


def plot_run(path: str | Path, run: str, t: np.ndarray, est: np.ndarray, truth: np.ndarray) -> None:
    """Estimate against truth over time, like figures 5.12-5.15 (PNG)."""
    from dil_app.errors import require_extra

    require_extra("matplotlib", "dil evaluate-estimator", "plot").use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7.5, 3.6), dpi=110)
    ax.plot(t, truth, color="black", lw=1.4, label="simulated (truth)")
    ax.plot(t, est, color="tab:red", lw=1.1, label="network estimate")
    ax.set_xlabel("time [s]")
    ax.set_ylabel("slip angle velocity [rad/s]")
    ax.set_title(f"Slip angle velocity estimate: {run}")
    ax.grid(alpha=0.3)
    ax.legend(loc="best", fontsize=8)
    fig.tight_layout()
    Path(path).parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path)
    plt.close(fig)


def format_table(rows: list[EstimatorFigures]) -> str:
    """Return the runs' figures as a text table, one line a run."""
    lines = [f"{'run':22s} {'n':>5s} {'MSE':>9s} {'zero MSE':>9s} {'bias':>8s} {'lag [s]':>8s} "
             f"{'peak err':>9s} {'spikes':>6s} {'spike pk':>9s}"]
    for r in rows:
        lines.append(f"{r.run:22s} {r.n:5d} {r.mse:9.5f} {r.zero_mse:9.5f} {r.bias:+8.4f} {r.phase_lag:8.2f} "
                     f"{r.peak_error:9.4f} {r.phantom_spikes:6d} {r.phantom_peak:9.4f}")
    return "\n".join(lines)
