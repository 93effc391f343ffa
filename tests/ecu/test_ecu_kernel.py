"""The compiled ECU tick (dil_app/ecu/kernel.py) against the Python objects, bit for bit.

Every comparison is ``np.array_equal`` (exact, NaN-free data): the kernel computes every
expression in the Python path's order, rounds half to even as Python's ``round()`` does,
and takes its sensor noise from the sensors' own Generator in the Python path's order, so
no tolerance is needed anywhere. The car's runs compare every 1 ms output row, every ECU
signal row and every command profile the coupling was given.
"""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np
import pytest

from dil_app.config.controller_plugin import PluginController
from dil_app.config.can_file import DBC_PATH, load_can_codecs
from dil_app.config.ecu_calibration import load_ecu, load_ecu_calibration
from dil_app.config.maneuver_file import load_maneuver
from dil_app.driver.maneuver_driver import run_maneuver
from dil_app.ecu import kernel as EK
from dil_app.ecu import kernel_host as EH
from dil_app.ecu import kernel_layout as KL
from dil_app.ecu.can_link import IMU_AX, IMU_RATE, LSC_FEEDBACK
from dil_app.ecu.ecu import SIGNALS, Ecu, EcuConfig
from dil_app.runtime.session import learning_session
from dil_app.vehicle import layout as L

ROOT = Path(__file__).resolve().parents[2]
MANEUVERS = sorted(p.stem for p in (ROOT / "tracks" / "maneuvers").glob("*.yaml"))
CONFIGS = [("svc", "net"), ("svc", "oracle"), ("ytdc", "oracle")]


class Capture:
    """A recorder (the loop's and run_maneuver's protocol) keeping every block and ECU row."""

    def __init__(self):
        self.blocks: list[np.ndarray] = []
        self.ecu: list[np.ndarray] = []

    def begin_lap(self, number, initial_state=None, lap_meta=None):
        pass

    def add(self, outputs, inputs):
        self.blocks.append(np.array(outputs, copy=True))

    def add_ecu(self, row):
        self.ecu.append(np.array(row, copy=True))

    def end_lap(self, summary):
        pass


def profiles(ecu: Ecu) -> list[np.ndarray]:
    """Record every command profile the ECU hands out (wrapping the Ecu's own method)."""
    out: list[np.ndarray] = []
    inner = ecu.command_profile

    def command_profile(times):
        p = inner(times)
        out.append(np.array(p, copy=True))
        return p
    ecu.command_profile = command_profile
    return out


def drive(car, maneuver: str, controller: str, estimator: str, compiled: bool):
    ecu = load_ecu(car, EcuConfig(controller=controller, estimator=estimator), compiled=compiled)
    prof = profiles(ecu)
    rec = Capture()
    r = run_maneuver(car, load_maneuver(maneuver), ecu, recorder=rec)
    return ecu, r, rec, prof


def assert_same_run(a, b):
    """Two (ecu, result, capture, profiles) runs are identical, step by step."""
    (_, ra, ca, pa), (_, rb, cb, pb) = a, b
    assert ra.status == rb.status
    assert len(ca.blocks) == len(cb.blocks) and len(pa) == len(pb) and len(ca.ecu) == len(cb.ecu)
    assert np.array_equal(np.vstack(ca.blocks), np.vstack(cb.blocks))  # every 1 ms output row
    assert np.array_equal(np.array(ca.ecu), np.array(cb.ecu))  # every signal row
    assert np.array_equal(np.concatenate(pa), np.concatenate(pb))  # every command profile
    assert np.array_equal(ra.rows, rb.rows) and np.array_equal(ra.ecu, rb.ecu)


# --------------------------------------------------------------------------- the pieces

def test_the_kernel_signals_are_the_ecus():
    assert KL.SIGNAL_NAMES == SIGNALS
    assert KL.G_SIZE == len(SIGNALS)


@pytest.mark.parametrize("x", [0.5, 1.5, 2.5, -0.5, -1.5, -2.5, 0.49999999999999994, 2.5000000000000004,
                               -0.3, -0.0, 1e15 + 0.5, 4503599627370495.5, 7.0, -7.0])
def test_rounding_and_min_max_are_pythons(x):
    r = EK._pyround(x)
    assert r == round(x) and math.copysign(1.0, r) == math.copysign(1.0, float(round(x)))  # no -0.0 either
    for y in (0.0, -0.0, 1.0, x):
        for mine, py in ((EK._pymax(x, y), max(x, y)), (EK._pymin(x, y), min(x, y))):
            assert mine == py and math.copysign(1.0, mine) == math.copysign(1.0, py)


