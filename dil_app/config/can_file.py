"""Read the ECU's CAN files: the link configuration (``vehicles/ecu/can.yaml``) and the DBC.

* :func:`load_can_config`: the YAML file into a :class:`~dil_app.ecu.can_link.CanConfig`
  (interface, channel, bitrate, log file), with field overrides from code (``--can-log``);
* :func:`load_can_codecs`: the DBC (``vehicles/can/dil_awd.dbc``, read with cantools) into
  the compiled codecs :class:`~dil_app.ecu.can_link.CanLink` packs and unpacks frames with
  (cached by path: compiling takes a few milliseconds);
* :func:`open_link`: both, into an open link.

Every problem is one :class:`~dil_app.errors.ConfigError` naming the file (and the field).
"""

from __future__ import annotations

import functools
from pathlib import Path
from types import MappingProxyType
from typing import Any

from dil_app.config.text_file import read_bytes
from dil_app.config.vehicle_file import VEHICLES_DIR
from dil_app.config.yaml_file import read_yaml
from dil_app.ecu.can_link import REQUIRED_MESSAGES, CanConfig, CanLink, MessageCodec, compile_codec
from dil_app.errors import ConfigError
from dil_app.schema import build

DBC_PATH = VEHICLES_DIR / "can" / "dil_awd.dbc"
CAN_YAML = VEHICLES_DIR / "ecu" / "can.yaml"


def load_can_config(path: str | Path | None = CAN_YAML, **overrides: Any) -> CanConfig:
    """The CAN link configuration of the YAML file at ``path``, with field ``overrides`` from code.

    Args:
        path: The file (default ``vehicles/ecu/can.yaml``); None: the defaults of
            :class:`~dil_app.ecu.can_link.CanConfig`.
        **overrides: Fields set from code, on top of the file (``log_file="run/can.blf"``).

    Returns:
        The configuration; the link it opens names this file in its errors.

    Raises:
        ConfigError: The file is missing or not a mapping, or a field is bad.
    """
    data: dict[str, Any] = {}
    file = "<code>"
    if path is not None:
        file = str(path)
        raw = read_yaml(Path(path))
        if raw is not None and not isinstance(raw, dict):
            raise ConfigError(file, None, "must be a mapping of fields (interface, channel, ...)")
        data = dict(raw or {})
    if overrides:
        file = f"{file} (with overrides from code)" if path is not None else file
        data.update(overrides)
    if isinstance(data.get("log_file"), Path):
        data["log_file"] = str(data["log_file"])
    cfg = build(CanConfig, data, file)
    object.__setattr__(cfg, "_file", file)  # for error messages of the link it opens; not a field
    return cfg


def load_can_target(text: str | Path | None, what: str = "--can", **overrides: Any) -> CanConfig:
    """A CAN configuration from a YAML file or a spec ``INTERFACE:CHANNEL`` (``serial:/dev/pts/3``).

    A spec takes the other fields from ``vehicles/ecu/can.yaml`` (bitrate, watchdog timeout,
    ...); a path that exists, or ends in ``.yaml`` / ``.yml``, is a file.

    Args:
        text: The file or spec (None: ``vehicles/ecu/can.yaml``).
        what: The option it came from, named in its errors.
        **overrides: Fields set from code (``log_file``).

    Raises:
        ConfigError: A bad file or field, or a spec without a channel.
    """
    if text is None:
        return load_can_config(CAN_YAML, **overrides) if overrides else load_can_config()
    text = str(text)
    iface, sep, channel = text.partition(":")
    is_file = Path(text).exists() or text.endswith((".yaml", ".yml")) or not sep
    if is_file:
        return load_can_config(text, **overrides) if overrides else load_can_config(text)
    if not iface or not channel:
        raise ConfigError(what, None, f"expected a CAN YAML file or INTERFACE:CHANNEL (serial:/dev/pts/3), got {text!r}")
    cfg = load_can_config(CAN_YAML, interface=iface, channel=channel, **overrides)
    object.__setattr__(cfg, "_file", f"{what} {text}")
    return cfg


def dbc_of(config: CanConfig) -> Path:
    """The DBC ``config`` names (its ``dbc`` field, relative to its file), else the shipped one."""
    if config.dbc is None:
        return DBC_PATH
    p = Path(config.dbc)
    file = getattr(config, "_file", "")
    if not p.is_absolute() and file and Path(file.split(" (")[0]).is_file():
        p = Path(file.split(" (")[0]).parent / p
    return p


def load_database(path: str | Path = DBC_PATH) -> Any:
    """The cantools database of the DBC file at ``path``.

    Args:
        path: The DBC file (default ``vehicles/can/dil_awd.dbc``).

    Returns:
        A ``cantools.database.can.Database``.

    Raises:
        ConfigError: The file is missing or not a valid DBC file.
    """
    import cantools

    data = read_bytes(path)  # the guarded open: a pipe or a huge file is refused, not waited on
    try:
        text = data.decode("cp1252")  # what DBC editors write, and cantools' own default for .dbc
    except UnicodeDecodeError as e:
        raise ConfigError(str(path), None, f"byte 0x{data[e.start]:02x} at offset {e.start} is not "
                                           "Windows-1252 text (a DBC file's encoding)") from None
    try:
        return cantools.database.load_string(text, database_format="dbc", strict=True)
    except Exception as e:  # noqa: BLE001 - cantools raises ParseError, UnsupportedDatabaseFormatError, ...
        raise ConfigError(str(path), None, f"not a valid DBC file: {str(e).splitlines()[0]}") from None


@functools.lru_cache(maxsize=8)
def _codecs(path: str) -> MappingProxyType:
    db = load_database(path)
    codecs = {m.name: compile_codec(m) for m in db.messages}
    missing = [name for name in REQUIRED_MESSAGES if name not in codecs]
    if missing:
        raise ConfigError(path, None, f"missing message(s) {', '.join(missing)}")
    return MappingProxyType(codecs)


def load_can_codecs(path: str | Path = DBC_PATH) -> MappingProxyType[str, MessageCodec]:
    """Compiled codecs of every message of the DBC at ``path``, by message name (cached).

    Args:
        path: The DBC file (default ``vehicles/can/dil_awd.dbc``).

    Returns:
        Message name -> :class:`~dil_app.ecu.can_link.MessageCodec` (read-only).

    Raises:
        ConfigError: The file is missing, not a DBC file, or lacks a message the link needs.
    """
    return _codecs(str(path))


def open_link(path: str | Path | None = CAN_YAML, dbc: str | Path = DBC_PATH, **overrides: Any) -> CanLink:
    """A :class:`~dil_app.ecu.can_link.CanLink` from the YAML file at ``path`` and the DBC.

    Args:
        path: The CAN configuration file (None: the defaults).
        dbc: The DBC file.
        **overrides: Configuration fields set from code.

    Returns:
        The open link (close it, or use it as a context manager).

    Raises:
        ConfigError: A bad file or field, or a bus that cannot be opened.
    """
    return CanLink(load_can_config(path, **overrides), load_can_codecs(dbc))


__all__ = ["CAN_YAML", "DBC_PATH", "load_can_codecs", "load_can_config", "load_can_target", "dbc_of", "load_database", "open_link"]
