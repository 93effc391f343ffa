"""The index layouts and their generated module, dil_app/vehicle/indices.py."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from dil_app.vehicle import tire_params as tir
from dil_app.vehicle import indices
from dil_app.vehicle import layout as L

ROOT = Path(__file__).resolve().parents[2]
VEHICLE = ROOT / "dil_app" / "vehicle"


def test_every_slot_has_one_line_with_unit_and_meaning():
    text = L.GENERATOR.indices.read_text()
    for layout in L.LAYOUTS:
        for name, i in layout.index.items():
            const = f"{layout.prefix}_{name}"
            assert getattr(indices, const) == i
            lines = re.findall(rf"^{const} = {i} +# \[([^\]]*)\] (\S.*)$", text, re.MULTILINE)
            assert len(lines) == 1, const
            unit, meaning = lines[0]
            assert unit and meaning, const
        assert getattr(indices, f"{layout.prefix}_SIZE") == layout.size


def test_layout_module_reexports_the_model_constants():
    """Code reads the P_, S_, O_, U_ (and the model's internal) constants as L.<NAME>: plain ints."""
    for layout in L.EXPORTED:
        for const, i in layout.constants().items():
            value = getattr(L, const)
            assert type(value) is int and value == i, const
    assert not hasattr(L, "I_PKY1")  # the tire's come from indices (tire.py, model.py)
    assert "globals()" not in (VEHICLE / "layout.py").read_text()


def test_tire_indices_follow_the_tir_field_order():
    for k, name in enumerate(tir.TIR_FIELDS):
        assert getattr(indices, f"I_{name}") == k
    assert indices.I_SIZE == len(tir.TIR_FIELDS)
    assert not hasattr(tir, "I_PKY1")  # one home for the index constants: indices.py


def test_names_and_units_of_the_outputs():
    names = L.OUTPUTS.names()
    assert names[L.O_SPEED] == "SPEED" and names[L.O_FZ + 3] == "FZ_RR" and names[L.O_T_BRAKE] == "T_BRAKE_FL"
    cols = dict(L.output_columns())
    assert cols["speed"] == "m/s" and cols["mz_fl"] == "N m" and cols["p_brake_f"] == "MPa"
    assert cols["cpl_stiffness"] == "MBengt" and len(cols) == L.O_SIZE
    assert L.STATE.names()[L.S_UX + 1] == "UX_FR" and L.PARAMS.names()[L.P_I + 8] == "I[8]"


def test_a_slot_named_twice_is_refused():
    with pytest.raises(ValueError, match="twice"):
        L.Layout("X", "test", [("A", "-", "a"), ("A*4", "-", "a again")])


@pytest.mark.parametrize("source", ["model.py", "tire.py"])
def test_no_bare_offsets_into_the_scratch_or_star_imports(source):
    text = (VEHICLE / source).read_text()
    assert "import *" not in text
    assert not re.search(r"\bWk\[\s*\d", text), "scratch offsets are W_ constants"
    assert not re.search(r"\bcf\[i, *\d", text), "per-corner columns are CF_ constants"
