"""Read an engine-sound preset (``sounds/<name>.yaml``) into a :class:`~dil_app.audio.preset.SoundPreset`.

The format (engine orders, noise, limiter, shift, tire squeal; every field with its unit) is
described in :mod:`dil_app.audio.preset`; the schema builder (:func:`dil_app.schema.build`)
checks it, and a bad field is one :class:`~dil_app.errors.ConfigError` naming the file and
the field (``orders[2].order``).
"""

from __future__ import annotations

import difflib
from pathlib import Path

from dil_app import shipped
from dil_app.audio.preset import SoundPreset
from dil_app.config.text_file import exists
from dil_app.config.yaml_file import read_yaml
from dil_app.errors import ConfigError
from dil_app.schema import build

SOUNDS_DIR = shipped.folder("sounds")
DEFAULT_PRESET = "gsxr600"


def shipped_presets() -> list[str]:
    """Names of the presets in ``sounds/``."""
    return sorted(p.stem for p in SOUNDS_DIR.glob("*.yaml"))


def resolve_preset_path(name_or_path: str | Path) -> Path:
    """A preset by path, or by name in the shipped ``sounds/`` folder (``gsxr600``).

    Args:
        name_or_path: A preset file, or the name of a shipped one.

    Returns:
        The preset file's path.

    Raises:
        ConfigError: No such shipped preset (with the closest name and the shipped ones).
    """
    p = Path(name_or_path)
    if exists(p) or p.suffix:
        return p
    shipped = SOUNDS_DIR / f"{name_or_path}.yaml"
    if exists(shipped):
        return shipped
    names = shipped_presets()
    close = difflib.get_close_matches(str(name_or_path), names, n=1)
    hint = f" (did you mean '{close[0]}'?)" if close else ""
    raise ConfigError(str(name_or_path), None, f"no such sound preset{hint}; shipped: {', '.join(names)}")


def load_sound_preset(name_or_path: str | Path = DEFAULT_PRESET) -> SoundPreset:
    """Load and validate ``sounds/<name>.yaml`` (or a path); errors are one line naming file and field.

    Args:
        name_or_path: A preset file, or the name of a shipped one (default ``gsxr600``).

    Returns:
        The preset.

    Raises:
        ConfigError: No such preset, or a bad field naming the file and the field.
    """
    path = resolve_preset_path(name_or_path)
    data = read_yaml(path)
    return build(SoundPreset, data, str(path))


__all__ = ["DEFAULT_PRESET", "SOUNDS_DIR", "load_sound_preset", "resolve_preset_path", "shipped_presets"]