def test_can_signals_round_trip_as_the_codecs():
    """Encode-decode of the kernel equals the DBC codecs' for values in, at and beyond range."""
    codecs = load_can_codecs()
    C = np.zeros(KL.K_SIZE)
    sigs = EH._can_signals(codecs)
    C[KL.K_CAN_SCALE:KL.K_CAN_SCALE + 4] = sigs[:, 0]
    C[KL.K_CAN_OFFSET:KL.K_CAN_OFFSET + 4] = sigs[:, 1]
    C[KL.K_CAN_LO:KL.K_CAN_LO + 4] = sigs[:, 2]
    C[KL.K_CAN_HI:KL.K_CAN_HI + 4] = sigs[:, 3]
    rng = np.random.default_rng(1)
    cases = {
        KL.CAN_YAW_RATE: lambda v: codecs[IMU_RATE].decode(codecs[IMU_RATE].encode(v, 0.0, 0, 0))[0],
        KL.CAN_AY: lambda v: codecs[IMU_RATE].decode(codecs[IMU_RATE].encode(0.0, v, 0, 0))[1],
        KL.CAN_AX: lambda v: codecs[IMU_AX].decode(codecs[IMU_AX].encode(v, 0, 0))[0],
        KL.CAN_STIFFNESS: lambda v: codecs[LSC_FEEDBACK].decode(codecs[LSC_FEEDBACK].encode(v, 0, 0))[0],
    }
    for s, ref in cases.items():
        scale, offset, lo, hi = sigs[s]
        edge = [offset + lo * scale, offset + hi * scale]
        half = offset + (np.arange(-3, 4) + 0.5 + 1000) * scale  # exact halves of a raw step
        values = np.concatenate([rng.uniform(edge[0] - 10 * scale, edge[1] + 10 * scale, 2000), edge, half,
                                 [edge[0] - 1e6, edge[1] + 1e6, 0.0, -0.0]])
        for v in values:
            assert EK._can_roundtrip(C, s, float(v)) == ref(float(v)), (s, v)


# --------------------------------------------------------------------------- the car's runs

@pytest.mark.parametrize("controller, estimator", CONFIGS, ids=[f"{c}-{e}" for c, e in CONFIGS])
@pytest.mark.parametrize("maneuver", MANEUVERS)
def test_every_maneuver_runs_bit_for_bit_compiled(car, maneuver, controller, estimator):
    fast = drive(car, maneuver, controller, estimator, compiled=True)
    assert fast[0].path == "compiled" and fast[0].path_reason() is None
    ref = drive(car, maneuver, controller, estimator, compiled=False)
    assert ref[0].path == "python"
    assert_same_run(fast, ref)


@pytest.mark.parametrize("controller", ["ytc", "ydc", "legacy-map", "open", "locked"])
def test_the_other_built_in_controllers_run_bit_for_bit(car, controller):
    fast = drive(car, "lane_change_left", controller, "oracle", compiled=True)
    assert fast[0].path == "compiled"
    assert_same_run(fast, drive(car, "lane_change_left", controller, "oracle", compiled=False))


def test_an_autopilot_lap_runs_bit_for_bit_compiled(car, course):
    out = []
    for compiled in (True, False):
        ecu = load_ecu(car, EcuConfig(controller="svc", estimator="net"), compiled=compiled)
        prof = profiles(ecu)
        rec = Capture()
        laps, _ = learning_session(car, course, 1, ecu, recorder=rec)
        assert ecu.path == ("compiled" if compiled else "python")
        out.append((laps, rec, prof))
    (la, ra, pa), (lb, rb, pb) = out
    assert la[0].time == lb[0].time and la[0].finished == lb[0].finished
    assert len(ra.blocks) > 3000  # a whole lap of 10 ms blocks
    assert np.array_equal(np.vstack(ra.blocks), np.vstack(rb.blocks))
    assert np.array_equal(np.array(ra.ecu), np.array(rb.ecu))
    assert np.array_equal(np.concatenate(pa), np.concatenate(pb))


def test_a_plugin_controller_runs_on_the_python_path_and_says_so(car):
    ecu = load_ecu(car, EcuConfig(controller=PluginController("tests.plugin_controller:Constant")))
    assert ecu.path == "python"
    assert "tests.plugin_controller:Constant" in ecu.path_reason()
    r = run_maneuver(car, load_maneuver("step_steer_left"), ecu)
    assert r.ecu[-1, SIGNALS.index("cmd_shaped")] == pytest.approx(1234.0, abs=1.0)


