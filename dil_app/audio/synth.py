"""Engine-sound synthesis from engine speed and load: pure numpy, no sound device.

What is synthesised, per block of ``n`` samples (the real-time app renders 10 ms blocks):

* **engine orders**: a sum of sines ``a_k(load) sin(k phi + phase_k)`` at multiples ``k`` of the
  crank rotation frequency, where ``phi`` is the crank angle. A four-stroke four-cylinder
  engine fires ``cylinders / (strokes / 2) = 2`` times per revolution, so its firing order
  is ``k = 2`` (firing frequency ``rpm / 60 * 2``); its multiples and the half orders
  (``k = 0.5, 1.5, ...``: once per two-revolution cycle) give the engine its character. The
  levels move from the preset's closed-throttle to its full-throttle values with the load.
* **intake and exhaust noise**: white noise through a resonator (one band each), pulsed at
  the firing frequency (``((1 + cos(F phi)) / 2)^n`` envelope, ``F`` the firing order) and
  growing with the throttle.
* **rev limiter**: while ``limiter`` is set, the combustion sound is cut on and off at the
  preset's cut rate and duty (a hard-cut limiter's "brap"); the vehicle model cuts the fuel
  above its rev limit (``dil_app/vehicle/model.py``, engine section).
* **gear change**: while ``shifting`` is set the combustion sound drops to the ignition-cut
  level (the model cuts the fuel for ``gearbox.shift_time``); when the shift ends a short
  decaying "clunk" of the dog rings engaging.
* **tire squeal**: narrow-band noise once ``tire_slip`` passes the preset's threshold.

Continuity across blocks (no clicks): the crank angle is integrated per sample with the rpm
interpolated linearly from the previous block's value to this one's; every level (load,
slip) is interpolated the same way; every cut ramps over ``smoothing.fade``; the resonators
keep their state. Rendering the same constant input in one call or in many gives the same
samples. Output: float32 in [-1, 1] after a tanh soft clipper.
"""

from __future__ import annotations

import math

import numpy as np

from dil_app.audio.preset import SoundPreset, Tire
from dil_app.vehicle import layout as L

NYQUIST_FADE = (0.40, 0.45)  # [fraction of the sample rate] orders fade out between these
NOISE_TABLE = 1 << 18  # [samples] white-noise table, 5.9 s at 44.1 kHz: too long to hear it repeat


class Resonator:
    """Complex one-pole resonator ``y[n] = x[n] + c y[n-1]``, ``c = r e^{i w0}``; output ``Re(y)``.

    Its -3 dB bandwidth is ``(1 - r) rate / pi`` [Hz]. The output is scaled so white noise of
    unit variance comes out with unit RMS. The recursion is evaluated in closed form per chunk,
    ``y[m] = c^m (c y[-1] + sum_{j<=m} x[j] c^-j)``, with chunks short enough that ``|c|^-m``
    stays below 1e15, so it runs in numpy without a per-sample loop. (The relative rounding
    error stays ~1e-16 whatever the growth, since the newest terms dominate each partial sum;
    the bound only keeps clear of overflow.) ``center_hz`` and ``bandwidth_hz`` may be arrays:
    a bank of resonators filtering the rows of a ``(bands, n)`` input at once.
    """

    def __init__(self, center_hz, bandwidth_hz, rate: int):
        r = np.clip(1.0 - np.pi * np.asarray(bandwidth_hz, float) / rate, 0.05, 0.99995)
        w0 = 2.0 * np.pi * np.minimum(np.asarray(center_hz, float), 0.49 * rate) / rate
        self.c = r * np.exp(1j * w0)
        self.scale = np.sqrt(2.0 * (1.0 - r * r))
        self.chunk = max(1, int(np.min(np.log(1e15) / -np.log(r))))
        self.y = np.zeros_like(self.c)
        self._pow: dict[int, tuple[np.ndarray, np.ndarray]] = {}

    def _powers(self, m: int) -> tuple[np.ndarray, np.ndarray]:
        p = self._pow.get(m)
        if p is None:
            k = np.arange(m)
            c = self.c[..., None]
            p = (c ** k, c ** (-k))
            self._pow[m] = p
        return p

    def process(self, x: np.ndarray) -> np.ndarray:
        """Filter ``x`` (shape ``(n,)``, or ``(bands, n)`` for a bank), continuing from the last call."""
        n = x.shape[-1]
        out = np.empty(x.shape)
        c = self.c[..., None]
        i = 0
        while i < n:
            m = min(self.chunk, n - i)
            cp, cn = self._powers(m)
            y = cp * (c * self.y[..., None] + np.cumsum(x[..., i:i + m] * cn, axis=-1))
            self.y = y[..., -1].copy()
            out[..., i:i + m] = y.real
            i += m
        return out * self.scale[..., None]


