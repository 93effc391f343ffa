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
                          can_log: str | Path | None = None, ecu: str = "internal", lockstep: bool = True,
                          notice=None) -> tuple[CouplingSource, str]:
    """A fixed Haldex command, or the ECU in the loop when ``controller`` names one.

    Args:
        car: The car the ECU is built for.
        coupling: The fixed command [MBengt] when there is no controller.
        controller: A controller registry name or ``module:Class``; None for the fixed command.
        estimator: The ECU's slip-angle-velocity estimator, ``net`` or ``oracle``.
        net: The slip-velocity network file for ``estimator="net"`` (None: the car's shipped one).
        can: A CAN configuration YAML; None with no ``can_log``: the fast in-process link.
        can_log: A ``.blf`` / ``.asc`` file receiving every CAN frame, or None.
        ecu: ``internal`` (the ECU in this process) or ``external`` (an ECU on the far end of the
            bus of ``can``: :func:`build_external_ecu`).
        lockstep: For ``external``: wait for each command (headless) or run in real time (``dil drive``).
        notice: For ``external``: where to say that the car waits on the ECU.

    Returns:
        The source and a few words saying what it is (for the run's first line).

    Raises:
        DilError: A controller, estimator, network or CAN file that cannot be used.
    """
    if ecu == "external":
        return build_external_ecu(car, can=can, can_log=can_log, lockstep=lockstep, notice=notice)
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


def build_external_ecu(car: Car, *, can: str | Path | None = None, can_log: str | Path | None = None,
                       lockstep: bool = True, notice=None) -> tuple[CouplingSource, str]:
    """The car's side of ECU hardware in the loop (:class:`dil_app.ecu.hil.ExternalEcu`).

    Args:
        car: The car (unused but for symmetry: the sensors are the shipped calibration's).
        can: A CAN YAML or ``INTERFACE:CHANNEL`` (None: ``vehicles/ecu/can.yaml``).
        can_log: A ``.blf`` / ``.asc`` file receiving every frame, or None.
        lockstep: Wait for each set's command (headless) or not (real time).
        notice: Where to say that the car waits on the ECU.

    Raises:
        ConfigError: A bad file, a DBC without the HIL messages, a bus that cannot be opened.
    """
    from dil_app.config.can_file import dbc_of, load_can_codecs, load_can_target
    from dil_app.config.ecu_calibration import load_controller_calibration, load_fault_params, load_sensor_params
    from dil_app.ecu.hil import ExternalEcu, HilTiming, open_port
    from dil_app.errors import ConfigError

    cfg = load_can_target(can, **({"log_file": str(can_log)} if can_log else {}))
    source = getattr(cfg, "_file", "<code>")
    if cfg.interface == "virtual" and cfg.channel is None:
        raise ConfigError(source, "channel", "--ecu external needs a bus the external ECU can reach: a "
                                             "channel (serial:/dev/pts/N, socketcan:can0, ...)")
    shaping = load_controller_calibration().shaping
    timing = HilTiming(lockstep=lockstep, watchdog_timeout=cfg.watchdog_timeout,
                       connect_timeout=cfg.connect_timeout, safe_command=load_fault_params().coupling_safe_command)
    dbc = dbc_of(cfg)
    port = open_port(cfg, load_can_codecs(dbc), source, str(dbc))
    desc = {"interface": cfg.interface, "channel": cfg.channel, "bitrate": cfg.bitrate, "log_file": cfg.log_file}
    src = ExternalEcu(load_sensor_params(), port, timing, delay=shaping.delay, initial=shaping.min_stiffness,
                      describe=desc, notice=notice)
    sync = "lock-step" if lockstep else "real time"
    return src, (f"external ECU on {cfg.interface} {cfg.channel} ({sync}, watchdog "
                 f"{1000 * cfg.watchdog_timeout:.0f} ms; the loop on its Python path)")