def test_a_bus_or_a_patched_part_runs_on_the_python_path(car):
    from dil_app.ecu.can_link import CanConfig

    ecu = load_ecu(car, EcuConfig(controller="ytdc", can=CanConfig(interface="virtual", fast=False)))
    assert ecu.path == "python" and "python-can" in ecu.path_reason()
    ecu.close()
    ecu = load_ecu(car, EcuConfig(controller="ytdc"))
    ecu.sensors.imu = lambda row: (0.0, 0.0, 0.0)  # a test's stub, as test_ecu_loop's stuck IMU
    assert ecu.path == "python" and "Sensors.imu" in ecu.path_reason()
    ecu = load_ecu(car, EcuConfig(controller="fuzzy"))
    assert ecu.path == "python" and "fuzzy" in ecu.path_reason()


def test_a_dbc_the_kernel_does_not_model_runs_on_the_python_path(car, tmp_path):
    """The kernel takes the physical signals' scales and ranges from the link's codecs; a
    counter CanLink writes 0..15 into that the DBC gives only 3 bits is not modelled."""
    assert load_ecu(car, EcuConfig(controller="ytdc")).path == "compiled"
    dbc = tmp_path / "narrow.dbc"
    dbc.write_text(DBC_PATH.read_text().replace("IMU_Counter1 : 32|4@1+ (1,0) [0|15]",
                                                "IMU_Counter1 : 32|3@1+ (1,0) [0|7]"))
    cal = load_ecu_calibration(EcuConfig(controller="ytdc"), dbc=dbc)
    ecu = Ecu(car, EcuConfig(controller="ytdc"), calibration=cal)
    assert ecu.path == "python" and "IMU_Counter1" in ecu.path_reason()


# --------------------------------------------------------------------------- a synthetic drive

def synthetic_blocks(seed: int = 3, ticks: int = 700) -> list[np.ndarray]:
    """10 ms blocks of 1 ms rows exercising every branch: wheels from rest (timeouts), reverse,
    gear shifts through neutral, saturated IMU and yaw rate, brake and steering beyond their
    ADC bands, coupling feedback beyond the DBC range, a late tick (30 rows), one-row ticks and
    0.6 s of constant IMU readings."""
    rng = np.random.default_rng(seed)
    out = []
    t = 0.0
    for k in range(ticks):
        n = 30 if k == 300 else (1 if k in (400, 401) else 10)
        O = np.zeros((n, L.O_SIZE))
        times = t + 0.001 * np.arange(1, n + 1)
        t = float(times[-1])
        O[:, L.O_TIME] = times
        ramp = min(k / 100.0, 1.0)
        O[:, L.O_OMEGA:L.O_OMEGA + 4] = (40.0 * ramp * (1.0 if k < 600 else -1.0)
                                        + rng.normal(0.0, 0.5, (n, 4)))
        O[:, L.O_ENGINE_RPM] = 3000.0 * ramp + 50.0 * rng.standard_normal(n)
        O[:, L.O_GEAR] = 0.0 if 150 <= k < 160 or 250 <= k < 252 else (1.0 if k < 150 else 2.0)
        O[:, L.O_STEER_WHEEL] = 0.5 * math.sin(k / 40.0) + (2.2 if 450 <= k < 460 else 0.0)
        O[:, L.O_P_BRAKE_F] = 1.0 + (7.0 if 500 <= k < 505 else 0.0)
        O[:, L.O_P_BRAKE_R] = 0.5 * rng.random()
        O[:, L.O_THROTTLE] = min(max(0.5 + 0.6 * math.sin(k / 30.0), 0.0), 1.0)
        O[:, L.O_SPEED] = 12.0 * ramp
        O[:, L.O_AX] = 2.0 * math.sin(k / 20.0) + rng.normal(0.0, 0.1, n)
        O[:, L.O_AY] = 8.0 * math.sin(k / 25.0) + (50.0 if 350 <= k < 353 else 0.0)
        O[:, L.O_YAW_RATE] = 0.6 * math.sin(k / 25.0) + (3.0 if 360 <= k < 362 else 0.0)
        if 620 <= k < 680:  # a car holding still in its IMU's eyes (the stuck test, with a quiet IMU)
            O[:, L.O_AX], O[:, L.O_AY], O[:, L.O_YAW_RATE] = 0.3, 4.0, 0.2
        O[:, L.O_CPL_STIFFNESS] = 3000.0 * (1.0 + math.sin(k / 50.0)) - 500.0
        O[:, L.O_BETA_RATE] = 0.2 * math.sin(k / 15.0)
        out.append(O)
    return out


