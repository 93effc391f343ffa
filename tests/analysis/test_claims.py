"""The claims scorecard: metrics and relations on synthetic traces, the shipped claims and
sensitivity files, and `dil validate` end to end on one claim."""

from __future__ import annotations

import math
import textwrap

import numpy as np
import pytest

from dil_app.analysis import claims as C
from dil_app.analysis import validate as V
from dil_app.errors import ConfigError


def _trace(beta, t=None, events=None, lost_at=math.nan, **signals) -> C.Trace:
    t = np.arange(len(beta)) * 0.01 if t is None else t
    z = np.zeros_like(t)
    sig = {"beta": np.asarray(beta, float), "beta_rate": np.gradient(np.asarray(beta, float), t),
           "yaw_rate": z, "ay": z, "speed": z + 10.0, "command": z, "x": 10.0 * t, "y": z, "yaw": z}
    sig.update({k: np.asarray(v, float) for k, v in signals.items()})
    return C.Trace(t=t, signals=sig, events=events or {"exit": 1.0}, lost_at=lost_at)


def _claim(yaml_text: str, tmp_path) -> C.Claim:
    p = tmp_path / "claims.yaml"
    p.write_text("claims:\n" + textwrap.indent(textwrap.dedent(yaml_text), "  "), encoding="utf-8")
    return C.load_claims(p)[0]


BASE = """\
- id: x
  section: "5.1.1"
  quote: q
  claim: c
  maneuver: corner_exit
"""


def test_window_metrics_on_a_known_trace():
    t = np.arange(0, 4.0001, 0.01)
    beta = np.where(t < 1.0, 0.0, -0.1 * np.sin(np.pi * np.clip(t - 1.0, 0, 2) / 2))  # peak 0.1 at t = 2
    tr = _trace(beta, t)
    m = C.Metric("peak", "beta", C.TimeRef("exit"), C.TimeRef("exit", 3.0))
    assert C.evaluate(m, tr) == pytest.approx(0.1, abs=1e-6)
    assert C.evaluate(C.Metric("time_to_peak", "beta", C.TimeRef("exit"), C.TimeRef("exit", 3.0)), tr) == \
        pytest.approx(1.0, abs=0.011)
    # mean |beta| over [exit, exit + 2] of a half sine of amplitude 0.1: 2/pi * 0.1
    assert C.evaluate(C.Metric("mean", "beta", C.TimeRef("exit"), C.TimeRef("exit", 2.0)), tr) == \
        pytest.approx(0.2 / np.pi, rel=0.01)
    # falls back from 0.1 to 0 after the peak
    assert C.evaluate(C.Metric("drop_after_peak", "beta", C.TimeRef("exit"), C.TimeRef("exit", 3.0)), tr) == \
        pytest.approx(0.1, abs=1e-6)
    assert C.evaluate(C.Metric("end", "beta", C.TimeRef("exit"), C.TimeRef("exit", 3.0)), tr) == \
        pytest.approx(0.0, abs=1e-9)


def test_rise_time_and_overshoot_of_a_second_order_step():
    t = np.arange(0, 6.0001, 0.001)
    zeta, wn = 0.3, 10.0
    wd = wn * math.sqrt(1 - zeta ** 2)
    s = np.where(t >= 1.0, 1 - np.exp(-zeta * wn * (t - 1)) * (np.cos(wd * (t - 1))
                                                               + zeta / math.sqrt(1 - zeta ** 2) * np.sin(wd * (t - 1))), 0.0)
    tr = _trace(np.zeros_like(t), t, events={"step": 1.0, "centre": 6.0}, yaw_rate=s)
    w = (C.TimeRef("step"), C.TimeRef("centre"))
    overshoot = C.evaluate(C.Metric("overshoot", "yaw_rate", *w), tr)
    assert overshoot == pytest.approx(100 * math.exp(-zeta * math.pi / math.sqrt(1 - zeta ** 2)), rel=0.02)
    rise = C.evaluate(C.Metric("rise_time", "yaw_rate", *w), tr)
    assert 0.08 < rise < 0.2  # 10-90 % of an underdamped wn = 10 rad/s response
    # a response that rises linearly over 0.5 s and then sags to half (the accelerating step
    # steer's yaw rate): the rise is 0.4 s (10-90 % of the peak), whatever it settles to
    ramp = np.clip((t - 1.0) / 0.5, 0.0, 1.0) * np.where(t > 1.5, 1.0 - 0.5 * np.clip((t - 1.5) / 2.0, 0, 1), 1.0)
    sag = _trace(np.zeros_like(t), t, events={"step": 1.0, "centre": 6.0}, yaw_rate=ramp)
    assert C.evaluate(C.Metric("rise_time", "yaw_rate", *w), sag) == pytest.approx(0.4, abs=0.005)
    # oscillation: none in the sag, the decaying ringing's swings in the second-order response
    assert C.evaluate(C.Metric("oscillation", "yaw_rate", *w), sag) == pytest.approx(0.0, abs=1e-9)
    ring = C.evaluate(C.Metric("oscillation", "yaw_rate", *w), tr)
    d = math.exp(-zeta * math.pi / math.sqrt(1 - zeta ** 2))  # each half-period's swing shrinks by d
    assert ring == pytest.approx(2 * d ** 2 / (1 - d), rel=0.03)  # 2 (d^2 + d^3 + ...)


