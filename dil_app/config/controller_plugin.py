"""A user's controller plug-in (``path.py:Class`` or ``module:Class``), run only when the user asks.

A plug-in is Python code, so it runs with the user's rights the moment it is imported. Only
built-in controller names come from data files (sweep files) and recordings; a plug-in is
taken from the command line (``--controller x.py:Cls``, :func:`controller_option`), or from
a data file the user marks trusted (``dil sweep --trust-plugins``, ``dil replay
--trust-plugin``), and always as a :class:`PluginController`. A plain ``module:Class``
string reaching :func:`~dil_app.ecu.controllers.make_controller` is refused before any import.

A command-line plug-in runs its module's top level by design: the user named the code to
run. What can be checked before that is checked first (the spec's form, the file's
existence, and, when a recording's hash is expected, a ``.py`` file's sha256; a module
name's file is known, and checked, only once imported); a class that then turns out not to
be a controller is refused after the import.

The source file's sha256 is taken from the very bytes executed (a ``.py`` path), or from
the imported module's file (``module:Class``), and kept for the recording
(:meth:`PluginController.describe`): a replay can tell the plug-in that made a lap.
"""

from __future__ import annotations

import hashlib
import importlib
import importlib.util
import inspect
import re
from pathlib import Path
from typing import Any

from dil_app.ecu.controllers import (
    CONTROLLERS,
    ControllerCalibration,
    PluginAdapter,
    TrustedController,
    is_plugin_spec,
    known_controllers,
)
from dil_app.errors import ConfigError

_IDENT = re.compile(r"[A-Za-z_][A-Za-z0-9_]*")