def python_state(ecu: Ecu) -> dict:
    """Everything the Python objects remember between ticks (what EcuKernel.store writes)."""
    s, est, flt, ctl, sh, link = ecu.sensors, ecu.estimator, ecu.faults, ecu.controller, ecu.shaping, ecu.link
    gs = s.gear_sensor
    return {
        "wheels": [(w.angle, w.t, w.w, w.last_edge, w.prev_edge) for w in [*s.wheels, s.engine]],
        "imu": (s.next_imu, s.imu_frame), "gps": (s.next_gps, s.gps_speed), "drum": (s.drum, s.neutral_since),
        "gear": (gs.filtered, gs.gear, gs.candidate, gs.count, gs.last_t),
        "rng": s.rng.bit_generator.state,
        "link": (link._c_imu, link._c_cmd, link._c_fb, list(link._last_cnt), link._yaw_rate, link._ay, link._ax,
                 link._st_rate, link._st_ax, link._t_rate, link._t_ax, link._t_fb, link._stiffness, link._st_fb),
        "est": (est.v_fix, est.v_int, est.ax_prev, est.t_imu_prev, est.ay_sign, est.r_prev, est.t_r_prev,
                est.yaw_acc_raw, est.yaw_acc, est.t_prev, list(est.delay.t), list(est.delay.x)),
        "faults": ({b: (x.active, x.good) for b, x in flt._latch.items()},
                   {k: v for k, v in flt._analog_bad_ticks.items() if v}, flt._stuck_ref, flt._stuck_count,
                   flt.faults, flt.first_seen, flt.analog_bad),
        "controller": ctl.signals(),
        "shaping": (sh._k, sh._t, sh._raw, sh._rl, sh._sat, sh._lag, list(sh.delay._q), sh.delay._dropped),
    }


def same(a, b) -> bool:
    """Deep equality with NaN equal to NaN (the state holds NaN for 'none yet')."""
    if isinstance(a, dict) and isinstance(b, dict):
        return a.keys() == b.keys() and all(same(a[k], b[k]) for k in a)
    if isinstance(a, (list, tuple)) and isinstance(b, (list, tuple)):
        return len(a) == len(b) and all(same(x, y) for x, y in zip(a, b))
    if isinstance(a, float) and isinstance(b, float) and math.isnan(a) and math.isnan(b):
        return True
    return type(a) is type(b) and a == b


def synthetic(car, controller: str, estimator: str = "oracle", switch=None, quiet_imu: bool = False,
              events=None):
    """Tick an ECU over the synthetic blocks; ``switch(k)`` -> compiled or not at tick k,
    ``events(ecu, k)`` pokes the ECU before tick k. Returns (ecu, signal rows, profiles)."""
    ecu = load_ecu(car, EcuConfig(controller=controller, estimator=estimator), compiled=switch is None or switch(0))
    if quiet_imu:  # a noiseless IMU (the stuck test can fire on constant rows)
        cal = ecu.calibration
        p = cal.sensors
        quiet = dataclasses.replace(p, imu=dataclasses.replace(p.imu, noise_ax=0.0, noise_ay=0.0, noise_yaw_rate=0.0))
        ecu.calibration = dataclasses.replace(cal, sensors=quiet)
        ecu.reset()
    rows, profs, paths = [], [], []
    for k, O in enumerate(synthetic_blocks()):
        if switch is not None:
            ecu.compiled = switch(k)
        if events is not None:
            events(ecu, k)
        paths.append(ecu.path)
        t = float(O[-1, L.O_TIME])
        ecu.command(t, O)
        rows.append(ecu.signal_row())
        profs.append(ecu.command_profile(t + np.array([-0.02, -0.0105, 0.0, 0.001, 0.0049, 0.025, 0.03, 0.1])))
    return ecu, np.array(rows), np.array(profs), paths


@pytest.mark.parametrize("controller", ["svc", "ytdc", "legacy-map", "ydc"])
def test_a_synthetic_drive_through_every_branch_is_bit_for_bit(car, controller):
    fast, rf, pf, paths = synthetic(car, controller, "net" if controller == "svc" else "oracle")
    assert set(paths) == {"compiled"}
    ref, rr, pr, _ = synthetic(car, controller, "net" if controller == "svc" else "oracle", switch=lambda k: False)
    f = rr[:, SIGNALS.index("faults")].astype(int)
    assert f.any() and (f & 2).any() and (f & 32).any()  # IMU range and analog faults were raised
    assert np.array_equal(rf, rr) and np.array_equal(pf, pr)
    fast.sync()  # the Python objects now hold the kernel's state: the same as the Python run's
    assert same(python_state(fast), python_state(ref))


