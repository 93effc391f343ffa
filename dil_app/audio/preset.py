"""Engine-sound presets: typed, frozen parameters (``sounds/<name>.yaml``, read by
:func:`dil_app.config.sound_file.load_sound_preset`).

A preset describes how an engine sounds, not how it runs: which engine orders (multiples of
the crankshaft rotation frequency) it radiates and how loud each is with the throttle closed
and open, the band and pulsing of its intake and exhaust noise, its rev-limiter cut pattern,
its ignition cut on a gear change and the squeal of the tires. The running state (speed,
load, limiter, shift, slip) comes from the vehicle model each block; see
:mod:`dil_app.audio.synth`. Every field is declared with its unit; the YAML files give the
source of each number. Errors are one line naming the file and the field
(:func:`dil_app.schema.build`).
"""

from __future__ import annotations

from dataclasses import dataclass

from dil_app.errors import ConfigError
from dil_app.schema import quantity


@dataclass(frozen=True)
class EngineLayout:
    """The engine's layout: number of cylinders and stroke cycle (2 or 4)."""

    cylinders: int = quantity("-", ge=1, le=16, doc="number of cylinders")
    strokes: int = quantity("-", ge=2, le=4, doc="2 or 4 (stroke cycle)")

    @property
    def revs_per_cycle(self) -> int:
        """Crank revolutions per working cycle: 2 for a four-stroke, 1 for a two-stroke."""
        return self.strokes // 2

    @property
    def firing_order(self) -> float:
        """Engine order of the firing frequency: cylinders / revolutions per cycle (I4 4-stroke: 2)."""
        return self.cylinders / self.revs_per_cycle

    def validate(self, file: str, path: str) -> None:
        """Raise :class:`ConfigError` unless ``strokes`` is 2 or 4.

        Args:
            file: Preset file named in the error.
            path: Dotted path of this section in the file.
        """
        if self.strokes not in (2, 4):
            raise ConfigError(file, f"{path}.strokes", f"must be 2 or 4, got {self.strokes}")


@dataclass(frozen=True)
class Order:
    """One engine order: a sine at ``order`` x crank frequency with a throttle-dependent level."""

    order: float = quantity("-", gt=0.0, le=64.0, doc="multiple of the crank rotation frequency")
    closed: float = quantity("-", ge=0.0, le=2.0, doc="level at closed throttle (overrun)")
    open: float = quantity("-", ge=0.0, le=2.0, doc="level at full throttle")
    phase: float = quantity("deg", ge=-360.0, le=360.0, default=0.0, doc="start phase")


@dataclass(frozen=True)
class NoiseBand:
    """Filtered noise pulsing with the firing events (intake or exhaust)."""

    center: float = quantity("Hz", gt=0.0, lt=20000.0, doc="resonator centre frequency")
    bandwidth: float = quantity("Hz", gt=0.0, lt=10000.0, doc="resonator -3 dB bandwidth")
    closed: float = quantity("-", ge=0.0, le=2.0, doc="level at closed throttle")
    open: float = quantity("-", ge=0.0, le=2.0, doc="level at full throttle")
    pulse_depth: float = quantity("-", ge=0.0, le=1.0, doc="share of the noise pulsing with the firings")
    pulse_sharpness: int = quantity("-", ge=1, le=32, doc="exponent of the pulse envelope ((1+cos)/2)^n")
    follows_cut: bool = True  # silenced by an ignition cut (exhaust: yes; intake air flows on: no)


@dataclass(frozen=True)
class Level:
    """Output level: master gain, soft-clip drive, loudness over engine speed [rpm], stall speed [rpm]."""

    master: float = quantity("-", gt=0.0, le=4.0, doc="overall gain before the soft clipper")
    drive: float = quantity("-", ge=1.0, le=10.0, doc="tanh soft-clip drive (1 = nearly clean)")
    rpm_ref: float = quantity("rpm", gt=0.0, le=30000.0, doc="speed at which the rpm gain is 1 (a rev limit: 13500 shipped)")
    rpm_exponent: float = quantity("-", ge=0.0, le=3.0, doc="loudness ~ (rpm / rpm_ref)^exponent")
    stall_rpm: float = quantity("rpm", ge=0.0, le=30000.0, doc="below this the engine is silent (stalled)")


