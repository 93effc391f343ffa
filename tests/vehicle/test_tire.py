"""Tests of the .tir reader and the PAC2002 / MF-Tyre 5.2 tyre model."""

from __future__ import annotations

import math
import re
from pathlib import Path

import numpy as np
import pytest

from dil_app.config.tir import load_tir
from dil_app.errors import ConfigError
from dil_app.vehicle import tire as T
from dil_app.vehicle import indices as tir
from dil_app.vehicle.tire_params import TIR_FIELDS, TireParams, params_from_mapping, with_scaling

ROOT = Path(__file__).resolve().parents[2]
SHIPPED = ROOT / "vehicles" / "tires" / "fsae_20x7-13.tir"
LOADS = (500.0, 750.0, 1000.0, 1500.0)
DEG = math.pi / 180.0


@pytest.fixture(scope="module")
def shipped() -> TireParams:
    return load_tir(SHIPPED)


@pytest.fixture(scope="module")
def belt(shipped) -> TireParams:
    """The shipped tyre with the road-surface scaling removed (TTC belt friction)."""
    return with_scaling(shipped, LMUX=1.0, LMUY=1.0)


def fy(P, Fz, kappa, alpha, gamma=0.0, mu=1.0):
    return T.mf_forces(P, Fz, kappa, alpha, gamma, 15.0, mu)[1]


def fx(P, Fz, kappa, alpha, gamma=0.0, mu=1.0):
    return T.mf_forces(P, Fz, kappa, alpha, gamma, 15.0, mu)[0]


def rel(a, b):
    return abs(a - b) / abs(b)


# ----------------------------------------------------------------------------- loader basics

def test_fields_and_index_constants(shipped):
    assert len(TIR_FIELDS) == len(set(TIR_FIELDS))
    for i, name in enumerate(TIR_FIELDS):
        assert getattr(tir, f"I_{name}") == i
    assert shipped.array.dtype == np.float64 and shipped.array.shape == (len(TIR_FIELDS),)
    assert not shipped.array.flags.writeable
    with pytest.raises(TypeError):
        shipped.fields["PDY1"] = 0.0  # read-only mapping
    assert shipped.array[tir.I_PDY1] == shipped.fields["PDY1"] == 2.55
    assert shipped.tyreside == "LEFT"
    for name in ("PCX1", "PKY2", "LMUY", "QSX3", "SSZ4", "RVY6", "QEZ5", "LONGVL", "VXLOW"):
        assert name in TIR_FIELDS


def test_with_scaling(shipped):
    q = with_scaling(shipped, LMUY=0.5, LKY=2.0)
    assert q.fields["LMUY"] == 0.5 and q.fields["LKY"] == 2.0
    assert shipped.fields["LMUY"] == 0.75  # original untouched
    assert q.array[tir.I_LMUY] == 0.5
    with pytest.raises(ConfigError, match="LMUYY"):
        with_scaling(shipped, LMUYY=1.0)
    with pytest.raises(ConfigError, match="LMUX"):
        with_scaling(shipped, LMUX=-1.0)


# ----------------------------------------------------------------------------- (a) closed form

@pytest.mark.parametrize("Fz", LOADS)
@pytest.mark.parametrize("which", ["shipped", "belt"])
def test_peak_friction_equals_closed_form(Fz, which, request):
    p = request.getfixturevalue(which)
    mux, muy = T.peak_friction(p, Fz)
    assert rel(muy, T.hand_mu_y(p, Fz)) < 0.005
    assert rel(mux, T.hand_mu_x(p, Fz)) < 0.005


@pytest.mark.parametrize("gamma", [0.03, 0.06])
def test_peak_friction_with_camber_equals_closed_form(belt, gamma):
    mux, muy = T.peak_friction(belt, 650.0, gamma=gamma)
    assert rel(mux, T.hand_mu_x(belt, 650.0, gamma=gamma)) < 0.005
    assert rel(muy, T.hand_mu_y(belt, 650.0, gamma=gamma)) < 0.005
    # PDX3 from thesis fig 4.3: 4 deg camber costs ~5.7 % of the peak Fx
    assert mux < T.peak_friction(belt, 650.0)[0]


