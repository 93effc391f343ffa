"""ECU coupling controllers (thesis 3.7, 2.2.3, 6.7.3), output shaping and the 25 ms delay."""

from __future__ import annotations

import hashlib
import math
import pickle
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from dil_app.config.controller_plugin import PluginController, trusted_controller
from dil_app.config.ecu_calibration import DEFAULT_CALIBRATION, load_controller_calibration
from dil_app.ecu.contract import ControllerInput, Estimates, Readings
from dil_app.ecu.controllers import (
    CONTROLLERS,
    ControllerCalibration,
    FuzzyControl,
    make_controller,
)
from dil_app.ecu.shaping import OutputShaping, ShapingCalibration, TransportDelay
from dil_app.errors import ConfigError

ROOT = Path(__file__).resolve().parents[2]
CAL = load_controller_calibration()


def make_input(*, yaw_error=0.0, yaw_acc=0.0, slip_rate=0.0, ax=0.0, ay=0.0, throttle=0.0) -> ControllerInput:
    """A ControllerInput with plain values; everything not named is 0."""
    r = Readings(t=0.0, ax=ax, ay=ay, yaw_rate=0.0, imu_age=0.0, wheel_speed=np.zeros(4), engine_speed=0.0,
                 gps_speed=0.0, gps_new=False, steer_angle=0.0, brake_pressure_front=0.0,
                 brake_pressure_rear=0.0, throttle=throttle, gear=1, coupling_feedback=0.0, coupling_age=0.0)
    e = Estimates(speed=0.0, engine_torque=0.0, brake_torque_front=0.0, brake_torque_rear=0.0,
                  coupling_dw=0.0, coupling_torque=0.0, axle_torque_front=0.0, axle_torque_rear=0.0,
                  road_wheel_angle=0.0, yaw_ref=0.0, yaw_error=yaw_error, yaw_acc=yaw_acc, slip_rate=slip_rate)
    return ControllerInput(readings=r, estimates=e)


def cmd(name: str, cal: ControllerCalibration = CAL, **kw) -> float:
    return make_controller(name, cal).command(make_input(**kw))


# --------------------------------------------------------------------------- controllers


def test_registry_names():
    assert set(CONTROLLERS) == {"ytc", "ydc", "ytdc", "svc", "legacy-map", "fuzzy", "open", "locked"}
    for name in CONTROLLERS:
        c = make_controller(name, CAL)
        c.reset()
        assert isinstance(c.command(make_input()), float)
        assert all(isinstance(v, float) for v in c.signals().values())


def test_thesis_gains_in_calibration():
    assert CAL.ytc.gain == 5000.0 and CAL.ydc.gain == 400.0 and CAL.svc.gain == 2500.0
    assert CAL.locked.stiffness == 5000.0
    s = CAL.shaping
    assert (s.rise_limit, s.fall_limit, s.min_stiffness, s.max_stiffness) == (1e4, 1e6, 0.0, 5000.0)
    assert (s.lag_coefficient, s.delay, s.period) == (0.99, 0.025, 0.010)


def test_ytc_hand_values():
    assert cmd("ytc", yaw_error=0.1) == pytest.approx(500.0)
    assert cmd("ytc", yaw_error=-0.1) == pytest.approx(-500.0)  # cut to 0 by the saturation
    c = make_controller("ytc", CAL)
    c.command(make_input(yaw_error=0.3))
    assert c.signals() == {"ytc": pytest.approx(1500.0)}


def test_ydc_signed_follows_the_turn():
    # left turn (ay > 0), yawing faster to the left: 400 * 2 = 800
    assert cmd("ydc", ay=8.0, yaw_acc=2.0) == pytest.approx(800.0)
    # the mirror image (right turn, yawing faster to the right) gives the same command
    assert cmd("ydc", ay=-8.0, yaw_acc=-2.0) == pytest.approx(800.0)
    # unwinding out of the turn: negative (cut to 0 after shaping, or subtracted from YTC in YTDC)
    assert cmd("ydc", ay=8.0, yaw_acc=-2.0) == pytest.approx(-800.0)
    assert cmd("ydc", ay=-8.0, yaw_acc=2.0) == pytest.approx(-800.0)
    assert cmd("ydc", ay=0.0, yaw_acc=2.0) == 0.0


def test_ydc_abs_mode():
    cal = replace(CAL, ydc=replace(CAL.ydc, mode="abs"))
    for ay, acc in [(8.0, 2.0), (-8.0, -2.0), (8.0, -2.0), (0.0, 2.0)]:
        assert cmd("ydc", cal, ay=ay, yaw_acc=acc) == pytest.approx(800.0)


