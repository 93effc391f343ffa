"""What the two force-feedback backends share: the torque model's call, the level, and the
send-on-change / fail / close template.

:class:`ForceFeedbackBase` holds a backend's state (``gain``, ``max_torque``, ``invert``,
``available``, ``message``, the last ``torque`` and ``level``) and runs :meth:`~ForceFeedbackBase.update`
and :meth:`~ForceFeedbackBase.close`; a backend (:class:`~dil_app.adapters.ffb.ForceFeedback` on
evdev, :class:`~dil_app.adapters.haptic_sdl.SdlHaptic` on SDL's haptic API) implements only its
device calls: ``_open`` (find the wheel, upload and play the constant effect, and a damper where it
runs one), ``_send_level`` (update the playing effect), ``_stop_effects`` and ``_release`` (give the
device back). A device call that fails turns the backend off with a one-line ``message``, never an
exception into the loop.

The level: round(32767 clip(gain T / max_torque, -1, 1)), T the steering-wheel torque [N m],
+ = towards the left (ISO 8855), ``invert`` flips it. 32767 is the largest level of both APIs'
constant effect (Linux's ``struct ff_constant_effect`` and SDL's ``SDL_HapticConstant``: Sint16).
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from typing import Any

import numpy as np

LEVEL_MAX = 32767  # the constant effect's level is an int16 (linux/input.h ff_constant_effect, SDL_HapticConstant)
DEFAULT_MAX_TORQUE = 2.5  # [N m] peak torque of a Logitech G25/G27 (presets/g25.yaml)


def torque_level(torque: float, gain: float, max_torque: float, invert: bool = False) -> int:
    """The constant effect's level for a steering-wheel torque [N m]: gain, clipped at the device's peak."""
    x = min(max(gain * torque / max_torque, -1.0), 1.0)
    level = round(LEVEL_MAX * x)
    return -level if invert else level


class ForceFeedbackBase(ABC):
    """A constant force on the wheel that follows a torque model, on some device API.

    ``torque_model(out_row, damping_in_device) -> N m``: the steering-wheel torque of one output
    row (+ = towards the left), without the viscous damping where the device's firmware damps.
    ``max_torque`` [N m]: the device's peak; ``invert``: a preset's ``ffb.invert``.

    A subclass sets its own device state, then calls :meth:`_start` with its ``_open``'s arguments.
    """

    backend = ""  # 'SDL', 'evdev': named in WheelForceFeedback's messages
    off = "force feedback off: "  # how this backend's messages say it is off

    def __init__(self, torque_model: Any, *, gain: float = 1.0, max_torque: float = DEFAULT_MAX_TORQUE,
                 invert: bool = False) -> None:
        self.torque_model = torque_model
        self.gain = float(gain)
        self.max_torque = float(max_torque)
        self.invert = bool(invert)
        self.available = False
        self.message = ""
        self.torque = 0.0  # [N m] last steering-wheel torque
        self.level = 0  # last level written

    def _start(self, *args: Any) -> None:
        """Open the device: any trouble turns this backend off with a message."""
        try:
            self._open(*args)
        except Exception as e:  # noqa: BLE001 - any device trouble: off with a message
            self._fail(f"{self.off}{e}")

    # ------------------------------------------------------------------ the device calls of a backend
    @abstractmethod
    def _open(self, *args: Any) -> None:
        """Find the wheel, upload and play the effect at level 0; set ``available`` and ``message``."""

    @abstractmethod
    def _send_level(self, level: int) -> str | None:
        """Update the playing effect to ``level``: None when sent, else the one-line reason it was not."""

    @abstractmethod
    def _stop_effects(self) -> None:
        """Stop and remove the effects on the device (it may be gone already: never raises)."""

    @abstractmethod
    def _release(self) -> None:
        """Give the device back (it may be gone already: never raises)."""

    @property
    def damping_in_device(self) -> bool:
        """Whether the wheel's firmware damps (so the constant force leaves the damping out)."""
        return False

    # ------------------------------------------------------------------ the template
    def _fail(self, message: str) -> None:
        """Off, with a one-line ``message`` kept for the caller; the device given back."""
        self.available = False
        self.message = message
        self._release()

    def update(self, out_row: np.ndarray) -> None:
        """Set the effect to the torque of this output row (call at <= 100 Hz); never raises."""
        self.torque = self.torque_model(out_row, self.damping_in_device)
        if not self.available:
            return
        level = torque_level(self.torque, self.gain, self.max_torque, self.invert)
        if level == self.level:
            return  # unchanged: no call into the driver
        why = self._send_level(level)
        if why is not None:
            self._fail(f"{self.off}the wheel went away ({why})")
            return
        self.level = level

    def close(self) -> None:
        """Stop and remove the effects and release the device; a failure's message is kept."""
        self._stop_effects()
        self._fail(self.message if not self.available else "force feedback closed")