@pytest.mark.parametrize("Fz", LOADS)
def test_stiffness_equals_closed_form(shipped, Fz):
    P = shipped.array
    h = 1e-4
    Ky_fd = (fy(P, Fz, 0.0, h) - fy(P, Fz, 0.0, -h)) / (2 * h)
    Kx_fd = (fx(P, Fz, h, 0.0) - fx(P, Fz, -h, 0.0)) / (2 * h)
    assert rel(Ky_fd, T.hand_Ky(shipped, Fz)) < 0.005
    assert rel(Kx_fd, T.hand_Kx(shipped, Fz)) < 0.005
    Kx, Ky = T.pure_stiffness(shipped, Fz)
    assert rel(Kx, T.hand_Kx(shipped, Fz)) < 0.005 and rel(Ky, T.hand_Ky(shipped, Fz)) < 0.005
    # the stiffnesses returned by mf_forces are the closed-form ones
    out = T.mf_forces(P, Fz, 0.05, 0.02, 0.0, 15.0, 0.8)
    assert rel(out[4], T.hand_Kx(shipped, Fz)) < 1e-9
    assert rel(out[5], T.hand_Ky(shipped, Fz)) < 1e-9
    assert out[5] < 0.0 < out[4]  # ISO-W: Ky negative with PKY1 < 0


# ----------------------------------------------------------------------------- (b) symmetry

def _no_shift_params(shipped, **extra):
    f = dict(shipped.fields)
    for name in TIR_FIELDS:
        if re.match(r"^(PHY|PVY|RHY|RVY)\d$", name):
            f[name] = 0.0
    # non-trivial non-shift coefficients so the test means something
    f.update(PEY1=0.4, PEY2=-0.1, PDY3=2.0, PKY3=0.5, RBY1=12.0, RBY2=5.0, RCY1=1.1, REY1=-0.3)
    f.update(extra)
    return params_from_mapping(f)


def test_fy_is_odd_in_alpha_without_shifts(shipped):
    P = _no_shift_params(shipped).array
    for Fz in (400.0, 1000.0, 1800.0):
        for kappa in (0.0, 0.07, -0.15):
            for a in np.linspace(0.001, 0.5, 40):
                assert fy(P, Fz, kappa, a) == pytest.approx(-fy(P, Fz, kappa, -a), rel=1e-12, abs=1e-9)
    # sanity: with a shift the symmetry is broken
    Ps = _no_shift_params(shipped, PHY1=0.01).array
    assert abs(fy(Ps, 1000.0, 0.0, 0.05) + fy(Ps, 1000.0, 0.0, -0.05)) > 1.0


# ----------------------------------------------------------------------------- (c) combined slip

@pytest.mark.parametrize("alpha_deg", [2.0, 5.0, 10.0])
def test_fy_decreases_with_kappa(shipped, alpha_deg):
    P = shipped.array
    ks = np.linspace(0.0, 0.3, 61)
    for sign in (1.0, -1.0):
        vals = [abs(fy(P, 1000.0, sign * k, alpha_deg * DEG)) for k in ks]
        assert all(b < a for a, b in zip(vals, vals[1:])), (sign, vals)


@pytest.mark.parametrize("kappa", [0.03, 0.12, -0.1, -0.3])
def test_fx_decreases_with_alpha(shipped, kappa):
    P = shipped.array
    alphas = np.linspace(0.0, 0.3, 61)
    for sign in (1.0, -1.0):
        vals = [abs(fx(P, 1000.0, kappa, sign * a)) for a in alphas]
        assert all(b < a for a, b in zip(vals, vals[1:])), (sign, vals)


def test_friction_ellipse_never_exceeds_pure_peak(belt):
    P = belt.array
    for Fz in (500.0, 1000.0, 1500.0):
        peak = max(T.peak_friction(belt, Fz))
        for k in np.linspace(-0.4, 0.4, 41):
            for a in np.linspace(0.0, 0.35, 36):
                r = T.mf_forces(P, Fz, k, a, 0.0, 15.0, 1.0)
                assert math.hypot(r[0], r[1]) / Fz <= peak * 1.001


# ----------------------------------------------------------------------------- (d) PDY1 sign

def _edit(text: str, name: str, value: str) -> str:
    new, n = re.subn(rf"(?m)^{name}(\s*=\s*)\S+", rf"{name}\g<1>{value}", text)
    assert n == 1, name
    return new


