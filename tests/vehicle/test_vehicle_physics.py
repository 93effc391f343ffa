"""Physics tests of the full-vehicle model against hand calculations and the thesis's numbers.

Expected values are computed here from the vehicle-file numbers (re-read from the YAML where
it matters) and the thesis (tables 4.2-4.5, sections 3.3-3.4, 4.2.1-4.2.8), not by calling the
code path under test. Tests marked ``xfail(strict=True)`` document model or loader bugs found
while writing them; each reason states the measured numbers.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from dil_app.config.vehicle_file import VEHICLES_DIR, load_vehicle
from dil_app.config.yaml_file import read_yaml
from dil_app.errors import ConfigError, SimulationError
from dil_app.vehicle import coupling as C
from dil_app.vehicle import layout as L
from dil_app.vehicle import model
from dil_app.vehicle import tire as TM
from dil_app.vehicle.pack import Car

G = 9.81
RPM = 60.0 / (2.0 * math.pi)
RAW = read_yaml(VEHICLES_DIR / "fs_racecar.yaml")  # the numbers the hand calculations use
NO_LSD = {"differentials": {"bias_ratio_front": 1.0, "bias_ratio_rear": 1.0}}


# ----------------------------------------------------------------------------- helpers

@pytest.fixture(scope="module")
def awd() -> Car:
    return Car.from_vehicle(load_vehicle("fs_racecar"))


@pytest.fixture(scope="module")
def rwd_vehicle():
    return load_vehicle("fs_racecar_rwd")


@pytest.fixture(scope="module")
def passive_vehicle():
    return load_vehicle("fs_racecar_passive")


def _settle(car: Car, seconds: float = 2.0, drop: float = 0.02) -> np.ndarray:
    """Outputs of a car dropped ``drop`` [m] onto the ground and left for ``seconds``."""
    S = car.initial_state(0.0, 0)
    S[L.S_Z] += drop
    for i in range(4):
        S[L.S_HW + i] += drop
    return car.run(S, car.inputs(int(round(seconds / car.dt))))


def _masses(raw: dict, driver: bool = True, removed: float = 0.0) -> dict:
    """Hand mass properties from the YAML numbers: total mass and static axle / side loads."""
    g = raw["geometry"]
    fc, rc = raw["front_corner"], raw["rear_corner"]
    muf = fc["wheel_mass"] + fc["carrier_mass"]
    mur = rc["wheel_mass"] + rc["carrier_mass"]
    parts = [(raw["body"]["mass"], raw["body"]["cg"])]
    if driver:
        parts.append((raw["driver"]["mass"], raw["driver"]["cg"]))
    ms = sum(m for m, _ in parts)
    xs = sum(m * c[0] for m, c in parts) / ms
    ys = sum(m * c[1] for m, c in parts) / ms
    L_ = g["wheelbase"]
    xr = g["rear_axle_x"]
    f = (xs - xr) / L_
    lf = (ys + g["track_front"] / 2) / g["track_front"]
    corners = np.array([ms * f * lf + muf, ms * f * (1 - lf) + muf,
                        ms * (1 - f) * lf + mur, ms * (1 - f) * (1 - lf) + mur])
    m = ms + 2 * muf + 2 * mur - removed
    return {"m": m, "ms": ms, "xs": xs, "ys": ys, "corners": corners, "muf": muf, "mur": mur}


def _speed_hold(car: Car, S: np.ndarray, seconds: float, v_ref: float, steer: float, gear: int,
                chunk: int = 10) -> np.ndarray:
    """Closed-loop PI speed hold with throttle (and brake) in 10 ms chunks; outputs per chunk."""
    U = car.inputs(chunk)
    U[:, L.U_GEAR] = gear
    U[:, L.U_STEER] = steer
    integ = 0.0
    out = []
    for _ in range(int(round(seconds / (chunk * car.dt)))):
        e = v_ref - S[L.S_U]
        integ = min(max(integ + e * chunk * car.dt, -2.0), 2.0)
        c = 0.5 * e + 0.5 * integ
        U[:, L.U_THROTTLE] = min(max(c, 0.0), 1.0)
        U[:, L.U_BRAKE] = min(max(-0.3 * c, 0.0), 1.0)
        out.append(car.run(S, U, every=chunk)[-1])
    return np.array(out)


def _clutch_hold(car: Car, S: np.ndarray, seconds: float, v_ref: float, steer: float,
                 chunk: int = 10) -> np.ndarray:
    """Low-speed closed-loop speed hold in 1st gear by slipping the clutch at idle, no throttle.

    At 3-4 m/s the engine in 1st would turn 2300-3100 rpm, where the closed-throttle map is
    positive (idle-control bump, 4.2.1): holding speed with the throttle would need the brakes,
    whose front forces at the steered wheels bias the yaw rate. A slipping clutch from the
    idling engine drives the rear wheels only with the ~1 N m that rolling resistance needs.
    """
    U = car.inputs(chunk)
    U[:, L.U_GEAR] = 1
    U[:, L.U_STEER] = steer
    integ = 0.0
    out = []
    for _ in range(int(round(seconds / (chunk * car.dt)))):
        e = v_ref - S[L.S_U]
        integ = min(max(integ + e * chunk * car.dt, -5.0), 5.0)
        torque = min(max(20.0 * e + 10.0 * integ, 0.0), 130.0)  # [N m] asked of the clutch
        U[:, L.U_CLUTCH] = 1.0 - torque / RAW["clutch"]["max_torque"]
        out.append(car.run(S, U, every=chunk)[-1])
    return np.array(out)


def _energy_residual(car: Car, S0: np.ndarray, S: np.ndarray) -> tuple[float, float]:
    gained = S[L.S_E_ENG] + S[L.S_E_TIRE]
    lost = S[L.S_E_CLUTCH] + S[L.S_E_CPL] + S[L.S_E_LSD] + S[L.S_E_BRAKE]
    dk = model.drivetrain_energy(S, car.P) - model.drivetrain_energy(S0, car.P)
    scale = max(abs(S[k]) for k in (L.S_E_ENG, L.S_E_TIRE, L.S_E_CLUTCH, L.S_E_CPL,
                                    L.S_E_LSD, L.S_E_BRAKE))
    return gained - lost - dk, scale


def _horizontal_tire_forces(o: np.ndarray):
    """Tire forces of one output row in body-heading ground axes (rotated by the steer angles)."""
    d = o[L.O_DELTA:L.O_DELTA + 4]
    fx = o[L.O_FX:L.O_FX + 4]
    fy = o[L.O_FY:L.O_FY + 4]
    return np.cos(d) * fx - np.sin(d) * fy, np.sin(d) * fx + np.cos(d) * fy


# ----------------------------------------------------------------------------- 1. static loads

def test_static_total_weight_awd(awd):
    hand = _masses(RAW)
    assert hand["m"] == pytest.approx(348.0, abs=1e-9)  # table 4.5: 207 + 90 + 2(13.6) + 2(11.9)
    O = _settle(awd)
    fz = O[-200:, L.O_FZ:L.O_FZ + 4].mean(axis=0)
    assert fz.sum() / G == pytest.approx(348.0, rel=5e-4)
    assert np.all(np.abs(O[-200:, L.O_FZ:L.O_FZ + 4].std(axis=0)) < 1.0)  # settled


def test_static_distribution_without_driver_matches_table_4_4():
    car = Car.from_vehicle(load_vehicle("fs_racecar", overrides={"driver": {"mass": 0.0}}))
    fz = _settle(car)[-200:, L.O_FZ:L.O_FZ + 4].mean(axis=0)
    W = fz.sum()
    assert W / G == pytest.approx(258.0, rel=5e-4)
    assert 100 * (fz[0] + fz[1]) / W == pytest.approx(44.5, abs=0.1)
    assert 100 * (fz[2] + fz[3]) / W == pytest.approx(55.5, abs=0.1)
    assert 100 * (fz[0] + fz[2]) / W == pytest.approx(49.1, abs=0.1)
    assert 100 * (fz[1] + fz[3]) / W == pytest.approx(50.9, abs=0.1)
    # corner masses of table 4.4 (FL 55.9, FR 58.6, RL 70.5, RR 72.7 kg): the model's product
    # split cannot carry the table's small diagonal asymmetry, hence 0.6 kg
    assert fz / G == pytest.approx([55.9, 58.6, 70.5, 72.7], abs=0.6)


def test_static_weight_rwd_is_25_kg_less(rwd_vehicle):
    car = Car.from_vehicle(rwd_vehicle)
    fz = _settle(car)[-200:, L.O_FZ:L.O_FZ + 4].mean(axis=0)
    assert fz.sum() / G == pytest.approx(348.0 - 25.0, rel=5e-4)  # 3.8.2


@pytest.mark.parametrize("name, kind", [("fs_racecar_rwd", "none"), ("fs_racecar_passive", "viscous")])
def test_derived_vehicle_files_replace_the_coupling(name, kind):
    """The derived files' coupling replaces the base's Haldex section (it must not merge into it)."""
    vp = load_vehicle(name).params
    assert vp.coupling.type == kind
    assert vp.body == load_vehicle("fs_racecar").params.body


# ----------------------------------------------------------------------------- 2. cornering

@pytest.mark.parametrize("v, steer", [(3.0, 0.7275), (3.0, 0.30), (4.0, 0.50)])
def test_kinematic_yaw_rate_at_low_speed(awd, v, steer):
    """r = u delta / L, delta = steering-wheel angle / (92.6 / 19.07) (parallel steer, 4.2.7)."""
    ratio = RAW["steering"]["rack_ratio"] / RAW["steering"]["rack_to_wheel"]
    assert ratio == pytest.approx(4.85, abs=0.01)
    S = awd.initial_state(v, 1)
    O = _clutch_hold(awd, S, 6.0, v, steer)
    last = O[-100:]
    assert np.abs(last[:, L.O_U] - v).max() < 0.02  # the loop holds the speed
    u = last[:, L.O_U].mean()
    r = last[:, L.O_YAW_RATE].mean()
    kin = u * (steer / ratio) / RAW["geometry"]["wheelbase"]
    print(f"kinematic yaw rate at {v} m/s, steer {steer} rad: error {r / kin - 1:+.4f}")
    assert r == pytest.approx(kin, rel=0.02)  # measured: -0.5 .. -0.8 %


def _understeer(car: Car, steer=0.265, speeds=(8.0, 10.0, 12.0)):
    """Slope of delta - L r / u over a_y [rad/(m/s^2)] at constant steer (R ~ 30 m), 2nd gear."""
    ratio = car.P[L.P_STEER_RATIO]
    rows = []
    for v in speeds:
        S = car.initial_state(v, 2)
        o = _speed_hold(car, S, 4.0, v, steer, 2)[-100:].mean(axis=0)
        rows.append((o[L.O_AY], steer / ratio - RAW["geometry"]["wheelbase"] * o[L.O_YAW_RATE] / o[L.O_U]))
    a = np.array(rows)
    return np.polyfit(a[:, 0], a[:, 1], 1)[0], a


def _understeer_hand(vehicle, trail: bool = False) -> float:
    """K = (W_f / C_f - W_r / C_r) / g with axle stiffness = sum of |Ky| at the static corner loads.

    With ``trail``, each axle's side force acts a pneumatic trail t behind its contact points
    (t from the tire's own Mz/Fy at small slip): K = m/L ((b + t)/C_f - (a - t)/C_r).
    """
    h = _masses(RAW)
    fz = h["corners"] * G
    gamma = math.radians(abs(RAW["suspension"]["front"]["static_camber"]))
    ky = np.array([TM.hand_Ky(vehicle.tire, z, gamma) for z in fz])
    Cf, Cr = -(ky[0] + ky[1]), -(ky[2] + ky[3])
    if not trail:
        return ((fz[0] + fz[1]) / Cf - (fz[2] + fz[3]) / Cr) / G
    T = np.asarray(vehicle.tire.array, float)
    t = np.mean([-TM.mf_forces(T, z, 0.0, 0.005, 0.0, 10.0, 1.0)[2] / TM.mf_forces(T, z, 0.0, 0.005, 0.0, 10.0, 1.0)[1]
                 for z in fz])
    m = fz.sum() / G
    wb = RAW["geometry"]["wheelbase"]
    b_ = wb * (fz[0] + fz[1]) / fz.sum()  # CG to rear axle
    a_ = wb - b_
    return m / wb * ((b_ + t) / Cf - (a_ - t) / Cr)


@pytest.mark.parametrize("overrides", [None, NO_LSD], ids=["cam-and-pawl LSDs", "open diffs"])
def test_understeer_gradient_matches_bicycle_model(overrides):
    """Steady state at a_y 2-5 m/s^2 on R ~ 30 m, Haldex command 0 (rear drive only).

    Predicted K = -5.2e-5 rad/(m/s^2) (-0.03 deg/g, practically neutral; Cf = 75.8 kN/rad,
    Cr = 78.9 kN/rad). Tolerance 1.5e-4 rad/(m/s^2) (0.085 deg/g), the size of what the
    two-axle formula leaves out: pneumatic trail (~21 mm, moves both axle forces back:
    +m t/L (1/Cf + 1/Cr) = +1.2e-4), lateral load transfer on the concave Ky(Fz) (negative, grows
    with a_y), the rear-biased roll stiffness and toe-in acting through it, drive forces of the
    locking LSD; roll camber has no effect (PKY3 = PHY3 = PVY3 = 0). Measured: -1.9e-5 (open),
    +1.9e-5 (LSD).
    """
    vehicle = load_vehicle("fs_racecar", overrides=overrides)
    car = Car.from_vehicle(vehicle)
    K, a = _understeer(car)
    assert a[0, 0] > 1.9 and a[-1, 0] < 5.1
    K_hand = _understeer_hand(vehicle)
    assert K_hand == pytest.approx(-5.2e-5, abs=0.1e-5)
    K_trail = _understeer_hand(vehicle, trail=True)
    assert K_trail - K_hand == pytest.approx(1.2e-4, abs=0.3e-4)  # the docstring's estimate
    print(f"understeer gradient: measured {K:.3e}, bicycle {K_hand:.3e}, with trail {K_trail:.3e} "
          f"rad/(m/s^2); a_y {a[:, 0].round(2)}")
    assert abs(K - K_trail) < 1.0e-4, (K, K_trail)  # what is left: load transfer, toe, LSD


def _steady_turn(steer=0.265, v=12.0, overrides=NO_LSD):
    vehicle = load_vehicle("fs_racecar", overrides=overrides)
    car = Car.from_vehicle(vehicle)
    S = car.initial_state(v, 2)
    O = _speed_hold(car, S, 4.0, v, steer, 2)
    assert abs(O[-1, L.O_YAW_ACC]) < 1e-3 and abs(O[-1, L.O_U] - v) < 5e-3  # settled
    return car, O[-1]


def test_lateral_momentum_balance_in_steady_turn():
    car, o = _steady_turn()
    fhx, fhy = _horizontal_tire_forces(o)
    m = _masses(RAW)["m"]
    assert fhy.sum() == pytest.approx(m * o[L.O_AY], rel=5e-3)


def test_yaw_moment_balance_about_whole_car_cg():
    car, o = _steady_turn()
    h = _masses(RAW)
    g = RAW["geometry"]
    xf, xr = g["rear_axle_x"] + g["wheelbase"], g["rear_axle_x"]
    x = np.array([xf, xf, xr, xr])
    y = np.array([g["track_front"], -g["track_front"], g["track_rear"], -g["track_rear"]]) / 2
    xT = (h["ms"] * h["xs"] + 2 * h["muf"] * xf + 2 * h["mur"] * xr) / h["m"]
    yT = h["ms"] * h["ys"] / h["m"]
    fhx, fhy = _horizontal_tire_forces(o)
    M = np.sum((x - xT) * fhy - (y - yT) * fhx) + o[L.O_MZ:L.O_MZ + 4].sum()
    scale = np.sum(np.abs((x - xT) * fhy))
    assert abs(M) < 2e-3 * scale, (M, scale)


# ----------------------------------------------------------------------------- 3. drivetrain

def _haldex_k() -> float:
    c = RAW["coupling"]
    return c["clutch_faces"] * c["friction"] * c["effective_radius"] * c["piston_area"]


def test_haldex_torque_hand_values():
    car = Car.from_vehicle(load_vehicle("fs_racecar"))
    k, cap = car.P[L.P_HX_K], car.P[L.P_HX_CAP]
    assert cap == 300.0  # 3.4 relief valve
    # hand: tau = n mu R A Pc, Pc [MPa] = Cc dn^2 / Kc, dn in rpm (3.1, 3.2)
    for Cc, dw in [(1000.0, 3.0), (5000.0, 1.0), (250.0, -4.0)]:
        dn = dw * RPM
        pc = Cc * dn * dn / RAW["coupling"]["Kc"]  # [MPa]
        hand = math.copysign(_haldex_k() * pc * 1e6, dw)
        t, s = C.haldex_torque(Cc, dw, k, cap)
        assert t == pytest.approx(hand, rel=1e-12)
        assert abs(hand) < cap
        eps = 1e-6
        fd = (C.haldex_torque(Cc, dw + eps, k, cap)[0] - C.haldex_torque(Cc, dw - eps, k, cap)[0]) / (2 * eps)
        assert s == pytest.approx(fd, rel=1e-6)
    assert C.haldex_torque(1000.0, 3.0, k, cap)[0] == pytest.approx(137.3, abs=0.1)  # "140 at 3 rad/s"
    # Cc = 5000 reaches the cap at 1.98 rad/s (coupling.py)
    dw_cap = math.sqrt(cap / (k * 5000.0))
    assert dw_cap == pytest.approx(1.98, abs=0.01)


def test_haldex_linear_reading_hand_values():
    """pressure_law: linear (eq. 3.1 as Pc = Cc dn / Kc): torque / speed difference is the
    commanded "stiffness" times a constant, and 5000 MBengt reaches the cap at 37.5 rad/s."""
    from dil_app.analysis.sweep import vehicle_overrides

    car = Car.from_vehicle(load_vehicle("fs_racecar", vehicle_overrides({"coupling.pressure_law": "linear"})))
    k, cap, law = car.P[L.P_HX_K], car.P[L.P_HX_CAP], car.P[L.P_HX_LAW]
    assert law == 1.0 and Car.from_vehicle(load_vehicle("fs_racecar")).P[L.P_HX_LAW] == 2.0
    for Cc, dw in [(1000.0, 3.0), (5000.0, 7.0), (250.0, -40.0)]:
        pc = Cc * dw * RPM / RAW["coupling"]["Kc"]  # [MPa]
        hand = _haldex_k() * pc * 1e6
        t, s = C.haldex_torque(Cc, dw, k, cap, law)
        assert t == pytest.approx(hand, rel=1e-12) and abs(hand) < cap
        assert s == pytest.approx(t / dw, rel=1e-12)  # linear: the slope is the ratio
    assert C.haldex_torque(5000.0, 1.0, k, cap, law)[0] == pytest.approx(8.0, abs=0.05)  # [N m per rad/s]
    assert cap / (k * 5000.0) == pytest.approx(37.5, abs=0.1)  # [rad/s] across the coupling
    assert C.haldex_torque(5000.0, -60.0, k, cap, law)[0] == -cap
    with pytest.raises(ConfigError, match="pressure_law"):
        load_vehicle("fs_racecar", vehicle_overrides({"coupling.pressure_law": "cubic"}))


def test_haldex_torque_zero_and_cap():
    car = Car.from_vehicle(load_vehicle("fs_racecar"))
    k, cap = car.P[L.P_HX_K], car.P[L.P_HX_CAP]
    assert C.haldex_torque(5000.0, 0.0, k, cap) == (0.0, 0.0)
    for dw in (-100.0, -1.0, 0.3, 50.0):
        assert C.haldex_torque(0.0, dw, k, cap) == (0.0, 0.0)
    rng = np.random.default_rng(1)
    for Cc, dw in zip(rng.uniform(0, 5000, 2000), rng.uniform(-300, 300, 2000)):
        t, s = C.haldex_torque(Cc, dw, k, cap)
        assert abs(t) <= cap
        assert s >= 0.0
        assert t == 0.0 or math.copysign(1.0, t) == math.copysign(1.0, dw)
    assert C.haldex_torque(5000.0, 200.0, k, cap)[0] == cap
    assert C.haldex_torque(5000.0, -200.0, k, cap)[0] == -cap


def test_viscous_coupling_curve(passive_vehicle):
    P = Car.from_vehicle(passive_vehicle).P
    assert C.viscous_torque(0.0, P)[0] == 0.0
    assert C.viscous_torque(15.0, P)[0] == pytest.approx(75.0)  # 3.8.1
    assert C.viscous_torque(30.0, P)[0] == pytest.approx(125.0)
    assert C.viscous_torque(-15.0, P)[0] == pytest.approx(-75.0)
    assert C.viscous_torque(7.5, P)[0] == pytest.approx(37.5)
    assert C.viscous_torque(45.0, P)[0] == pytest.approx(125.0 + 10.0 * 15.0)  # drag slope beyond
    assert C.viscous_torque(20.0, P)[1] == pytest.approx(50.0 / 15.0)


def test_rwd_front_wheels_get_no_drive_torque(rwd_vehicle):
    car = Car.from_vehicle(rwd_vehicle)
    S = car.initial_state(5.0, 1)
    U = car.inputs(1500)
    U[:, L.U_GEAR] = 1
    U[:, L.U_THROTTLE] = 1.0
    O = car.run(S, U)
    assert O[-1, L.O_SPEED] > 10.0  # it does accelerate
    assert np.all(O[:, L.O_AXLE_TORQUE_F] == 0.0)
    assert np.all(O[:, L.O_CPL_TORQUE] == 0.0)
    assert O[:, L.O_AXLE_TORQUE_R].max() > 500.0
    fx = O[50:, L.O_FX:L.O_FX + 2]
    fz = O[50:, L.O_FZ:L.O_FZ + 2]
    # rolling resistance QSY1 = 0.015 of the load plus the wheels' spin-up (J a / R^2 ~ 0.433 * 30 / 0.06)
    assert np.all(fx <= 0.0)
    assert np.all(-fx < 0.015 * fz + 250.0)


def test_haldex_command_zero_passes_no_torque(awd):
    S = awd.initial_state(3.0, 1)
    U = awd.inputs(1000)
    U[:, L.U_GEAR] = 1
    U[:, L.U_THROTTLE] = 1.0  # wheelspin at the rear: a speed difference across the coupling
    O = awd.run(S, U)
    assert np.abs(O[:, L.O_CPL_DW]).max() > 5.0
    assert np.all(O[:, L.O_CPL_TORQUE] == 0.0)
    assert np.all(O[:, L.O_AXLE_TORQUE_F] == 0.0)
    assert np.all(O[:, L.O_CPL_STIFFNESS] == 0.0)


def test_haldex_stiffness_first_order_lag(awd):
    tau = RAW["coupling"]["hydraulic_lag"]
    cmd = 1000.0
    S = awd.initial_state(3.0, 1)
    U = awd.inputs(600)
    U[:, L.U_GEAR] = 1
    U[:, L.U_THROTTLE] = 1.0
    U[:, L.U_CC_CMD] = cmd
    O = awd.run(S, U)
    t = O[:, L.O_TIME]
    assert O[:, L.O_CPL_STIFFNESS] == pytest.approx(cmd * (1 - np.exp(-t / tau)), rel=1e-9)
    k60 = int(round(tau / awd.dt)) - 1
    assert O[k60, L.O_CPL_STIFFNESS] / cmd == pytest.approx(1 - math.exp(-1), abs=1e-9)
    # the coupling torque follows tau = k Cc dw |dw| with the lagged stiffness (not capped here)
    k = _haldex_k() * 1e6 / RAW["coupling"]["Kc"] * RPM ** 2
    dw = O[:, L.O_CPL_DW]
    hand = k * O[:, L.O_CPL_STIFFNESS] * dw * np.abs(dw)
    sel = (np.abs(hand) > 20.0) & (np.abs(hand) < 290.0)
    assert sel.sum() > 100
    # abs 1.5 N m: the output is the implicit end-of-step torque (first order in the step)
    assert O[sel, L.O_CPL_TORQUE] == pytest.approx(hand[sel], rel=0.02, abs=1.5)
    assert np.all(np.abs(O[:, L.O_CPL_TORQUE]) <= 300.0 + 1e-9)
    # front axle torque = coupling torque times the front final drive
    assert O[:, L.O_AXLE_TORQUE_F] == pytest.approx(RAW["final_drive"]["ratio_front"] * O[:, L.O_CPL_TORQUE])


@pytest.mark.parametrize("case", ["1st full throttle, Haldex 1500, steering", "2nd full throttle",
                                  "full brake from 20 m/s"])
def test_drivetrain_power_balance(awd, case):
    if case.startswith("1st"):
        S = awd.initial_state(3.0, 1)
        U = awd.inputs(1500)
        U[:, L.U_GEAR] = 1
        U[:, L.U_THROTTLE] = 1.0
        U[:, L.U_STEER] = 0.5
        U[:, L.U_CC_CMD] = 1500.0
    elif case.startswith("2nd"):
        S = awd.initial_state(8.0, 2)
        U = awd.inputs(2000)
        U[:, L.U_GEAR] = 2
        U[:, L.U_THROTTLE] = 1.0
    else:
        S = awd.initial_state(20.0, 0)
        U = awd.inputs(2500)
        U[:, L.U_BRAKE] = 1.0
    S0 = S.copy()
    O = awd.run(S, U)
    assert np.all(O[:, L.O_GEAR] == O[0, L.O_GEAR])  # no shift inside the run
    res, scale = _energy_residual(awd, S0, S)
    assert scale > 1e3
    assert abs(res) < 1e-6 * scale
    for k in (L.S_E_CLUTCH, L.S_E_CPL, L.S_E_LSD, L.S_E_BRAKE):
        assert S[k] >= -1e-9 * scale  # friction elements only dissipate
    if case.startswith("1st"):
        assert S[L.S_E_CPL] > 10.0 and S[L.S_E_LSD] > 10.0 and S[L.S_E_TIRE] < 0.0
    if case.startswith("full"):
        assert S[L.S_E_BRAKE] > 1e4


# ----------------------------------------------------------------------------- 4. brakes

def test_brake_line_pressures_at_full_pedal(awd):
    b = RAW["brakes"]
    p_full = b["pedal_force_max"] * b["pedal_ratio"] / b["master_cylinder_area"] / 1e6
    pf, pr = p_full * b["front_bias"], p_full * (1 - b["front_bias"])
    assert pf == pytest.approx(4.632, abs=1e-3)
    assert pf < 711 * 6894.757e-6  # 711 psi = 4.902 MPa design maximum, 3.2.2
    S = awd.initial_state(10.0, 0)
    U = awd.inputs(20)
    U[:, L.U_BRAKE] = 1.0
    O = awd.run(S, U)
    assert O[-1, L.O_P_BRAKE_F] == pytest.approx(pf, rel=1e-12)
    assert O[-1, L.O_P_BRAKE_R] == pytest.approx(pr, rel=1e-12)
    U[:, L.U_BRAKE] = 0.5
    assert awd.run(S, U)[-1, L.O_P_BRAKE_F] == pytest.approx(0.5 * pf, rel=1e-12)


def test_full_pedal_stop_from_20_ms_locks_all_wheels(awd):
    S = awd.initial_state(20.0, 0)
    U = awd.inputs(3000)
    U[:, L.U_BRAKE] = 1.0
    O = awd.run(S, U)
    v = O[:, L.O_SPEED]
    om = O[:, L.O_OMEGA:L.O_OMEGA + 4]
    for i in range(4):
        locked = np.abs(om[:, i]) < 1e-3
        assert locked.any()
        assert v[locked.argmax()] > 15.0  # each wheel locks early in the stop
    t = O[:, L.O_TIME]
    i1, i2 = int((v < 18.0).argmax()), int((v < 5.0).argmax())
    decel = (v[i1] - v[i2]) / (t[i2] - t[i1]) / G
    # locked tires slide at Fx(kappa=-1)/Fz = 1.26 .. 1.42 (PAC2002 at 560-1110 N) times mu 0.8
    assert 0.9 < decel < 1.15, decel
    assert v[-1] < 1e-3
    # no tire exceeds its friction limit Dx = mu_x(Fz) mu_road Fz while the car moves
    moving = v > 2.0
    assert np.all(_friction_use(awd, O)[moving] <= 1.02)  # 2 %: implicit Fx update (measured 1.016)
    print(f"full-pedal stop from 20 m/s: mean decel 18->5 m/s {decel:.3f} g, "
          f"peak a_x {O[:, L.O_AX].min() / G:.3f} g")


def _friction_use(car: Car, O: np.ndarray) -> np.ndarray:
    """|Fx| / (mu_x(Fz, gamma) mu_road Fz) per sample and corner, mu_x from the .tir coefficients."""
    fz = O[:, L.O_FZ:L.O_FZ + 4]
    gam = O[:, L.O_GAMMA:L.O_GAMMA + 4]
    mux = np.vectorize(lambda z, g: TM.hand_mu_x(car.vehicle.tire, z, g) if z > 0 else 0.0)(fz, gam)
    lim = mux * O[:, L.O_MU_ROAD:L.O_MU_ROAD + 4] * fz
    return np.abs(O[:, L.O_FX:L.O_FX + 4]) / np.maximum(lim, 1.0)


def test_full_pedal_stop_ends_without_reversing(awd):
    """After a locked-wheel stop only the tires' carcass wind-up may let the car settle back.

    The stored longitudinal deflection at the friction limit is sigma_k mu Fz / Kx (a few mm
    for the .tir at ~1 kN); the contact points may move back by no more than that, and then the
    car stands. (The CG moves back further as the body pitches out of the dive, about the
    ground-level carriers: h_cg * d pitch, ~7 mm.)
    """
    S = awd.initial_state(20.0, 0)
    U = awd.inputs(4000)
    U[:, L.U_BRAKE] = 1.0
    O = awd.run(S, U)
    stop = int(np.argmax(O[:, L.O_U] < 0.0))
    hx = awd.P[L.P_HPX]  # front axle ahead of the sprung CG
    th = O[:, L.O_PITCH]
    x_patch = O[:, L.O_X] + np.cos(th) * hx - np.sin(th) * O[:, L.O_Z]  # front contact points
    back = x_patch[stop] - x_patch[stop:].min()
    T = np.asarray(awd.vehicle.tire.array, float)
    fz = 1500.0  # [N] front corner under braking, upper end
    kx = TM.mf_forces(T, fz, 0.01, 0.0, 0.0, 10.0, 0.8)[4]
    wind_up = TM.relaxation_lengths(T, fz, 0.0)[0] * TM.hand_mu_x(awd.vehicle.tire, fz) * 0.8 * fz / kx
    assert back <= wind_up, (back, wind_up)  # brakes locked: the car cannot roll back further
    assert abs(O[-500:, L.O_U]).max() < 1e-3  # and then it stands
    assert np.all(_friction_use(awd, O) <= 1.02)


# ----------------------------------------------------------------------------- 5. gearbox, engine

def test_top_speed_in_sixth_at_the_rev_limiter(awd):
    """Thesis 3.3.1: 160 km/h maximum; from the outputs' ratios, not by driving to top speed."""
    S = awd.initial_state(30.0, 6)
    U = awd.inputs(500)
    U[:, L.U_GEAR] = 6
    U[:, L.U_THROTTLE] = 0.2
    o = awd.run(S, U)[-1]
    w_wheel = o[L.O_OMEGA:L.O_OMEGA + 4].mean()
    ratio = o[L.O_ENGINE_RPM] / RPM / o[L.O_OMEGA + 2]
    assert ratio == pytest.approx(RAW["gearbox"]["ratios"][5] * RAW["final_drive"]["ratio_rear"], rel=1e-6)
    re = o[L.O_U] / w_wheel
    # PAC2002 effective rolling radius from the .tir at the static rear load (~880 N):
    # Re = R0 - (FNOMIN/Cz)(DREFF atan(BREFF Fz/FNOMIN) + FREFF Fz/FNOMIN)
    tf = awd.vehicle.tire.fields
    rho = 880.0 / tf["FNOMIN"]
    re_hand = tf["UNLOADED_RADIUS"] - tf["FNOMIN"] / tf["VERTICAL_STIFFNESS"] * (
        tf["DREFF"] * math.atan(tf["BREFF"] * rho) + tf["FREFF"] * rho)
    assert re == pytest.approx(re_hand, abs=5e-4)  # 0.2495 m (the YAML comment's 0.2475 m is 0.8 % low)
    v_top = RAW["engine"]["rev_limit"] / RPM / ratio * re * 3.6
    assert v_top == pytest.approx(160.0, abs=4.0)
    print(f"top speed at {RAW['engine']['rev_limit']:.0f} rpm in 6th: {v_top:.1f} km/h (re {re:.4f} m)")


def test_engine_peak_torque_and_first_gear_output(awd):
    rpm = np.linspace(0, 15000, 3001)
    full = np.array([model.engine_torque(awd.P, r / RPM, 1.0) for r in rpm])
    zero = np.array([model.engine_torque(awd.P, r / RPM, 0.0) for r in rpm])
    half = np.array([model.engine_torque(awd.P, r / RPM, 0.5) for r in rpm])
    assert full.max() == pytest.approx(55.0, abs=0.5)  # figure 4.2
    assert 8000 <= rpm[full.argmax()] <= 9500
    assert full.max() * RAW["gearbox"]["ratios"][0] == pytest.approx(295.0, rel=0.01)  # 3.4
    assert half == pytest.approx(0.5 * (full + zero))  # 4.2.1 linear throttle interpolation
    # in a full-throttle run in 1st: clutch torque = crank torque - J_e dw_e/dt
    S = awd.initial_state(6.0, 1)
    U = awd.inputs(800)
    U[:, L.U_GEAR] = 1
    U[:, L.U_THROTTLE] = 1.0
    O = awd.run(S, U)
    we = O[:, L.O_ENGINE_RPM] / RPM
    J = RAW["engine"]["inertia"] + RAW["clutch"]["inertia_in"]
    wdot = np.gradient(we, awd.dt)
    sel = slice(20, 700)
    assert np.all(O[sel, L.O_ENGINE_RPM] < RAW["engine"]["rev_limit"])
    assert O[sel, L.O_CLUTCH_TORQUE] == pytest.approx(O[sel, L.O_ENGINE_TORQUE] - J * wdot[sel], abs=0.5)
    out = O[sel, L.O_CLUTCH_TORQUE] * RAW["gearbox"]["ratios"][0]
    assert out.max() < 296.0


# ----------------------------------------------------------------------------- 6. determinism, rest

def test_identical_runs_are_bit_identical(awd):
    def go():
        S = awd.initial_state(15.0, 3)
        U = awd.inputs(3000)
        U[:, L.U_GEAR] = 3
        U[:, L.U_THROTTLE] = np.linspace(0, 1, 3000)
        U[:, L.U_STEER] = 0.8 * np.sin(np.arange(3000) * 0.004)
        U[:, L.U_CC_CMD] = 2000.0
        U[2000:, L.U_BRAKE] = 0.6
        return awd.run(S, U), S

    (O1, S1), (O2, S2) = go(), go()
    assert O1.tobytes() == O2.tobytes()
    assert S1.tobytes() == S2.tobytes()


def test_standstill_does_not_creep(awd):
    S = awd.initial_state(0.0, 0)
    awd.run(S, awd.inputs(1000))
    x0, y0, psi0 = S[L.S_X], S[L.S_Y], S[L.S_PSI]
    O = awd.run(S, awd.inputs(10000), every=10)
    assert abs(O[:, L.O_X] - x0).max() < 1e-3
    assert abs(O[:, L.O_Y] - y0).max() < 1e-3
    assert abs(O[:, L.O_YAW] - psi0).max() < 1e-6
    assert np.abs(O[:, L.O_SPEED]).max() < 1e-4
    assert np.abs(O[:, L.O_OMEGA:L.O_OMEGA + 4]).max() < 1e-4


# ----------------------------------------------------------------------------- 7. stability

def test_spin_stays_finite_and_comes_to_rest(awd):
    S = awd.initial_state(22.0, 2)
    S[L.S_R] = 1.5  # flicked into a spin
    U = awd.inputs(12000)
    U[:, L.U_GEAR] = 2
    U[:, L.U_STEER] = math.radians(100.0)
    U[:2000, L.U_THROTTLE] = 1.0
    U[2000:, L.U_BRAKE] = 1.0
    U[2000:, L.U_CLUTCH] = 1.0
    O = awd.run(S, U, every=10)
    assert np.isfinite(O).all() and np.isfinite(S).all()
    assert np.abs(O[:, L.O_BETA]).max() > math.radians(90)  # it did spin
    assert O[-1, L.O_SPEED] < 0.05 and abs(O[-1, L.O_YAW_RATE]) < 0.05


@pytest.mark.parametrize("v", [5.0, 20.0])
def test_sideways_slide_stays_finite(awd, v):
    S = awd.initial_state(0.0, 0)
    S[L.S_V] = v
    U = awd.inputs(8000)
    U[:, L.U_BRAKE] = 1.0
    O = awd.run(S, U, every=10)
    assert np.isfinite(O).all() and np.isfinite(S).all()
    assert O[:, L.O_SPEED].max() <= v + 1e-6


@pytest.mark.parametrize("v", [5.0, 20.0])
def test_sideways_slide_comes_to_rest_without_rebound(awd, v):
    S = awd.initial_state(0.0, 0)
    S[L.S_V] = v
    U = awd.inputs(8000)
    U[:, L.U_BRAKE] = 1.0
    O = awd.run(S, U, every=10)
    sp = O[:, L.O_SPEED]
    k = int((sp < 0.5).argmax())
    assert sp[k] < 0.5
    assert sp[k:].max() < 1.0  # with all wheels braked, nothing can push it back
    assert sp[-1] < 0.01


@pytest.mark.parametrize("col", ["STEER", "THROTTLE", "CC_CMD", "MU_FL", "BRAKE", "CLUTCH", "GEAR"])
def test_nan_input_raises_simulation_error(awd, col):
    S = awd.initial_state(10.0, 2)
    U = awd.inputs(1000)
    U[:, L.U_GEAR] = 2
    U[:, L.U_THROTTLE] = 0.3
    U[:, L.U_CC_CMD] = 1000.0
    U[500:, L.INPUTS.names().index(col)] = np.nan
    with pytest.raises(SimulationError) as ei:
        awd.run(S, U)
    err = ei.value
    assert err.step == 501  # 1-based: row 500 is the 501st step
    assert "step 501" in str(err)
    assert err.quantity == f"input {col.lower()}" and err.quantity in str(err)
    assert err.outputs.shape[0] == 500 and np.isfinite(err.outputs).all()  # recorded rows kept


def test_simulation_error_attaches_only_recorded_outputs(awd):
    S = awd.initial_state(10.0, 2)
    U = awd.inputs(1000)
    U[:, L.U_GEAR] = 2
    U[500:, L.U_THROTTLE] = np.nan
    with pytest.raises(SimulationError) as ei:
        awd.run(S, U)
    out = ei.value.outputs
    assert out.shape[0] == 500
    assert out[-1, L.O_TIME] == pytest.approx(0.5)


def test_standstill_to_top_speed_in_sixth(awd):
    """Stable from a standing start to the rev limiter in 6th (thesis 3.3.1: 160 km/h)."""
    from dil_app.driver.longitudinal import longitudinal_for

    lon = longitudinal_for(awd)
    S = awd.initial_state(0.0, 1)
    U = awd.inputs(10)
    out = awd.run(S, U[:1])[-1]
    top = 0.0
    for _ in range(6000):  # 60 s
        thr, brk, clu, gear = lon.update(0.01, out[L.O_SPEED], 100.0, 0.0, out[L.O_ENGINE_RPM],
                                         int(out[L.O_GEAR]), slip=float(out[L.O_KAPPA:L.O_KAPPA + 4].max()))
        U[:, L.U_THROTTLE], U[:, L.U_BRAKE], U[:, L.U_CLUTCH], U[:, L.U_GEAR] = thr, brk, clu, gear
        U[:, L.U_CC_CMD] = 2500.0
        out = awd.run(S, U, every=10)[-1]
        top = max(top, out[L.O_SPEED])
    assert np.isfinite(S).all()
    assert out[L.O_GEAR] == 6
    assert 150.0 <= top * 3.6 <= 165.0
    assert out[L.O_ENGINE_RPM] <= RAW["engine"]["rev_limit"] + 200.0
