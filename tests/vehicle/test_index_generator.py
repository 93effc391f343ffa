"""The generator of the checked-in index modules, run for both layout modules."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import pytest

from dil_app.ecu import kernel_layout
from dil_app.vehicle import layout

ROOT = Path(__file__).resolve().parents[2]
GENERATORS = [pytest.param(layout.GENERATOR, id="vehicle"), pytest.param(kernel_layout.GENERATOR, id="ecu")]


@pytest.mark.parametrize("gen", GENERATORS)
def test_generated_module_is_what_the_layouts_give(gen):
    """Regenerating the index module (and the layout module's import block) gives the checked-in text."""
    assert gen.indices.read_text() == gen.render(), f"run: python -m {gen.command} --write"
    assert gen.stale() == []
    source = gen.source.read_text()
    assert gen.with_import_block(source) == source
    assert f"from {gen.indices_module} import (" in source


@pytest.mark.parametrize("gen", GENERATORS)
def test_generator_runs_from_the_command_line(gen):
    run = subprocess.run([sys.executable, "-m", gen.command, "--check"], cwd=ROOT,
                         capture_output=True, text=True, check=False)
    assert run.returncode == 0, run.stderr
    run = subprocess.run([sys.executable, "-m", gen.command], cwd=ROOT,
                         capture_output=True, text=True, check=False)
    assert run.returncode == 0, run.stderr
    assert run.stdout == gen.indices.read_text()


@pytest.mark.parametrize("gen", GENERATORS)
def test_check_reports_a_stale_module(gen, tmp_path, monkeypatch, capsys):
    """One constant off by one in a copy of the index module: --check names that file, exit 1."""
    text = gen.render()
    first = re.search(r"^(\w+) = (\d+)", text, re.M)
    stale = tmp_path / gen.indices.name
    stale.write_text(text[:first.start()] + f"{first[1]} = {int(first[2]) + 1}" + text[first.end():])
    assert stale.read_text() != text
    monkeypatch.setattr(gen, "indices", stale)
    assert gen.stale() == [str(stale)]
    assert gen.main(["--check"]) == 1
    assert str(stale) in capsys.readouterr().err


@pytest.mark.parametrize("gen", GENERATORS)
def test_a_stale_import_block_is_reported(gen, tmp_path, monkeypatch):
    """The layout module's import block missing a name: --check names the layout module."""
    source = tmp_path / gen.source.name
    source.write_text(gen.source.read_text().replace(" P_DT,", "").replace(" K_GPS_RES,", ""))
    monkeypatch.setattr(gen, "source", source)
    assert gen.stale() == [str(source)]


@pytest.mark.parametrize("gen", GENERATORS)
def test_check_current_refuses_a_stale_index(gen, monkeypatch):
    """A re-exported constant that disagrees with its layout is an ImportError naming the fix."""
    me = sys.modules[gen.command]
    name, i = next(iter(gen.exported[0].constants().items()))
    monkeypatch.setattr(me, name, i + 1)
    with pytest.raises(ImportError, match=f"{name} is {i + 1}.*python -m {gen.command} --write"):
        gen.check_current()