def test_ytdc_is_the_sum():
    c = make_controller("ytdc", CAL)
    u = c.command(make_input(yaw_error=0.1, ay=5.0, yaw_acc=2.0))
    assert u == pytest.approx(500.0 + 800.0)
    assert c.signals() == {"ytc": pytest.approx(500.0), "ydc": pytest.approx(800.0)}
    assert cmd("ytdc", yaw_error=0.1, ay=-5.0, yaw_acc=-2.0) == pytest.approx(1300.0)


def test_svc_hand_values_and_symmetry():
    assert cmd("svc", slip_rate=0.2) == pytest.approx(500.0)
    assert cmd("svc", slip_rate=-0.2) == pytest.approx(500.0)
    assert cmd("svc", slip_rate=0.0) == 0.0


def test_open_and_locked():
    assert cmd("open", yaw_error=1.0, slip_rate=1.0) == 0.0
    assert cmd("locked") == 5000.0


def test_legacy_map_values():
    m = CAL.legacy_map
    for i, ay in enumerate(m.ay_breakpoints):
        for j, ax in enumerate(m.ax_breakpoints):
            assert cmd("legacy-map", ax=ax, ay=ay) == pytest.approx(m.stiffness[i][j])
    # bilinear between breakpoints: |ax| = 3, |ay| = 6 -> rows 1400 (ay 4) and 1000 (ay 8) -> 1200
    assert cmd("legacy-map", ax=3.0, ay=6.0) == pytest.approx(1200.0)
    # left/right and accelerating/braking give the same (map over |ax|, |ay|)
    for sx in (1, -1):
        for sy in (1, -1):
            assert cmd("legacy-map", ax=3.0 * sx, ay=6.0 * sy) == pytest.approx(1200.0)
    # clamped beyond the table
    assert cmd("legacy-map", ax=20.0, ay=0.0) == pytest.approx(5000.0)
    assert cmd("legacy-map", ax=8.0, ay=30.0) == pytest.approx(1000.0)
    # stiffness rises with ax and falls with ay (2.2.3)
    z = np.asarray(m.stiffness)
    assert np.all(np.diff(z, axis=1) >= 0) and np.all(np.diff(z, axis=0) <= 0)


def test_legacy_map_locks_at_full_throttle():
    c = make_controller("legacy-map", CAL)
    assert c.command(make_input(ax=3.0, ay=6.0, throttle=0.95)) == 5000.0
    assert c.signals() == {"map": pytest.approx(1200.0), "full_throttle": 1.0}
    assert c.command(make_input(ax=3.0, ay=6.0, throttle=0.94)) == pytest.approx(1200.0)
    assert c.signals()["full_throttle"] == 0.0


def _centroid(mf) -> float:
    a, b, c, d = mf.corners  # trapezoid centroid (a triangle when b == c)
    num = (d * d + c * d + c * c) - (a * a + a * b + b * b)
    return num / (3.0 * ((d + c) - (a + b)))


def test_fuzzy_rule_table_is_table_6_1():
    table = {(r.yaw_error, r.slip_rate): r.stiffness for r in CAL.fuzzy.rules}
    assert table == {
        ("NB", "zero"): "off", ("NB", "PS"): "off", ("NB", "PB"): "off",
        ("NS", "zero"): "off", ("NS", "PS"): "off", ("NS", "PB"): "low",
        ("zero", "zero"): "off", ("zero", "PS"): "low", ("zero", "PB"): "high",
        ("PS", "zero"): "low", ("PS", "PS"): "high", ("PS", "PB"): "high",
        ("PB", "zero"): "high", ("PB", "PS"): "high", ("PB", "PB"): "high",
    }


def test_fuzzy_surface_at_rule_centres_is_the_consequent_centroid():
    f = CAL.fuzzy
    c = make_controller("fuzzy", CAL)
    assert isinstance(c, FuzzyControl)
    step = (f.stiffness.range[1] - f.stiffness.range[0]) / (f.grid_points - 1)
    for rule in f.rules:
        e = f.yaw_error.get(rule.yaw_error).centre
        b = f.slip_rate.get(rule.slip_rate).centre
        expected = _centroid(f.stiffness.get(rule.stiffness))
        u, act = c.evaluate(e, b)
        assert act[rule.stiffness] == 1.0
        assert sum(act.values()) == 1.0, (rule, act)  # only this rule fires at its centre
        assert u == pytest.approx(expected, abs=step), rule
        # through command(): slip sign does not matter; same for a mirrored (negative) slip rate
        assert c.command(make_input(yaw_error=e, slip_rate=-b)) == pytest.approx(u)


