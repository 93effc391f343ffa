"""Output shaping of the coupling command (thesis 3.7) and its 25 ms transport delay (fig. C.2).

Each 10 ms ECU loop the controller's raw command [MBengt] goes through, in order
(3.7: "rate limited to 1e4 MBengt/loop rising rate and 1e6 MBengt/loop falling
rate, and saturated between 0 and 5000 MBengt. This output was also filtered
using a first order lag filter with a coefficient 0.99"):

1. **rate limit** on the raw signal, per loop, against the previous rate-limited
   value: ``r_k = clip(u_k, r_{k-1} - fall, r_{k-1} + rise)`` (Simulink Rate Limiter
   order: before the saturation, so a very negative raw history holds the output
   at 0 for a loop or more when the raw command jumps back up);
2. **saturation** ``s_k = clip(r_k, 0, 5000)``;
3. **first-order lag** ``f_k = a s_k + (1 - a) f_{k-1}`` with ``a = 0.99`` -- the
   coefficient read as the *weight of the new sample* (see below);
4. **transport delay** of 25 ms between the ECU and the coupling (fig. C.2, "25ms
   Transport Delay" on VCSCmdPID -> VCSAct).

Reading of "coefficient 0.99" (not stated in the thesis which way round it is):
the weight of the new sample, ``f_k = 0.99 s_k + 0.01 f_{k-1}`` (pole 0.01, a
time constant of about 2 ms at 10 ms -- nearly pass-through, it only takes the
edge off single-loop steps). The other reading, ``f_k = 0.99 f_{k-1} + 0.01 s_k``
(pole 0.99, time constant ~1 s), contradicts the results: fig. 5.7 shows YTC/YDC
commands with "large spikes ... above 1000 MBengt" and 5.1.1 output oscillations
from too much SVC gain, neither of which a 1 s lag on a 0.2-0.5 s manoeuvre
would let through; a 1 s lag would also dwarf the 25 ms delay and 48 ms yaw lag
the thesis bothers to model. ``lag_weight: previous`` in the calibration selects
the other reading.

Transport delay, exactly: the value the ECU computes at tick time ``t_k`` is the
command valid at the coupling from ``t_k + 0.025`` until the next value's valid
time ``t_{k+1} + 0.025`` (a zero-order-held 10 ms signal, delayed by 25 ms, read
at any model time -- the Simulink Transport Delay on a held signal).
:meth:`TransportDelay.command_at` gives it at any ``t``; with ``t_k = k * 0.010``
and the model's 1 ms steps ``t = n * 0.001`` the value of tick k is seen for
``n = 10 k + 25 ... 10 k + 34``; before ``t_0 + 0.025`` the coupling holds the
initial value (0 MBengt). At a tick instant ``t_k`` the coupling holds the value
of tick ``k - 3``; at ``t_k + 5 ms`` that of tick ``k - 2`` (2.5 ticks on average).
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass

from dil_app.ecu.contract import ECU_PERIOD
from dil_app.errors import ConfigError
from dil_app.schema import quantity

_EPS_T = 1e-9  # [s] time tolerance: 0.010 * k + 0.025 is not exact in binary


@dataclass(frozen=True)
class ShapingCalibration:
    """Output shaping numbers (thesis 3.7, fig. C.2); defaults are the thesis values."""

    # plausible ranges: a 0.1-1000 ms ECU loop; the Haldex's 5000 MBengt saturation (3.7)
    # with a factor 20 to spare; rate limits up to 1e9 (1e6 = none, shipped)
    period: float = quantity("s", gt=0.0, ge=1.0e-4, le=1.0, default=ECU_PERIOD, doc="ECU loop period (3.2.5)")
    rise_limit: float = quantity("MBengt/loop", gt=0.0, le=1.0e9, default=1.0e4, doc="3.7")
    fall_limit: float = quantity("MBengt/loop", gt=0.0, le=1.0e9, default=1.0e6, doc="3.7")
    min_stiffness: float = quantity("MBengt", ge=0.0, le=1.0e5, default=0.0, doc="3.7")
    max_stiffness: float = quantity("MBengt", gt=0.0, le=1.0e5, default=5000.0, doc="3.7")
    lag_coefficient: float = quantity("-", ge=0.0, le=1.0, default=0.99, doc="3.7")
    lag_weight: str = quantity("", default="input", doc="what the coefficient weighs: input | previous")
    delay: float = quantity("s", ge=0.0, le=1.0, default=0.025, doc="fig. C.2 transport delay")

    def validate(self, file: str, path: str) -> None:
        """Raise :class:`ConfigError` on an unknown ``lag_weight`` or max_stiffness not above min_stiffness.

        Args:
            file: Calibration file named in the error.
            path: Dotted path of this section in the file.
        """
        p = f"{path}." if path else ""
        if self.lag_weight not in ("input", "previous"):
            msg = f"must be 'input' or 'previous', got {self.lag_weight!r}"
            raise ConfigError(file, f"{p}lag_weight", msg)
        if self.max_stiffness <= self.min_stiffness:
            raise ConfigError(file, f"{p}max_stiffness", "must be above min_stiffness")

    @property
    def input_weight(self) -> float:
        """Weight of the new sample in the lag: f_k = w s_k + (1 - w) f_{k-1}."""
        return self.lag_coefficient if self.lag_weight == "input" else 1.0 - self.lag_coefficient


class TransportDelay:
    """A zero-order-held tick signal seen ``delay_s`` later, readable at any model time.

    :meth:`push` stores the value computed at tick time ``t``; :meth:`command_at`
    returns the value whose ``t + delay_s <= t_query`` is latest (the initial value
    before the first one is due). Queries may go back at most a few ticks.
    """

    def __init__(self, delay_s: float, period_s: float = ECU_PERIOD, initial: float = 0.0):
        if delay_s < 0.0 or period_s <= 0.0:
            raise ValueError("delay must be >= 0 and period > 0")
        self.delay = float(delay_s)
        self.period = float(period_s)
        self.initial = float(initial)
        self._keep = int(math.ceil(self.delay / self.period)) + 8
        self.reset()

    def reset(self) -> None:
        """Forget every stored value: until the next push, :meth:`command_at` gives the initial value."""
        self._q: deque[tuple[float, float]] = deque(maxlen=self._keep)  # (valid from [s], value)
        self._dropped = False

    def push(self, t: float, value: float) -> None:
        """Store the value computed at tick time ``t`` [s]; ticks must come in time order."""
        if self._q and t + self.delay < self._q[-1][0] - _EPS_T:
            raise ValueError(f"transport delay: tick at t = {t} s is earlier than the last one")
        if len(self._q) == self._keep:
            self._dropped = True
        self._q.append((t + self.delay, float(value)))

    def command_at(self, t: float) -> float:
        """The delayed command [MBengt] valid at model time ``t`` [s]."""
        for valid_from, value in reversed(self._q):
            if valid_from <= t + _EPS_T:
                return value
        if self._dropped:  # older than the kept history: the oldest value we still have
            return self._q[0][1]
        return self.initial


class OutputShaping:
    """Rate limit, saturation and first-order lag of the raw command, then the transport delay.

    ``step(raw)`` runs once per ECU tick and returns the command the ECU sends this
    tick (after the lag, before the delay); the coupling model reads the delayed
    command with ``command_at(t)`` at every model step. Tick times are
    ``k * period`` after :meth:`reset` unless ``t`` is passed to :meth:`step`.
    """

    def __init__(self, cal: ShapingCalibration | None = None):
        self.cal = cal if cal is not None else ShapingCalibration()
        self.delay = TransportDelay(self.cal.delay, self.cal.period, initial=self.cal.min_stiffness)
        self.reset()

    def reset(self) -> None:
        """Return to the state at t = 0: rate limiter at 0, lag at min_stiffness, delay line empty."""
        self._k = 0
        self._t = 0.0
        self._raw = 0.0
        self._rl = 0.0  # rate limiter state (starts at rest: 0 MBengt)
        self._sat = 0.0
        self._lag = self.cal.min_stiffness
        self.delay.reset()

    def step(self, raw: float, t: float | None = None) -> float:
        """Shape one tick's raw command [MBengt]; returns the (undelayed) filtered command."""
        c = self.cal
        t = self._k * c.period if t is None else float(t)
        raw = float(raw)
        if not math.isfinite(raw):
            raise ValueError(f"output shaping: raw command is not finite ({raw}) at t = {t:.3f} s")
        rl = min(max(raw, self._rl - c.fall_limit), self._rl + c.rise_limit)
        sat = min(max(rl, c.min_stiffness), c.max_stiffness)
        w = c.input_weight
        lag = w * sat + (1.0 - w) * self._lag
        self._raw, self._rl, self._sat, self._lag, self._t = raw, rl, sat, lag, t
        self.delay.push(t, lag)
        self._k += 1
        return lag

    def command_at(self, t: float) -> float:
        """The command [MBengt] the coupling holds at model time ``t`` [s] (after the delay)."""
        return self.delay.command_at(t)

    def signals(self) -> dict[str, float]:
        """Last tick's stages [MBengt]; ``delayed`` is the coupling's command at that tick's time."""
        return {
            "raw": self._raw,
            "rate_limited": self._rl,
            "saturated": self._sat,
            "filtered": self._lag,
            "delayed": self.delay.command_at(self._t) if self._k else self.delay.initial,
        }