@dataclass(frozen=True)
class Limiter:
    """Hard-cut rev limiter: ignition cut on and off while the engine sits on the limit."""

    cut_rate: float = quantity("Hz", gt=0.0, le=200.0, doc="cut cycles per second")
    cut_duty: float = quantity("-", gt=0.0, lt=1.0, doc="fraction of each cycle with the ignition cut")
    cut_level: float = quantity("-", ge=0.0, le=1.0, doc="combustion level left during a cut")


@dataclass(frozen=True)
class Shift:
    """Gear change: ignition cut while the gearbox shifts, then a dog-ring engagement clunk."""

    cut_level: float = quantity("-", ge=0.0, le=1.0, doc="combustion level during the cut")
    clunk_level: float = quantity("-", ge=0.0, le=2.0, doc="peak level of the engagement clunk")
    clunk_decay: float = quantity("ms", gt=0.0, le=200.0, doc="decay time constant of the clunk")
    clunk_center: float = quantity("Hz", gt=0.0, lt=20000.0, doc="resonance of the clunk")


@dataclass(frozen=True)
class Tire:
    """Tire squeal from slip: a narrow band of noise above a slip threshold."""

    # combined slip normalised to the peak (1 = at the peak force): 0.7 and 1.3 shipped
    threshold: float = quantity("-", ge=0.0, le=100.0, doc="tire_slip at which squeal starts")
    full: float = quantity("-", gt=0.0, le=100.0, doc="tire_slip at full squeal")
    center: float = quantity("Hz", gt=0.0, lt=20000.0, doc="squeal centre frequency")
    bandwidth: float = quantity("Hz", gt=0.0, lt=10000.0, doc="squeal bandwidth")
    level: float = quantity("-", ge=0.0, le=2.0, doc="squeal level at full slip")
    kappa_peak: float = quantity("-", gt=0.0, le=1.0, doc="longitudinal slip of peak force (slip 1)")
    alpha_peak: float = quantity("rad", gt=0.0, le=1.0, doc="slip angle of peak force (slip 1)")

    def validate(self, file: str, path: str) -> None:
        """Raise :class:`ConfigError` unless ``full`` is above ``threshold``.

        Args:
            file: Preset file named in the error.
            path: Dotted path of this section in the file.
        """
        if self.full <= self.threshold:
            raise ConfigError(file, f"{path}.full",
                              f"must be > threshold ({self.threshold}), got {self.full}")


@dataclass(frozen=True)
class Smoothing:
    """Click-free cuts: the ``fade`` [ms] every cut ramps over."""

    fade: float = quantity("ms", gt=0.0, le=50.0, doc="ramp time of every cut (no clicks)")


@dataclass(frozen=True)
class SoundPreset:
    """An engine-sound preset (``sounds/<name>.yaml``): orders, noise, level, limiter, shift, squeal."""

    name: str
    engine: EngineLayout
    orders: tuple[Order, ...]
    intake: NoiseBand
    exhaust: NoiseBand
    level: Level
    limiter: Limiter
    shift: Shift
    tire: Tire
    smoothing: Smoothing
    description: str = ""

    def validate(self, file: str, path: str) -> None:
        """Raise :class:`ConfigError` on no orders, or an order not repeating once per working cycle.

        Args:
            file: Preset file named in the error.
            path: Dotted path of this section (unused: errors name top-level fields).
        """
        if not self.orders:
            raise ConfigError(file, "orders", "must list at least one engine order")
        n = self.engine.revs_per_cycle
        for i, o in enumerate(self.orders):
            # every order must repeat once per working cycle (n revolutions), or the phase
            # wrap at the cycle end would click: order * n must be a whole number
            k = o.order * n
            if abs(k - round(k)) > 1e-9:
                raise ConfigError(
                    file, f"orders[{i}].order",
                    f"must be a multiple of 1/{n} for a {self.engine.strokes}-stroke engine, got {o.order}",
                )
