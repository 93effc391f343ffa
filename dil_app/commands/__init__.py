"""Subcommands that live in their own modules: each module here defines ``register(sub)``.

``dil_app.cli`` discovers them (a registry, not a list to edit): a module ``foo.py`` with
``def register(sub: argparse._SubParsersAction) -> None`` adds its parser(s) and sets
``func``. The CLI's error handling (one line, exit status) applies to them as to the rest.
"""

from __future__ import annotations

import importlib
import pkgutil


def register_all(sub) -> None:
    for info in sorted(pkgutil.iter_modules(__path__), key=lambda m: m.name):
        module = importlib.import_module(f"{__name__}.{info.name}")
        module.register(sub)