def _ramp(prev: float, new: float, n: int, t: np.ndarray) -> np.ndarray:
    """Linear interpolation from ``prev`` (just before the block) to ``new`` (its last sample)."""
    if prev == new:
        return np.full(n, new)
    return prev + (new - prev) * t


def _ipow(x: np.ndarray, n: int) -> np.ndarray:
    """``x ** n`` for a whole ``n >= 1`` by squaring (numpy's float ``**`` is 30x slower)."""
    out = None
    while n:
        if n & 1:
            out = x if out is None else out * x
        n >>= 1
        if n:
            x = x * x
    return out


def _slew(prev: float, target: float, step: float, i1: np.ndarray) -> np.ndarray:
    """Move from ``prev`` towards ``target`` by at most ``step`` per sample."""
    d = target - prev
    if d == 0.0:
        return np.full(i1.shape[0], prev)
    return prev + np.clip(d, -step * i1, step * i1)


class EngineSynth:
    """Real-time engine-sound synthesiser; one instance per sound stream (keeps the phases)."""

    def __init__(self, preset: SoundPreset, rate: int = 44100, *, seed: int = 0) -> None:
        if rate < 8000:
            raise ValueError(f"sample rate must be >= 8000 Hz, got {rate}")
        self.preset = preset
        self.rate = int(rate)
        p = preset
        # white noise, read sequentially from a 6 s table (drawing it per block costs 3x more)
        self._noise = np.random.default_rng(seed).standard_normal(NOISE_TABLE)
        self._noise_at = [0, NOISE_TABLE // 3, 2 * NOISE_TABLE // 3]
        self._cycle = 2.0 * math.pi * p.engine.revs_per_cycle  # [rad] crank angle of one working cycle
        self._firing = p.engine.firing_order
        self._k = np.array([o.order for o in p.orders], dtype=np.float32)
        self._kmax = float(self._k.max())
        self._ph = np.radians([o.phase for o in p.orders])[:, None].astype(np.float32)
        self._a0 = np.array([o.closed for o in p.orders], dtype=np.float32)
        self._da = np.array([o.open - o.closed for o in p.orders], dtype=np.float32)
        self._fade = max(1.0, p.smoothing.fade * 1e-3 * rate)  # [samples]
        bands = (p.intake, p.exhaust)  # filtered together: one bank, rows 0 intake, 1 exhaust
        self._bands = bands
        self._bank = Resonator([b.center for b in bands], [b.bandwidth for b in bands], rate)
        self._band_lvl0 = np.array([[b.closed] for b in bands])
        self._band_dlvl = np.array([[b.open - b.closed] for b in bands])
        # pulse envelope (1 - depth) + depth / mean * ((1 + cos) / 2)^n, with the mean of
        # ((1 + cos) / 2)^n over a period, C(2n, n) / 4^n, so each band keeps its average level
        self._pulse_mean = [math.comb(2 * b.pulse_sharpness, b.pulse_sharpness) / 4.0 ** b.pulse_sharpness
                            for b in bands]
        self._squeal = Resonator(p.tire.center, p.tire.bandwidth, rate)
        self._clunk = Resonator(p.shift.clunk_center, 0.5 * p.shift.clunk_center, rate)
        self._t_cache: dict[int, tuple[np.ndarray, np.ndarray]] = {}
        # state carried from block to block
        self._phi = 0.0  # [rad] crank angle in the working cycle, [0, cycle)
        self._rpm: float | None = None  # [rpm] at the last sample of the previous block
        self._load: float | None = None  # [-] likewise (the first block starts where it ends)
        self._slip: float | None = None
        self._lim_mix = 0.0  # 0..1 how far the limiter pattern is engaged
        self._lim_phase = 0.0  # [cycles] of the limiter cut pattern, [0, 1)
        self._shift_gain = 1.0
        self._shifting = False
        self._clunk_t = -1  # [samples] since the last gear engagement; -1 = none sounding
        self.samples = 0  # samples rendered so far

    def _t(self, n: int) -> tuple[np.ndarray, np.ndarray]:
        t = self._t_cache.get(n)
        if t is None:
            i1 = np.arange(1, n + 1, dtype=float)
            t = (i1 / n, i1)
            self._t_cache[n] = t
        return t

    def prepare(self, n: int) -> None:
        """Fill the per-block-length caches for blocks of ``n`` samples (no state changes)."""
        self._t(n)
        for res in (self._bank, self._squeal, self._clunk):
            res._powers(min(n, res.chunk))

    def _squeal_amount(self, slip: float) -> float:
        """0 below the squeal threshold .. 1 at full slide."""
        tp = self.preset.tire
        return min(max((slip - tp.threshold) / (tp.full - tp.threshold), 0.0), 1.0)

    def _rpm_gain(self, rpm: float) -> float:
        """Loudness with speed, ``(rpm / rpm_ref)^exponent``, faded to 0 below the stall speed."""
        lv = self.preset.level
        g = (rpm / lv.rpm_ref) ** lv.rpm_exponent
        if lv.stall_rpm > 0.0:
            g *= min(max(rpm / lv.stall_rpm - 1.0, 0.0), 1.0)
        return g

    def _white(self, stream: int, m: int) -> np.ndarray:
        """The next ``m`` samples (unit variance) of noise stream 0, 1 or 2, a third of the table apart."""
        i = self._noise_at[stream]
        j = i + m
        self._noise_at[stream] = j % NOISE_TABLE
        if j <= NOISE_TABLE:
            return self._noise[i:j]
        return np.concatenate((self._noise[i:], np.resize(self._noise, j - NOISE_TABLE)))

    def _noise_bands(self, phi: np.ndarray, load_s: np.ndarray, g_c) -> np.ndarray:
        """Intake + exhaust noise: filtered noise pulsed at the firing frequency, growing with load."""
        n = phi.shape[0]
        x = np.stack((self._white(0, n), self._white(1, n)))
        b = self._bank.process(x) * (self._band_lvl0 + self._band_dlvl * load_s)
        half = 0.5 + 0.5 * np.cos(self._firing * phi)  # 1 at each firing, 0 between
        out = 0.0
        for row, (band, mean) in enumerate(zip(self._bands, self._pulse_mean)):
            env = (1.0 - band.pulse_depth) + (band.pulse_depth / mean) * _ipow(half, band.pulse_sharpness)
            part = b[row] * env
            out = out + (part * g_c if band.follows_cut else part)
        return out

    def render(self, n: int, rpm: float, load: float, limiter: bool = False, shifting: bool = False,
               tire_slip: float = 0.0) -> np.ndarray:
        """Render the next ``n`` samples; ``rpm`` [rpm] and ``load`` [0..1] are reached at the last one.

        ``load``: engine load / throttle, 0 closed .. 1 full; ``limiter``: the engine sits on
        its rev limiter; ``shifting``: a gear change is under way (ignition cut);
        ``tire_slip``: combined slip, 0 rolling .. 1 at the tire's force peak (see
        :func:`sound_cues`). Returns float32 samples in [-1, 1].
        """
        n = int(n)
        if n <= 0:
            return np.zeros(0, dtype=np.float32)
        p = self.preset
        rpm = max(float(rpm), 0.0) if math.isfinite(rpm) else 0.0
        load = min(max(float(load), 0.0), 1.0) if math.isfinite(load) else 0.0
        slip = max(float(tire_slip), 0.0) if math.isfinite(tire_slip) else 0.0
        t, i1 = self._t(n)
        rpm0 = rpm if self._rpm is None else self._rpm
        rpm_s = _ramp(rpm0, rpm, n, t)
        load_s = _ramp(load if self._load is None else self._load, load, n, t)

        # crank angle, integrated per sample (phase-continuous whatever the rpm does)
        dphi = rpm_s * (2.0 * math.pi / 60.0 / self.rate)
        phi = self._phi + np.cumsum(dphi)
        self._phi = float(phi[-1] % self._cycle)
        # float32 trigonometry is 5x faster; a 10 ms block spans < 30 rad, where float32 resolves
        # 2e-6 rad; long renders are wrapped to one cycle first
        if phi[-1] > 64.0:
            phi %= self._cycle
        phi = phi.astype(np.float32)

        # engine orders
        s = np.sin(self._k[:, None] * phi[None, :] + self._ph)
        if self._kmax * max(rpm0, rpm) / 60.0 > NYQUIST_FADE[0] * self.rate:
            f = self._k[:, None] * (rpm_s / 60.0)[None, :]
            lo, hi = NYQUIST_FADE[0] * self.rate, NYQUIST_FADE[1] * self.rate
            s *= np.clip((hi - f) / (hi - lo), 0.0, 1.0)
        tone = self._a0 @ s + load_s * (self._da @ s)

        # ignition cuts: limiter pattern and gear change, each ramped over `fade`
        step = 1.0 / self._fade
        if limiter and self._lim_mix == 0.0:
            self._lim_phase = 0.0  # a hard-cut limiter cuts as soon as it trips
        mix = _slew(self._lim_mix, 1.0 if limiter else 0.0, step, i1)
        self._lim_mix = float(mix[-1])
        lim = p.limiter
        if self._lim_mix > 0.0 or mix[0] > 0.0:
            ph = (self._lim_phase + i1 * (lim.cut_rate / self.rate)) % 1.0
            self._lim_phase = float(ph[-1])
            edge = max(self._fade * lim.cut_rate / self.rate, 1e-6)  # [cycles] ramp of one edge
            inside = np.minimum(ph, lim.cut_duty - ph)
            outside = -np.minimum(ph - lim.cut_duty, 1.0 - ph)
            d = np.where(ph < lim.cut_duty, inside, outside)
            w = np.clip(d / edge + 0.5, 0.0, 1.0)  # 1 = cut
            g_lim = 1.0 - mix * w * (1.0 - lim.cut_level)
        else:
            g_lim = 1.0
        sh = p.shift
        g_sh = _slew(self._shift_gain, sh.cut_level if shifting else 1.0, step * (1.0 - sh.cut_level), i1)
        self._shift_gain = float(g_sh[-1])
        if self._shifting and not shifting:
            self._clunk_t = 0  # the dogs engage when the shift ends
        self._shifting = bool(shifting)
        g_c = g_lim * g_sh

        # intake and exhaust noise, pulsed at the firing frequency
        bands = self._noise_bands(phi, load_s, g_c)

        # loudness with speed; silent below the stall speed
        lv = p.level
        g_rpm = _ramp(self._rpm_gain(rpm0), self._rpm_gain(rpm), n, t)  # (a pow per sample: 30 us)
        y = lv.master * g_rpm * (tone * g_c + bands)

        # tire squeal from slip
        tp = p.tire
        amt0 = self._squeal_amount(slip if self._slip is None else self._slip)
        amt1 = self._squeal_amount(slip)
        self._slip = slip
        if amt0 > 0.0 or amt1 > 0.0:
            y = y + tp.level * _ramp(amt0, amt1, n, t) * self._squeal.process(self._white(2, n))

        # gear engagement clunk: 1 ms attack, exponential decay
        if self._clunk_t >= 0:
            tau = sh.clunk_decay * 1e-3 * self.rate
            k = self._clunk_t + i1
            env = sh.clunk_level * (1.0 - np.exp(-k / (1e-3 * self.rate))) * np.exp(-k / tau)
            y = y + env * self._clunk.process(self._white(2, n))
            self._clunk_t += n
            if self._clunk_t > 8.0 * tau:
                self._clunk_t = -1

        self._rpm = rpm
        self._load = load
        self.samples += n
        out = np.tanh(lv.drive * y) * (1.0 / math.tanh(lv.drive))
        return np.clip(out, -1.0, 1.0).astype(np.float32)


def firing_frequency(preset: SoundPreset, rpm: float) -> float:
    """[Hz] firing frequency: ``rpm / 60 * cylinders / (strokes / 2)`` (I4 four-stroke: rpm / 30)."""
    return rpm / 60.0 * preset.engine.firing_order


def sound_cues(out: np.ndarray, rev_limit_rpm: float, tire: Tire) -> tuple[float, float, bool, bool, float]:
    """``(rpm, load, limiter, shifting, tire_slip)`` for :meth:`EngineSynth.render` from one model output row.

    ``load`` is the throttle pedal (``O_THROTTLE``); ``limiter`` is set within 0.5 % of the rev
    limit with the throttle open (the model cuts the fuel above it, so the speed sits there);
    ``shifting``: the model reports gear 0 while a flat shift is under way (ignition cut), so
    gear 0 while rolling (> 0.5 m/s) counts as a shift; ``tire_slip`` is the largest combined
    slip of the four tires, ``sqrt((kappa / kappa_peak)^2 + (alpha / alpha_peak)^2)``.
    """
    rpm = float(out[L.O_ENGINE_RPM])
    load = float(out[L.O_THROTTLE])
    limiter = rpm >= 0.995 * rev_limit_rpm and load > 0.05
    shifting = int(out[L.O_GEAR]) == 0 and float(out[L.O_SPEED]) > 0.5
    kap = out[L.O_KAPPA:L.O_KAPPA + 4] / tire.kappa_peak
    alp = out[L.O_ALPHA:L.O_ALPHA + 4] / tire.alpha_peak
    slip = float(np.sqrt(np.max(kap * kap + alp * alp)))
    return rpm, load, bool(limiter), bool(shifting), slip