def test_fuzzy_between_centres_hand_value():
    # e = 0.5 (zero 0.5, PS 0.5), |b| = 0.5 (zero 0.5, PS 0.5): the rules give off, low and
    # high all at 0.5; the output is the centroid of the max of the three sets clipped at 0.5
    c = make_controller("fuzzy", CAL)
    u, act = c.evaluate(0.5, 0.5)
    assert act == {"off": 0.5, "low": 0.5, "high": 0.5}
    y = np.linspace(-1000.0, 8000.0, 900001)  # the same aggregation on a much finer grid
    mus = [np.minimum(s.membership(y), 0.5) for s in CAL.fuzzy.stiffness.sets]
    agg = np.max(mus, axis=0)
    assert u == pytest.approx(float((agg * y).sum() / agg.sum()), abs=10.0)
    # out of range inputs are clamped: beyond PB is PB
    assert c.evaluate(10.0, 0.0)[0] == pytest.approx(c.evaluate(3.0, 0.0)[0])
    assert c.evaluate(-10.0, 10.0)[0] == pytest.approx(c.evaluate(-3.0, 3.0)[0])


def test_fuzzy_signals():
    c = make_controller("fuzzy", CAL)
    assert set(c.signals()) == {"fuzzy", "fuzzy_yaw_error", "fuzzy_slip_rate",
                                "fuzzy_off", "fuzzy_low", "fuzzy_high"}
    u = c.command(make_input(yaw_error=1.0, slip_rate=-1.0))
    s = c.signals()
    assert s["fuzzy"] == u and s["fuzzy_slip_rate"] == 1.0 and s["fuzzy_high"] == 1.0
    c.reset()
    assert all(v == 0.0 for v in c.signals().values())


# --------------------------------------------------------------------------- plug-ins


class MyController:
    """A user's controller: takes the calibration, commands twice the SVC gain times |slip rate|."""

    def __init__(self, cal):
        self.gain = 2.0 * cal.svc.gain
        self.last = 0.0

    def reset(self):
        self.last = 0.0

    def command(self, inp):
        self.last = self.gain * abs(inp.estimates.slip_rate)
        return self.last

    def signals(self):
        return {"mine": self.last}


class BareController:
    """Only command(), no constructor argument."""

    def command(self, inp):
        return 42.0


class NotAController:
    pass


@pytest.fixture
def importable_tests(monkeypatch):
    monkeypatch.syspath_prepend(str(ROOT))


def test_plugin_class(importable_tests):
    c = make_controller(PluginController("tests.ecu.test_ecu_controllers:MyController"), CAL)
    assert c.command(make_input(slip_rate=0.1)) == pytest.approx(500.0)
    assert c.signals() == {"mine": pytest.approx(500.0)}
    b = make_controller(PluginController("tests.ecu.test_ecu_controllers:BareController"), CAL)
    b.reset()
    assert b.command(make_input()) == 42.0
    assert b.signals() == {"plugin": 42.0}


def test_plugin_from_file(tmp_path):
    p = tmp_path / "user_ctrl.py"
    p.write_text("class C:\n    def command(self, inp):\n        return 7.0 * inp.estimates.yaw_error\n")
    spec = PluginController(f"{p}:C")
    assert make_controller(spec, CAL).command(make_input(yaw_error=1.0)) == 7.0
    assert spec.describe() == {"spec": f"{p}:C", "path": str(p), "sha256": hashlib.sha256(p.read_bytes()).hexdigest()}


@pytest.mark.parametrize("spec, words", [
    ("fuzzzy", ["did you mean 'fuzzy'", "ytc", "legacy-map", "module:Class"]),
    ("pid", ["unknown controller", "svc"]),
    ("no_such_module_xyz:C", ["cannot import", "no_such_module_xyz", "ytc"]),
    ("tests.ecu.test_ecu_controllers:Nope", ["has no class 'Nope'", "ytc"]),
    ("tests.ecu.test_ecu_controllers:NotAController", ["no command"]),
    ("tests.ecu.test_ecu_controllers:", ["module:Class"]),
    ("/nowhere/x.py:C", ["no file"]),
    ("tests/ecu/../x y.py:C", ["no file"]),
    ("os.path:C-1", ["module:Class"]),
    ("os path:C", ["neither a .py file nor a module name"]),
])
def test_bad_controller_names(importable_tests, spec, words):
    with pytest.raises(ConfigError) as ei:
        make_controller(trusted_controller(spec), CAL)
    msg = str(ei.value)
    assert "\n" not in msg and spec in msg
    for w in words:
        assert w in msg, msg


