"""The file readers of dil_app.config: a bad field is one ConfigError naming the file and the field.

One table per format family (course, maneuver, ECU calibration, CAN, network, sound preset,
sweep): a shipped file with one edit, the field the error must name and words of its message.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest

from dil_app.config import can_file, course_file, ecu_calibration, maneuver_file, network_file, sound_file
from dil_app.config.sweep_file import load_sweep_file
from dil_app.ecu.ecu import Ecu, EcuCalibration, EcuConfig
from dil_app.errors import ConfigError
from dil_app.schema import build, quantity

ROOT = Path(__file__).resolve().parents[2]


def variant(tmp_path: Path, src: Path, old: str, new: str, name: str | None = None) -> Path:
    text = src.read_text()
    assert old in text, old
    p = tmp_path / (name or src.name)
    p.write_text(text.replace(old, new, 1))
    return p


def check(e: pytest.ExceptionInfo, path: Path, field: str | None, words: str) -> None:
    err = e.value
    assert err.file == str(path), str(err)
    assert err.field == field, str(err)
    assert words in err.message and "\n" not in str(err), str(err)


# --------------------------------------------------------------------------- course files

COURSE = ROOT / "tracks" / "acceleration.yaml"


@pytest.mark.parametrize("old, new, field, words", [
    ("width: 5.0", "width: -5.0", "road.width", "must be > 0.0 m"),
    ("mu_road: 0.8", "mu_raod: 0.8", "road.mu_raod", "did you mean 'mu_road'"),
    ("  - straight: {length: 100.0}", "  - curve: {length: 100.0}", "segments[1]", "unknown segment type 'curve'"),
    ("  - straight: {length: 100.0}", "  - turn_left: {radius: 10.0}", "segments[1].turn_left.angle",
     "missing required field [deg]"),
    ("finish_line: 75.3", "finish_line: 500.0", "timing.finish_line", "must lie on the course"),
    ("runoff: 20.0", "runoff: far", "runoff", "must be a number"),
])
def test_course_file_errors(tmp_path, old, new, field, words):
    p = variant(tmp_path, COURSE, old, new)
    with pytest.raises(ConfigError) as e:
        course_file.load_course(p)
    check(e, p, field, words)


def test_unknown_course_name_lists_the_shipped_ones():
    with pytest.raises(ConfigError, match="no such course; shipped courses: .*autocross_2007"):
        course_file.load_course("nurburgring")


# --------------------------------------------------------------------------- maneuver files

MANEUVER = ROOT / "tracks" / "maneuvers" / "step_steer_left.yaml"


@pytest.mark.parametrize("old, new, field, words", [
    ("steer: {to: 60.0, over: 0.2}", "steer: {to: 60.0, over: -0.2}", "events[1].steer.over", "must be >= 0.0 s"),
    ("direction: left", "direction: up", "direction", "must be left or right"),
    ("  - at: 3.5", "  - at: 3.5\n    brake: 1.0", "events[1].brake", "unknown event key"),
    ("road_mu: 0.8", "road_mu: 3.0", "road_mu", "must be <= 2.0"),
    ("response: {start: step, end: centre}", "response: {start: stepp, end: centre}", "analysis.response.start",
     "no event labelled 'stepp'"),
])
def test_maneuver_file_errors(tmp_path, old, new, field, words):
    p = variant(tmp_path, MANEUVER, old, new)
    with pytest.raises(ConfigError) as e:
        maneuver_file.load_maneuver(p)
    check(e, p, field, words)


# --------------------------------------------------------------------------- ECU calibration files

SENSORS = ecu_calibration.DEFAULT_SENSORS
CONTROLLERS = ecu_calibration.DEFAULT_CALIBRATION
FAULTS = ecu_calibration.FAULTS_YAML


@pytest.mark.parametrize("loader, src, old, new, field, words", [
    ("load_sensor_params", SENSORS, "period: 0.010", "period: 0.0", "imu.period", "must be > 0.0 s"),
    ("load_sensor_params", SENSORS, "noise_ax: 0.02", "noise_axx: 0.02", "imu.noise_axx", "did you mean 'noise_ax'"),
    ("load_estimator_calibration", SENSORS, "yaw_error: target - measured", "yaw_error: sideways",
     "estimators.yaw_error", "must be one of 'target - measured'"),
    ("load_controller_calibration", CONTROLLERS, "gain: 2500.0", "gain: -2500.0", "svc.gain", "must be >= 0.0"),
    ("load_fault_params", FAULTS, "imu_timeout: 0.030", "imu_timeout: soon", "imu_timeout", "must be a number"),
    ("load_fault_params", FAULTS, "recover_ticks: 10", "recover_ticks: 0", "recover_ticks", "must be >= 1 ticks, got 0"),
])
def test_ecu_calibration_errors(tmp_path, loader, src, old, new, field, words):
    p = variant(tmp_path, src, old, new)
    with pytest.raises(ConfigError) as e:
        getattr(ecu_calibration, loader)(p)
    check(e, p, field, words)


def test_controller_calibration_overrides_are_checked_too():
    cal = ecu_calibration.load_controller_calibration(overrides={"svc": {"gain": 1234.0}})
    assert cal.svc.gain == 1234.0 and cal.path == str(CONTROLLERS)
    with pytest.raises(ConfigError) as e:
        ecu_calibration.load_controller_calibration(overrides={"svc": {"gain": -1.0}})
    check(e, CONTROLLERS, "svc.gain", "must be >= 0.0")


def test_load_ecu_builds_the_ecu_from_typed_calibration(car):
    ecu = ecu_calibration.load_ecu(car, EcuConfig(controller="ytdc"))
    cal = ecu.calibration
    assert isinstance(cal, EcuCalibration) and cal.net is None  # oracle: no network read
    assert cal.controllers.path == str(CONTROLLERS) and set(cal.codecs) >= {"IMU_Ax", "LSC_Command"}
    with pytest.raises(dataclasses.FrozenInstanceError):
        cal.net = None  # type: ignore[misc]
    # the ECU itself reads nothing: the same calibration makes the same ECU
    other = Ecu(car, EcuConfig(controller="ytdc"), calibration=cal)
    assert other.faults.params == cal.faults and other.sensors.p is cal.sensors
    net = ecu_calibration.load_ecu(car, EcuConfig(controller="svc", estimator="net"))
    assert net.calibration.net is not None and net.estimator.slip.net is net.calibration.net
    with pytest.raises(ConfigError, match=r"nope\.npz: no trained slip-velocity network"):
        ecu_calibration.load_ecu(car, EcuConfig(estimator="net", net_path=str(ROOT / "nope.npz")))


# --------------------------------------------------------------------------- CAN files

def test_can_config_errors(tmp_path):
    p = variant(tmp_path, can_file.CAN_YAML, "bitrate: 500000", "bitrate: 0")
    with pytest.raises(ConfigError) as e:
        can_file.load_can_config(p)
    check(e, p, "bitrate", "must be > 0 bit/s")
    p.write_text("- virtual\n")
    with pytest.raises(ConfigError) as e:
        can_file.load_can_config(p)
    check(e, p, None, "must be a mapping of fields")


def test_dbc_errors(tmp_path):
    p = tmp_path / "missing.dbc"
    with pytest.raises(ConfigError) as e:
        can_file.load_can_codecs(p)
    check(e, p, None, "file not found")
    p = tmp_path / "no_command.dbc"
    p.write_text(can_file.DBC_PATH.read_text().replace("LSC_Command", "LSC_Cmd"))  # a valid DBC, renamed
    with pytest.raises(ConfigError) as e:
        can_file.load_can_codecs(p)
    check(e, p, None, "missing message(s) LSC_Command")


# --------------------------------------------------------------------------- network files

def test_network_file_errors(tmp_path):
    net = network_file.load_slip_net(network_file.default_net_path("fs_racecar"))
    p = network_file.save_slip_net(net, tmp_path / "n.npz")
    with np.load(p, allow_pickle=False) as z:
        arrays = {k: z[k] for k in z.files}
    bad = tmp_path / "bad.npz"
    np.savez(bad, **{**arrays, "W1": arrays["W1"][:, :5]})
    with pytest.raises(ConfigError) as e:
        network_file.load_slip_net(bad)
    check(e, bad, "topology", "W1 is (20, 5)")
    np.savez(bad, **{k: v for k, v in arrays.items() if k != "y_scale"})
    with pytest.raises(ConfigError) as e:
        network_file.load_slip_net(bad)
    check(e, bad, "y_scale", "missing from the network file")


# --------------------------------------------------------------------------- sound presets

def test_sound_preset_errors(tmp_path):
    p = variant(tmp_path, sound_file.SOUNDS_DIR / "gsxr600.yaml", "cylinders: 4 ", "cylinders: 0 ")
    with pytest.raises(ConfigError) as e:
        sound_file.load_sound_preset(p)
    check(e, p, "engine.cylinders", "must be >= 1")


# --------------------------------------------------------------------------- sweep files

SWEEP = ROOT / "tracks" / "sweeps" / "mass_sensitivity.yaml"


@pytest.mark.parametrize("old, new, field, words", [
    ("sd: 25.0", "sd: -25.0", "parameters.body.mass.normal.sd", "a spread must not be negative"),
    ("{normal: {mean: 207.0, sd: 25.0}}", "{gauss: 1}", "parameters.body.mass", "must be one distribution"),
    ("laps: 30", "laps: 0", "run.session.laps", "must be >= 1 laps, got 0"),
    ("samples: 600 ", "samples: many ", "samples", "must be a whole number"),
    ("seed: 207", "sead: 207", "sead", "did you mean 'seed'"),
    ("controller: null", "controller: 5", "controller", "must be text (a built-in controller name or null; a plug-in needs dil sweep --trust-plugins)"),
    ("run:\n  session: {course: autocross_2007, laps: 30}", "run: fast", "run",
     "must be {session: {course, laps}} or {maneuver: NAME_OR_FILE}"),
    ("  x: body.mass", "  x: body.height", "report.x", "'body.height' is not a swept parameter"),
    ("parameters:\n  body.mass: {normal: {mean: 207.0, sd: 25.0}}   # [kg] thesis C.1.2",
     "parameters: {}", "parameters", "no parameter to vary"),
])
def test_sweep_file_errors(tmp_path, old, new, field, words):
    p = variant(tmp_path, SWEEP, old, new)
    with pytest.raises(ConfigError) as e:
        load_sweep_file(p)
    check(e, p, field, words)


def test_sweep_file_grid_and_references(tmp_path):
    p = tmp_path / "g.yaml"
    p.write_text("run: {maneuver: step_steer_left}\n"
                 "grid:\n  body.mass: [190, 210]\n  tires.scaling.LMUY: {start: 0.9, stop: 1.1, num: 3}\n")
    sf = load_sweep_file(p)
    assert sf.grid["tires.scaling.LMUY"].values == (0.9, 1.0, 1.1) and sf.samples is None
    assert sf.run.kind == "maneuver" and sf.run.maneuver == str(maneuver_file.MANEUVERS_DIR / "step_steer_left.yaml")
    assert sf.vehicle.endswith("vehicles/fs_racecar.yaml") and sf.path == str(p)
    p.write_text("run: {maneuver: step_steer_left}\nparameters:\n  body.mass: {list: [1]}\n"
                 "grid:\n  body.mass: [190, 210]\n")
    with pytest.raises(ConfigError) as e:
        load_sweep_file(p)
    check(e, p, "body.mass", "given twice")


# --------------------------------------------------------------------------- the schema builder

@dataclasses.dataclass(frozen=True)
class _Part:
    count: int = quantity("parts", ge=1)


@dataclasses.dataclass(frozen=True)
class _Doc:
    parts: dict[str, _Part] = quantity("", default=None, doc="part name -> part")  # type: ignore[assignment]
    label: str | None = quantity("", default=None, doc="a name")


def test_schema_mappings_ints_and_docs():
    d = build(_Doc, {"parts": {"a": {"count": 2}}}, "f.yaml")
    assert d.parts["a"].count == 2
    with pytest.raises(TypeError):
        d.parts["b"] = _Part(1)  # read-only mapping  # type: ignore[index]
    with pytest.raises(ConfigError, match=r"^f\.yaml: parts\.a\.count: must be >= 1 parts, got 0$"):
        build(_Doc, {"parts": {"a": {"count": 0}}}, "f.yaml")
    with pytest.raises(ConfigError, match=r"^f\.yaml: parts: must be a mapping of part name -> part, got \[1\]$"):
        build(_Doc, {"parts": [1]}, "f.yaml")
    with pytest.raises(ConfigError, match=r"^f\.yaml: label: must be text \(a name\), got 5$"):
        build(_Doc, {"label": 5}, "f.yaml")
