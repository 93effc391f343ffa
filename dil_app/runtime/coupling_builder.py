"""The coupling source a run asks for, built from plain values: a fixed command or the ECU.

The commands read these values from their options (``--coupling``, ``--controller``,
``--estimator``, ``--net``, ``--can``, ``--can-log``); analysis code can pass them directly.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from dil_app.vehicle.coupling_source import CouplingSource
    from dil_app.vehicle.pack import Car


def build_coupling_source(car: Car, *, coupling: float = 0.0, controller: str | None = None,
                          estimator: str = "oracle", net: str | Path | None = None,
                          can: str | Path | None = None,
                          can_log: str | Path | None = None) -> tuple[CouplingSource, str]:
    """A fixed Haldex command, or the ECU in the loop when ``controller`` names one.

    Args:
        car: The car the ECU is built for.
        coupling: The fixed command [MBengt] when there is no controller.
        controller: A controller registry name or ``module:Class``; None for the fixed command.
        estimator: The ECU's slip-angle-velocity estimator, ``net`` or ``oracle``.
        net: The slip-velocity network file for ``estimator="net"`` (None: the car's shipped one).
        can: A CAN configuration YAML; None with no ``can_log``: the fast in-process link.
        can_log: A ``.blf`` / ``.asc`` file receiving every CAN frame, or None.

    Returns:
        The source and a few words saying what it is (for the run's first line).

    Raises:
        DilError: A controller, estimator, network or CAN file that cannot be used.
    """
    if not controller:
        from dil_app.vehicle.coupling_source import FixedCoupling

        return FixedCoupling(coupling), f"Haldex command {coupling:.0f} MBengt"
    from dil_app.config.can_file import load_can_config
    from dil_app.config.ecu_calibration import load_ecu
    from dil_app.ecu.ecu import EcuConfig

    can_config = None
    if can or can_log:
        # the file alone first: its own errors name it without "(with overrides from code)"
        can_config = load_can_config(can) if can else load_can_config()
        if can_log:
            can_config = (load_can_config(can, log_file=str(can_log)) if can
                          else load_can_config(log_file=str(can_log)))
    ecu = load_ecu(car, EcuConfig(controller=controller, estimator=estimator, can=can_config,
                                  net_path=None if net is None else str(net)))
    return ecu, f"ECU controller {controller} (slip estimator {estimator})"
