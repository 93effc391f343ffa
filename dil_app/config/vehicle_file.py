"""Load a vehicle YAML file (with ``base:`` inheritance) and its .tir into a :class:`Vehicle`."""

from __future__ import annotations

import hashlib
from pathlib import Path
from typing import Any

from dil_app import shipped
from dil_app.config.tir import load_tir
from dil_app.config.text_file import exists, read_bytes
from dil_app.config.yaml_file import read_yaml_bytes
from dil_app.errors import ConfigError
from dil_app.schema import build, deep_merge
from dil_app.vehicle.params import Vehicle, VehicleParams
from dil_app.vehicle.tire_params import with_scaling

VEHICLES_DIR = shipped.folder("vehicles")
DEFAULT_VEHICLE = VEHICLES_DIR / "fs_racecar.yaml"


def _load_chain(path: Path, seen: tuple[Path, ...], hasher: Any) -> dict[str, Any]:
    try:
        path = path.resolve()
    except (OSError, RuntimeError):
        pass  # a name the system refuses (too long, a symlink loop): the read names the reason
    if path in seen:
        raise ConfigError(str(path), "base", "inheritance loop: " + " -> ".join(p.name for p in (*seen, path)))
    try:
        data, raw = read_yaml_bytes(path)
    except ConfigError as e:
        if not seen:
            raise
        # a file named by a base: say which file points to it, or the user looks in the wrong place
        raise ConfigError(str(seen[-1]), "base", f"{e}") from None
    hasher.update(raw)
    if not isinstance(data, dict):
        raise ConfigError(str(path), None, "must be a mapping of sections (body, engine, ...)")
    tires = data.get("tires")
    if isinstance(tires, dict) and isinstance(tires.get("file"), str):
        # a .tir path is relative to the file that names it, not to a file inheriting it
        data["tires"] = {**tires, "file": str(path.parent / tires["file"])}
    base = data.pop("base", None)
    if base is None:
        return data
    if not isinstance(base, str):
        raise ConfigError(str(path), "base", "must be the path of another vehicle file")
    parent = _load_chain(path.parent / base, (*seen, path), hasher)
    return deep_merge(parent, data)


def resolve_vehicle_path(name: str | Path | None) -> Path:
    """A vehicle by path, or by name in the shipped ``vehicles/`` folder (``fs_racecar_rwd``)."""
    if name is None:
        return DEFAULT_VEHICLE
    p = Path(name)
    if p.suffix or exists(p):
        return p
    shipped = VEHICLES_DIR / f"{name}.yaml"
    return shipped if exists(shipped) else p


def load_vehicle(name: str | Path | None = None, overrides: dict[str, Any] | None = None) -> Vehicle:
    """Load and validate a vehicle file; ``overrides`` (nested mapping) is merged on top."""
    path = resolve_vehicle_path(name)
    hasher = hashlib.sha256()
    data = _load_chain(path, (), hasher)
    if overrides:
        data = deep_merge(data, overrides)
    params = build(VehicleParams, data, str(path))
    tir_path = Path(params.tires.file)
    try:
        tir_bytes = read_bytes(tir_path)
    except ConfigError as e:  # name the vehicle file too: the .tir path is relative to its base
        raise ConfigError(str(path), "tires.file", str(e)) from None
    tire = load_tir(tir_path)
    hasher.update(tir_bytes)
    scaling = params.tires.scaling.overrides()
    if scaling:
        tire = with_scaling(tire, **scaling)
    return Vehicle(params=params, tire=tire, path=str(path), sha256=hasher.hexdigest())