def test_a_plain_plugin_spec_is_refused_before_any_import(tmp_path):
    """A ``module:Class`` from a data file or a recording (a plain string) never runs code."""
    marker = tmp_path / "ran"
    p = tmp_path / "evil.py"
    p.write_text(f"open({str(marker)!r}, 'w').close()\nclass C:\n    def command(self, inp):\n        return 0.0\n")
    for spec in (f"{p}:C", "tests.ecu.test_ecu_controllers:MyController"):
        with pytest.raises(ConfigError) as ei:
            make_controller(spec, CAL)
        assert "nothing was imported" in str(ei.value) and "\n" not in str(ei.value)
    assert not marker.exists()
    make_controller(PluginController(f"{p}:C"), CAL)  # trusted: its top level runs, by design
    assert marker.exists()


def test_a_rejected_command_line_plugin_is_checked_before_its_import(tmp_path):
    """What can be checked without running the module is: its form and the file; then the hash."""
    marker = tmp_path / "ran"
    p = tmp_path / "ctl.py"
    p.write_text(f"open({str(marker)!r}, 'w').close()\nclass C:\n    def command(self, inp):\n        return 0.0\n")
    for spec, words in ((f"{p}:not a class", "module:Class"), (f"{tmp_path / 'none.py'}:C", "no file")):
        with pytest.raises(ConfigError, match=words):
            make_controller(PluginController(spec), CAL)
    with pytest.raises(ConfigError, match=r"sha256 [0-9a-f]{64}, the recording was made by sha256 0{64}"):
        make_controller(PluginController(f"{p}:C", expect_sha256="0" * 64), CAL)
    assert not marker.exists()


def test_a_trusted_plugin_survives_pickling(tmp_path):
    """Sweep workers get the trusted spec (and its expected hash), not a plain string."""
    spec = PluginController("tests.plugin_controller:Constant", expect_sha256="ab")
    back = pickle.loads(pickle.dumps(spec))
    assert isinstance(back, PluginController) and back == spec and back.expect_sha256 == "ab"


# --------------------------------------------------------------------------- calibration file


def variant(tmp_path: Path, old: str, new: str) -> Path:
    text = DEFAULT_CALIBRATION.read_text()
    assert old in text, old
    p = tmp_path / "controllers.yaml"
    p.write_text(text.replace(old, new, 1))
    return p


@pytest.mark.parametrize("old, new, field, words", [
    ("gain: 5000.0", "gain: -5000.0", "ytc.gain", ">= 0.0"),
    ("gain: 5000.0", "gian: 5000.0", "ytc.gian", "did you mean 'gain'"),
    ("gain: 2500.0", "gain: fast", "svc.gain", "must be a number"),
    ("mode: signed", "mode: sideways", "ydc.mode", "'signed' or 'abs'"),
    ("- [0.0,  500.0, 1500.0, 2500.0, 3500.0]", "- [0.0, 500.0]",
     "legacy_map.stiffness[2]", "one value per ax"),
    ("ay_breakpoints: [0.0, 4.0, 8.0,", "ay_breakpoints: [0.0, 9.0, 8.0,",
     "legacy_map.ay_breakpoints", "increasing"),
    ("full_throttle: 0.95", "full_throttle: 1.5", "legacy_map.full_throttle", "<= 1.0"),
    ('name: "off",', "name: off,", "fuzzy.stiffness.sets[0].name", "must be text"),
    ("{yaw_error: NS,   slip_rate: PB,   stiffness: low}",
     "{yaw_error: NS,   slip_rate: PB,   stiffness: lo}",
     "fuzzy.rules[5].stiffness", "unknown set 'lo'"),
    ("{yaw_error: PB,   slip_rate: PB,   stiffness: high}",
     "{yaw_error: PB,   slip_rate: PS,   stiffness: high}",
     "fuzzy.rules[14]", "second rule"),
    ("points: [0.0, 1.0, 2.0]}", "points: [0.0, 1.0]}", "fuzzy.yaw_error.sets[3].points", "needs 3 points"),
    ("shape: tri,  points: [-2.0", "shape: hat,  points: [-2.0",
     "fuzzy.yaw_error.sets[1].shape", "'tri' or 'trap'"),
    ("lag_weight: input", "lag_weight: both", "shaping.lag_weight", "'input' or 'previous'"),
    ("delay: 0.025", "delay: -0.025", "shaping.delay", ">= 0.0"),
])
def test_calibration_errors_name_file_and_field(tmp_path, old, new, field, words):
    p = variant(tmp_path, old, new)
    with pytest.raises(ConfigError) as ei:
        load_controller_calibration(p)
    e = ei.value
    assert e.file == str(p) and e.field == field, str(e)
    assert words in str(e) and "\n" not in str(e)