def test_negative_pdy1_gives_same_pure_fy(shipped, tmp_path):
    """Some fits store Dy < 0 (PDY1 < 0, with PDY2 flipped too so muy keeps its
    load dependence); By = Ky/(Cy Dy) absorbs the sign, so pure Fy is unchanged."""
    text = SHIPPED.read_text()
    path = tmp_path / "neg_pdy1.tir"
    text = _edit(text, "PDY1", str(-shipped.fields["PDY1"]))
    path.write_text(text)
    only1 = load_tir(path)  # PDY1 alone negated: identical at the nominal load
    path.write_text(_edit(text, "PDY2", str(-shipped.fields["PDY2"])))
    neg = load_tir(path)
    assert neg.fields["PDY1"] == -shipped.fields["PDY1"] < 0.0
    Fn = shipped.fields["FNOMIN"]
    for a in np.linspace(-0.4, 0.4, 33):
        assert fy(only1.array, Fn, 0.0, a) == pytest.approx(fy(shipped.array, Fn, 0.0, a), rel=1e-9, abs=1e-9)
    for Fz in LOADS:
        for a in np.linspace(-0.4, 0.4, 33):
            assert fy(neg.array, Fz, 0.0, a) == pytest.approx(fy(shipped.array, Fz, 0.0, a), rel=1e-9, abs=1e-9)
        assert T.hand_mu_y(neg, Fz) == pytest.approx(T.hand_mu_y(shipped, Fz))
        assert T.peak_friction(neg, Fz)[1] == pytest.approx(T.peak_friction(shipped, Fz)[1])


# ----------------------------------------------------------------------------- (e) mu_road

@pytest.mark.parametrize("Fz", LOADS)
def test_mu_road_scales_peak_friction(shipped, Fz):
    mx1, my1 = T.peak_friction(shipped, Fz, mu_road=1.0)
    mx8, my8 = T.peak_friction(shipped, Fz, mu_road=0.8)
    mx7, my7 = T.peak_friction(shipped, Fz, mu_road=0.7)
    assert mx8 / mx1 == pytest.approx(0.8, rel=1e-3) and my8 / my1 == pytest.approx(0.8, rel=1e-3)
    assert mx7 / mx1 == pytest.approx(0.7, rel=1e-3) and my7 / my1 == pytest.approx(0.7, rel=1e-3)
    # stiffness is not a friction property
    a = T.mf_forces(shipped.array, Fz, 0.0, 0.0, 0.0, 15.0, 0.8)
    assert a[4] == pytest.approx(T.hand_Kx(shipped, Fz)) and a[5] == pytest.approx(T.hand_Ky(shipped, Fz))


# ----------------------------------------------------------------------------- (f) no load

@pytest.mark.parametrize("Fz", [0.0, -1.0, -2000.0, float("nan")])
def test_no_load_gives_zero(shipped, Fz):
    assert T.mf_forces(shipped.array, Fz, 0.1, 0.1, 0.02, 20.0, 0.8) == (0.0,) * 6
    assert T.relaxation_lengths(shipped.array, Fz, 0.0) == (T.SIGMA_MIN, T.SIGMA_MIN)


# ----------------------------------------------------------------------------- (g) loader errors

def _write(tmp_path, text, name="t.tir"):
    p = tmp_path / name
    p.write_text(text)
    return p


def _expect_error(path, fieldname):
    with pytest.raises(ConfigError) as ei:
        load_tir(path)
    msg = str(ei.value)
    assert str(path) in msg and fieldname in msg, msg
    assert ei.value.field == fieldname
    return msg


def test_missing_required_field(tmp_path):
    text = re.sub(r"(?m)^PKY1\s*=.*\n", "", SHIPPED.read_text())
    _expect_error(_write(tmp_path, text), "PKY1")


def test_misspelled_coefficient(tmp_path):
    text = SHIPPED.read_text().replace("\nPEY2 ", "\nPEYY2 ", 1)
    msg = _expect_error(_write(tmp_path, text), "PEYY2")
    assert "PEY2" in msg.replace("PEYY2", "")  # suggests the closest known name


def test_misspelled_required_field_outside_coefficients(tmp_path):
    text = SHIPPED.read_text().replace("\nVERTICAL_STIFFNESS ", "\nVERTICAL_STIFNESS ", 1)
    msg = _expect_error(_write(tmp_path, text), "VERTICAL_STIFNESS")
    assert "did you mean VERTICAL_STIFFNESS" in msg


@pytest.mark.parametrize("header,field", [
    ("PROPERTY_FILE_FORMAT     = 'MF_61'", "PROPERTY_FILE_FORMAT"),
    ("PROPERTY_FILE_FORMAT     = 'PAC89'", "PROPERTY_FILE_FORMAT"),
    ("FITTYP = 61", "FITTYP"),
    ("FITTYP = 5", "FITTYP"),
    ("", "PROPERTY_FILE_FORMAT"),  # no header at all
    ("PROPERTY_FILE_FORMAT     = 'USER'", "PROPERTY_FILE_FORMAT"),  # USER needs FITTYP
])
def test_bad_header(tmp_path, header, field):
    text = re.sub(r"(?m)^PROPERTY_FILE_FORMAT.*$", header, SHIPPED.read_text())
    _expect_error(_write(tmp_path, text), field)


