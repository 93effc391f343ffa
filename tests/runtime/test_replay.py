"""Replay: a recorded lap's inputs reproduce it bit for bit; another controller or car shows the change."""

from __future__ import annotations

import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from recording_helpers import drive_recorded_lap

from dil_app.config.course_file import load_course
from dil_app.config.ecu_calibration import load_ecu
from dil_app.config.vehicle_file import load_vehicle
from dil_app.ecu.ecu import EcuConfig
from dil_app.record.recorder import Recorder, run_metadata
from dil_app.record.recording import read_lap
from dil_app.runtime.replay import compare_outputs, recorded_coupling, replay, time_lap
from dil_app.vehicle import layout as L
from dil_app.vehicle.coupling_source import FixedCoupling
from dil_app.vehicle.pack import Car

ROOT = Path(__file__).resolve().parents[2]
DRIVER_COLS = [L.U_STEER, L.U_THROTTLE, L.U_BRAKE, L.U_CLUTCH, L.U_GEAR] + [L.U_MU + i for i in range(4)]


@pytest.fixture(scope="module")
def autocross_lap(tmp_path_factory, car):
    """Six seconds of the autocross with the autopilot and the YTDC ECU (sensor-noise seed 5)."""
    course = load_course("autocross_2007")
    ecu = load_ecu(car, EcuConfig(controller="ytdc", seed=5))
    folder = tmp_path_factory.mktemp("autocross")
    rec = Recorder(folder, run_metadata(car=car, course=course, coupling=ecu, driver="autopilot",
                                        kind="session"))
    summary = drive_recorded_lap(car, course, ecu, rec, 1, max_s=6.0)
    path = rec.end_lap(summary)
    rec.close()
    return read_lap(path), course


@pytest.fixture(scope="module")
def acceleration_lap(tmp_path_factory, car):
    """A whole (timed) lap of the 75 m acceleration course, fixed Haldex command 2000."""
    course = load_course("acceleration")
    src = FixedCoupling(2000.0)
    folder = tmp_path_factory.mktemp("accel")
    rec = Recorder(folder, run_metadata(car=car, course=course, coupling=src, driver="autopilot",
                                        kind="session"))
    summary = drive_recorded_lap(car, course, src, rec, 1, max_s=15.0)
    path = rec.end_lap(summary)
    rec.close()
    assert summary["finished"]
    return read_lap(path), course, summary


def test_open_loop_replay_is_bit_exact(autocross_lap, car):
    lap, _ = autocross_lap
    assert lap.outputs()[:, L.O_CPL_COMMAND].max() > 100  # the ECU did command the coupling
    r = replay(lap, car)
    assert r.complete and not r.closed_loop
    assert lap.reproduced_by(r.outputs, r.inputs)  # bit for bit: the sha256 of the recorded rows
    assert np.array_equal(lap.as_recorded(r.outputs), lap.outputs())  # and as the file keeps them


def test_closed_loop_replay_through_rebuilt_ecu_is_bit_exact(autocross_lap, car):
    lap, _ = autocross_lap
    ecu = recorded_coupling(lap, car)
    assert ecu.config.controller == "ytdc" and ecu.config.seed == 5
    r = replay(lap, car, ecu)
    assert r.closed_loop
    assert lap.reproduced_by(r.outputs, r.inputs, r.ecu)
    assert np.array_equal(lap.ecu_as_recorded(r.ecu), lap.ecu_rows())
    assert np.array_equal(r.inputs, lap.inputs())


def test_other_seed_or_controller_changes_the_lap_not_the_driver(autocross_lap, car):
    lap, _ = autocross_lap
    for source in (recorded_coupling(lap, car, controller="svc"), FixedCoupling(5000.0)):
        r = replay(lap, car, source)
        assert np.array_equal(r.inputs[:, DRIVER_COLS], lap.inputs()[:, DRIVER_COLS])  # same driver
        assert not np.array_equal(r.inputs[:, L.U_CC_CMD], lap.inputs()[:, L.U_CC_CMD])
        c = compare_outputs(lap.outputs(), lap.as_recorded(r.outputs))
        assert not c["identical"] and c["channels"]["cpl_command"][0] > 100
        assert not lap.reproduced_by(r.outputs, r.inputs)
    # the ECU's noise seed is part of what makes a replay exact
    other_seed = load_ecu(car, EcuConfig(controller="ytdc", seed=6))
    r = replay(lap, car, other_seed)
    assert not lap.reproduced_by(r.outputs, r.inputs)


