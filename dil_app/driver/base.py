"""What the loop asks of whoever drives: :class:`Driver`, the drivers' base class.

A driver (the autopilot, the live driver of ``dil drive``, a test's script) writes
:meth:`Driver.control`; the base gives the rest a default, so the loop calls every method
on every driver without asking what it has.
"""

from __future__ import annotations

import abc

import numpy as np

from dil_app.driver.controls import DriverCommand


class Driver(abc.ABC):
    """Anything that drives: gives the controls from the last output row each block.

    ``s`` and ``d`` are the car's distance along and offset from the course's centre line at
    the row last given to :meth:`control` (the driver projects it anyway; the loop uses it for
    the timer and the surface under the tires). ``name`` says who drives (a lap's
    ``LapResult.driver``); ``message`` is a line for the dashboard ("" for none).
    """

    name: str = ""
    s: float = 0.0  # [m]
    d: float = 0.0  # [m] + left of the centre line
    message: str = ""

    @abc.abstractmethod
    def control(self, out: np.ndarray, dt: float) -> tuple[float, float, float, float, int]:
        """The controls for the next block, from the last output row.

        Args:
            out: The model's last output row.
            dt: [s] The block's duration (the time since the last call).

        Returns:
            Steering-wheel angle [rad] (ISO, + left), throttle, brake, clutch [0..1], gear.
        """

    def reset(self) -> None:
        """A new run from standstill (default: nothing to forget)."""

    def next_lap(self) -> None:
        """A flying lap begins: the car drives on across the line (default: nothing to forget).

        Unlike :meth:`reset` the driver keeps its hands', feet's and gear's state.
        """

    def note_off_road(self) -> None:
        """A wheel left the road or a cone was hit where the car is now (default: ignored).

        The autopilot learns from it where to stay clear.
        """

    def command(self, cmd: DriverCommand) -> None:
        """A live command for the driver (the browser's keys, a shift); default: ignored."""

    def line_offset(self, s: float) -> float | None:
        """[m] Where the driver wants the car across the road at ``s`` [m] (its racing line).

        None (the default): no line of its own; a reset to the track puts the car on the
        centre line.
        """
        return None

    def lap_done(self, finished: bool) -> None:
        """The lap being driven ended (``dil drive`` tells the driver); default: nothing."""


__all__ = ["Driver"]
