"""The slip network's inference (dil_app.ecu.slipnet._forward), the ECU's and the compiled tick's."""

from __future__ import annotations

import math

import numpy as np
import pytest

from dil_app.ecu.slipnet import SlipNet, _forward


def reference(net: SlipNet, x: np.ndarray) -> float:
    """One neuron at a time in plain Python: bias, then each input in order, tanh between layers."""
    a = [(x[c] - m) * (1.0 / s) for c, m, s in zip(net.cols, net.x_mean, net.x_scale)]
    for k, w in enumerate(net.weights):
        out = []
        for row in w:
            s = float(row[0])
            for wi, ai in zip(row[1:], a):
                s += float(wi) * ai
            out.append(s if k == len(net.weights) - 1 else math.tanh(s))
        a = out
    return a[0] * net.y_scale


@pytest.mark.parametrize("hidden", [(), (1,), (3,), (4,), (5,), (13, 9), (20, 20), (8, 7, 6)])
def test_inference_is_bit_for_bit_one_neuron_at_a_time(hidden):
    """The four-neurons-at-a-time loop keeps each neuron's order of additions: every width
    (multiples of four and the remainders) gives exactly the plain loop's result."""
    rng = np.random.default_rng(len(hidden) + sum(hidden))
    sizes = (7, *hidden, 1)
    weights = [rng.normal(0.0, 0.6, (b, a + 1)) for a, b in zip(sizes[:-1], sizes[1:])]
    net = SlipNet(weights=weights, x_mean=rng.normal(0.0, 1.0, 7), x_scale=1.0 + rng.random(7), y_scale=0.7)
    X = rng.normal(0.0, 2.0, (200, 7))
    got = [_forward(x, net._ints, net._flt, net._buf) for x in X]
    want = [reference(net, x) for x in X]
    assert got == want
