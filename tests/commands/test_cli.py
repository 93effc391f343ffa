"""The ``dil`` dispatcher: every command of the table in ``dil --help``, and nothing heavy imported for it."""

from __future__ import annotations

import importlib
import subprocess
import sys
from pathlib import Path

import pytest

from dil_app.cli import COMMANDS

ROOT = Path(__file__).resolve().parents[2]
HEAVY = ("numba", "torch", "viser", "pygame")


def run(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, *args], capture_output=True, text=True, cwd=ROOT, timeout=300,
                          check=False)


def python(code: str) -> subprocess.CompletedProcess:
    return run("-c", code)


def test_help_lists_every_command_in_the_tables_order():
    r = run("-m", "dil_app.cli", "--help")
    assert r.returncode == 0, r.stderr
    listed = [line.split()[0] for line in r.stdout.splitlines() if line.startswith("    ") and line.split()
              and line.split()[0] in {c.name for c in COMMANDS}]
    assert listed == [c.name for c in COMMANDS]
    text = " ".join(r.stdout.split())
    for c in COMMANDS:
        assert " ".join(c.help.split()) in text, c.name


def test_importing_the_cli_and_its_help_import_nothing_heavy():
    r = python("import sys; import dil_app.cli; print(sorted(m for m in sys.modules if m.split('.')[0] == 'numba'))")
    assert r.returncode == 0, r.stderr
    assert r.stdout.strip() == "[]"
    r = python("import sys; from dil_app.cli import main\n"
               "try:\n    main(['--help'])\nexcept SystemExit:\n    pass\n"
               f"print(sorted({{m.split('.')[0] for m in sys.modules}} & set({HEAVY!r})),"
               " sorted(m for m in sys.modules if m.startswith('dil_app.commands.')))")
    assert r.returncode == 0, r.stderr
    assert r.stdout.splitlines()[-1] == "[] []"


def test_only_the_chosen_commands_module_is_imported():
    r = python("import sys; from dil_app.cli import main\n"
               "try:\n    main(['check', '--help'])\nexcept SystemExit:\n    pass\n"
               "print(sorted(m for m in sys.modules if m.startswith('dil_app.commands.')))")
    assert r.returncode == 0, r.stderr
    assert r.stdout.splitlines()[-1] == "['dil_app.commands.check', 'dil_app.commands.options']"


@pytest.mark.parametrize("command", COMMANDS, ids=lambda c: c.name)
def test_every_command_module_has_the_interface(command):
    module = importlib.import_module(f"dil_app.commands.{command.module}")
    assert callable(module.add_arguments) and callable(module.run)
    assert module.run.__doc__ and module.add_arguments.__doc__


def test_our_errors_are_one_line_and_their_exit_status(tmp_path):
    from dil_app.cli import main

    bad = tmp_path / "nope.yaml"
    r = run("-m", "dil_app.cli", "check", str(bad))
    assert r.returncode == 2 and r.stderr.count("\n") == 1 and r.stderr.startswith("dil: error: ")
    assert main([]) == 0  # no command: the help
    with pytest.raises(SystemExit) as e:
        main(["no-such-command"])
    assert e.value.code == 2


def test_no_module_outside_the_commands_imports_them():
    offenders = []
    for p in (ROOT / "dil_app").rglob("*.py"):
        rel = p.relative_to(ROOT / "dil_app").as_posix()
        if rel.startswith("commands/") or rel == "cli.py":
            continue
        text = p.read_text(encoding="utf-8")
        if "dil_app.cli" in text or "dil_app.commands" in text or "from dil_app import cli" in text:
            offenders.append(rel)
    assert offenders == []