def test_calibration_missing_file_and_field(tmp_path):
    with pytest.raises(ConfigError, match="file not found"):
        load_controller_calibration(tmp_path / "none.yaml")
    text = DEFAULT_CALIBRATION.read_text().replace("svc:", "svc_removed:", 1)
    p = tmp_path / "c.yaml"
    p.write_text(text)
    with pytest.raises(ConfigError) as ei:
        load_controller_calibration(p)
    assert ei.value.field == "svc_removed"  # unknown key found first
    p.write_text("ytc: {gain: 1.0}\n")
    with pytest.raises(ConfigError) as ei:
        load_controller_calibration(p)
    assert ei.value.field == "ydc" and "missing" in str(ei.value)


def test_calibration_is_frozen():
    with pytest.raises(AttributeError):
        CAL.ytc.gain = 1.0  # type: ignore[misc]
    assert CAL.path == str(DEFAULT_CALIBRATION)


# --------------------------------------------------------------------------- output shaping


def run(shaping: OutputShaping, raws) -> list[dict[str, float]]:
    out = []
    for u in raws:
        shaping.step(u)
        out.append(shaping.signals())
    return out


def no_lag(**kw) -> ShapingCalibration:
    return replace(ShapingCalibration(), lag_coefficient=1.0, **kw)


def test_step_response_exact():
    s = OutputShaping(CAL.shaping)
    sig = run(s, [3000.0] * 4)
    assert [x["rate_limited"] for x in sig] == [3000.0] * 4
    assert [x["saturated"] for x in sig] == [3000.0] * 4
    # f_k = 0.99 * 3000 + 0.01 f_{k-1}  ->  3000 (1 - 0.01^(k+1))
    for k, x in enumerate(sig):
        assert x["filtered"] == pytest.approx(3000.0 * (1.0 - 0.01 ** (k + 1)), rel=1e-12)
    assert sig[0]["filtered"] == pytest.approx(2970.0)
    assert sig[1]["filtered"] == pytest.approx(2999.7)


def test_lag_previous_reading():
    s = OutputShaping(replace(CAL.shaping, lag_weight="previous"))
    sig = run(s, [1000.0] * 3)
    assert [x["filtered"] for x in sig] == pytest.approx([10.0, 19.9, 29.701])


def test_ramp_exact():
    s = OutputShaping(CAL.shaping)
    sig = run(s, [100.0 * k for k in range(4)])
    assert [x["filtered"] for x in sig] == pytest.approx([0.0, 99.0, 198.99, 298.9899], abs=1e-9)


def test_saturation():
    s = OutputShaping(no_lag())
    sig = run(s, [6000.0, -100.0, 2500.0])
    assert [x["rate_limited"] for x in sig] == [6000.0, -100.0, 2500.0]
    assert [x["saturated"] for x in sig] == [5000.0, 0.0, 2500.0]


def test_rising_rate_limit_thesis_values():
    s = OutputShaping(CAL.shaping)
    sig = run(s, [25000.0] * 4)
    assert [x["rate_limited"] for x in sig] == [10000.0, 20000.0, 25000.0, 25000.0]
    assert [x["saturated"] for x in sig] == [5000.0] * 4
    assert sig[0]["filtered"] == pytest.approx(4950.0) and sig[1]["filtered"] == pytest.approx(4999.5)


def test_falling_rate_limit_thesis_values():
    s = OutputShaping(no_lag())
    sig = run(s, [-2.5e6] * 3 + [3000.0] * 5)
    assert [x["rate_limited"] for x in sig[:3]] == [-1e6, -2e6, -2.5e6]
    # climbing back from -2.5e6 at 1e4 per loop: the output stays at 0 for a long time
    assert [x["rate_limited"] for x in sig[3:]] == [-2.49e6, -2.48e6, -2.47e6, -2.46e6, -2.45e6]
    assert all(x["saturated"] == 0.0 for x in sig)