def test_lost_control_and_missing_windows():
    tr = _trace(np.zeros(500), lost_at=2.0)
    assert C.evaluate(C.Metric("lost_control"), tr) == 1.0
    assert C.evaluate(C.Metric("lost_control", end=C.TimeRef(None, 1.5)), tr) == 0.0  # lost after the window
    assert math.isnan(C.evaluate(C.Metric("peak", "beta", C.TimeRef("exit"), C.TimeRef("exit", 3.0)), tr))
    assert math.isnan(C.evaluate(C.Metric("peak", "beta", C.TimeRef("never")), _trace(np.zeros(100))))


def test_lateral_deviation_of_a_known_path():
    t = np.arange(0, 3.0001, 0.01)
    y = np.where(t < 1.0, 0.0, 4.0 * np.sin(np.pi * np.clip(t - 1.0, 0, 2) / 4) ** 2)
    tr = _trace(np.zeros_like(t), t, events={"sine": 1.0}, y=y)
    m = C.Metric("lateral_deviation", start=C.TimeRef("sine"), end=C.TimeRef("sine", 2.0))
    assert C.evaluate(m, tr) == pytest.approx(4.0, abs=1e-6)


@pytest.mark.parametrize("holds, values, expect", [
    ("{below: 0.1}", {"ytdc": 0.05}, True),
    ("{below: 0.1}", {"ytdc": 0.15}, False),
    ("{above: 0.2}", {"ytdc": 0.25}, True),
    ("{near: 0.07, tol: 0.02}", {"ytdc": 0.085}, True),
    ("{near: 0.07, tol: 0.02}", {"ytdc": 0.1}, False),
    ("{below: 0.1}", {"ytdc": math.nan}, False),  # no value (lost control) fails the claim
])
def test_single_config_relations(tmp_path, holds, values, expect):
    c = _claim(BASE + f"  configs: [ytdc]\n  metric: {{stat: peak, signal: beta}}\n  holds: {holds}\n", tmp_path)
    assert C.judge(c, values).holds is expect


def test_order_least_ratio_difference(tmp_path):
    order = _claim(BASE + "  configs: [ytdc, svc-net, passive]\n  metric: {stat: peak, signal: beta}\n"
                          "  holds: {order: decreasing}\n", tmp_path)
    assert C.judge(order, {"ytdc": 0.16, "svc-net": 0.08, "passive": 0.04}).holds
    v = C.judge(order, {"ytdc": 0.04, "svc-net": 0.08, "passive": 0.16})
    assert not v.holds and "passive > svc-net > ytdc" in v.detail
    least = _claim(BASE + "  configs: [svc-net, ytdc]\n  metric: {stat: peak, signal: beta_rate}\n"
                          "  holds: {least: svc-net}\n", tmp_path)
    assert C.judge(least, {"svc-net": 0.1, "ytdc": 0.3}).holds
    assert not C.judge(least, {"svc-net": 0.4, "ytdc": 0.3}).holds
    ratio = _claim(BASE + "  configs: [svc-net, rwd]\n  metric: {stat: rise_time, signal: yaw_rate}\n"
                          "  holds: {ratio_near: 1.0, tol: 0.2}\n", tmp_path)
    assert C.judge(ratio, {"svc-net": 0.11, "rwd": 0.1}).holds
    assert not C.judge(ratio, {"svc-net": 0.15, "rwd": 0.1}).holds
    diff = _claim(BASE + "  configs: [svc-net, ytdc]\n  metric: {stat: time_to_peak, signal: ay}\n"
                         "  holds: {difference_near: 0.25, tol: 0.1}\n", tmp_path)
    assert C.judge(diff, {"svc-net": 1.3, "ytdc": 1.0}).holds
    assert not C.judge(diff, {"svc-net": 1.0, "ytdc": 1.0}).holds


