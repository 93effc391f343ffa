"""Read the ECU's calibration files (``vehicles/ecu/``) and build the ECU with them.

* ``sensors.yaml``: the sensor models (:class:`~dil_app.ecu.sensors.SensorParams`) and,
  in its ``estimators:`` section, the estimators
  (:class:`~dil_app.ecu.sensors.EstimatorCalibration`);
* ``controllers.yaml``: the controllers and the output shaping
  (:class:`~dil_app.ecu.controllers.ControllerCalibration`);
* ``faults.yaml``: the fault monitor (:class:`~dil_app.ecu.faults.FaultParams`).

:func:`load_ecu_calibration` reads them with the DBC (:mod:`dil_app.config.can_file`) and,
for the ``net`` slip estimator, the network (:mod:`dil_app.config.network_file`) into one
:class:`~dil_app.ecu.ecu.EcuCalibration`; :func:`load_ecu` builds the
:class:`~dil_app.ecu.ecu.Ecu` with it. Every field is checked by the schema builder
(:func:`dil_app.schema.build`): a bad one is one :class:`~dil_app.errors.ConfigError`
naming the file and the field (``imu.period``, ``estimators.yaw_error``).
"""

from __future__ import annotations

from pathlib import Path
from types import MappingProxyType
from typing import Any

from dil_app.config.can_file import DBC_PATH, load_can_codecs
from dil_app.config.network_file import default_net_path, load_slip_net
from dil_app.config.provenance import file_info
from dil_app.config.vehicle_file import VEHICLES_DIR
from dil_app.config.yaml_file import read_yaml
from dil_app.ecu.controllers import ControllerCalibration
from dil_app.ecu.ecu import Ecu, EcuCalibration, EcuConfig
from dil_app.ecu.faults import FaultParams
from dil_app.ecu.sensors import EstimatorCalibration, SensorParams
from dil_app.errors import ConfigError
from dil_app.schema import build, deep_merge
from dil_app.vehicle.pack import Car

ECU_DIR = VEHICLES_DIR / "ecu"
DEFAULT_SENSORS = ECU_DIR / "sensors.yaml"
DEFAULT_CALIBRATION = ECU_DIR / "controllers.yaml"
FAULTS_YAML = ECU_DIR / "faults.yaml"


def _read_sections(path: Path, what: str) -> dict[str, Any]:
    data = read_yaml(path)
    if not isinstance(data, dict):
        raise ConfigError(str(path), None, f"must be a mapping of {what}")
    return data


def load_sensor_params(path: str | Path | None = None) -> SensorParams:
    """The sensor calibration of ``path`` (default ``vehicles/ecu/sensors.yaml``).

    Args:
        path: The sensor file; its ``estimators:`` section is left to
            :func:`load_estimator_calibration`.

    Returns:
        The sensor models' parameters.

    Raises:
        ConfigError: A missing file, or a bad field naming the file and the field.
    """
    p = Path(path) if path is not None else DEFAULT_SENSORS
    data = _read_sections(p, "sensor sections (imu, gps, ...)")
    return build(SensorParams, {k: v for k, v in data.items() if k != "estimators"}, str(p))


def load_estimator_calibration(path: str | Path | None = None) -> EstimatorCalibration:
    """The ``estimators:`` section of the sensor file (defaults where it is absent).

    Args:
        path: The sensor file (default ``vehicles/ecu/sensors.yaml``).

    Returns:
        The estimators' calibration.

    Raises:
        ConfigError: A missing file, or a bad field (``estimators.yaw_error``).
    """
    p = Path(path) if path is not None else DEFAULT_SENSORS
    data = _read_sections(p, "sensor sections (imu, gps, ...)")
    return build(EstimatorCalibration, data.get("estimators", {}), str(p), "estimators")


