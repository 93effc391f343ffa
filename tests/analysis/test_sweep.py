"""dil sweep: sampling from the seed, validation before any run, local pool = Dask, resume, failures."""

from __future__ import annotations

import csv
import textwrap
from pathlib import Path

import numpy as np
import pytest

from dil_app.analysis import sweep as SW
from dil_app.cli import main
from dil_app.config.sweep_file import SWEEPS_DIR
from dil_app.errors import ConfigError, DilError

TINY = """\
name: tiny
vehicle: fs_racecar
run:
  session: {course: acceleration, laps: 2}
parameters:
  body.mass: {normal: {mean: 207.0, sd: 25.0}}
  tires.scaling.LMUY: {uniform: {low: 0.9, high: 1.1}}
samples: 4
seed: 11
"""


def write(tmp_path: Path, text: str, name: str = "sweep.yaml") -> Path:
    p = tmp_path / name
    p.write_text(textwrap.dedent(text))
    return p


def table(path: Path, drop=("wall_s", "worker")) -> list[dict[str, str]]:
    with path.open(newline="") as f:
        return [{k: v for k, v in r.items() if k not in drop} for r in csv.DictReader(f)]


def test_sampling_reproducible_from_the_seed(tmp_path):
    a = SW.load_sweep(write(tmp_path, TINY))
    b = SW.load_sweep(write(tmp_path, TINY, "again.yaml"))
    draws = [SW.sample(a, i) for i in range(50)]
    assert draws == [SW.sample(b, i) for i in range(50)]
    assert [SW.sample(a, i) for i in reversed(range(50))] == draws[::-1]  # order does not matter
    assert SW.sample(a.with_samples(600), 3) == draws[3]  # nor the sample count
    assert SW.run_seed(11, 3) == SW.run_seed(11, 3) != SW.run_seed(12, 3)
    # another seed gives other draws; adding a parameter leaves the others' draws alone
    c = SW.load_sweep(write(tmp_path, TINY.replace("seed: 11", "seed: 12"), "c.yaml"))
    assert SW.sample(c, 0) != draws[0]
    d = SW.load_sweep(write(tmp_path, TINY.replace("parameters:\n", "parameters:\n  driver.mass: {list: [80]}\n"),
                            "d.yaml"))
    assert all(SW.sample(d, i)["body.mass"] == draws[i]["body.mass"] for i in range(10))
    m = np.array([SW.sample(a.with_samples(2000), i)["body.mass"] for i in range(2000)])
    assert abs(m.mean() - 207.0) < 2.0 and abs(m.std() - 25.0) < 2.0
    lm = np.array([SW.sample(a, i)["tires.scaling.LMUY"] for i in range(500)])
    assert lm.min() >= 0.9 and lm.max() <= 1.1
    # grid over several: full factorial, the last varying fastest; a list cycles
    g = SW.load_sweep(write(tmp_path, """\
        run: {session: {course: acceleration, laps: 1}}
        parameters:
          driver.mass: {list: [70, 80, 90]}
        grid:
          body.mass: [190, 210]
          tires.scaling.LMUY: {start: 0.9, stop: 1.1, num: 3}
        """, "g.yaml"))
    assert g.samples == 6
    pts = [SW.sample(g, i) for i in range(6)]
    assert [(p["body.mass"], p["tires.scaling.LMUY"]) for p in pts] == \
        [(190, 0.9), (190, 1.0), (190, 1.1), (210, 0.9), (210, 1.0), (210, 1.1)]
    assert [p["driver.mass"] for p in pts] == [70, 80, 90, 70, 80, 90]


