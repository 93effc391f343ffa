"""Engine-sound synthesis (dil_app.audio): pitch, loudness, continuity, cuts, presets. No device."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from dil_app.audio import EngineSynth, firing_frequency, sound_cues
from dil_app.config.sound_file import load_sound_preset, shipped_presets
from dil_app.errors import ConfigError
from dil_app.vehicle import layout as L

RATE = 44100
BLOCK = 441  # 10 ms, as the real-time app renders


def render_blocks(synth: EngineSynth, seconds: float, rpm, load=1.0, **kw) -> np.ndarray:
    """Render ``seconds`` in 10 ms blocks; ``rpm`` a number or a function of the block's end time."""
    blocks = []
    for k in range(int(round(seconds * RATE / BLOCK))):
        r = rpm((k + 1) * BLOCK / RATE) if callable(rpm) else rpm
        blocks.append(synth.render(BLOCK, r, load, **kw))
    return np.concatenate(blocks)


def peak_frequency(x: np.ndarray, pad: int = 8) -> float:
    """[Hz] frequency of the largest spectral peak (Hann window, zero-padded, 20 Hz .. 5 kHz)."""
    n = x.size * pad
    spec = np.abs(np.fft.rfft((x - x.mean()) * np.hanning(x.size), n))
    f = np.fft.rfftfreq(n, 1.0 / RATE)
    band = (f > 20.0) & (f < 5000.0)
    return float(f[band][np.argmax(spec[band])])


def rms(x: np.ndarray) -> float:
    return float(np.sqrt(np.mean(np.square(x, dtype=np.float64))))


def tone_only(preset):
    """The preset without its noise bands: the engine orders alone (for sample-exact checks)."""
    quiet = {"closed": 0.0, "open": 0.0}
    return dataclasses.replace(preset, intake=dataclasses.replace(preset.intake, **quiet),
                               exhaust=dataclasses.replace(preset.exhaust, **quiet))


@pytest.fixture(scope="module")
def gsxr():
    return load_sound_preset("gsxr600")


# ------------------------------------------------------------------------------- pitch
@pytest.mark.parametrize("rpm", [4000.0, 6500.0, 9000.0, 11500.0, 13400.0])
@pytest.mark.parametrize("load", [0.2, 1.0])
def test_dominant_frequency_is_the_firing_frequency(gsxr, rpm, load):
    synth = EngineSynth(gsxr, RATE)
    render_blocks(synth, 0.1, rpm, load)  # settle the resonators
    x = render_blocks(synth, 0.5, rpm, load)
    f_fire = rpm / 60.0 * 2.0  # inline four, four-stroke: 2 firings per revolution
    assert firing_frequency(gsxr, rpm) == pytest.approx(f_fire)
    assert peak_frequency(x) == pytest.approx(f_fire, rel=0.03)


