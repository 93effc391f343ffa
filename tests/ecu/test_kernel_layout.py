"""The ECU kernel's index layouts and their generated module, dil_app/ecu/kernel_indices.py."""

from __future__ import annotations

import re
from pathlib import Path

from dil_app.ecu import kernel_indices
from dil_app.ecu import kernel_layout as KL
from dil_app.ecu.ecu import SIGNAL_UNITS, SIGNALS

ROOT = Path(__file__).resolve().parents[2]
ECU = ROOT / "dil_app" / "ecu"


def test_every_slot_has_one_line_with_unit_and_meaning():
    text = KL.GENERATOR.indices.read_text()
    n = 0
    for layout in KL.LAYOUTS:
        for name, i in layout.index.items():
            const = f"{layout.prefix}_{name}"
            assert layout.units[name] and layout.meanings[name], const
            assert getattr(kernel_indices, const) == i
            lines = re.findall(rf"^{const} = {i} +# \[([^\]]*)\] (\S.*)$", text, re.MULTILINE)
            assert len(lines) == 1, const
            unit, meaning = lines[0]
            assert unit and meaning, const
            n += 1
        assert getattr(kernel_indices, f"{layout.prefix}_SIZE") == layout.size
    assert n > 150


def test_kernel_layout_reexports_plain_ints_without_globals():
    """The kernel reads them as K.<NAME> (numba folds module-level ints): imported by name."""
    for layout in KL.LAYOUTS:
        for const, i in layout.constants().items():
            value = getattr(KL, const)
            assert type(value) is int and value == i, const
    source = (ECU / "kernel_layout.py").read_text()
    assert "globals()" not in source
    assert "import *" not in source


def test_blocks_name_their_slots():
    names = KL.CONST.names()
    assert names[KL.K_TW_PITCH + KL.TW_ENGINE] == "TW_PITCH_ENGINE"
    assert names[KL.K_CAN_SCALE + KL.CAN_STIFFNESS] == "CAN_SCALE_STIFFNESS"
    assert names[KL.K_CH_NOISE + KL.CH_THROTTLE] == "CH_NOISE_THROTTLE"
    assert KL.STATE.names()[KL.F_CAN_LAST_CNT + KL.MB_FEEDBACK] == "CAN_LAST_CNT_FEEDBACK"
    assert KL.STATE.names()[KL.F_IMU_VAL + KL.AX_YAW] == "IMU_VAL_YAW"
    assert KL.STATE.names()[KL.F_NOISE + 1] == "NOISE[1]"  # no corner names on the ECU's blocks


def test_signal_units_are_the_ecus():
    assert KL.SIGNAL_NAMES == SIGNALS
    for name in SIGNALS:
        assert KL.SIGNAL.units[name.upper()] == SIGNAL_UNITS[name], name