def test_other_vehicle_replays_from_the_same_pose(autocross_lap, car):
    lap, _ = autocross_lap
    rwd = Car.from_vehicle(load_vehicle("fs_racecar_rwd"))
    r = replay(lap, rwd, recorded_coupling(lap, rwd))
    assert r.complete and len(r.outputs) == len(lap.t)
    start = lap.summary["start"]
    assert r.outputs[0, L.O_X] == pytest.approx(start["x"], abs=0.01)
    assert np.all(r.outputs[:, L.O_CPL_TORQUE] == 0.0)  # no front drive on the RWD car
    assert not compare_outputs(lap.outputs(), r.outputs)["identical"]


def test_replayed_lap_times_like_the_recording(acceleration_lap, car):
    lap, course, summary = acceleration_lap
    r = replay(lap, car, recorded_coupling(lap, car))  # fixed 2000, rebuilt from the metadata
    assert lap.reproduced_by(r.outputs, r.inputs)
    timing = time_lap(course, car, r.outputs)
    assert timing.finished and timing.time == pytest.approx(summary["time"], abs=0.011)
    faster = replay(lap, car, FixedCoupling(0.0))
    assert not lap.reproduced_by(faster.outputs, faster.inputs)


def test_maneuver_recording_replays_exactly(tmp_path, car):
    from dil_app.config.maneuver_file import load_maneuver
    from dil_app.driver.maneuver_driver import run_maneuver
    from dil_app.runtime.headless import maneuver_metadata

    m = load_maneuver("step_steer_left")
    ecu = load_ecu(car, EcuConfig(controller="ydc", seed=2))
    rec = Recorder(tmp_path, maneuver_metadata(car, m, ecu))
    result = run_maneuver(car, m, ecu, recorder=rec)
    rec.close()
    lap = read_lap(tmp_path / "lap_01.mf4")
    assert lap.meta["maneuver"] == "step_steer_left" and lap.meta["driver"] == "maneuver: step_steer_left"
    assert lap.meta["valid"] == result.completed
    assert lap.meta["figures"]["peak_beta"] == pytest.approx(result.figures.peak_beta)
    out = lap.outputs()
    assert np.array_equal(lap.ecu_rows(), lap.ecu_as_recorded(result.ecu))
    for r in (replay(lap, car), replay(lap, car, recorded_coupling(lap, car))):
        assert lap.reproduced_by(r.outputs, r.inputs) and np.array_equal(lap.as_recorded(r.outputs), out)
        assert np.array_equal(r.outputs[9::10], result.rows)  # the runner's 100 Hz rows, in full


def test_sim_recording_matches_csv_and_replays(tmp_path, car):
    from dil_app.config.inputs_file import load_inputs
    from dil_app.record.csv_writer import read_csv
    from dil_app.runtime.headless import sim_metadata, simulate_script

    script_file = ROOT / "tracks" / "inputs" / "demo.yaml"
    script = load_inputs(script_file)
    plain = simulate_script(car, script, tmp_path / "plain.csv", str(script_file))
    rec = Recorder(tmp_path / "run", sim_metadata(car, script_file))
    summary = simulate_script(car, script, tmp_path / "rec.csv", str(script_file), recorder=rec)
    rec.close()
    assert summary.rows == plain.rows
    _, a = read_csv(tmp_path / "plain.csv")
    _, b = read_csv(tmp_path / "rec.csv")
    assert np.array_equal(a, b)  # recording does not change what the CSV holds
    lap = read_lap(tmp_path / "run" / "lap_01.mf4")
    assert len(lap.t) == summary.steps and lap.meta["kind"] == "sim"
    r = replay(lap, car)
    assert lap.reproduced_by(r.outputs, r.inputs)


def _dil(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "dil_app.cli", *args], capture_output=True, text=True,
                          cwd=str(ROOT), timeout=300)