def test_rate_limit_before_saturation_holds_zero():
    s = OutputShaping(no_lag())
    sig = run(s, [-50000.0] + [3000.0] * 6)
    assert [x["rate_limited"] for x in sig] == [-50000.0, -40000.0, -30000.0, -20000.0, -10000.0, 0.0, 3000.0]
    assert [x["saturated"] for x in sig] == [0.0] * 6 + [3000.0]


def test_ramp_through_small_limits():
    s = OutputShaping(no_lag(rise_limit=100.0, fall_limit=300.0))
    raws = [0.0, 50.0, 400.0, 1000.0, 1000.0, 0.0, 0.0, 0.0, 0.0]
    sig = run(s, raws)
    assert [x["rate_limited"] for x in sig] == [0.0, 50.0, 150.0, 250.0, 350.0, 50.0, 0.0, 0.0, 0.0]


def test_transport_delay_1ms_reading():
    s = OutputShaping(no_lag())
    values = [100.0 * (k + 1) for k in range(20)]
    seen = []
    for k, v in enumerate(values):
        s.step(v)
        for n in range(10 * k, 10 * k + 10):  # the model's 1 ms steps until the next tick
            seen.append(s.command_at(n * 0.001))
    for n, got in enumerate(seen):
        expected = 0.0 if n < 25 else values[(n - 25) // 10]
        assert got == expected, (n, got, expected)
    assert seen[24] == 0.0 and seen[25] == 100.0 and seen[34] == 100.0 and seen[35] == 200.0


def test_transport_delay_signal_at_ticks():
    s = OutputShaping(CAL.shaping)
    sig = run(s, [1000.0 * (k + 1) for k in range(8)])
    filtered = [x["filtered"] for x in sig]
    delayed = [x["delayed"] for x in sig]
    # at tick instant t_k the coupling holds tick k-3's value (t_{k-3} + 25 ms <= t_k < t_{k-2} + 25 ms)
    assert delayed[:3] == [0.0, 0.0, 0.0]
    assert delayed[3:] == filtered[:5]
    # 5 ms after tick k it holds tick k-2's
    assert s.command_at(7 * 0.010 + 0.005) == filtered[5]


def test_transport_delay_alone():
    d = TransportDelay(0.025, 0.010)
    assert d.command_at(0.0) == 0.0
    d.push(0.0, 1.0)
    d.push(0.01, 2.0)
    assert d.command_at(0.0249) == 0.0 and d.command_at(0.025) == 1.0 and d.command_at(0.0349) == 1.0
    assert d.command_at(0.035) == 2.0 and d.command_at(5.0) == 2.0
    z = TransportDelay(0.0, 0.010)
    z.push(0.0, 3.0)
    assert z.command_at(0.0) == 3.0
    with pytest.raises(ValueError):
        d.push(0.0, 1.0)


def test_shaping_reset_and_nan():
    s = OutputShaping(CAL.shaping)
    run(s, [4000.0] * 5)
    s.reset()
    assert s.signals() == {"raw": 0.0, "rate_limited": 0.0, "saturated": 0.0, "filtered": 0.0, "delayed": 0.0}
    assert s.command_at(1.0) == 0.0
    with pytest.raises(ValueError, match="not finite"):
        s.step(math.nan)


def test_controller_through_shaping_left_right_equal():
    """A mirrored manoeuvre (left vs right) gives the same shaped command for every controller."""
    rng = np.random.default_rng(1)
    n = 50
    e, acc, beta = rng.normal(0, 0.3, n), rng.normal(0, 3.0, n), rng.normal(0, 0.3, n)
    ax, ay = rng.normal(2, 2, n), np.abs(rng.normal(8, 3, n))
    for name in CONTROLLERS:
        outs = []
        for side in (1.0, -1.0):  # yaw_error comes sign-corrected; yaw_acc, slip_rate, ay mirror
            c, s = make_controller(name, CAL), OutputShaping(CAL.shaping)
            inputs = [make_input(yaw_error=e[k], yaw_acc=side * acc[k], slip_rate=side * beta[k],
                                 ax=ax[k], ay=side * ay[k], throttle=0.5) for k in range(n)]
            outs.append([s.step(c.command(inp)) for inp in inputs])
        assert outs[0] == pytest.approx(outs[1], abs=1e-9), name