def test_a_stuck_imu_is_caught_compiled_as_in_python(car):
    fast, rf, pf, _ = synthetic(car, "locked", quiet_imu=True)
    ref, rr, pr, _ = synthetic(car, "locked", quiet_imu=True, switch=lambda k: False)
    assert (rr[:, SIGNALS.index("faults")].astype(int) & 4).any()  # IMU_STUCK
    assert np.array_equal(rf, rr) and np.array_equal(pf, pr)
    fast.sync()
    assert same(python_state(fast), python_state(ref))


def test_the_paths_hand_over_the_state_mid_run(car):
    """Switching between the paths every few ticks changes nothing: each takes the other's state."""
    _, rr, pr, _ = synthetic(car, "svc", "net", switch=lambda k: False)
    _, rs, ps, paths = synthetic(car, "svc", "net", switch=lambda k: (k // 7) % 3 != 1)
    assert "python" in paths and "compiled" in paths
    assert np.array_equal(rs, rr) and np.array_equal(ps, pr)


def test_a_line_cut_and_frames_dropped_mid_run_carry_on_in_python(car):
    def events(ecu, k):
        if k == 200:
            ecu.sensors.cut("throttle")
        if k == 230:
            ecu.sensors.restore("throttle")  # back to the compiled path
        if k == 500:
            ecu.link.drop("imu", 5.2, 5.4)  # Python from here on (the link's fault windows)

    _, rr, pr, _ = synthetic(car, "ytdc", switch=lambda k: False, events=events)
    ecu, rs, ps, paths = synthetic(car, "ytdc", events=events)
    assert paths[199] == "compiled" and paths[200] == "python" and paths[230] == "compiled"
    assert paths[-1] == "python" and "dropped" in ecu.path_reason()
    f = rr[:, SIGNALS.index("faults")].astype(int)
    assert (f[200:230] & 32).any() and (f[520:540] & 1).any()  # the cut and the lost frames were seen
    assert np.array_equal(rs, rr) and np.array_equal(ps, pr)


def test_a_gain_changed_mid_run_is_repacked(car):
    """The live menu's set_gain gives the controller a new calibration object between ticks."""
    def events(ecu, k):
        if k == 250:
            cal = ecu.controller.cal
            ecu.controller.cal = dataclasses.replace(cal, ytc=dataclasses.replace(cal.ytc, gain=1234.0),
                                                     ydc=dataclasses.replace(cal.ydc, gain=0.0))

    _, rr, pr, _ = synthetic(car, "ytdc", switch=lambda k: False, events=events)
    _, rs, ps, paths = synthetic(car, "ytdc", events=events)
    assert set(paths) == {"compiled"}
    raw = rr[:, SIGNALS.index("cmd_raw")]
    err = rr[:, SIGNALS.index("yaw_error")]
    assert np.array_equal(raw[260:], 1234.0 * err[260:])  # the new gains from the tick they were set
    assert np.array_equal(rs, rr) and np.array_equal(ps, pr)


def test_a_tick_back_in_time_fails_as_in_python(car):
    for compiled in (True, False):
        ecu = load_ecu(car, EcuConfig(controller="ytdc"), compiled=compiled)
        blocks = synthetic_blocks(ticks=3)
        ecu.command(float(blocks[2][-1, L.O_TIME]), blocks[2])
        with pytest.raises(ValueError, match="transport delay: tick at t = 0.01 s is earlier"):
            ecu.command(float(blocks[0][-1, L.O_TIME]), blocks[0])


def test_the_state_table_names_real_attributes_of_their_type(car):
    """Each plain slot of the hand-over table is an attribute its part has, of the type stored back,
    and no two entries share a slot (a typo would move a value into the wrong place silently)."""
    ecu = load_ecu(car, EcuConfig(controller="svc", estimator="net"))
    host = EH.select(ecu)
    objs = host._objects()
    slots = [slot for _, _, slot, _ in EH._SCALARS]
    slots += [have for have, _, _ in EH._OPTIONAL] + [s for _, _, held in EH._OPTIONAL for s, _ in held]
    slots += [slot + j for slot, _ in EH._WHEEL for j in range(KL.TW_N)]
    assert len(slots) == len(set(slots))
    for part, attr, _, typ in EH._SCALARS:
        assert isinstance(getattr(objs[part], attr), typ), (part, attr)
    for _, key, held in EH._OPTIONAL:
        assert key in [a for _, a in held]
        for _, attr in held:
            assert hasattr(ecu.estimator, attr)