@pytest.mark.slow
def test_cli_replay_export_info_recover(autocross_lap, tmp_path):
    lap, _ = autocross_lap
    r = _dil("replay", str(lap.path))
    assert r.returncode == 0 and "bit for bit" in r.stdout, r.stdout + r.stderr
    r = _dil("replay", str(lap.path), "--closed-loop")
    assert r.returncode == 0 and "bit for bit" in r.stdout, r.stdout + r.stderr
    r = _dil("replay", str(lap.path), "--controller", "locked", "--record", str(tmp_path / "rep"))
    assert r.returncode == 0 and "max |difference|" in r.stdout, r.stdout + r.stderr
    assert "peak |beta|" in r.stdout
    replayed = next((tmp_path / "rep").glob("*/lap_01.mf4"))
    rl = read_lap(replayed)
    assert rl.meta["driver"] == "replay" and rl.meta["replay_of"] == str(lap.path)
    assert rl.meta["coupling"]["controller"] == "locked"
    r = _dil("export", str(lap.path), "--csv", str(tmp_path / "x.csv"), "--rate", "50")
    assert r.returncode == 0 and (tmp_path / "x.csv").exists(), r.stderr
    r = _dil("info", str(lap.path))
    assert r.returncode == 0 and "ytdc" in r.stdout and "autopilot" in r.stdout
    r = _dil("info", str(lap.path.parent))
    assert r.returncode == 0 and "lap_01.mf4" in r.stdout
    r = _dil("recover", str(lap.path.parent))
    assert r.returncode == 0 and "nothing to recover" in r.stdout
    (tmp_path / "bad.mf4").write_bytes(b"MDF     4.10    broken")
    for args in (("replay", str(tmp_path / "bad.mf4")),
                 ("export", str(tmp_path / "nope.mf4"), "--csv", "x.csv"),
                 ("replay", str(lap.path), "--controller", "nosuch")):
        r = _dil(*args)
        assert r.returncode == 2 and r.stderr.count("\n") == 1 and "Traceback" not in r.stderr, r.stderr
    assert math.isfinite(lap.t[-1])


PLUGIN = """\
with open({marker!r}, "a") as f:  # the module's top level: counts each time it runs
    f.write("ran\\n")


class Steady:
    def command(self, inp):
        return 1500.0 + 100.0 * abs(inp.estimates.yaw_error)
"""


def test_a_plugin_recording_replays_only_with_the_plugin_given_and_its_hash(tmp_path, car, capsys):
    """A recording names its plug-in and the sha256 of its source; replay never runs it by itself."""
    import hashlib

    from dil_app.cli import main
    from dil_app.config.controller_plugin import PluginController
    from dil_app.config.maneuver_file import load_maneuver
    from dil_app.driver.maneuver_driver import run_maneuver
    from dil_app.runtime.headless import maneuver_metadata

    marker, ctl = tmp_path / "ran.txt", tmp_path / "ctl.py"
    ctl.write_text(PLUGIN.format(marker=str(marker)))
    runs = lambda: marker.read_text().count("ran") if marker.exists() else 0  # noqa: E731
    spec = f"{ctl}:Steady"
    m = load_maneuver("step_steer_left")
    ecu = load_ecu(car, EcuConfig(controller=PluginController(spec), seed=2))
    rec = Recorder(tmp_path / "run", maneuver_metadata(car, m, ecu))
    run_maneuver(car, m, ecu, recorder=rec)
    rec.close()
    path = str(tmp_path / "run" / "lap_01.mf4")
    lap = read_lap(path)
    sha = hashlib.sha256(ctl.read_bytes()).hexdigest()
    assert lap.meta["coupling"]["controller"] == spec
    assert lap.meta["coupling"]["plugin"] == {"spec": spec, "path": str(ctl), "sha256": sha}
    assert runs() == 1
    capsys.readouterr()

    def dil(*args: str) -> tuple[int, str, str]:
        code = main(["replay", path, *args])
        r = capsys.readouterr()
        return code, r.out, r.err.strip()

    code, _, err = dil("--closed-loop")  # the recording alone: refused, nothing imported
    assert code == 2 and err.count("\n") == 0 and path in err and spec in err and sha in err, err
    assert runs() == 1
    with pytest.raises(Exception, match="nothing was imported"):
        recorded_coupling(lap, car)  # the runtime's own rebuild refuses a plain spec as well
    assert runs() == 1
    code, out, _ = dil()  # open loop needs no controller
    assert code == 0 and "bit for bit" in out
    for args in (("--closed-loop", "--trust-plugin"), ("--controller", spec)):
        code, out, err = dil(*args)
        assert code == 0 and "bit for bit" in out, out + err
    assert runs() == 3
    ctl.write_text(ctl.read_text() + "# edited\n")  # not the plug-in that made the lap
    new = hashlib.sha256(ctl.read_bytes()).hexdigest()
    for args in (("--closed-loop", "--trust-plugin"), ("--controller", spec)):
        code, _, err = dil(*args)
        assert code == 2 and err.count("\n") == 0 and sha in err and new in err and "--force" in err, err
    assert runs() == 3  # the hash is checked before the file runs
    code, out, _ = dil("--closed-loop", "--trust-plugin", "--force")
    assert code == 0 and f"plug-in {spec} differs from the recorded one (sha256 {new[:12]} vs {sha[:12]})" in out
    assert runs() == 4