@pytest.mark.parametrize("rpm", [3000.0, 6000.0, 10000.0])
def test_single_cylinder_fires_every_other_revolution(rpm):
    single = load_sound_preset("single450")
    synth = EngineSynth(single, RATE)
    x = render_blocks(synth, 0.6, rpm, 1.0)[RATE // 10:]
    assert peak_frequency(x) == pytest.approx(rpm / 120.0, rel=0.03)


def test_pitch_follows_a_rising_engine(gsxr):
    synth = EngineSynth(gsxr, RATE)
    rise = 4000.0  # [rpm/s]
    x = render_blocks(synth, 2.0, lambda t: 4500.0 + rise * t, 0.8)
    w = RATE // 20  # 50 ms windows
    for i in range(RATE // 10, x.size - w, RATE // 5):
        t_mid = (i + w / 2) / RATE
        expected = (4500.0 + rise * t_mid) / 30.0
        assert peak_frequency(x[i:i + w]) == pytest.approx(expected, rel=0.04), f"window at {t_mid:.2f} s"


# ---------------------------------------------------------------------------- loudness
@pytest.mark.parametrize("rpm", [5000.0, 11000.0])
def test_loudness_grows_with_load(gsxr, rpm):
    levels = []
    for load in (0.0, 0.25, 0.5, 0.75, 1.0):
        synth = EngineSynth(gsxr, RATE)
        levels.append(rms(render_blocks(synth, 0.4, rpm, load)[RATE // 10:]))
    assert all(b > a for a, b in zip(levels, levels[1:])), levels
    assert levels[-1] > 2.0 * levels[0], levels


def test_noise_grows_with_throttle(gsxr):
    """Intake and exhaust noise (what lies between the order lines) is louder at full throttle."""
    def between_lines(load):
        synth = EngineSynth(gsxr, RATE)
        x = render_blocks(synth, 1.0, 6000.0, load)[RATE // 10:]
        spec = np.abs(np.fft.rfft(x * np.hanning(x.size))) ** 2
        f = np.fft.rfftfreq(x.size, 1.0 / RATE)
        order = f / 100.0  # crank frequency at 6000 rpm: 100 Hz
        off_line = (np.abs(order * 2 - np.round(order * 2)) > 0.2) & (f > 100) & (f < 3000)
        return spec[off_line].sum()
    assert between_lines(1.0) > 4.0 * between_lines(0.0)


def test_output_is_bounded_float32(gsxr):
    synth = EngineSynth(gsxr, RATE)
    nan, inf = float("nan"), float("inf")
    for rpm, load in [(20000.0, 5.0), (13500.0, 1.0), (0.0, 0.0), (nan, inf), (-50.0, -1.0)]:
        x = synth.render(BLOCK, rpm, load, True, True, 9.0)
        assert x.dtype == np.float32 and x.shape == (BLOCK,)
        assert np.all(np.isfinite(x)) and np.max(np.abs(x)) <= 1.0


def test_stalled_engine_is_silent(gsxr):
    synth = EngineSynth(gsxr, RATE)
    render_blocks(synth, 0.05, 0.0, 1.0)
    assert np.max(np.abs(render_blocks(synth, 0.1, 0.0, 1.0))) == 0.0


# -------------------------------------------------------------------------- continuity
def test_block_joints_are_no_louder_than_the_samples_between_them(gsxr):
    """rpm and load jump every block; the step across a joint stays within the in-block steps."""
    rng = np.random.default_rng(3)
    for preset in (tone_only(gsxr), gsxr):
        synth = EngineSynth(preset, RATE)
        rpm, out = 8000.0, []
        for _ in range(200):
            rpm = float(np.clip(rpm + rng.uniform(-400.0, 400.0), 4000.0, 13400.0))
            out.append(synth.render(BLOCK, rpm, float(rng.uniform(0.0, 1.0))))
        x = np.concatenate(out).astype(np.float64)
        d = np.abs(np.diff(x))
        joint = np.zeros(d.size, bool)
        joint[BLOCK - 1::BLOCK] = True
        assert d[joint].max() <= d[~joint].max()
        assert np.percentile(d[joint], 90) <= 1.5 * np.percentile(d[~joint], 90)


def test_restarting_phase_each_block_would_fail_the_joint_check(gsxr):
    """The continuity check can fail: a synth whose phase restarts each block clicks at joints."""
    out = []
    for k in range(100):
        synth = EngineSynth(tone_only(gsxr), RATE)  # fresh phase every block
        out.append(synth.render(BLOCK, 4000.0 + 37.0 * k, 1.0))
    d = np.abs(np.diff(np.concatenate(out).astype(np.float64)))
    joint = np.zeros(d.size, bool)
    joint[BLOCK - 1::BLOCK] = True
    assert d[joint].max() > d[~joint].max()


def test_same_input_same_samples_whatever_the_block_size(gsxr):
    one = EngineSynth(gsxr, RATE, seed=5).render(4410, 7300.0, 0.6)
    synth = EngineSynth(gsxr, RATE, seed=5)
    pieces = np.concatenate([synth.render(n, 7300.0, 0.6) for n in (1, 100, 340, 441, 1000, 2528)])
    np.testing.assert_allclose(pieces, one, atol=2e-5)


def test_same_seed_same_sound(gsxr):
    a, b = EngineSynth(gsxr, RATE, seed=1), EngineSynth(gsxr, RATE, seed=1)
    c = EngineSynth(gsxr, RATE, seed=2)
    xa = render_blocks(a, 0.2, lambda t: 5000 + 1e4 * t, 0.7, tire_slip=1.0)
    xb = render_blocks(b, 0.2, lambda t: 5000 + 1e4 * t, 0.7, tire_slip=1.0)
    xc = render_blocks(c, 0.2, lambda t: 5000 + 1e4 * t, 0.7, tire_slip=1.0)
    np.testing.assert_array_equal(xa, xb)
    assert not np.array_equal(xa, xc)


# ------------------------------------------------------------------ limiter and shifts
def envelope(x: np.ndarray, ms: float = 5.0) -> np.ndarray:
    w = int(RATE * ms / 1000)
    m = x.size // w
    return np.sqrt(np.mean(np.square(x[: m * w].reshape(m, w), dtype=np.float64), axis=1))


def test_rev_limiter_cuts_on_and_off(gsxr):
    free = render_blocks(EngineSynth(gsxr, RATE), 1.0, 13500.0, 1.0)
    cut = render_blocks(EngineSynth(gsxr, RATE), 1.0, 13500.0, 1.0, limiter=True)
    e_free, e_cut = envelope(free), envelope(cut)
    low = 0.5 * np.median(e_free)
    assert not np.any(e_free < low)  # no dips without the limiter
    dips = np.flatnonzero(np.diff((e_cut < low).astype(int)) == 1).size + int(e_cut[0] < low)
    expected = gsxr.limiter.cut_rate * 1.0  # cuts per second
    assert abs(dips - expected) <= 1.5, (dips, expected)
    # the envelope pulses at the cut rate
    spec = np.abs(np.fft.rfft(e_cut - e_cut.mean(), 8 * e_cut.size))
    f = np.fft.rfftfreq(8 * e_cut.size, 5e-3)
    assert f[np.argmax(spec)] == pytest.approx(gsxr.limiter.cut_rate, rel=0.1)
    # the cut time is about the duty cycle
    assert np.mean(e_cut < low) == pytest.approx(gsxr.limiter.cut_duty, abs=0.12)


def test_gear_change_cuts_then_clunks(gsxr):
    synth = EngineSynth(tone_only(gsxr), RATE)
    before = render_blocks(synth, 0.2, 11000.0, 1.0)
    during = render_blocks(synth, 0.08, 11000.0, 1.0, shifting=True)  # gearbox.shift_time 0.08 s
    after = render_blocks(synth, 0.2, 8500.0, 1.0)
    assert rms(during[BLOCK:]) < 0.35 * rms(before[-RATE // 10:])
    assert rms(after[-RATE // 10:]) > 0.6 * rms(before[-RATE // 10:])
    # the clunk: broadband energy right after the shift that the same engine without it lacks
    plain = dataclasses.replace(gsxr.shift, clunk_level=0.0)
    quiet = EngineSynth(dataclasses.replace(tone_only(gsxr), shift=plain), RATE)
    render_blocks(quiet, 0.2, 11000.0, 1.0)
    render_blocks(quiet, 0.08, 11000.0, 1.0, shifting=True)
    after_plain = render_blocks(quiet, 0.2, 8500.0, 1.0)
    first = slice(0, RATE // 40)
    assert rms(after[first] - after_plain[first]) > 0.02
    late = slice(RATE // 8, RATE // 5)
    np.testing.assert_allclose(after[late], after_plain[late], atol=1e-3)


def test_tire_squeal_grows_with_slip(gsxr):
    def squeal_band(slip):
        synth = EngineSynth(gsxr, RATE)
        x = render_blocks(synth, 0.5, 6000.0, 0.3, tire_slip=slip)[RATE // 10:]
        spec = np.abs(np.fft.rfft(x * np.hanning(x.size))) ** 2
        f = np.fft.rfftfreq(x.size, 1.0 / RATE)
        band = np.abs(f - gsxr.tire.center) < gsxr.tire.bandwidth
        return spec[band].sum()
    grip, sliding = squeal_band(0.0), squeal_band(1.5)
    assert squeal_band(0.5) == pytest.approx(grip, rel=1e-6)  # below the threshold: no squeal
    assert sliding > 5.0 * grip


def test_sound_cues_from_a_model_output_row(gsxr):
    out = np.zeros(L.O_SIZE)
    out[L.O_ENGINE_RPM], out[L.O_THROTTLE], out[L.O_GEAR], out[L.O_SPEED] = 9000.0, 0.7, 3, 20.0
    out[L.O_KAPPA + 2] = 0.06  # RL: half the peak slip
    out[L.O_ALPHA + 1] = 0.14  # FR: at the peak slip angle
    rpm, load, limiter, shifting, slip = sound_cues(out, 13500.0, gsxr.tire)
    assert (rpm, load, limiter, shifting) == (9000.0, 0.7, False, False)
    assert slip == pytest.approx(1.0)
    out[L.O_ENGINE_RPM] = 13480.0
    assert sound_cues(out, 13500.0, gsxr.tire)[2] is True
    out[L.O_THROTTLE] = 0.0  # over-revving on a closed throttle: no limiter pattern
    assert sound_cues(out, 13500.0, gsxr.tire)[2] is False
    out[L.O_GEAR] = 0  # the model reports gear 0 during a flat shift
    assert sound_cues(out, 13500.0, gsxr.tire)[3] is True
    out[L.O_SPEED] = 0.0  # neutral at a standstill is not a shift
    assert sound_cues(out, 13500.0, gsxr.tire)[3] is False


# ---------------------------------------------------------------------------- presets
def test_shipped_presets_load():
    assert {"gsxr600", "single450"} <= set(shipped_presets())
    for name in shipped_presets():
        p = load_sound_preset(name)
        assert p.orders and p.name


def test_gsxr600_preset_is_the_thesis_engine(gsxr):
    assert (gsxr.engine.cylinders, gsxr.engine.strokes) == (4, 4)
    assert gsxr.engine.firing_order == 2.0
    loudest = max(gsxr.orders, key=lambda o: o.open)
    assert loudest.order == 2.0


def _write_preset(tmp_path, edit):
    import yaml

    from dil_app.config.sound_file import SOUNDS_DIR
    data = yaml.safe_load((SOUNDS_DIR / "gsxr600.yaml").read_text())
    edit(data)
    path = tmp_path / "bad.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


@pytest.mark.parametrize("edit, field, words", [
    (lambda d: d["intake"].update(centre=600.0), "intake.centre", "did you mean 'center'"),
    (lambda d: d["orders"][3].update(open=7.0), "orders[3].open", "must be <= 2.0"),
    (lambda d: d["orders"][0].update(order=0.3), "orders[0].order", "multiple of 1/2"),
    (lambda d: d["engine"].update(strokes=3), "engine.strokes", "must be 2 or 4"),
    (lambda d: d["limiter"].pop("cut_rate"), "limiter.cut_rate", "missing required field [Hz]"),
    (lambda d: d["tire"].update(full=0.5), "tire.full", "must be > threshold"),
    (lambda d: d["level"].update(master="loud"), "level.master", "must be a number"),
    (lambda d: d.update(orders=[]), "orders", "at least one"),
])
def test_preset_errors_are_one_line_naming_file_and_field(tmp_path, edit, field, words):
    path = _write_preset(tmp_path, edit)
    with pytest.raises(ConfigError) as e:
        load_sound_preset(path)
    msg = str(e.value)
    assert "\n" not in msg
    assert msg.startswith(f"{path}: {field}: "), msg
    assert words in msg


def test_unknown_preset_name_lists_the_shipped_ones():
    with pytest.raises(ConfigError) as e:
        load_sound_preset("gsxr6000")
    msg = str(e.value)
    assert "\n" not in msg and "no such sound preset" in msg
    assert "did you mean 'gsxr600'" in msg and "single450" in msg


def test_missing_preset_file_and_broken_yaml(tmp_path):
    with pytest.raises(ConfigError, match="file not found"):
        load_sound_preset(tmp_path / "none.yaml")
    broken = tmp_path / "broken.yaml"
    broken.write_text("engine: {cylinders: 4\n")
    with pytest.raises(ConfigError, match="YAML syntax error"):
        load_sound_preset(broken)