def _sha256(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


class PluginController(TrustedController):
    """A ``module:Class`` plug-in the user trusted; :meth:`build` imports and makes it.

    Attributes:
        expect_sha256: The sha256 its source file must have (a recording's), or None.
        path: The source file, once known (a ``.py`` spec: from the start).
        sha256: The source file's sha256 once built (None before, or when the module has no file).
    """

    def __new__(cls, spec: str, expect_sha256: str | None = None) -> PluginController:
        """A trusted spec; nothing is read or imported until :meth:`check` / :meth:`build`."""
        obj = super().__new__(cls, str(spec).strip())
        obj.expect_sha256 = expect_sha256
        obj.sha256 = None
        mod = obj.rpartition(":")[0]
        obj.path = str(Path(mod)) if mod.endswith(".py") else None
        obj._cls = None  # the class, once imported: an ECU reset at each lap makes a new instance only
        return obj

    def __reduce__(self) -> tuple[Any, ...]:
        """Pickled (to sweep workers) as the spec and the expected hash; the worker imports it itself."""
        return (PluginController, (str(self), self.expect_sha256))

    def parts(self) -> tuple[str, str]:
        """``(module or file, class name)``, checked for form (nothing read or imported).

        Raises:
            ConfigError: Not ``module:Class`` / ``file.py:Class`` with identifiers where they belong.
        """
        mod, _, cls = self.rpartition(":")
        if not mod or not _IDENT.fullmatch(cls):
            raise ConfigError("controller", str(self), f"expected module:Class or file.py:Class; "
                                                       f"known controllers: {known_controllers()}")
        if not mod.endswith(".py") and not all(_IDENT.fullmatch(p) for p in mod.split(".")):
            raise ConfigError("controller", str(self), f"{mod!r} is neither a .py file nor a module name")
        return mod, cls

    def check(self) -> None:
        """Everything that can be checked without running the plug-in's code.

        The spec's form, the file's existence and, with :attr:`expect_sha256`, the file's hash.

        Raises:
            ConfigError: A bad spec, a missing file or a hash other than the expected one.
        """
        mod, _ = self.parts()
        if mod.endswith(".py"):
            p = Path(mod)
            if not p.is_file():
                raise ConfigError("controller", str(self), f"no file {mod}; known controllers: {known_controllers()}")
            if self.expect_sha256 is not None:
                self._check_hash(_sha256(p))
        else:
            try:
                found = importlib.util.find_spec(mod.partition(".")[0])  # the top package: nothing runs
            except (ImportError, ValueError):
                found = None
            if found is None:
                raise ConfigError("controller", str(self), f"cannot import {mod!r} (no such module); "
                                                           f"known controllers: {known_controllers()}")

    def _check_hash(self, got: str | None) -> None:
        if self.expect_sha256 is not None and got != self.expect_sha256:
            raise ConfigError("controller", str(self), f"its source has sha256 {got}, the recording was made by "
                                                       f"sha256 {self.expect_sha256} (--force runs it anyway)")

    def _import(self) -> Any:
        mod, _ = self.parts()
        try:
            if mod.endswith(".py"):
                path = Path(mod)
                source = path.read_bytes()
                self.sha256 = hashlib.sha256(source).hexdigest()
                self._check_hash(self.sha256)  # the bytes that run are the bytes hashed
                spec = importlib.util.spec_from_file_location(f"dil_plugin_{path.stem}", path)
                if spec is None:
                    raise ImportError(f"cannot load {mod}")
                module = importlib.util.module_from_spec(spec)
                exec(compile(source, str(path), "exec"), module.__dict__)  # noqa: S102 - the user's plug-in
                return module
            module = importlib.import_module(mod)
            file = getattr(module, "__file__", None)
            if file:
                self.path, self.sha256 = str(file), _sha256(Path(file))
            self._check_hash(self.sha256)  # a module name: checked once imported (it may be a package)
            return module
        except ConfigError:
            raise
        except Exception as e:  # noqa: BLE001 - any failure importing user code is one line
            why = f"{type(e).__name__}: {e}"
            raise ConfigError("controller", str(self), f"cannot import {mod!r} ({why}); "
                                                       f"known controllers: {known_controllers()}") from None

    def build(self, calibration: ControllerCalibration) -> Any:
        """Import the plug-in (its top level runs, once per spec object) and make its controller.

        The class is called with the calibration if its constructor takes an argument, else
        with none; it must have ``command(inp) -> float`` and may have ``reset()`` and
        ``signals()``.

        Args:
            calibration: The controller calibration.

        Returns:
            The controller (wrapped in a :class:`~dil_app.ecu.controllers.PluginAdapter` when it
            lacks ``reset``/``signals``).

        Raises:
            ConfigError: A bad spec, missing file, failing import, other hash, or a class that is no controller.
        """
        if self._cls is None:
            self.check()
            mod, cls_name = self.parts()
            module = self._import()
            cls = getattr(module, cls_name, None)
            if cls is None or not inspect.isclass(cls):
                raise ConfigError("controller", str(self), f"module {mod!r} has no class {cls_name!r}; "
                                                           f"known controllers: {known_controllers()}")
            if not callable(getattr(cls, "command", None)):
                raise ConfigError("controller", str(self), "class has no command(inp) method")
            self._cls = cls
        cls = self._cls
        try:
            params = [p for p in inspect.signature(cls).parameters.values()
                      if p.kind in (p.POSITIONAL_ONLY, p.POSITIONAL_OR_KEYWORD) and p.default is p.empty]
        except (TypeError, ValueError):
            params = []
        try:
            obj = cls(calibration) if params else cls()
        except Exception as e:  # noqa: BLE001
            raise ConfigError("controller", str(self), f"constructing it failed ({type(e).__name__}: {e})") from None
        if callable(getattr(obj, "reset", None)) and callable(getattr(obj, "signals", None)):
            return obj
        return PluginAdapter(obj, str(self))

    def describe(self) -> dict[str, Any]:
        """``{"spec", "path", "sha256"}``: what a recording keeps to name the plug-in that made it."""
        return {"spec": str(self), "path": self.path, "sha256": self.sha256}


def trusted_controller(name: str | None, expect_sha256: str | None = None) -> str | None:
    """A controller given by the user: a built-in (or unknown) name as is, a plug-in spec trusted.

    Args:
        name: What the user typed (``--controller``), or a data file's value the user marked trusted.
        expect_sha256: The sha256 the plug-in's source must have (a recording's), or None.

    Returns:
        ``name`` itself for a name, a :class:`PluginController` for ``module:Class``; None for None.
    """
    if name is None or isinstance(name, TrustedController) or not is_plugin_spec(name):
        return name
    return PluginController(name, expect_sha256=expect_sha256)


def controller_option(text: str) -> str:
    """The argparse ``type`` of ``--controller``: the command line is where plug-ins may come from."""
    return trusted_controller(text) or text


def refuse_untrusted(value: str | None, file: str, field: str = "controller") -> None:
    """Refuse a data file's plug-in spec unless the user trusted the file (nothing imported).

    Args:
        value: The file's controller value.
        file: The file, named in the error.
        field: The field, named in the error.

    Raises:
        ConfigError: ``value`` is a ``module:Class`` spec that is not a :class:`PluginController`.
    """
    if value is None or isinstance(value, TrustedController) or value in CONTROLLERS or not is_plugin_spec(value):
        return
    raise ConfigError(file, field, f"{value!r} is a plug-in (it would run that module's code): a data file may "
                                   f"name only built-in controllers ({', '.join(CONTROLLERS)}); nothing was imported "
                                   f"(run it by trusting the file, or give --controller on the command line)")


__all__ = ["PluginController", "controller_option", "refuse_untrusted", "trusted_controller"]