@pytest.mark.parametrize("edit, field", [
    (("body.mass:", "body.masss:"), "parameters.body.masss"),
    (("tires.scaling.LMUY", "tires.scaling.LMUZ"), "parameters.tires.scaling.LMUZ"),
    (("body.mass:", "body.cg:"), "parameters.body.cg"),
    (("sd: 25.0", "sd: -25.0"), "parameters.body.mass.normal.sd"),
    (("low: 0.9, high: 1.1", "low: 1.1, high: 0.9"), "parameters.tires.scaling.LMUY.uniform.high"),
    (("samples: 4", "samples: 0"), "samples"),
    (("tires.scaling.LMUY", "ecu.svc.gain"), "parameters.ecu.svc.gain"),  # no controller
    (("mean: 207.0", "mean: -207.0"), "parameters"),  # the representative value is out of range
])
def test_bad_sweep_files_stop_before_any_run(tmp_path, capsys, edit, field):
    p = write(tmp_path, TINY.replace(*edit))
    with pytest.raises(ConfigError) as e:
        SW.load_sweep(p)
    assert e.value.field.startswith(field)
    out = tmp_path / "out.csv"
    assert main(["sweep", str(p), "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and field in err
    assert not out.exists()


@pytest.mark.slow
def test_bad_command_line_and_unreachable_cluster(tmp_path, capsys):
    p = write(tmp_path, TINY)
    out = tmp_path / "out.csv"
    assert main(["sweep", str(p), "--out", str(out), "--samples", "0"]) == 2
    assert "--samples" in capsys.readouterr().err
    assert main(["sweep", str(p), "--out", str(out), "--cluster", "tcp://127.0.0.1:9"]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and "tcp://127.0.0.1:9" in err and "cannot reach" in err
    assert not out.exists()


@pytest.mark.slow
def test_local_pool_and_dask_cluster_give_identical_tables(tmp_path):
    distributed = pytest.importorskip("distributed")
    sweep = SW.load_sweep(write(tmp_path, TINY))
    serial = SW.run_sweep(sweep, tmp_path / "serial.csv", workers=1, progress=None)
    pool = SW.run_sweep(sweep, tmp_path / "pool.csv", workers=2, progress=None)
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=False,
                                  dashboard_address=None) as cluster:
        dask = SW.run_sweep(sweep, tmp_path / "dask.csv", cluster=cluster.scheduler_address, progress=None)
        addresses = {w.address for w in cluster.workers.values()}
    assert serial.complete and pool.complete and dask.complete
    t = table(tmp_path / "serial.csv")
    assert [int(r["index"]) for r in t] == [0, 1, 2, 3]
    assert all(r["status"] == "ok" for r in t) and all(float(r["best_lap"]) > 3.5 for r in t)
    assert table(tmp_path / "pool.csv") == t
    assert table(tmp_path / "dask.csv") == t
    assert {r["worker"] for r in table(tmp_path / "dask.csv", drop=())} <= addresses
    # heavier masses are slower over 75 m
    m = np.array([float(r["body.mass"]) for r in t])
    lap = np.array([float(r["best_lap"]) for r in t])
    assert np.corrcoef(m, lap)[0, 1] > 0.9


@pytest.mark.slow
def test_resume_neither_repeats_nor_loses_runs(tmp_path):
    sweep = SW.load_sweep(write(tmp_path, TINY.replace("samples: 4", "samples: 6")))
    ref = SW.run_sweep(sweep, tmp_path / "ref.csv", workers=1, progress=None)
    assert ref.complete and ref.ran == 6
    out = tmp_path / "out.csv"
    seen = []

    def interrupt(line: str) -> None:
        if line.startswith("["):
            seen.append(line)
            if len(seen) == 3:
                raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        SW.run_sweep(sweep, out, workers=1, progress=interrupt)
    assert len(table(out)) == 3
    with out.open("a") as f:  # killed in the middle of writing a fourth row
        f.write("3,12345,207.0,1.0,o")
    again = SW.run_sweep(sweep, out, workers=1, progress=None)
    assert again.complete and again.skipped == 3 and again.ran == 3
    assert table(out) == table(tmp_path / "ref.csv")
    # a sub-study, then the full study resumes it: its runs are the first runs of the full one
    sub = SW.run_sweep(sweep.with_samples(2), tmp_path / "sub.csv", workers=1, progress=None)
    assert sub.complete and sub.ran == 2
    full = SW.run_sweep(sweep, tmp_path / "sub.csv", workers=1, progress=None)
    assert full.skipped == 2 and full.ran == 4
    assert table(tmp_path / "sub.csv") == table(tmp_path / "ref.csv")
    # a different sweep does not append to this table
    other = SW.load_sweep(write(tmp_path, TINY.replace("seed: 11", "seed: 5"), "other.yaml"))
    with pytest.raises(DilError, match="another sweep"):
        SW.run_sweep(other, out, workers=1, progress=None)


def test_a_failing_run_is_recorded_and_the_sweep_finishes(tmp_path, capsys):
    p = write(tmp_path, """\
        name: with a failure
        controller: svc
        run:
          maneuver: step_steer_left
        parameters:
          body.mass: {list: [207.0, -5.0, 215.0]}
          ecu.svc.gain: {list: [2500.0, 2500.0, 4000.0]}
        seed: 3
        samples: 3
        """)
    out = tmp_path / "m.csv"
    assert main(["sweep", str(p), "--out", str(out), "--workers", "1"]) == 0
    t = table(out)
    assert [r["index"] for r in t] == ["0", "1", "2"]
    assert t[1]["status"].startswith("failed:") and "body.mass" in t[1]["status"]
    assert t[0]["status"] == "ok" and t[2]["status"] == "ok" and float(t[0]["peak_ay"]) > 5
    assert t[1]["ecu.svc.gain"] == "2500.0" and t[1]["peak_ay"] == ""
    printed = capsys.readouterr().out
    assert "1 failed" in printed and (tmp_path / "m.png").exists()


def test_ecu_calibration_parameters_reach_the_controller():
    sweep = SW.load_sweep(SWEEPS_DIR / "mass_sensitivity.yaml")
    assert (sweep.samples, sweep.laps, sweep.seed) == (600, 30, 207)
    assert sweep.params[0].path == "body.mass" and sweep.params[0].args == (207.0, 25.0)
    assert sweep.params[0].unit == "kg"
    cal = SW.calibration({"ecu.svc.gain": 1234.0, "ecu.shaping.rise_limit": 50.0, "body.mass": 1.0})
    assert cal.svc.gain == 1234.0 and cal.shaping.rise_limit == 50.0 and cal.ytc.gain == 5000.0
    assert SW.vehicle_overrides({"body.mass": 1.0, "tires.scaling.LMUY": 0.9, "ecu.svc.gain": 1.0}) == \
        {"body": {"mass": 1.0}, "tires": {"scaling": {"LMUY": 0.9}}}


PLUGIN = """\
open({marker!r}, "a").close()  # the module's top level: runs only if the sweep is trusted


class Stiff:
    def command(self, inp):
        return 2000.0
"""


def test_a_sweep_file_naming_a_plugin_runs_no_code_unless_trusted(tmp_path, capsys):
    """A data file names built-in controllers only: its plug-in is refused, nothing imported."""
    marker = tmp_path / "plugin_ran"
    (tmp_path / "ctl.py").write_text(PLUGIN.format(marker=str(marker)))
    p = write(tmp_path, TINY + f"controller: {tmp_path / 'ctl.py'}:Stiff\n")
    with pytest.raises(ConfigError) as e:
        SW.load_sweep(p)
    assert (e.value.file, e.value.field) == (str(p), "controller") and "nothing was imported" in e.value.message
    out = tmp_path / "out.csv"
    assert main(["sweep", str(p), "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and str(p) in err and "controller" in err and "plug-in" in err
    assert not marker.exists() and not out.exists()
    # a module name is refused the same way (tests.plugin_controller is importable here)
    q = write(tmp_path, TINY + "controller: tests.plugin_controller:Constant\n", "module.yaml")
    with pytest.raises(ConfigError, match="nothing was imported"):
        SW.load_sweep(q)
    # built-in names stay allowed; a trusted file's plug-in is loaded (its top level runs)
    assert SW.load_sweep(write(tmp_path, TINY + "controller: svc\n", "svc.yaml")).controller == "svc"
    trusted = SW.load_sweep(p, trust_plugins=True)
    assert marker.exists() and trusted.controller == f"{tmp_path / 'ctl.py'}:Stiff"
