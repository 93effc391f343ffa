"""The one guarded open (config/text_file.py) and the YAML loader's caps, reader by reader."""

from __future__ import annotations

import os

import pytest

from dil_app.config import can_file, course_file, ecu_calibration, inputs_file, maneuver_file, sound_file, sweep_file
from dil_app.config import tir, vehicle_file
from dil_app.config.text_file import MAX_BYTES, read_bytes
from dil_app.config.yaml_file import MAX_ALIAS_NODES, MAX_DEPTH, parse_yaml
from dil_app.ecu.can_link import REQUIRED_MESSAGES
from dil_app.errors import ConfigError
from dil_app.schema import shown

READERS = {  # every file reader of dil_app.config
    "vehicle": vehicle_file.load_vehicle,
    "inputs": inputs_file.load_inputs,
    "course": course_file.load_course,
    "maneuver": maneuver_file.load_maneuver,
    "sweep": sweep_file.load_sweep_file,
    "tir": tir.load_tir,
    "sound": sound_file.load_sound_preset,
    "can": can_file.load_can_config,
    "dbc": can_file.load_database,
    "sensors": ecu_calibration.load_sensor_params,
    "controllers": ecu_calibration.load_controller_calibration,
    "faults": ecu_calibration.load_fault_params,
}


@pytest.mark.parametrize("name", READERS)
def test_every_reader_refuses_a_named_pipe_without_waiting(name, tmp_path):
    pipe = tmp_path / "pipe.yaml"
    os.mkfifo(pipe)
    with pytest.raises(ConfigError, match=r"pipe\.yaml: is a named pipe"):
        READERS[name](pipe)  # an open() of it would wait for a writer for ever


@pytest.mark.parametrize("name", READERS)
def test_every_reader_refuses_a_folder(name, tmp_path):
    folder = tmp_path / "x.yaml"
    folder.mkdir()
    with pytest.raises(ConfigError, match=r"x\.yaml: is a folder"):
        READERS[name](folder)


def test_size_cap(tmp_path):
    big = tmp_path / "big.yaml"
    big.write_bytes(b"#" * (MAX_BYTES + 1))
    with pytest.raises(ConfigError, match=r"big\.yaml: is 4\.0 MiB; an input file may be at most 4 MiB"):
        read_bytes(big)
    big.write_bytes(b"#" * MAX_BYTES)  # at the cap: read
    assert len(read_bytes(big)) == MAX_BYTES


def test_utf8_byte_order_mark_is_read(tmp_path):
    p = tmp_path / "bom.yaml"
    p.write_bytes(b"\xef\xbb\xbfduration: 1.0\n")
    assert inputs_file.load_inputs(p).duration == 1.0


def test_nesting_at_the_cap_is_read_and_beyond_refused():
    assert parse_yaml("[" * MAX_DEPTH + "]" * MAX_DEPTH, "f.yaml") is not None
    with pytest.raises(ConfigError, match=rf"^f\.yaml: refused: line 1, column {MAX_DEPTH + 1}: nested deeper"):
        parse_yaml("[" * (MAX_DEPTH + 1) + "]" * (MAX_DEPTH + 1), "f.yaml")


def test_aliases_reuse_sections_up_to_the_cap():
    text = "a: &a {x: 1, y: [1, 2]}\nb: *a\nc: *a\n"
    doc = parse_yaml(text, "f.yaml")
    assert doc["b"] == doc["c"] == {"x": 1, "y": [1, 2]}
    # one alias of a list of n items adds n + 1 nodes: at the cap it is read, one more is refused
    n = MAX_ALIAS_NODES - 1
    ok = "a: &a [" + ", ".join(["1"] * n) + "]\nb: *a\n"
    assert len(parse_yaml(ok, "f.yaml")["b"]) == n
    with pytest.raises(ConfigError, match="alias bomb"):
        parse_yaml(ok + "c: *a\n", "f.yaml")


def test_shown_is_short_and_bounded_whatever_the_value():
    # 10^9 strings once expanded, as an alias bomb's: repr() would build a ~7 GB string;
    # reprlib stops after a few items and levels
    huge = [[["lol"] * 1000] * 1000] * 1000
    s = shown(huge)
    assert len(s) <= 60 and s.startswith("[[[") and "..." in s
    long = shown("x" * 10_000)
    assert len(long) <= 60 and "..." in long
    assert shown(207.0) == "207.0"


def test_a_line_break_in_a_key_stays_on_one_line(tmp_path):
    p = tmp_path / "v.yaml"
    p.write_text(f"base: {vehicle_file.DEFAULT_VEHICLE}\n\"a\\nb\": 1\n")
    with pytest.raises(ConfigError) as e:
        vehicle_file.load_vehicle(p)
    assert "\n" not in str(e.value) and "a\\nb: unknown field" in str(e.value)


def test_every_shipped_file_is_within_its_ranges():
    """The plausible ranges refuse nonsense, never a file we ship."""
    root = vehicle_file.VEHICLES_DIR.parent
    for p in sorted(vehicle_file.VEHICLES_DIR.glob("*.yaml")):
        assert vehicle_file.load_vehicle(p).params.body.mass > 0
    for name in course_file.shipped_courses():
        course_file.load_course(name)
    for p in maneuver_file.maneuver_files():
        maneuver_file.load_maneuver(p)
    for p in sorted((root / "tracks" / "inputs").glob("*.yaml")):
        inputs_file.load_inputs(p)
    for p in sorted((root / "tracks" / "sweeps").glob("*.yaml")):
        sweep_file.load_sweep_file(p)
    for name in sound_file.shipped_presets():
        sound_file.load_sound_preset(name)
    ecu_calibration.load_sensor_params()
    ecu_calibration.load_estimator_calibration()
    ecu_calibration.load_controller_calibration()
    ecu_calibration.load_fault_params()
    can_file.load_can_config()
    assert set(REQUIRED_MESSAGES) <= {m.name for m in can_file.load_database().messages}
