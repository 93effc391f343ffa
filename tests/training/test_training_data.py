"""Training data of the slip-angle-velocity network: format, the ECU's view, targets, files, laps, CLI."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from dil_app.config.ecu_calibration import load_ecu
from dil_app.config.maneuver_file import load_maneuver
from dil_app.config.vehicle_file import VEHICLES_DIR, load_vehicle
from dil_app.driver.maneuver_driver import run_maneuver
from dil_app.ecu.ecu import SIGNAL_UNITS, SIGNALS, EcuConfig
from dil_app.ecu.estimators import NET_INPUTS
from dil_app.errors import ConfigError
from dil_app.record.csv_writer import CsvWriter, read_csv
from dil_app.training.dataset import (
    ECU_SIGNAL,
    INPUT_UNITS,
    STARTUP_DROP,
    TRAINING_MANEUVERS,
    DataSet,
    concat,
    dataset_from_laps,
    load_dataset,
    make_training_data,
    save_dataset,
)
from dil_app.vehicle import layout as L

ROOT = Path(__file__).resolve().parents[2]
SHIPPED = VEHICLES_DIR / "training" / "fs_racecar_slip_data.npz"
col = SIGNALS.index


@pytest.fixture(scope="module")
def fresh():
    """Two maneuvers collected afresh (run 0 uses sensor seed 0, run 1 seed 1)."""
    return make_training_data(maneuvers=("step_steer_left", "lane_change_right"))


@pytest.fixture(scope="module")
def lap_files(car, tmp_path_factory):
    """One autopilot lap of autocross_2007 with the ECU in the loop, written as dil autopilot does."""
    from dil_app.config.course_file import load_course
    from dil_app.runtime.session import learning_session, write_laps

    folder = tmp_path_factory.mktemp("laps")
    ecu = load_ecu(car, EcuConfig(controller="ytdc"))
    laps, _ = learning_session(car, load_course("autocross_2007"), 1, ecu)
    ecu.close()
    with_ecu = write_laps(laps, folder / "with_ecu")
    # the same lap without the ECU columns (a lap recorded with a fixed --coupling)
    plain = folder / "plain" / "lap_01.csv"
    with CsvWriter(plain) as w:
        w.write(laps[0].outputs)
    return with_ecu[0], plain


# ------------------------------------------------------------------------ the shipped data set

def test_shipped_data_set_shapes_units_and_provenance():
    assert SHIPPED.stat().st_size < 5e6
    ds = load_dataset(SHIPPED)
    n = len(ds.y)
    assert ds.X.shape == (n, 7) and ds.X.dtype == np.float64 and ds.y.dtype == np.float64
    assert ds.t.shape == ds.run.shape == ds.gear.shape == (n,)
    assert ds.inputs == NET_INPUTS == ("road_wheel_angle", "axle_torque_front", "axle_torque_rear",
                                       "ax", "ay", "yaw_rate", "speed")
    assert ds.units == INPUT_UNITS == tuple(SIGNAL_UNITS[ECU_SIGNAL[k]] for k in NET_INPUTS)
    assert ds.units == ("rad", "N m", "N m", "m/s^2", "m/s^2", "rad/s", "m/s")
    assert ds.runs == TRAINING_MANEUVERS
    lengths = ds.run_lengths()
    assert sum(lengths.values()) == n and all(v > 500 for v in lengths.values())
    assert np.isfinite(ds.X).all() and np.isfinite(ds.y).all()
    # every run covers its maneuver from 0.1 s to its end at 100 Hz, in order
    for k, name in enumerate(ds.runs):
        t = ds.t[ds.run == k]
        assert t[0] == pytest.approx(STARTUP_DROP) and np.allclose(np.diff(t), 0.01)
        assert np.all(np.diff(np.flatnonzero(ds.run == k)) == 1)
    m = ds.meta
    assert m["vehicle"]["path"] == "vehicles/fs_racecar.yaml" and len(m["vehicle"]["sha256"]) == 64
    assert m["controller"] == "ytdc" and m["seed"] == 0 and m["sample_rate_hz"] == 100.0
    assert m["dil_app_version"] and m["command"].startswith("dil train-data")
    assert [r["name"] for r in m["maneuvers"]] == list(TRAINING_MANEUVERS)
    assert all(r["status"] == "completed" for r in m["maneuvers"])
    assert [r["samples"] for r in m["maneuvers"]] == list(lengths.values())
    # the file needs no pickle; meta is a JSON string
    with np.load(SHIPPED, allow_pickle=False) as z:
        assert json.loads(str(z["meta"]))["format"] == m["format"]
        assert z["run"].dtype == np.int32 and list(z["inputs"]) == list(NET_INPUTS)
    # both directions of each maneuver: the targets balance (3.6.6.2)
    assert abs(ds.y.mean()) < 0.01 and ds.y.max() > 0.2 and ds.y.min() < -0.2


# ------------------------------------------------------------------------ what the samples are

def test_inputs_are_the_ecus_view_and_targets_the_true_slip_velocity(car, fresh):
    assert fresh.runs == ("step_steer_left", "lane_change_right")
    assert fresh.meta["vehicle"]["sha256"] == load_vehicle(None).sha256
    assert fresh.meta["maneuvers"][1]["sensor_seed"] == 1
    ecu = load_ecu(car, EcuConfig(controller="ytdc", estimator="oracle", seed=0))
    r = run_maneuver(car, load_maneuver("step_steer_left"), ecu)
    ecu.close()
    E, O = r.ecu, r.rows
    one = fresh.of_run("step_steer_left")
    # ECU tick k (at ecu_time) read the output row of the end of tick k-1: that row is the truth
    k = np.flatnonzero(E[:, col("ecu_time")] >= STARTUP_DROP - 1e-9)
    assert len(one.y) == len(k) == len(E) - 10
    assert np.allclose(O[k - 1, L.O_TIME], E[k, col("ecu_time")], atol=1e-9)
    np.testing.assert_array_equal(one.t, E[k, col("ecu_time")])
    np.testing.assert_array_equal(one.y, O[k - 1, L.O_BETA_RATE])
    np.testing.assert_array_equal(one.y, E[k, col("slip_rate_est")])  # the oracle read the same row
    np.testing.assert_array_equal(one.gear, O[k - 1, L.O_GEAR].astype(int))
    for i, name in enumerate(NET_INPUTS):
        np.testing.assert_array_equal(one.X[:, i], E[k, col(ECU_SIGNAL[name])])
    # the ECU's speed (GPS + integrated ax), not the simulator's
    speed = one.X[:, NET_INPUTS.index("speed")]
    true = O[k - 1, L.O_SPEED]
    assert not np.array_equal(speed, true)
    assert 0.0 < np.abs(speed - true).max() < 1.0
    # the IMU channels are quantised and noisy, not the model's
    assert not np.array_equal(one.X[:, NET_INPUTS.index("ay")], O[k - 1, L.O_AY])


def test_save_load_round_trip_and_concat(fresh, tmp_path):
    p = save_dataset(fresh, tmp_path / "sub" / "data.npz")
    back = load_dataset(p)
    for name in ("X", "y", "t", "run", "gear"):
        np.testing.assert_array_equal(getattr(back, name), getattr(fresh, name))
    assert back.runs == fresh.runs and back.inputs == fresh.inputs and back.units == fresh.units
    assert back.meta == json.loads(json.dumps(fresh.meta))
    # a name without .npz is kept as given
    q = save_dataset(fresh, tmp_path / "data.bin")
    assert q.exists() and load_dataset(q).runs == fresh.runs
    both = concat(fresh, back)
    assert len(both) == 2 * len(fresh) and both.runs == fresh.runs * 2
    assert both.run.max() == 3 and both.of_run("lane_change_right").runs == ("lane_change_right",)
    assert len(both.meta["parts"]) == 2


def _write(path: Path, **arrays) -> Path:
    with open(path, "wb") as f:
        np.savez(f, **arrays)
    return path


def _arrays(ds: DataSet) -> dict:
    return {"X": ds.X.copy(), "y": ds.y.copy(), "t": ds.t.copy(), "run": ds.run.copy(),
            "gear": ds.gear.copy(),
            "runs": np.array(ds.runs), "inputs": np.array(ds.inputs), "units": np.array(ds.units),
            "meta": np.array(json.dumps(ds.meta))}


@pytest.mark.parametrize("change,message", [
    (lambda a: a["X"].__setitem__((np.array([5, 9, 40]), 2), np.nan), "X has NaN in 3 rows"),
    (lambda a: a["y"].__setitem__(7, np.inf), "y has infinite values in 1 row"),
    (lambda a: a.__setitem__("inputs", np.array(NET_INPUTS[::-1])), "wrong columns: speed, yaw_rate"),
    (lambda a: a.__setitem__("units", np.array(["deg", *INPUT_UNITS[1:]])), "wrong units: deg"),
    (lambda a: a.__setitem__("X", a["X"][:, :6]), "shape"),
    (lambda a: a.__setitem__("y", a["y"][:-1]), "different lengths"),
    (lambda a: a.pop("gear"), "missing arrays: gear"),
    (lambda a: a.__setitem__("meta", np.array("{not json")), "not JSON"),
    (lambda a: a.__setitem__("run", a["run"] + 5), "outside the 2 runs"),
])
def test_bad_data_files_name_the_file_and_the_problem(fresh, tmp_path, change, message):
    a = _arrays(fresh)
    change(a)
    p = _write(tmp_path / "bad.npz", **a)
    with pytest.raises(ConfigError) as e:
        load_dataset(p)
    assert str(p) in str(e.value) and message in str(e.value)
    assert "\n" not in str(e.value)


def test_missing_or_garbage_data_file(tmp_path):
    with pytest.raises(ConfigError, match="file not found") as e:
        load_dataset(tmp_path / "none.npz")
    assert "none.npz" in str(e.value)
    g = tmp_path / "garbage.npz"
    g.write_text("time,speed\n1,2\n")
    with pytest.raises(ConfigError, match="not a training-data .npz file") as e:
        load_dataset(g)
    assert "garbage.npz" in str(e.value)
    # an object array would need pickle: refused, not unpickled
    o = _write(tmp_path / "pickled.npz", X=np.array([{"a": 1}], dtype=object))
    with pytest.raises(ConfigError, match="pickled.npz"):
        load_dataset(o)


# ------------------------------------------------------------------------ recorded laps as data

def test_autopilot_lap_with_the_ecu_as_training_data(lap_files):
    lap, _plain = lap_files
    ds = dataset_from_laps([lap])
    names, data = read_csv(lap)
    c = {n: i for i, n in enumerate(names)}
    assert ds.runs == (f"lap:{lap.parent.name}/lap_01",)
    # ECU tick k pairs with the row before it; the first 0.1 s (10 ticks) after power-up dropped
    assert len(ds) == len(data) - 10
    assert ds.t[0] == pytest.approx(data[0, c["ecu_time"]] + STARTUP_DROP)
    k = np.searchsorted(data[:, c["ecu_time"]], ds.t)
    np.testing.assert_array_equal(ds.X[:, NET_INPUTS.index("speed")], data[k, c["speed_est"]])
    np.testing.assert_array_equal(ds.y, data[k - 1, c["beta_rate"]])
    np.testing.assert_allclose(data[k - 1, c["time"]], ds.t, atol=1e-6)
    np.testing.assert_array_equal(ds.y, data[k, c["slip_rate_est"]])  # the oracle ECU agrees
    assert ds.meta["laps"][0]["path"].endswith("lap_01.csv") and len(ds.meta["laps"][0]["sha256"]) == 64
    assert np.abs(ds.y).max() > 0.1 and set(np.unique(ds.gear)) >= {1, 2}
    # laps added to the maneuvers: one more run, provenance of both
    both = make_training_data(maneuvers=("lane_change_left",), laps=[lap])
    assert both.runs == ("lane_change_left", ds.runs[0])
    np.testing.assert_array_equal(both.X[both.run == 1], ds.X)
    assert both.meta["controller"] == "ytdc" and both.meta["laps"][0]["samples"] == len(ds)


def test_laps_without_ecu_columns_or_missing_are_refused(lap_files, tmp_path):
    _lap, plain = lap_files
    with pytest.raises(ConfigError, match="no ECU columns") as e:
        dataset_from_laps([plain])
    assert str(plain) in str(e.value)
    with pytest.raises(ConfigError, match="file not found"):
        dataset_from_laps([tmp_path / "lap_99.csv"])
    # checked before any maneuver is driven
    with pytest.raises(ConfigError, match="no ECU columns"):
        make_training_data(maneuvers=TRAINING_MANEUVERS, laps=[plain])


# ------------------------------------------------------------------------ the command

def test_cli_train_data_writes_a_loadable_file(tmp_path, capsys):
    from dil_app.cli import main

    out = tmp_path / "d.npz"
    assert main(["train-data", "--seed", "3", "--out", str(out)]) == 0
    text = capsys.readouterr().out
    ds = load_dataset(out)
    assert ds.runs == TRAINING_MANEUVERS and ds.meta["seed"] == 3
    assert ds.meta["command"] == f"dil train-data --vehicle fs_racecar --controller ytdc --seed 3 --out {out}"
    assert "corner_exit_left" in text and "axle_torque_rear" in text and "wall" in text


def test_cli_exit_2_on_a_bad_laps_file(lap_files, tmp_path):
    _lap, plain = lap_files
    for bad, why in ((tmp_path / "nope.csv", "file not found"), (plain, "no ECU columns")):
        r = subprocess.run([sys.executable, "-m", "dil_app.cli", "train-data", "--laps", str(bad),
                            "--out", str(tmp_path / "x.npz")],
                           capture_output=True, text=True, cwd=ROOT, timeout=300)
        assert r.returncode == 2, r.stderr
        assert r.stderr.count("\n") == 1 and str(bad) in r.stderr and why in r.stderr
        assert not (tmp_path / "x.npz").exists()
