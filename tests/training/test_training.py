"""The slip-angle-velocity network: numpy run-time network, file checks, cost, torch training, dil train."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from dil_app.config.network_file import load_slip_net, save_slip_net
from dil_app.ecu.estimators import NET_INPUTS, NetSlip
from dil_app.ecu.slipnet import SlipNet, ranges_to_scaling
from dil_app.errors import ConfigError

ROOT = Path(__file__).resolve().parents[2]


def random_net(topology=(7, 20, 20, 1), inputs=NET_INPUTS, seed=0) -> SlipNet:
    rng = np.random.default_rng(seed)
    W = [rng.normal(size=(b, a + 1)) * 0.4 for a, b in zip(topology[:-1], topology[1:])]
    n = len(inputs)
    return SlipNet(W, rng.normal(size=n), rng.uniform(0.5, 2.0, n), 0.3, inputs, {"seed": seed})


def reference(net: SlipNet, x7: np.ndarray) -> float:
    """Eq. 3.4 written out with np.r_ (bias input first)."""
    h = (x7[[NET_INPUTS.index(n) for n in net.inputs]] - net.x_mean) / net.x_scale
    for k, W in enumerate(net.weights):
        h = W @ np.r_[1.0, h]
        if k < len(net.weights) - 1:
            h = np.tanh(h)
    return float(h[0]) * net.y_scale


# ----------------------------------------------------------------------------- numpy network

def test_normalisation_round_trip():
    lo = np.array([-0.4, -2000, -2000, -20, -20, -2, 0.0])
    hi = np.array([0.4, 2000, 2000, 20, 20, 2, 40.0])
    mean, scale = ranges_to_scaling(lo, hi)
    assert np.allclose((lo - mean) / scale, -1.0) and np.allclose((hi - mean) / scale, 1.0)
    x = np.random.default_rng(1).uniform(lo, hi, (100, 7))
    assert np.allclose(((x - mean) / scale) * scale + mean, x, rtol=0, atol=1e-12)


@pytest.mark.parametrize("topology, inputs", [((7, 20, 20, 1), NET_INPUTS), ((7, 15, 10, 1), NET_INPUTS),
                                              ((7, 20, 1), NET_INPUTS),
                                              ((6, 20, 20, 1), tuple(n for n in NET_INPUTS if n != "ax"))])
def test_kernel_matches_eq_3_4_and_round_trips_the_file(tmp_path, topology, inputs):
    net = random_net(topology, inputs)
    p = save_slip_net(net, tmp_path / "n.npz")
    with np.load(p, allow_pickle=False) as z:  # no pickled objects
        assert list(z["topology"]) == list(topology) and tuple(z["inputs"]) == inputs
    loaded = load_slip_net(p)
    assert loaded.meta == {"seed": 0}
    X = np.random.default_rng(2).normal(size=(50, 7))
    ref = np.array([reference(net, x) for x in X])
    assert np.allclose([loaded(x) for x in X], ref, rtol=0, atol=1e-12)
    assert np.allclose(loaded.batch(X), ref, rtol=0, atol=1e-12)
    est = NetSlip(load_slip_net(p))  # the ECU's estimator picks the network's columns of the 7-vector
    assert est.estimate(X[0], None) == pytest.approx(ref[0], abs=1e-12)


def test_cost_reproduces_thesis_6_6():
    c = random_net().cost()
    assert (c.mults, c.adds, c.activations, c.bytes) == (540, 601, 48, 4808)
    assert c.weights == 601
    e = random_net().cost("exact")
    assert (e.mults, e.adds, e.activations, e.bytes) == (560, 560, 40, 4808)
    s = random_net((7, 20, 1)).cost()
    assert (s.mults, s.adds, s.activations, s.bytes) == (140, 181, 28, 1448)


def test_evaluation_is_fast():
    import time

    net = random_net()
    x = np.random.default_rng(3).normal(size=7)
    net(x)
    best = 1e9
    for _ in range(5):
        t0 = time.perf_counter()
        for _ in range(2000):
            net(x)
        best = min(best, (time.perf_counter() - t0) / 2000)
    assert best < 20e-6, f"{best * 1e6:.1f} us per evaluation"


def test_bad_network_files_name_the_file_and_problem(tmp_path):
    with pytest.raises(ConfigError, match=r"missing\.npz: no trained slip-velocity network"):
        load_slip_net(tmp_path / "missing.npz")
    net = random_net()
    good = {f"W{k}": w for k, w in enumerate(net.weights)}
    good.update(x_mean=net.x_mean, x_scale=net.x_scale, y_scale=np.float64(0.3),
                inputs=np.array(NET_INPUTS), topology=np.array([7, 20, 20, 1]), meta=np.array("{}"))

    def write(name, **change):
        d = {**good, **change}
        for k in [k for k, v in change.items() if v is None]:
            del d[k]
        p = tmp_path / name
        np.savez(p, **d)
        return p

    cases = [
        (write("topo.npz", topology=np.array([7, 15, 20, 1])),
         r"topo\.npz: topology: weight shapes .* W0 is \(20, 8\), expected \(15, 8\)"),
        (write("layers.npz", topology=np.array([7, 20, 1])),
         r"layers\.npz: topology: .* needs weight layers W0\.\.W1"),
        (write("names.npz", inputs=np.array([*NET_INPUTS[:6], "throttle"])),
         r"names\.npz: unknown input names \['throttle'\]"),
        (write("count.npz", inputs=np.array(NET_INPUTS[:6])),
         r"count\.npz: topology: .* says 7 inputs but the file names 6"),
        (write("nokey.npz", x_scale=None), r"nokey\.npz: x_scale: missing"),
        (write("scale.npz", x_scale=np.zeros(7)), r"scale\.npz: .*x_scale non-zero"),
    ]
    for p, pattern in cases:
        with pytest.raises(ConfigError, match=pattern):
            load_slip_net(p)
    junk = tmp_path / "junk.npz"
    junk.write_text("not a zip")
    with pytest.raises(ConfigError, match=r"junk\.npz: not a network \.npz file"):
        load_slip_net(junk)
    pickled = tmp_path / "pickled.npz"
    np.savez(pickled, **{**good, "meta": np.array([{"a": 1}], dtype=object)})
    with pytest.raises(ConfigError, match=r"pickled\.npz: holds pickled objects"):
        load_slip_net(pickled)


# ----------------------------------------------------------------------------- torch training

def synthetic(n=2000, seed=0):
    rng = np.random.default_rng(seed)
    X = rng.uniform(-1.5, 1.5, (n, 7))
    return X, np.sin(X[:, 0]) + 0.5 * X[:, 1] * X[:, 2]


@pytest.mark.slow
def test_training_reaches_goal_and_export_matches_torch(tmp_path):
    pytest.importorskip("torch")
    from dil_app.training.train import export_network, train_network

    X, y = synthetic()
    seen = []
    r = train_network(X, y, goal=1e-3, time_cap=30.0, ranges="data", progress=lambda *a: seen.append(a))
    assert r.stop_reason == "goal" and r.mse <= 1e-3, (r.stop_reason, r.mse, r.epochs)
    assert seen[-1] == r.history[-1] and r.history[0][0] == 0
    assert [e for e, _, _ in r.history] == sorted({e for e, _, _ in r.history})
    r2 = train_network(X, y, goal=1e-3, time_cap=30.0, ranges="data")  # same seed, same network
    assert r2.epochs == r.epochs and np.array_equal(r2.weights[0], r.weights[0])
    p = export_network(r, tmp_path / "net.npz", {"data": "synthetic"})
    net = load_slip_net(p)
    assert net.meta["data"] == "synthetic" and net.meta["epochs"] == r.epochs
    Xt = np.random.default_rng(5).uniform(-2, 2, (300, 7))
    yt = r.torch_predict(Xt)
    assert np.allclose(net.batch(Xt), yt, rtol=0, atol=1e-6)
    assert np.allclose([net(x) for x in Xt], yt, rtol=0, atol=1e-6)


def test_training_without_an_input_and_one_hidden_layer(tmp_path):
    pytest.importorskip("torch")
    from dil_app.training.train import C31_RANGES, export_network, train_network

    X, y = synthetic(500)
    inputs = tuple(n for n in NET_INPUTS if n != "ax")
    r = train_network(X, y, hidden=(10,), inputs=inputs, goal=0.0, max_epochs=30, seed=3)
    assert r.stop_reason in ("epochs", "stalled") and r.topology == (6, 10, 1)
    lo, hi = C31_RANGES["speed"]  # C.3.1 ranges by default
    assert r.x_mean[-1] == (lo + hi) / 2 and r.x_scale[-1] == (hi - lo) / 2
    net = load_slip_net(export_network(r, tmp_path / "n.npz"))
    Xt = np.random.default_rng(6).uniform(-2, 2, (50, 7))
    cols = [NET_INPUTS.index(n) for n in inputs]
    assert np.allclose(net.batch(Xt), r.torch_predict(Xt[:, cols]), rtol=0, atol=1e-6)


def test_plot_training_curve(tmp_path):
    pytest.importorskip("torch")
    from dil_app.training.train import plot_training_curve

    png = plot_training_curve([(0, 1.0, 0.0), (1, 0.1, 0.1), (2, 1e-3, 0.2)], tmp_path / "c.png", goal=1e-3)
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


# ----------------------------------------------------------------------------- dil train

def write_data(path: Path, n_runs=3, n=300, seed=0) -> Path:
    rng = np.random.default_rng(seed)
    N = n_runs * n
    lo = np.array([-0.3, -200, -200, -10, -15, -1.2, 5.0])
    hi = np.array([0.3, 1000, 1000, 10, 15, 1.2, 35.0])
    X = rng.uniform(lo, hi, (N, 7))
    y = 0.2 * np.tanh(2 * (X[:, 0] * X[:, 6] / 1.6 - X[:, 5])) + 0.01 * X[:, 4] / 15
    np.savez(path, X=X, y=y, run=np.repeat(np.arange(n_runs), n).astype(np.int32),
             t=np.tile(np.arange(n) * 0.01, n_runs), gear=np.full(N, 2, np.int32),
             runs=np.array([f"run_{k}" for k in range(n_runs)]), inputs=np.array(NET_INPUTS),
             units=np.array(["rad", "N m", "N m", "m/s^2", "m/s^2", "rad/s", "m/s"]),
             meta=np.array(json.dumps({"format": "dil-app slip-angle-velocity training data 1",
                                       "source": "test"})))
    return path


def dil(*args, **kw):
    return subprocess.run([sys.executable, "-m", "dil_app.cli", *args], capture_output=True, text=True,
                          cwd=ROOT, timeout=300, **kw)


@pytest.mark.slow
def test_cli_train_end_to_end(tmp_path):
    pytest.importorskip("torch")
    data = write_data(tmp_path / "data.npz")
    out, png = tmp_path / "net.npz", tmp_path / "curve.png"
    r = dil("train", "--data", str(data), "--out", str(out), "--hidden", "8,8", "--goal", "1e-4",
            "--epochs", "200", "--time-cap", "20", "--plot", str(png), "--show", "50")
    assert r.returncode == 0, r.stderr
    assert "epoch     0" in r.stdout and "stopped:" in r.stdout and png.is_file()
    net = NetSlip(load_slip_net(out)).net
    assert net.topology == (7, 8, 8, 1)
    assert net.meta["command"].startswith("dil train") and len(net.meta["data_sha256"]) == 64
    r = dil("train", "--data", str(data), "--out", str(tmp_path / "noax.npz"), "--hidden", "6",
            "--drop-input", "ax", "--epochs", "5")
    assert r.returncode == 0, r.stderr
    assert load_slip_net(tmp_path / "noax.npz").inputs == tuple(n for n in NET_INPUTS if n != "ax")


@pytest.mark.parametrize("args, text", [
    (["--drop-input", "throttle"], "--drop-input: unknown input 'throttle'"),
    (["--hidden", "20,x"], "--hidden '20,x'"),
    (["--data", "/nonexistent/d.npz"], "/nonexistent/d.npz"),
])
@pytest.mark.slow
def test_cli_train_bad_input_is_one_line(args, text, tmp_path):
    pytest.importorskip("torch")
    r = dil("train", "--out", str(tmp_path / "n.npz"), *args)
    assert r.returncode == 2, (r.stdout, r.stderr)
    assert r.stderr.count("\n") == 1 and "Traceback" not in r.stderr and text in r.stderr


def test_cli_train_without_torch_is_one_line(tmp_path):
    code = ("import sys; sys.modules['torch'] = None; from dil_app.cli import main; "
            f"raise SystemExit(main(['train', '--out', {str(tmp_path / 'n.npz')!r}]))")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT, timeout=120)
    assert r.returncode == 2
    assert r.stderr.strip() == "dil: error: dil train needs torch: pip install 'dil-app[train]'"


def test_shipped_network_tracks_the_held_out_autocross_better_than_zero():
    """The shipped 7-20-20-1 network on a lap of the autocross that is not in its training data.

    Margin: its MSE is under a fifth of the zero estimate's (measured 2.0e-4 against
    1.7e-3, the held-out variance); and it fits its own training data to the goal it was
    trained to (1e-5, `dil train --goal 1e-5`).
    """
    from dil_app.config.vehicle_file import VEHICLES_DIR
    from dil_app.training.dataset import load_dataset

    net = load_slip_net(VEHICLES_DIR / "fs_racecar_slip_net.npz")
    held = load_dataset(VEHICLES_DIR / "training" / "fs_racecar_autocross_heldout.npz")
    assert "autocross" in " ".join(held.runs) or len(held.runs) == 1
    mse = float(np.mean((net.batch(held.X) - held.y) ** 2))
    zero = float(np.mean(held.y**2))
    assert mse < 0.2 * zero, (mse, zero)
    train = load_dataset(VEHICLES_DIR / "training" / "fs_racecar_slip_data.npz")
    assert float(np.mean((net.batch(train.X) - train.y) ** 2)) <= 1.05e-5