def test_score_needs_every_side_and_reports_not_run(tmp_path):
    c = _claim(BASE + "  configs: [rwd]\n  metric: {stat: lost_control}\n  holds: {is: true}\n", tmp_path)
    lost, kept = _trace(np.zeros(300), lost_at=1.0), _trace(np.zeros(300))
    assert C.score(c, {("rwd", "corner_exit_left"): lost, ("rwd", "corner_exit_right"): lost}).holds is True
    s = C.score(c, {("rwd", "corner_exit_left"): lost, ("rwd", "corner_exit_right"): kept})
    assert s.holds is False and s.word == "FAILS"
    assert C.score(c, {("rwd", "corner_exit_left"): lost}).holds is None  # right not run
    text = C.format_scorecard([s])
    assert text.splitlines()[-1] == "claims held: 0 of 1"


def test_session_metrics_and_percent_relation(tmp_path):
    c = _claim("""\
- id: ax
  section: "table 5.1"
  quote: q
  claim: c
  session: autocross
  configs: [svc-net, passive]
  metric: {stat: best_lap}
  holds: {within_pct_of: {svc-net: 65.81, passive: 66.581}, pct: 1.0}
""", tmp_path)
    laps = lambda *ts: [{"number": i + 1, "total": x, "finished": True, "valid": x < 90} for i, x in enumerate(ts)]
    runs = {("svc-net", "autocross"): laps(74.0, 66.2, 99.0), ("passive", "autocross"): laps(74.0, 66.9)}
    s = C.score(c, runs)
    assert s.values["-"] == {"svc-net": 66.2, "passive": 66.9}
    assert s.holds is True
    assert C.evaluate(C.Metric("laps_to_best"), runs[("svc-net", "autocross")]) == 2.0
    assert C.evaluate(C.Metric("first_lap"), runs[("svc-net", "autocross")]) == 74.0
    runs[("passive", "autocross")] = laps(74.0, 68.0)
    assert C.score(c, runs).holds is False


@pytest.mark.parametrize("body, field", [
    ("  configs: [ytdc]\n  metric: {stat: peak, signal: beta}\n", "holds"),
    ("  configs: [nope]\n  metric: {stat: peak, signal: beta}\n  holds: {below: 1}\n", "configs"),
    ("  configs: [ytdc]\n  metric: {stat: peek, signal: beta}\n  holds: {below: 1}\n", "metric.stat"),
    ("  configs: [ytdc]\n  metric: {stat: peak, signal: bta}\n  holds: {below: 1}\n", "metric.signal"),
    ("  configs: [ytdc]\n  metric: {stat: peak, signal: beta, from: 'exit +'}\n  holds: {below: 1}\n",
     "metric.from"),
    ("  configs: [ytdc]\n  metric: {stat: peak, signal: beta}\n  holds: {order: decreasing}\n", "configs"),
    ("  configs: [ytdc, rwd]\n  metric: {stat: peak, signal: beta}\n  holds: {least: svc-net}\n", "holds.least"),
    ("  configs: [ytdc]\n  metric: {stat: peak, signal: beta}\n  holds: {near: 1}\n", "holds.tol"),
])
def test_bad_claims_name_the_field(tmp_path, body, field):
    with pytest.raises(ConfigError) as e:
        _claim(BASE + body, tmp_path)
    assert field in str(e.value) and "claims.yaml" in str(e.value)


def test_time_references():
    assert C.parse_time("exit + 3", "f", "p") == C.TimeRef("exit", 3.0)
    assert C.parse_time("step-0.5", "f", "p") == C.TimeRef("step", -0.5)
    assert C.parse_time(4.5, "f", "p") == C.TimeRef(None, 4.5)
    assert C.parse_time("sine", "f", "p").resolve({"sine": 4.5}) == 4.5
    with pytest.raises(ConfigError):
        C.parse_time("-3", "f", "p")


