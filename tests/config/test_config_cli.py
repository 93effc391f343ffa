"""Vehicle/input file validation, the `dil` command's errors, determinism and divergence handling."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from dil_app.config.inputs_file import load_inputs
from dil_app.config.vehicle_file import VEHICLES_DIR, load_vehicle
from dil_app.errors import ConfigError
from dil_app.record.csv_writer import read_csv
from dil_app.vehicle.params import HaldexCoupling, NoCoupling, ViscousCoupling

ROOT = Path(__file__).resolve().parents[2]
MAIN = VEHICLES_DIR / "fs_racecar.yaml"


def dil(*args: str, cwd: Path | None = None) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "dil_app.cli", *args], capture_output=True, text=True,
                          cwd=cwd or ROOT, timeout=300)


def write_variant(tmp_path: Path, old: str, new: str) -> Path:
    text = MAIN.read_text()
    assert old in text, old
    p = tmp_path / "variant.yaml"
    p.write_text(text.replace(old, new, 1).replace("tires/fsae_20x7-13.tir", str(VEHICLES_DIR / "tires/fsae_20x7-13.tir")))
    return p


def test_three_shipped_vehicles_share_their_base():
    awd, passive, rwd = (load_vehicle(n) for n in ("fs_racecar", "fs_racecar_passive", "fs_racecar_rwd"))
    assert isinstance(awd.params.coupling, HaldexCoupling)
    assert isinstance(passive.params.coupling, ViscousCoupling)
    assert isinstance(rwd.params.coupling, NoCoupling)
    # inherited, not copied: the derived files change only what 3.8 changes
    assert passive.params.suspension == awd.params.suspension
    assert rwd.params.engine == awd.params.engine
    assert rwd.params.mass_removed.mass == 25.0
    assert len((VEHICLES_DIR / "fs_racecar_passive.yaml").read_text().splitlines()) < 25
    assert awd.sha256 != passive.sha256


@pytest.mark.parametrize("old,new,field", [
    ("  mass: 207.0 ", "  mass: -207.0 ", "body.mass"),
    ("  wheelbase: 1.64 ", "  wheelbase: 0.0 ", "geometry.wheelbase"),
    ("  type: haldex", "  type: torsen", "coupling.type"),
    ("    wheel_rate: 20700.0", "    wheel_rat: 20700.0", "suspension.front.wheel_rat"),
    ("  rev_limit: 13500.0 ", "  rev_limit: fast ", "engine.rev_limit"),
    ("  front_bias: 0.66 ", "  front_bias: 1.66 ", "brakes.front_bias"),
    ("  ratios: [5.364, 3.852, 3.082, 2.625, 2.327, 2.092]", "  ratios: []", "gearbox.ratios"),
    ("  max_torque: 130.0 ", "", "clutch.max_torque"),
])
def test_bad_vehicle_field_names_file_and_field(tmp_path, old, new, field):
    p = write_variant(tmp_path, old, new)
    with pytest.raises(ConfigError) as e:
        load_vehicle(p)
    assert str(p) in str(e.value) and field in str(e.value)


def test_yaml_syntax_error_names_line(tmp_path):
    p = tmp_path / "broken.yaml"
    p.write_text("body:\n  mass: [1, 2\n")
    with pytest.raises(ConfigError, match=r"broken.yaml: YAML syntax error: line \d+"):
        load_vehicle(p)


def test_base_loop_is_reported(tmp_path):
    (tmp_path / "a.yaml").write_text("base: b.yaml\n")
    (tmp_path / "b.yaml").write_text("base: a.yaml\n")
    with pytest.raises(ConfigError, match="inheritance loop"):
        load_vehicle(tmp_path / "a.yaml")


def test_bad_input_script_fields(tmp_path):
    p = tmp_path / "in.yaml"
    p.write_text("duration: 2\nthrottle: [[0, 0], [1, 1.5]]\n")
    with pytest.raises(ConfigError, match=r"in.yaml: throttle\[1\]: value must be within 0.0..1.0"):
        load_inputs(p)
    p.write_text("duration: 2\nsteering_wheel: [[1, 0], [0.5, 10]]\n")
    with pytest.raises(ConfigError, match="steering_wheel: times must not decrease"):
        load_inputs(p)
    p.write_text("duration: 0\n")
    with pytest.raises(ConfigError, match="duration: must be > 0.0 s"):
        load_inputs(p)


def test_cli_bad_input_is_one_line_exit_2(tmp_path):
    p = write_variant(tmp_path, "  type: haldex", "  type: haldx")
    r = dil("sim", "--vehicle", str(p), "--out", str(tmp_path / "o.csv"))
    assert r.returncode == 2
    assert r.stderr.count("\n") == 1 and "Traceback" not in r.stderr
    assert "coupling.type" in r.stderr and str(p) in r.stderr
    assert not (tmp_path / "o.csv").exists()  # validated before anything runs
    r = dil("sim", "--inputs", str(tmp_path / "missing.yaml"))
    assert r.returncode == 2 and "missing.yaml: file not found" in r.stderr


SCRIPT = """
duration: 3.0
start: {speed: 0.0, gear: 1}
output_rate: 100
clutch: [[0, 1], [0.3, 1], [0.7, 0]]
throttle: [[0, 0.4], [0.5, 1.0]]
steering_wheel: [[0, 0], [1.5, 0], [2.0, 30]]
gear: [[0, 1], [2.5, 2]]
coupling_command: [[0, 2000]]
"""


@pytest.mark.slow
def test_sim_writes_csv_and_is_deterministic(tmp_path):
    inp = tmp_path / "in.yaml"
    inp.write_text(SCRIPT)
    outs = []
    for k in range(2):
        out = tmp_path / f"o{k}.csv"
        r = dil("sim", "--inputs", str(inp), "--out", str(out))
        assert r.returncode == 0, r.stderr
        outs.append(out.read_bytes())
    assert outs[0] == outs[1]  # bit-identical
    names, data = read_csv(tmp_path / "o0.csv")
    assert data.shape == (300, len(names))
    col = {n: i for i, n in enumerate(names)}
    assert np.isclose(data[-1, col["time"]], 3.0)
    assert data[-1, col["speed"]] > 10.0  # it drove off
    assert data[-1, col["gear"]] == 2
    assert data[-1, col["yaw_rate"]] > 0.1  # turning left under positive steering


def test_divergence_stops_with_step_and_quantity_and_keeps_output(tmp_path):
    # dampers at the top of their plausible range (1e5 N s/m) at the coarsest step (5 ms) make the
    # explicit suspension blow up: c dt / m_unsprung ~ 38, far beyond the ~2 it is stable to
    # (a wheel rate of 5e7 N/m did it before wheel rates were bounded)
    v = tmp_path / "unstable.yaml"
    v.write_text(f"base: {MAIN}\nsuspension:\n  front: {{wheel_rate: 1.0e+6, damper_bump: 1.0e+5, "
                 "damper_rebound: 1.0e+5}\nnumerics: {dt: 0.005}\n")
    inp = tmp_path / "in.yaml"
    inp.write_text("duration: 5.0\n")
    out = tmp_path / "o.csv"
    r = dil("sim", "--vehicle", str(v), "--inputs", str(inp), "--out", str(out))
    assert r.returncode == 3
    assert "diverged at step" in r.stderr and "is not finite" in r.stderr and "Traceback" not in r.stderr
    names, data = read_csv(out)
    assert 0 < len(data) < 500 and np.isfinite(data[0]).all()