@pytest.mark.parametrize("header", ["FITTYP = 6", "FITTYP = 21  $MF-Tyre 5.2",
                                    "PROPERTY_FILE_FORMAT = 'MF_05'",
                                    "PROPERTY_FILE_FORMAT = 'USER'\nFITTYP = 6"])
def test_fittyp_header_accepted(tmp_path, shipped, header):
    text = re.sub(r"(?m)^PROPERTY_FILE_FORMAT.*$", header, SHIPPED.read_text())
    p = load_tir(_write(tmp_path, text))
    assert np.array_equal(p.array, shipped.array)


@pytest.mark.parametrize("name,value", [("FNOMIN", "-1000.0"), ("UNLOADED_RADIUS", "0.0"),
                                        ("VERTICAL_STIFFNESS", "-5"), ("LMUY", "-0.75"),
                                        ("PDY2", "abc"), ("PCY1", "1.2.3")])
def test_bad_values(tmp_path, name, value):
    text = _edit(SHIPPED.read_text(), name, value)
    _expect_error(_write(tmp_path, text), name)


def test_file_not_found(tmp_path):
    path = tmp_path / "nope.tir"
    with pytest.raises(ConfigError, match="not found") as ei:
        load_tir(path)
    assert str(path) in str(ei.value)


def test_non_si_units_rejected(tmp_path):
    text = SHIPPED.read_text().replace("LENGTH                   = 'meter'", "LENGTH = 'mm'")
    _expect_error(_write(tmp_path, text), "LENGTH")


def test_minimal_file_takes_defaults(tmp_path):
    text = """[MODEL]
FITTYP = 6
[VERTICAL]
FNOMIN = 1000   ! comment
VERTICAL_STIFFNESS = 1.0D+05
[DIMENSION]
UNLOADED_RADIUS = 0.25
[LONGITUDINAL_COEFFICIENTS]
PCX1 = 1.6
PDX1 = 2.0
PKX1 = 50
[LATERAL_COEFFICIENTS]
pcy1 = 1.4 $ lower case name
PDY1 = 2.0
PKY1 = -40
PKY2 = 1.5
[ALIGNING_COEFFICIENTS]
QTZ1 = 0.0 $ gyroscopic, read and ignored
MBELT = 5.4
"""
    p = load_tir(_write(tmp_path, text))
    assert p.fields["VERTICAL_STIFFNESS"] == 1e5 and p.fields["PCY1"] == 1.4
    assert p.fields["LMUY"] == 1.0 and p.fields["RBX1"] == 0.0 and p.fields["BREFF"] == 8.4
    # no combined-slip coefficients -> no combined-slip reduction
    assert fy(p.array, 1000.0, 0.2, 0.05) == pytest.approx(fy(p.array, 1000.0, 0.0, 0.05))


# ----------------------------------------------------------------------------- (h) aligning moment

@pytest.mark.parametrize("Fz", (500.0, 1000.0, 1500.0))
@pytest.mark.parametrize("mu", (1.0, 0.8))
def test_aligning_moment_sign_and_trail(shipped, Fz, mu):
    alpha = 0.2 * DEG
    Fx, Fy, Mz, My, Kx, Ky = T.mf_forces(shipped.array, Fz, 0.0, alpha, 0.0, 15.0, mu)
    assert Fy < 0.0 < Mz  # force opposes sliding; moment turns the wheel toward its velocity
    trail = -Mz / Fy
    assert 0.015 <= trail <= 0.030
    # and the mirror image
    _, Fy_m, Mz_m, *_ = T.mf_forces(shipped.array, Fz, 0.0, -alpha, 0.0, 15.0, mu)
    assert Fy_m > 0.0 > Mz_m


def test_aligning_moment_shape(belt):
    P = belt.array
    al = np.linspace(0.2, 20.0, 100) * DEG
    mz = np.array([T.mf_forces(P, 1000.0, 0.0, a, 0.0, 15.0, 1.0)[2] for a in al])
    k = int(np.argmax(mz))
    assert 2.0 < al[k] / DEG < 5.0  # Mz peaks well before Fy
    assert 20.0 < mz[k] < 50.0  # N m at 1000 N


