"""What a person at the controls does: one :class:`HumanControls` snapshot per poll, and the
browser's live commands a driver acts on (:class:`KeyDrive`, :class:`Shift`).

The wheel adapter (:mod:`dil_app.adapters.wheel`) polls a snapshot from a wheel, pedals or
gamepad, the live driver (:mod:`dil_app.driver.live`) makes one from the browser's keys, and
the human driver (:mod:`dil_app.driver.human`) turns it into the car's inputs. The loop hands
the driver the :data:`DriverCommand` values of the browser's commands
(:data:`dil_app.runtime.live.UiCommand`). Plain data, no imports: the device side stays light.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class HumanControls:
    """What a person at the controls does, one snapshot per poll (a wheel, pedals, the keys)."""

    connected: bool  # a device is plugged in and opened
    active: bool  # someone is at the controls (moved something in the last active_s, or holds a pedal)
    steer: float  # [rad] car steering-wheel angle, ISO sign (left +), mapped as the preset says
    throttle: float  # 0..1
    brake: float  # 0..1
    clutch: float  # 0..1 (1 = pedal fully pressed = disengaged)
    has_clutch: bool
    actions: tuple[str, ...]  # edge-triggered since the last poll: see dil_app.adapters.wheel.ACTIONS
    device: str  # "Logitech G25 Racing Wheel (preset g25)" or "" when none
    message: str = ""  # one line for the driver ("wheel unplugged", a preset that does not fit, ...)


@dataclass(frozen=True)
class KeyDrive:
    """Keyboard / mouse driving from the browser: held-state of the four controls."""

    steer: float = 0.0  # -1 (right) .. +1 (left), ISO 8855 sign
    throttle: float = 0.0  # 0..1
    brake: float = 0.0  # 0..1
    active: bool = True  # False: the browser let go of the controls


@dataclass(frozen=True)
class Shift:
    """A gear change asked for from the browser: ``direction`` +1 up, -1 down."""

    direction: int  # +1 up, -1 down


#: The live commands the loop hands to its driver (:meth:`dil_app.driver.base.Driver.command`).
DriverCommand = KeyDrive | Shift
