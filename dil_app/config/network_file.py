"""Read and write the slip-angle-velocity network file (``vehicles/<car>_slip_net.npz``).

The format (arrays ``W0..Wn``, ``topology``, ``inputs``, ``x_mean``, ``x_scale``, ``y_scale``,
``meta``; and the first ECU commit's ``W1``/``W2``/``V`` file) is described in
:mod:`dil_app.ecu.slipnet`. Files are read with ``allow_pickle=False``; every problem is
one :class:`~dil_app.errors.ConfigError` naming the file (and the array at fault).
"""

from __future__ import annotations

import json
import zipfile
from pathlib import Path

import numpy as np

from dil_app.config.vehicle_file import VEHICLES_DIR
from dil_app.ecu.slipnet import NET_INPUTS, SlipNet
from dil_app.errors import ConfigError


def default_net_path(vehicle: str) -> Path:
    """The shipped network of a vehicle: ``vehicles/<vehicle>_slip_net.npz``.

    Args:
        vehicle: The vehicle file's stem (``fs_racecar``).

    Returns:
        The path (not checked for existence).
    """
    return VEHICLES_DIR / f"{vehicle}_slip_net.npz"


def load_slip_net(path: str | Path) -> SlipNet:
    """Read and validate a network file; every problem is one ConfigError naming the file.

    Args:
        path: The ``.npz`` file.

    Returns:
        The network, ready to evaluate.

    Raises:
        ConfigError: The file is missing, not a network ``.npz``, holds pickled objects, or
            its arrays do not fit together (naming the key when one is to blame).
    """
    p = Path(path)
    f = str(p)
    if not p.is_file():
        raise ConfigError(f, None, "no trained slip-velocity network; run dil train")
    if not zipfile.is_zipfile(p):
        raise ConfigError(f, None, "not a network .npz file (not a zip archive)")
    try:
        with np.load(p, allow_pickle=False) as z:
            d = {k: z[k] for k in z.files}
    except ValueError as e:
        if "pickle" in str(e):
            raise ConfigError(f, None, "holds pickled objects; a network file must not") from None
        raise ConfigError(f, None, f"not a network .npz file: {e}") from None
    except (OSError, zipfile.BadZipFile, EOFError) as e:
        raise ConfigError(f, None, f"not a network .npz file: {e}") from None
    if "W0" not in d and {"W1", "W2", "V"} <= set(d):
        return _legacy(d, f)
    missing = [k for k in ("W0", "topology", "inputs", "x_mean", "x_scale", "y_scale") if k not in d]
    if missing:
        raise ConfigError(f, missing[0], f"missing from the network file (keys: {', '.join(sorted(d))})")
    try:
        topo = [int(v) for v in np.asarray(d["topology"]).ravel()]
        inputs = tuple(str(s) for s in np.asarray(d["inputs"]).ravel())
        y_scale = float(np.asarray(d["y_scale"]).ravel()[0])
    except (TypeError, ValueError, IndexError) as e:
        raise ConfigError(f, None, f"unreadable topology / inputs / y_scale: {e}") from None
    if len(topo) < 2 or topo[-1] != 1 or min(topo) < 1:
        raise ConfigError(f, "topology", f"{topo}: expected [n_inputs, hidden..., 1]")
    if topo[0] != len(inputs):
        raise ConfigError(f, "topology", f"{topo} says {topo[0]} inputs but the file names "
                          f"{len(inputs)}: {list(inputs)}")
    layers = sorted(int(k[1:]) for k in d if k[:1] == "W" and k[1:].isdigit())
    if layers != list(range(len(topo) - 1)):
        raise ConfigError(f, "topology", f"{topo} needs weight layers W0..W{len(topo) - 2}, "
                          f"the file has {', '.join(f'W{k}' for k in layers)}")
    weights = [np.asarray(d[f"W{k}"]) for k in layers]
    for k, w in enumerate(weights):
        want = (topo[k + 1], topo[k] + 1)
        if w.shape != want:
            raise ConfigError(f, "topology", f"weight shapes {[tuple(x.shape) for x in weights]} "
                              f"do not fit topology {topo}: W{k} is {tuple(w.shape)}, expected {want}")
        if w.dtype.kind not in "fiu":
            raise ConfigError(f, f"W{k}", f"dtype {w.dtype} is not numeric")
    meta = {}
    if "meta" in d:
        try:
            meta = json.loads(str(np.asarray(d["meta"]).ravel()[0]))
        except (ValueError, IndexError) as e:
            raise ConfigError(f, "meta", f"not a JSON string: {e}") from None
    return SlipNet(weights, d["x_mean"], d["x_scale"], y_scale, inputs, meta, f)


def _legacy(d: dict, f: str) -> SlipNet:
    """The first ECU commit's file: W1, W2, V for the 7 inputs, optional scaling."""
    n = len(NET_INPUTS)
    W1, W2 = np.asarray(d["W1"], float), np.asarray(d["W2"], float)
    V = np.asarray(d["V"], float).ravel()
    h1, h2 = W1.shape[0], W2.shape[0]
    if W1.shape != (h1, n + 1) or W2.shape != (h2, h1 + 1) or V.shape != (h2 + 1,):
        raise ConfigError(f, None, f"weight shapes W1 {W1.shape}, W2 {W2.shape}, "
                          f"V {V.shape} do not fit {n} inputs")
    x_mean = d.get("x_mean", np.zeros(n))
    x_scale = d.get("x_scale", np.ones(n))
    y_scale = float(np.asarray(d.get("y_scale", 1.0)).ravel()[0])
    return SlipNet([W1, W2, V[None, :]], x_mean, x_scale, y_scale, NET_INPUTS,
               {"format": "legacy W1/W2/V"}, f)



def save_slip_net(net: SlipNet, path: str | Path) -> Path:
    """Write the ``.npz`` network file (no pickled objects), atomically (a ``.tmp`` renamed).

    Args:
        net: The network.
        path: The file to write (its folder is made when missing).

    Returns:
        The path written.
    """
    p = Path(path)
    p.parent.mkdir(parents=True, exist_ok=True)
    arrays = {f"W{k}": w for k, w in enumerate(net.weights)}
    arrays.update(x_mean=net.x_mean, x_scale=net.x_scale, y_scale=np.float64(net.y_scale),
                  inputs=np.array(net.inputs, dtype=str),
                  topology=np.array(net.topology, np.int64),
                  meta=np.array(json.dumps(net.meta, sort_keys=True)))
    tmp = p.with_name(p.name + ".tmp")
    with open(tmp, "wb") as f:
        np.savez(f, **arrays)
    tmp.replace(p)
    return p


__all__ = ["default_net_path", "load_slip_net", "save_slip_net"]