def test_rolling_resistance_opposes_rolling(shipped):
    P = shipped.array
    My_f = T.mf_forces(P, 1000.0, 0.0, 0.0, 0.0, 15.0, 0.8)[3]
    My_r = T.mf_forces(P, 1000.0, 0.0, 0.0, 0.0, -15.0, 0.8)[3]
    assert My_f == pytest.approx(-0.015 * 1000.0 * 0.254)
    assert My_r == pytest.approx(-My_f)
    assert T.mf_forces(P, 1000.0, 0.0, 0.0, 0.0, 0.0, 0.8)[3] == 0.0


# ----------------------------------------------------------------------------- (i) shipped figures

@pytest.mark.parametrize("Fz,lo,hi", [(500.0, 2.7, 2.9), (1000.0, 2.45, 2.65), (1500.0, 2.25, 2.4)])
def test_shipped_belt_friction(belt, Fz, lo, hi):
    mux, muy = T.peak_friction(belt, Fz)
    assert lo <= muy <= hi and lo <= mux <= hi


def test_shipped_friction_falls_with_load(belt):
    mus = [T.peak_friction(belt, Fz) for Fz in (500.0, 750.0, 1000.0, 1250.0, 1500.0)]
    assert all(b[1] < a[1] and b[0] < a[0] for a, b in zip(mus, mus[1:]))


def test_shipped_road_friction(shipped):
    # LMUX = LMUY = 0.75 and mu_road 0.8: ~1.5 at the static corner load
    mux, muy = T.peak_friction(shipped, 850.0, mu_road=0.8)
    assert 1.45 < muy < 1.65 and 1.45 < mux < 1.65


@pytest.mark.parametrize("Fz,lo,hi", [(500.0, 350.0, 700.0), (1000.0, 600.0, 1000.0), (1500.0, 700.0, 1200.0)])
def test_shipped_cornering_stiffness(shipped, Fz, lo, hi):
    Ky_deg = abs(T.pure_stiffness(shipped, Fz)[1]) * DEG
    assert lo <= Ky_deg <= hi
    Ks = [abs(T.hand_Ky(shipped, f)) for f in (500.0, 1000.0, 1500.0)]
    assert Ks[0] < Ks[1] < Ks[2]


@pytest.mark.parametrize("Fz", LOADS)
def test_shipped_peak_slip(belt, Fz):
    kp, ap = T.peak_slip(belt, Fz)
    assert 8.0 <= ap / DEG <= 12.0
    assert 0.10 <= kp <= 0.15


def test_shipped_camber_sensitivity_matches_thesis_fig_4_3(belt):
    # thesis fig 4.3: ~1750 N at 0 deg, ~1650 N at 4 deg camber, 650 N load
    f0 = T.peak_friction(belt, 650.0)[0] * 650.0
    f4 = T.peak_friction(belt, 650.0, gamma=4 * DEG)[0] * 650.0
    assert 1700.0 < f0 < 1800.0
    assert (f0 - f4) / f0 == pytest.approx(100.0 / 1750.0, rel=0.05)


@pytest.mark.parametrize("Fz", (500.0, 1000.0, 1500.0))
def test_shipped_relaxation_and_radii(shipped, Fz):
    sk, sa = T.relaxation_lengths(shipped.array, Fz, 0.0)
    assert 0.05 <= sk <= 0.3 and 0.1 <= sa <= 0.3
    R0, Cz, Fn = 0.254, 1.0e5, 1000.0
    re_expected = R0 - (Fn / Cz) * (0.27 * math.atan(8.4 * Fz / Fn) + 0.07 * Fz / Fn)
    assert T.rolling_radius(shipped.array, Fz) == pytest.approx(re_expected)
    assert T.loaded_radius(shipped.array, Fz) == pytest.approx(R0 - Fz / Cz)
    assert T.loaded_radius(shipped.array, Fz) < T.rolling_radius(shipped.array, Fz) < R0


def test_relaxation_floor(shipped):
    f = dict(shipped.fields)
    f.update(PTX1=0.0, PTY1=0.0)
    P = params_from_mapping(f).array
    assert T.relaxation_lengths(P, 1000.0, 0.0) == (T.SIGMA_MIN, T.SIGMA_MIN)


def test_every_coefficient_line_is_commented():
    for line in SHIPPED.read_text().splitlines():
        s = line.strip()
        if "=" in s and not s.startswith(("$", "!")) and not s.startswith(("FILE_", "LENGTH", "FORCE",
                                                                           "ANGLE", "MASS", "TIME")):
            assert "$" in s, line