def test_shipped_claims_load_and_cover_chapter_5():
    claims = C.load_claims()
    sections = {c.section.split(",")[0].split(";")[0] for c in claims}
    assert {"5.1.1", "5.1.2", "5.1.3", "5.1.4"} <= sections
    assert len(claims) >= 30
    plan = V.plan_for(claims)
    assert set(plan.maneuvers) == {"corner_exit", "lane_change", "step_steer"} and not plan.session_configs
    assert set(V.plan_for(claims, sessions=True).session_configs) == {"rwd", "passive", "ytdc", "svc-net"}


def test_sensitivity_file_states_the_shipped_values():
    """Each guess's `shipped` is what the shipped files hold, and lies inside its range."""
    from dil_app.analysis.study import CONFIGS
    from dil_app.analysis.sweep import calibration
    from dil_app.config.vehicle_file import load_vehicle
    from dil_app.driver.maneuver_driver import DRIVER_DEFAULTS

    guesses = V.load_sensitivity()
    assert len(guesses) >= 14
    cal = calibration({})
    for g in guesses:
        vehicles = g.vehicles or tuple({c.vehicle for c in CONFIGS.values()})
        for name in vehicles:
            if g.path.startswith("ecu.estimators."):
                from dil_app.config.ecu_calibration import load_estimator_calibration

                obj: object = load_estimator_calibration()
                parts = g.path.split(".")[2:]
            elif g.path.startswith("ecu."):
                obj = cal
                parts = g.path.split(".")[1:]
            elif g.path.startswith("driver."):
                assert DRIVER_DEFAULTS[g.path.split(".", 1)[1]] == g.shipped
                continue
            else:
                obj = load_vehicle(name).params
                parts = g.path.split(".")
            if parts[:2] == ["tires", "scaling"]:
                continue  # the .tir's own value: test_tire_scaling_guesses_match_the_tir
            for p in parts:
                obj = getattr(obj, p)
            got = [list(map(float, x)) for x in obj] if isinstance(obj, (list, tuple)) else obj
            assert got == g.shipped, (g.path, name, got)


def test_tire_scaling_guesses_match_the_tir():
    from dil_app.config.tir import load_tir
    from dil_app.config.vehicle_file import load_vehicle

    tir = load_tir(load_vehicle("fs_racecar").params.tires.file)
    for g in V.load_sensitivity():
        if g.path.startswith("tires.scaling."):
            assert tir[g.path.rsplit(".", 1)[1]] == pytest.approx(g.shipped), g.path


def test_friction_circle_of_the_maneuver_driver():
    from dil_app.config.vehicle_file import load_vehicle
    from dil_app.driver.longitudinal import grip_estimate, longitudinal_for
    from dil_app.vehicle.pack import Car

    car = Car.from_vehicle(load_vehicle("fs_racecar"))
    assert math.isinf(longitudinal_for(car, 0.8).envelope(5.0))  # shipped: no circle
    lon = longitudinal_for(car, 0.8, grip_fraction=1.0)
    g = grip_estimate(car, 0.8)
    assert 11.0 < g < 15.0  # [m/s^2] about the car's skidpad figure
    assert lon.envelope(0.0) == pytest.approx(g)
    assert lon.envelope(0.6 * g) == pytest.approx(0.8 * g)  # 3-4-5 triangle
    assert lon.envelope(1.2 * g) == 0.0
    # the cap reaches the throttle: at the limit "accelerate" asks for no engine torque
    thr_free = lon.update(0.01, 10.0, 100.0, 0.0, 8000.0, 1, slip=0.0)[0]
    thr_cap = longitudinal_for(car, 0.8, 1.0).update(0.01, 10.0, 100.0, 0.0, 8000.0, 1, slip=0.0,
                                                     a_max=lon.envelope(g))[0]
    assert thr_free == 1.0 and thr_cap == 0.0


