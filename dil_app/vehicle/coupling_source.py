"""Where the Haldex stiffness command comes from, every driver/ECU period (10 ms).

A *coupling source* gives the command: a fixed value (:class:`FixedCoupling`), the ECU
(:class:`dil_app.ecu.ecu.Ecu`), a controller of ``dil drive``'s menu
(:class:`~dil_app.runtime.controllers_menu.MenuSource`), a recorded lap's ECU rebuilt for a
replay. :class:`CouplingSource` is their base class, in the manner of python-can's
``BusABC``: a source writes :meth:`~CouplingSource.command` and overrides what it has of
the rest; the base writes the shared behaviour once (the period's command column, the
defaults of a source without delay, signals, calibration or resources), so the loop, the
replay and the maneuver runner call every method on every source without asking what it
has.

It sits with the car it commands, below the ECU that subclasses it and the drivers and
loops that tick it: plain numpy, no file and no other room.
"""

from __future__ import annotations

import abc
from dataclasses import dataclass
from typing import Any

import numpy as np


class CouplingSource(abc.ABC):
    """Base class of the coupling sources: :meth:`command` to write, the rest has defaults.

    The defaults are those of a source that answers at once and holds nothing: the command
    applies unchanged at every model step of the period (:meth:`command_profile`), no
    transport delay, no signals to record (:meth:`signal_row` gives None), nothing to power
    up or release (:meth:`reset`, :meth:`close`), and a description naming its class
    (:meth:`describe`). Subclasses may be frozen dataclasses: the base keeps its one piece of
    state (the last command) whatever the subclass's ``__setattr__``.
    """

    _last_command: float = 0.0  # [MBengt] the last command given (what command_profile holds)

    @abc.abstractmethod
    def command(self, t: float, outputs: np.ndarray) -> float:
        """Tick at ``t``: the stiffness command [MBengt] for the next period.

        Args:
            t: Time [s] of the tick (the last output row's).
            outputs: The model's 1 ms output rows since the last tick, ``(n, O_SIZE)`` (the
                loop always passes two dimensions; a source may accept one row as well).

        Returns:
            The command sent this tick [MBengt].
        """

    def command_column(self, t: float, block: np.ndarray, times: np.ndarray) -> np.ndarray:
        """Tick at ``t`` with ``block`` and give the command at each model time of ``times``.

        The one call the loop, the replay and the maneuver runner make each period: it ticks
        :meth:`command`, remembers the command, and answers through :meth:`command_profile`.
        A wrapper source (a menu entry) hands the whole period to the source it wraps.

        Args:
            t: Time [s] of the tick.
            block: The output rows run since the last tick (one row is taken as ``(1, O_SIZE)``).
            times: The model times [s] of the next period's steps.

        Returns:
            The command [MBengt] at each of ``times``.
        """
        cmd = self.command(t, block if block.ndim == 2 else block[None, :])
        object.__setattr__(self, "_last_command", cmd)  # frozen dataclass subclasses too
        return self.command_profile(times)

    @property
    def last_command(self) -> float:
        """[MBengt] The command of the last tick (0 before the first)."""
        return self._last_command

    def command_profile(self, times: np.ndarray) -> np.ndarray:
        """The command [MBengt] the coupling applies at each model time of ``times``.

        Default: the last command at every time (no transport delay). The ECU answers from its
        output shaping's delay line (its command of 25 ms before).
        """
        return np.full(len(times), self._last_command, dtype=float)

    @property
    def transport_delay(self) -> float:
        """[s] How long a command stays in flight to the coupling (0 by default; the ECU's 25 ms).

        After a live switch the loop keeps applying the old source's :meth:`command_profile`
        for this long: the commands it sent before the switch are still on their way.
        """
        return 0.0

    def signal_row(self) -> np.ndarray | None:
        """The source's signals at the last tick, one row to record per tick; None: nothing to record.

        The default is None (a fixed command has no signals): the loop then keeps no ECU
        array for the lap (``LapResult.ecu`` stays None) and records no ECU channel group.
        The ECU gives its :data:`~dil_app.ecu.ecu.SIGNALS`.
        """
        return None

    def live_signals(self) -> dict[str, float]:
        """The signals by name for a live display (the dashboard's ECU panel); empty by default."""
        return {}

    def reset(self) -> None:
        """Power up afresh for a new run (the car at rest, or the car as it is at a live switch).

        Default: nothing to do.
        """

    def close(self) -> None:
        """Release what the source holds (the ECU's CAN link); default: nothing."""

    def describe(self) -> dict[str, Any]:
        """What the recorder stores about the source (the run metadata's ``coupling`` field).

        Plain values (the recorder also converts dataclasses, tuples, paths and numpy values to
        JSON). Always a ``type``: ``"fixed"`` (with ``command``), ``"ecu"`` (controller,
        estimator, seed, calibration files and their hashes ...), or by default
        ``"<module>:<class>"``. A ``seed`` key is the run's seed unless the caller gives one.
        One key is not part of ``coupling``: ``estimator_weights`` (the slip network's file
        and hash, or None) goes to the metadata's top level, where the recordings keep it.
        """
        return {"type": f"{type(self).__module__}:{type(self).__qualname__}"}


@dataclass(frozen=True)
class FixedCoupling(CouplingSource):
    """A constant command: 0 = open, 5000 = the Haldex's maximum stiffness (thesis 3.7)."""

    value: float = 0.0

    def command(self, t: float, outputs: np.ndarray) -> float:
        """The constant value [MBengt], whatever the car does."""
        return self.value

    def describe(self) -> dict[str, Any]:
        """``{"type": "fixed", "command": value}``."""
        return fixed_description(self.value)


def fixed_description(value: float) -> dict[str, Any]:
    """The recorder's description of a source that sends one value [MBengt] (fixed, tunable)."""
    return {"type": "fixed", "command": float(value)}


def coupling_inputs(source: CouplingSource, t: float, block: np.ndarray, times: np.ndarray) -> np.ndarray:
    """The command column for the next model steps at ``times``, after ticking ``source`` at ``t``.

    ``block`` holds the 1 ms output rows of the tick just run (the ECU's sensors sample them);
    :meth:`CouplingSource.command_column` answers per step (the ECU's transport delay).
    """
    return source.command_column(t, block, times)


__all__ = ["CouplingSource", "FixedCoupling", "coupling_inputs", "fixed_description"]
