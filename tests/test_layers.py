"""The package's layering (pyproject.toml ``[tool.importlinter]``), checked by import-linter.

import-linter is in the ``test`` extra: this test runs it, it is never skipped. On a broken
contract the assertion message is import-linter's report: which module imports which, and
on which line.
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def test_import_contracts_are_kept():
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(filter(None, [str(ROOT), os.environ.get("PYTHONPATH")]))}
    code = "import sys; from importlinter.cli import lint_imports_command; sys.exit(lint_imports_command())"
    r = subprocess.run([sys.executable, "-c", code, "--no-cache", "--no-logo", str(ROOT / "pyproject.toml")],
                       cwd=ROOT, env=env, capture_output=True, text=True, timeout=300, check=False)
    assert "Contracts:" in r.stdout, r.stdout + r.stderr  # it ran and read both contracts
    assert r.returncode == 0, r.stdout + r.stderr
    assert "2 kept, 0 broken" in r.stdout, r.stdout


def test_the_layers_contract_covers_every_top_level_module():
    """exhaustive = true: a new top-level module or package must be placed in a layer."""
    try:
        import tomllib
    except ModuleNotFoundError:  # Python 3.10: import-linter's own TOML reader
        import tomli as tomllib

    cfg = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["importlinter"]
    layers = next(c for c in cfg["contracts"] if c["type"] == "layers")
    assert layers["exhaustive"] is True and layers["containers"] == ["dil_app"]
    named = {m.strip() for layer in layers["layers"] for m in layer.split("|")}
    pkg = ROOT / "dil_app"
    present = {p.stem for p in pkg.glob("*.py") if p.stem != "__init__"}
    present |= {p.name for p in pkg.iterdir() if (p / "__init__.py").is_file()}
    assert named == present