def test_validate_command_scores_one_claim(tmp_path, capsys):
    from dil_app.cli import main

    rc = main(["validate", "--only", "lc-rwd-loses", "--workers", "1", "--out", str(tmp_path)])
    out = capsys.readouterr().out
    assert rc == 0
    assert "lc-rwd-loses" in out and out.strip().splitlines()[-2].startswith("claims held: ")
    data = (tmp_path / "scorecard.json").read_text()
    assert '"lc-rwd-loses"' in data


def test_validate_bad_input_is_one_line(tmp_path, capsys):
    from dil_app.cli import main

    assert main(["validate", "--only", "no-such-claim"]) != 0
    assert main(["validate", "--set", "nonsense"]) != 0
    assert main(["validate", "--only", "lc-rwd-loses", "--set", "differentials.bias_ratio_rear=0.5"]) == 2
    assert main(["validate", "--only", "ss-slip-order", "--set", "ecu.estimators.yaw_error=sideways"]) == 2
    assert main(["validate", "--only", "lc-rwd-loses", "--set", "driver.warp=1"]) == 2
    err = capsys.readouterr().err
    assert "no-such-claim" in err and "--set" in err and "Traceback" not in err
    assert "bias_ratio_rear" in err and "yaw_error" in err and "driver.warp" in err
    assert len([x for x in err.splitlines() if x.strip()]) == 5  # one line each


HOLD_40 = """
name: hold_40
start: {speed: 0.0, gear: 1}
events:
  - at: 0.0
    speed: {hold: 40.0}
  - at: 4.0
    label: end
    end: true
"""


def test_held_speed_from_a_standing_start_does_not_overshoot(tmp_path):
    """Table 4.8's "accelerate to 40 km/h": the PI's integral must not fill during the launch."""
    from dil_app.config.maneuver_file import load_maneuver
    from dil_app.config.vehicle_file import load_vehicle
    from dil_app.driver.maneuver_driver import run_maneuver
    from dil_app.vehicle import layout as L
    from dil_app.vehicle.coupling_source import FixedCoupling
    from dil_app.vehicle.pack import Car

    p = tmp_path / "hold.yaml"
    p.write_text(HOLD_40)
    car = Car.from_vehicle(load_vehicle("fs_racecar"))
    m = load_maneuver(p)
    v = run_maneuver(car, m, FixedCoupling(0.0)).rows[:, L.O_SPEED] * 3.6
    assert v.max() < 40.5 and v[-1] > 39.0
    wound = run_maneuver(car, m, FixedCoupling(0.0), driver={"integ_band": math.inf}).rows[:, L.O_SPEED] * 3.6
    assert wound.max() > 43.0  # the wind-up this guards against
    with pytest.raises(ValueError, match="unknown maneuver-driver setting"):
        run_maneuver(car, m, FixedCoupling(0.0), driver={"nonsense": 1.0})


def test_authority_table_open_against_locked():
    h, rows = V.authority(maneuvers=("lane_change_left",), commands=(0.0, 5000.0))
    assert len(rows) == 2 and h[0] == "maneuver"
    open_, locked = rows
    assert open_[2] == "lost control" and locked[2] == "completed"  # open coupling: the RWD-like car spins
    assert open_[5] == 0.0 and locked[5] > 10.0  # [N m] mean coupling torque
    assert 0.0 < locked[6] < 0.6  # front share of the axle torque with the centre locked


def test_study_overrides_reach_the_run():
    from dil_app.analysis.study import Job, StudyPlan, run_job

    plan = StudyPlan(maneuvers=("step_steer",), sides=("left",), maneuver_configs=("passive", "ytdc"),
                     session_configs=(), overrides=(("coupling.hydraulic_lag", 0.15, ("fs_racecar",)),
                                                    ("driver.accel_max", 3.0, ())))
    jobs = {j.config: j for j in plan.jobs()}
    assert jobs["ytdc"].overrides == (("coupling.hydraulic_lag", 0.15), ("driver.accel_max", 3.0))
    assert jobs["passive"].overrides == (("driver.accel_max", 3.0),)  # the viscous car has no hydraulic lag
    slow = run_job(Job("maneuver", "passive", "step_steer_left", overrides=(("driver.accel_max", 3.0),)))
    fast = run_job(Job("maneuver", "passive", "step_steer_left", overrides=(("driver.accel_max", math.inf),)))
    shipped = run_job(Job("maneuver", "passive", "step_steer_left"))
    from dil_app.vehicle import layout as L

    at = lambda r: float(r.result.rows[int(np.argmin(np.abs(r.result.rows[:, L.O_TIME] - 3.5))), L.O_SPEED])
    assert at(slow) < 0.6 * at(fast)  # 3 m/s^2 from rest for 3.5 s is ~38 km/h; full demand ~85
    # the shipped driver puts the step where figures 5.9-5.10 do: v = ay / r = 12.4-16 m/s
    assert 12.4 < at(shipped) < 16.0


