"""The slip-angle-velocity network at run time (thesis 3.6.6.1, eq. 3.4): numpy + numba, no torch.

A general multilayer perceptron: hidden layers tanh (Matlab ``tansig``), one linear
output neuron (``purelin``). The ECU runs it every tick, so :meth:`SlipNet.__call__`
is one compiled kernel over a flat weight vector with preallocated scratch (about
2 us for 7-20-20-1; ``python -m dil_app.training.bench`` measures it).

Network file (``.npz``, read and written by :mod:`dil_app.config.network_file` with
``allow_pickle=False``):

* ``W0``, ``W1``, ..., ``Wn`` -- layer k is (out, in + 1); column 0 multiplies the bias
  input 1 (eq. 3.4: x0 = 1, h1_0 = 1, h2_0 = 1). The last layer has one row.
* ``topology`` -- int array, e.g. ``[7, 20, 20, 1]``: inputs, hidden sizes, 1.
* ``inputs`` -- str array, the input names in the order the network takes them; a
  subset of :data:`NET_INPUTS` (e.g. without ``ax``); the network picks those columns
  from the estimator's 7-vector.
* ``x_mean``, ``x_scale`` -- per input: z = (x - x_mean) / x_scale before ``W0``
  (appendix C.3.1 ranges to [-1, 1]: mean = (lo + hi) / 2, scale = (hi - lo) / 2).
* ``y_scale`` -- the linear output times y_scale is the slip-angle velocity [rad/s].
* ``meta`` -- JSON string: training data file and sha256, seed, epochs, final MSE, ...

The older file of the first ECU commit (``W1`` (h1, 8), ``W2`` (h2, h1 + 1), ``V``
(h2 + 1,), optional ``x_mean``/``x_scale``/``y_scale``, the 7 inputs) still loads.

Cost per evaluation (:meth:`SlipNet.cost`), counted the way thesis 6.6 does for
7-20-20-1 (540 multiplications, 601 additions, 48 activations, 4808 bytes):

* multiplications: weight x input products into the tanh (hidden) neurons,
  sum over hidden layers of n_in * n_out (7*20 + 20*20 = 540; the thesis leaves the
  linear output neuron's products out);
* additions: one per weight including the biases, i.e. every term is added into a
  sum that starts at zero: sum of (n_in + 1) * n_out over all layers (601);
* activations: one per node, inputs and the linear output included:
  sum of the topology (7 + 20 + 20 + 1 = 48);
* bytes: every weight and bias as a 64-bit double: 8 * 601 = 4808.

``cost("exact")`` counts what the kernel does instead: all n_in * n_out products
(560), n_in additions per neuron (560), tanh only in the hidden neurons (40), the
same bytes; plus 2 per input and 1 for the output scaling (``norm_ops``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np
from numba import njit

from dil_app.errors import ConfigError

# the estimator's input vector (thesis figure 3.10); estimators.py re-exports it
NET_INPUTS = ("road_wheel_angle", "axle_torque_front", "axle_torque_rear", "ax", "ay", "yaw_rate", "speed")


class NetCost(NamedTuple):
    """Arithmetic and memory of one network evaluation."""

    mults: int
    adds: int
    activations: int
    bytes: int
    weights: int


LANES = 8  # neurons evaluated together: each packed weight row holds one input's weights for 8 neurons


@njit(cache=True)
def _forward(x, ints, flt, buf):
    """One evaluation. ``ints`` = [n_layers, n_in, sizes..., cols...]; ``flt`` = [y_scale,
    x_mean (n_in), 1/x_scale (n_in), zeros to a multiple of :data:`LANES`, then the layers
    packed by :func:`pack_layer`]; ``buf`` scratch of 2 * (max width) floats."""
    nl = ints[0]
    n_in = ints[1]
    half = buf.size // 2
    cols = 2 + nl
    for i in range(n_in):
        buf[i] = (x[ints[cols + i]] - flt[1 + i]) * flt[1 + n_in + i]
    head = (1 + 2 * n_in + LANES - 1) // LANES * LANES
    W = flt[head:].reshape(((flt.size - head) // LANES, LANES))
    r = 0
    src = 0
    dst = half
    nin = n_in
    for layer in range(nl):
        nout = ints[2 + layer]
        last = layer == nl - 1
        # eight neurons at a time, one packed row per input (row 0 the biases): each sum keeps its
        # own order (bias, then inputs 0, 1, ...), so the result is bit for bit the one-neuron-at-a-
        # time loop's; the eight sums are lanes of two vector registers (no fused multiply-add:
        # no fast-math), and one index check a row serves all eight loads
        for j in range(0, nout, LANES):
            s0 = W[r, 0]
            s1 = W[r, 1]
            s2 = W[r, 2]
            s3 = W[r, 3]
            s4 = W[r, 4]
            s5 = W[r, 5]
            s6 = W[r, 6]
            s7 = W[r, 7]
            for i in range(nin):
                b = buf[src + i]
                q = r + 1 + i
                s0 += W[q, 0] * b
                s1 += W[q, 1] * b
                s2 += W[q, 2] * b
                s3 += W[q, 3] * b
                s4 += W[q, 4] * b
                s5 += W[q, 5] * b
                s6 += W[q, 6] * b
                s7 += W[q, 7] * b
            r += nin + 1
            m = nout - j  # real neurons in this group (the rest are zero padding, not stored)
            d = dst + j
            buf[d] = s0 if last else math.tanh(s0)
            if m > 1:
                buf[d + 1] = s1 if last else math.tanh(s1)
            if m > 2:
                buf[d + 2] = s2 if last else math.tanh(s2)
            if m > 3:
                buf[d + 3] = s3 if last else math.tanh(s3)
            if m > 4:
                buf[d + 4] = s4 if last else math.tanh(s4)
            if m > 5:
                buf[d + 5] = s5 if last else math.tanh(s5)
            if m > 6:
                buf[d + 6] = s6 if last else math.tanh(s6)
            if m > 7:
                buf[d + 7] = s7 if last else math.tanh(s7)
        src, dst = dst, src
        nin = nout
    return buf[src] * flt[0]


def pack_layer(w: np.ndarray) -> np.ndarray:
    """Layer ``w`` (out, in + 1; column 0 the bias) as :func:`_forward` reads it: the neurons in
    groups of :data:`LANES` (the last group padded with zero neurons), each group (in + 1) rows
    of LANES values, row 0 the biases and row 1 + i input i's weights; flat."""
    n_out, row = w.shape
    groups = -(-n_out // LANES)
    packed = np.zeros((groups, row, LANES))
    for g in range(groups):
        lanes = w[g * LANES:(g + 1) * LANES]  # (lanes, in + 1)
        packed[g, :, :lanes.shape[0]] = lanes.T
    return packed.ravel()


@dataclass
class SlipNet:
    """A loaded network: ``net(x7) -> float`` for one 7-vector in :data:`NET_INPUTS` order."""

    weights: list[np.ndarray]  # layer k: (out, in + 1), column 0 the bias
    x_mean: np.ndarray
    x_scale: np.ndarray
    y_scale: float = 1.0
    inputs: tuple[str, ...] = NET_INPUTS
    meta: dict = field(default_factory=dict)
    path: str | None = None

    def __post_init__(self):
        self.weights = [np.ascontiguousarray(w, dtype=np.float64) for w in self.weights]
        self.inputs = tuple(str(s) for s in self.inputs)
        self.x_mean = np.asarray(self.x_mean, np.float64).ravel()
        self.x_scale = np.asarray(self.x_scale, np.float64).ravel()
        self.y_scale = float(self.y_scale)
        problem = self.check()
        if problem:
            raise ConfigError(self.path or "slip network", None, problem)
        self.cols = np.array([NET_INPUTS.index(n) for n in self.inputs], np.int64)
        sizes = [w.shape[0] for w in self.weights]
        self._ints = np.array([len(self.weights), len(self.inputs), *sizes, *self.cols], np.int64)
        head = np.concatenate([[self.y_scale], self.x_mean, 1.0 / self.x_scale])
        head = np.concatenate([head, np.zeros(-head.size % LANES)])
        self._flt = np.concatenate([head, *[pack_layer(w) for w in self.weights]])
        self._buf = np.zeros(2 * max([len(self.inputs), *sizes]))

    # ---- structure
    @property
    def topology(self) -> tuple[int, ...]:
        """Neuron count per layer: inputs, each hidden layer, the output (7-20-20-1 in the thesis)."""
        return (len(self.inputs), *(w.shape[0] for w in self.weights))

    def check(self) -> str | None:
        """The first thing wrong with this network, or None."""
        unknown = [n for n in self.inputs if n not in NET_INPUTS]
        if unknown:
            return (f"unknown input names {unknown}; the inputs must be a subset of "
                    f"{', '.join(NET_INPUTS)}")
        if len(set(self.inputs)) != len(self.inputs) or not self.inputs:
            return f"inputs {list(self.inputs)}: empty or repeated"
        if not self.weights:
            return "no weight layers"
        n = len(self.inputs)
        for k, w in enumerate(self.weights):
            last = k == len(self.weights) - 1
            if w.ndim != 2 or w.shape[1] != n + 1 or (last and w.shape[0] != 1) or w.shape[0] < 1:
                want = f"({1 if last else 'h'}, {n + 1})"
                return (f"weight shapes {[tuple(x.shape) for x in self.weights]} do not fit "
                        f"{len(self.inputs)} inputs: W{k} is {tuple(w.shape)}, expected {want}")
            n = w.shape[0]
            if not np.all(np.isfinite(w)):
                return f"W{k} has non-finite entries"
        if self.x_mean.shape != (len(self.inputs),) or self.x_scale.shape != (len(self.inputs),):
            return (f"x_mean {self.x_mean.shape} / x_scale {self.x_scale.shape} do not fit "
                    f"{len(self.inputs)} inputs")
        if not (np.all(np.isfinite(self.x_mean)) and np.all(np.isfinite(self.x_scale))
                and np.all(self.x_scale != 0.0)):
            return "x_mean / x_scale must be finite and x_scale non-zero"
        if not (math.isfinite(self.y_scale) and self.y_scale != 0.0):
            return f"y_scale {self.y_scale} must be finite and non-zero"
        return None

    # ---- evaluation
    def __call__(self, x7) -> float:
        """Slip-angle velocity [rad/s] from one 7-vector in :data:`NET_INPUTS` order."""
        x = x7 if type(x7) is np.ndarray and x7.dtype == np.float64 else np.asarray(x7, np.float64)
        return _forward(x, self._ints, self._flt, self._buf)

    def batch(self, X7: np.ndarray) -> np.ndarray:
        """Vectorised over rows of an (N, 7) array in :data:`NET_INPUTS` order -> (N,)."""
        X7 = np.asarray(X7, np.float64)
        return self.batch_own(X7[:, self.cols])

    def batch_own(self, X: np.ndarray) -> np.ndarray:
        """Vectorised over rows of (N, n_in) in this network's own input order -> (N,)."""
        h = (np.asarray(X, np.float64) - self.x_mean) / self.x_scale
        for k, w in enumerate(self.weights):
            h = h @ w[:, 1:].T + w[:, 0]
            if k < len(self.weights) - 1:
                h = np.tanh(h)
        return h[:, 0] * self.y_scale

    def cost(self, rule: str = "thesis") -> NetCost:
        """Per evaluation: multiplications, additions, activations, bytes (float64), weights.

        ``thesis``: the counting of thesis 6.6 (540 / 601 / 48 / 4808 for 7-20-20-1, see
        the module docstring); ``exact``: what the kernel computes (560 / 560 / 40 / 4808).
        """
        topo = self.topology
        pairs = list(zip(topo[:-1], topo[1:]))
        nw = sum((a + 1) * b for a, b in pairs)
        if rule == "thesis":
            return NetCost(sum(a * b for a, b in pairs[:-1]), nw, sum(topo), 8 * nw, nw)
        if rule == "exact":
            return NetCost(sum(a * b for a, b in pairs), sum(a * b for a, b in pairs),
                           sum(topo[1:-1]), 8 * nw, nw)
        raise ValueError(f"unknown cost rule {rule!r}")


def ranges_to_scaling(lo, hi) -> tuple[np.ndarray, np.ndarray]:
    """x_mean, x_scale mapping [lo, hi] onto [-1, 1] (Matlab ``mapminmax`` / newff's PR)."""
    lo, hi = np.asarray(lo, np.float64), np.asarray(hi, np.float64)
    scale = (hi - lo) / 2.0
    return (lo + hi) / 2.0, np.where(scale > 0.0, scale, 1.0)
