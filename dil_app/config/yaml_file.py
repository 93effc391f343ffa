"""Read a YAML file of dil-app (vehicles, ECU calibration, courses, maneuvers, presets, sweeps).

Every YAML file the app reads goes through :func:`read_yaml`: the same loader (YAML 1.2
floats) and the same one-line :class:`~dil_app.errors.ConfigError` for a missing file or a
syntax error, naming the file and the line.
"""

from __future__ import annotations

import re
from pathlib import Path
from typing import Any

import yaml

from dil_app.errors import ConfigError


class _Loader(yaml.SafeLoader):
    """SafeLoader that also reads ``7.89e5`` as a float (YAML 1.2; PyYAML's 1.1 wants ``7.89e+5``)."""


_Loader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(r"^[-+]?(?:[0-9][0-9_]*)?(?:\.[0-9_]*)?[eE][-+]?[0-9]+$"),
    list("-+0123456789."),
)


def read_yaml(path: Path) -> Any:
    """Read a YAML file; syntax errors become one-line ConfigErrors naming the file and line.

    Args:
        path: The file.

    Returns:
        The parsed document (a mapping, a list, a scalar or None for an empty file).

    Raises:
        ConfigError: The file is missing or unreadable, or not valid YAML.
    """
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise ConfigError(str(path), None, "file not found") from None
    except OSError as e:
        raise ConfigError(str(path), None, f"cannot read: {e.strerror}") from None
    try:
        return yaml.load(text, Loader=_Loader)
    except yaml.MarkedYAMLError as e:
        mark = e.problem_mark
        where = f"line {mark.line + 1}, column {mark.column + 1}: " if mark else ""
        raise ConfigError(str(path), None, f"YAML syntax error: {where}{e.problem}") from None
    except yaml.YAMLError as e:
        raise ConfigError(str(path), None, f"YAML error: {e}") from None