def test_autopilot_overrides_reach_the_session():
    """``autopilot.`` settings change the sessions' learning driver (how the noise floor of
    table 5.1 is measured: an imperceptible change to the driver, the same car)."""
    from dil_app.analysis.study import Job, autopilot_params, run_job

    assert autopilot_params(()) is None
    assert autopilot_params((("autopilot.learn_rate", 0.1001),)).learn_rate == 0.1001
    with pytest.raises(ConfigError, match="unknown autopilot setting"):
        autopilot_params((("autopilot.nonsense", 1.0),))
    with pytest.raises(ConfigError, match="finite number"):
        autopilot_params((("autopilot.grip_start", "fast"),))
    first = lambda over: run_job(Job("session", "rwd", laps=1, overrides=over)).laps[0]["total"]
    assert first((("autopilot.grip_start", 0.5),)) > first(()) + 3.0  # a first lap at 0.5 of the grip, not 0.7


def test_tornado_tables_and_report_from_synthetic_scores(tmp_path):
    c = _claim(BASE + "  configs: [rwd]\n  metric: {stat: lost_control}\n  holds: {is: true}\n", tmp_path)
    lost, kept = _trace(np.zeros(300), lost_at=1.0), _trace(np.zeros(300))
    both = lambda tr: {("rwd", "corner_exit_left"): tr, ("rwd", "corner_exit_right"): tr}
    base = [C.score(c, both(lost))]
    g = V.Guess(path="differentials.bias_ratio_rear", low=1.5, high=4.0, shipped=2.5, why="w")
    rows = [V.TornadoRow(g, low=[C.score(c, both(kept))], high=[C.score(c, both(lost))])]
    h, r = V.tornado_rows(base, rows)
    assert r[0][2] == "0 / 1 / 1" and "x holds->FAILS" in r[0][3] and r[0][4] == "-"
    gh, grid = V.tornado_grid(base, rows)
    assert grid == [["x", "holds", "F/h"]]
    index = V.write_tornado_report(base, rows, tmp_path / "t")
    page = index.read_text()
    assert "tornado_grid.png" in page and "bias_ratio_rear" in page
    assert (tmp_path / "t" / "tornado_grid.png").read_bytes()[:4] == b"\x89PNG"


def test_study_report_and_tables_carry_the_claims(tmp_path, capsys):
    from dil_app.cli import main

    out = tmp_path / "study"
    assert main(["study", "--maneuvers", "lane_change", "--configs", "rwd", "--no-sessions", "--workers", "1",
                 "--out", str(out)]) == 0
    text = capsys.readouterr().out
    assert "[  holds] lc-rwd-loses" in text
    more = len(C.load_claims()) - 1
    assert f"claims held: 1 of 1 ({more} more not run)" in text  # only the RWD lane change was run
    page = (out / "index.html").read_text()
    assert "The thesis&#x27;s claims: 1 of 1 hold" in page and "lc-rwd-loses" in page


def test_scores_json_is_strict_json_with_the_diagnosis(tmp_path):
    import json

    c = _claim(BASE + "  configs: [ytdc]\n  metric: {stat: peak, signal: beta, from: exit, to: exit + 1}\n"
                      "  holds: {below: 0.1}\n  diagnosis: measured thing\n", tmp_path)
    lost = _trace(np.zeros(300), lost_at=1.5)  # lost in the window: no value
    s = C.score(c, {("ytdc", "corner_exit_left"): lost, ("ytdc", "corner_exit_right"): lost})
    data = json.loads(json.dumps(C.scores_json([s]), allow_nan=False))
    assert data[0]["values"]["left"]["ytdc"] is None and data[0]["verdict"] == "FAILS"
    assert data[0]["diagnosis"] == "measured thing"
    assert "why (measured): measured thing" in C.format_scorecard([s])