def load_controller_calibration(path: str | Path | None = None,
                                overrides: dict[str, Any] | None = None) -> ControllerCalibration:
    """Load and validate a controller calibration file (default ``vehicles/ecu/controllers.yaml``).

    Args:
        path: The calibration file.
        overrides: A nested mapping merged onto the file's before it is checked
            (``{"svc": {"gain": 1234.0}}``: a sweep's ``ecu.svc.gain``).

    Returns:
        The calibration; its ``path`` is the file's.

    Raises:
        ConfigError: A missing file, or a bad field naming the file and the field.
    """
    p = Path(path) if path is not None else DEFAULT_CALIBRATION
    data = _read_sections(p, "sections (ytc, ydc, svc, ...)")
    if overrides:
        data = deep_merge(data, overrides)
    cal = build(ControllerCalibration, data, str(p))
    object.__setattr__(cal, "path", str(p))  # frozen; set once here
    return cal


def load_fault_params(path: str | Path = FAULTS_YAML) -> FaultParams:
    """The fault-monitor calibration of ``path`` (default ``vehicles/ecu/faults.yaml``).

    Args:
        path: The fault file; an empty file gives the code defaults.

    Returns:
        The fault monitor's parameters.

    Raises:
        ConfigError: A missing file, or a bad field naming the file and the field.
    """
    data = read_yaml(Path(path))
    return build(FaultParams, data if data is not None else {}, str(path))


def load_ecu_calibration(config: EcuConfig | None = None, vehicle: str = "fs_racecar", *,
                         controllers: ControllerCalibration | None = None,
                         estimators: EstimatorCalibration | None = None,
                         dbc: str | Path = DBC_PATH) -> EcuCalibration:
    """Read everything the ECU runs with: the files of ``vehicles/ecu/``, the DBC, the network.

    Args:
        config: The ECU's configuration: the network is read when its estimator is ``net``
            (from ``net_path``, default ``vehicles/<vehicle>_slip_net.npz``).
        vehicle: The vehicle file's stem, naming the default network.
        controllers: A controller calibration to run with instead of the shipped file's.
        estimators: An estimator calibration to run with instead of the shipped file's.
        dbc: The DBC file.

    Returns:
        The calibration, read once (an ECU keeps it across resets), with the path and SHA-256
        of the shipped controllers, sensors and faults files and of the network (its
        ``provenance``; a controller or estimator calibration given here does not change it).

    Raises:
        ConfigError: A missing or bad file, naming the file and the field.
    """
    cfg = config or EcuConfig()
    sensors = load_sensor_params()
    if estimators is None:
        estimators = load_estimator_calibration()
    if controllers is None:
        controllers = load_controller_calibration()
    faults = load_fault_params()
    net = None
    files = {"controllers": file_info(DEFAULT_CALIBRATION), "sensors": file_info(DEFAULT_SENSORS),
             "faults": file_info(FAULTS_YAML)}
    if cfg.estimator == "net":
        net_path = Path(cfg.net_path) if cfg.net_path else default_net_path(vehicle)
        net = load_slip_net(net_path)
        files["network"] = file_info(net_path)
    return EcuCalibration(sensors=sensors, estimators=estimators, controllers=controllers, faults=faults,
                          codecs=load_can_codecs(dbc), net=net, provenance=MappingProxyType(files))


def load_ecu(car: Car, config: EcuConfig | None = None, compiled: bool = True, *,
             controllers: ControllerCalibration | None = None,
             estimators: EstimatorCalibration | None = None) -> Ecu:
    """The ECU for ``car``, calibrated from the shipped files (see :func:`load_ecu_calibration`).

    Args:
        car: The car (its vehicle file's stem names the default network).
        config: Controller, estimator, seed, CAN link and network file (default :class:`EcuConfig`).
        compiled: Tick compiled whenever the kernel runs every part (False: the Python objects).
        controllers: A controller calibration to run with instead of the shipped file's.
        estimators: An estimator calibration to run with instead of the shipped file's.

    Returns:
        The powered-up ECU.

    Raises:
        ConfigError: A missing or bad calibration file, network or controller name.
    """
    vname = car.vehicle.path.rsplit("/", 1)[-1].removesuffix(".yaml")
    cal = load_ecu_calibration(config, vname, controllers=controllers, estimators=estimators)
    return Ecu(car, config, compiled, calibration=cal)


__all__ = ["DEFAULT_CALIBRATION", "DEFAULT_SENSORS", "FAULTS_YAML", "load_controller_calibration", "load_ecu",
           "load_ecu_calibration", "load_estimator_calibration", "load_fault_params", "load_sensor_params"]
