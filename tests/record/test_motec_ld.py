"""MoTeC i2 ``.ld`` export (issue 17): read back by a reader of its own, written from the published layout.

No ``.ld`` reader installs from PyPI (``pip download ldparser``: no such distribution), so the
reader below is the test's own: the struct formats of the reverse-engineered layout as
gotzl/ldparser publishes them (https://github.com/gotzl/ldparser, ``ldparser.py`` at commit
776d393: ``ldHead``, ``ldEvent``, ``ldVenue``, ``ldVehicle``, ``ldChan`` and its data types and
conversion), unpacked whole, with nothing taken from :mod:`dil_app.record.motec_ld` (which
writes by field offsets). A file both agree on is laid out as that layout says.
"""

from __future__ import annotations

import dataclasses
import struct
from pathlib import Path

import numpy as np
import pytest

from dil_app.cli import main
from dil_app.record.motec_ld import ld_bytes, write_ld
from dil_app.record.recording import RecordingError, read_lap

GOLDEN = Path(__file__).resolve().parents[1] / "data" / "golden_step.mf4"  # SVC, ECU in the loop, 1.5 s

# --- the published layout (ldparser.py), as format strings --------------------------------------
HEAD = ("<I4xII20xI24xHHHI8sHHI4x16s16x16s16x64s64s64x64s64x1024xI66x64s126x")
HEAD_KEYS = ("marker", "meta_ptr", "data_ptr", "event_ptr", "u1", "u2", "u3", "serial", "device", "version",
             "u4", "n_channels", "date", "time", "driver", "vehicle", "venue", "pro", "short_comment")
EVENT = "<64s64s1024sH"  # name, session, comment, venue pointer
VENUE = "<64s1034xH"  # name, vehicle pointer
VEHICLE = "<64s128xI32s32s"  # id, weight, type, comment
CHAN = "<IIIIHHHHhhhh32s8s12s40x"
CHAN_KEYS = ("prev", "next", "data_ptr", "n", "counter", "type_a", "type_b", "freq", "shift", "mul", "scale",
             "dec", "name", "short_name", "unit")


def _text(b: bytes) -> str:
    return b.decode("ascii").rstrip("\0").strip()


def _unpack(fmt: str, raw: bytes, at: int, keys=None):
    vals = struct.unpack_from(fmt, raw, at)
    vals = tuple(_text(v) if isinstance(v, bytes) else v for v in vals)
    return dict(zip(keys, vals, strict=True)) if keys else vals


def read_ld(path: Path) -> dict:
    """Header, event, venue, vehicle and channels (with decoded samples) of an ``.ld`` file."""
    raw = path.read_bytes()
    head = _unpack(HEAD, raw, 0, HEAD_KEYS)
    event = dict(zip(("name", "session", "comment", "venue_ptr"), _unpack(EVENT, raw, head["event_ptr"]),
                     strict=True))
    venue = dict(zip(("name", "vehicle_ptr"), _unpack(VENUE, raw, event["venue_ptr"]), strict=True))
    vehicle = dict(zip(("id", "weight", "type", "comment"), _unpack(VEHICLE, raw, venue["vehicle_ptr"]),
                       strict=True))
    chans, at, prev = [], head["meta_ptr"], 0
    while at:
        c = _unpack(CHAN, raw, at, CHAN_KEYS)
        assert c["prev"] == prev, f"{c['name']}: previous pointer {c['prev']}, expected {prev}"
        kind = {7: "f"}.get(c["type_a"], "i" if c["type_a"] in (0, 3, 5) else None)
        dtype = np.dtype(f"<{kind}{c['type_b']}")
        end = c["data_ptr"] + c["n"] * dtype.itemsize
        assert end <= len(raw), f"{c['name']}: data runs past the end of the file"
        words = np.frombuffer(raw, dtype, c["n"], c["data_ptr"])
        c["dtype"] = dtype
        c["end"] = end
        c["values"] = (words / c["scale"] * 10.0 ** -c["dec"] + c["shift"]) * c["mul"]
        c["words"] = words
        chans.append(c)
        prev, at = at, c["next"]
    return {"head": head, "event": event, "venue": venue, "vehicle": vehicle, "channels": chans,
            "size": len(raw)}


# --- the tests -----------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def lap():
    return read_lap(GOLDEN)


def _expected(lap) -> dict[str, tuple[str, int, np.ndarray]]:
    """name -> (unit, frequency, samples at 64 bits) as the lap holds them (the golden lap's ECU ticks
    fall on its 100 Hz grid, its vehicle rows are the model rate's)."""
    exp = {n: (lap.units[n], 1000, v) for n, v in lap.channels.items() if n != "time"}
    exp.update({f"ecu_{n}": (lap.units[f"ecu_{n}"], 100, v) for n, v in lap.ecu.items() if n != "ecu_time"})
    return exp


def test_every_channel_and_header_field_reads_back_with_an_independent_reader(lap, tmp_path):
    out = write_ld(lap, tmp_path / "lap.ld")
    ld = read_ld(out)
    exp = _expected(lap)
    got = {c["name"]: c for c in ld["channels"]}
    assert len(ld["channels"]) == ld["head"]["n_channels"] == len(exp) == 114  # 85 outputs, 10 inputs, 19 ECU signals
    assert list(got) == list(exp)  # the CSV export's names and order (output columns, inputs, ecu_*)
    for name, (unit, freq, want) in exp.items():
        c = got[name]
        assert (c["unit"], c["freq"], c["dtype"]) == (unit, freq, np.dtype("<f4")), name
        assert len(c["values"]) == len(want), name
        np.testing.assert_array_equal(c["words"], want.astype(np.float32), err_msg=name)
        np.testing.assert_allclose(c["values"], want, rtol=2 ** -24, atol=1e-30, err_msg=name)
    shorts = [c["short_name"] for c in ld["channels"]]
    assert len(set(shorts)) == len(shorts) and max(map(len, shorts)) <= 7
    assert got["axle_torque_f"]["short_name"] != got["axle_torque_r"]["short_name"]
    # the blocks: pointers, and the data packed after the channel blocks without gaps or overlaps
    h = ld["head"]
    assert (h["marker"], h["device"], h["pro"]) == (0x40, "ADL", 0xC81A4)
    assert h["data_ptr"] == ld["channels"][0]["data_ptr"] == h["meta_ptr"] + 124 * len(exp)
    for a, b in zip(ld["channels"], ld["channels"][1:], strict=False):
        assert b["data_ptr"] == a["end"]
    assert ld["channels"][-1]["end"] == ld["size"] == out.stat().st_size
    # the header's text, from the lap's metadata
    m = lap.meta
    assert (h["driver"], h["vehicle"], h["venue"]) == (m["driver"], m["vehicle"]["name"], m["maneuver"])
    assert (h["date"], h["time"]) == ("17/12/2026", "23:03:14")  # created_utc 2026-12-17T23:03:14+00:00
    assert h["short_comment"] == "lap 1 1.500 s valid"
    ev = ld["event"]
    assert (ev["name"], ev["session"]) == ("dil-app maneuver", "lap 1")
    assert "ECU svc, estimator net" in ev["comment"] and "model time 0.001 s" in ev["comment"]
    assert ld["venue"]["name"] == m["maneuver"]
    assert ld["vehicle"] == {"id": m["vehicle"]["name"], "weight": 0, "type": "fs_racecar",
                             "comment": "sha256 " + m["vehicle"]["sha256"][:16]}


def test_the_rate_sets_the_vehicle_channels_and_the_ecu_keeps_its_ticks(lap, tmp_path):
    ld = read_ld(write_ld(lap, tmp_path / "lap100.ld", rate_hz=100))
    got = {c["name"]: c for c in ld["channels"]}
    assert got["speed"]["freq"] == 100 and len(got["speed"]["values"]) == 150
    np.testing.assert_array_equal(got["speed"]["words"], lap.channels["speed"][::10].astype(np.float32))
    np.testing.assert_array_equal(got["ecu_cmd_shaped"]["words"], lap.ecu["cmd_shaped"].astype(np.float32))
    # a lap starting between two ECU ticks: each ECU sample is the latest tick at or before it
    cut = dataclasses.replace(lap, t=lap.t[15:], channels={k: v[15:] for k, v in lap.channels.items()})
    got = {c["name"]: c for c in read_ld(write_ld(cut, tmp_path / "cut.ld"))["channels"]}
    assert cut.t[0] == pytest.approx(0.016) and got["ecu_yaw_ref"]["freq"] == 100
    # log times 0.016 + k/100 s hold the ticks at 0.01 (k + 1) s
    np.testing.assert_array_equal(got["ecu_yaw_ref"]["words"], lap.ecu["yaw_ref"][1:150].astype(np.float32))
    np.testing.assert_array_equal(got["x"]["words"], lap.channels["x"][15:].astype(np.float32))
    # an ECU that started after the lap's first row: its first tick is held back to the log's start
    late = dataclasses.replace(lap, ecu_t=lap.ecu_t[3:], ecu={k: v[3:] for k, v in lap.ecu.items()})
    got = {c["name"]: c for c in read_ld(write_ld(late, tmp_path / "late.ld"))["channels"]}
    w = got["ecu_cmd_raw"]["words"]
    assert len(w) == 150 and np.all(w[:3] == np.float32(lap.ecu["cmd_raw"][3]))
    np.testing.assert_array_equal(w[3:], lap.ecu["cmd_raw"][3:].astype(np.float32))


def test_text_that_does_not_fit_is_made_ascii_and_cut_and_empty_names_are_filled(lap, tmp_path):
    meta = {**lap.meta, "driver": "Jürgen  Müller\tat 25 °C", "maneuver": "", "course": None,
            "vehicle": {**lap.meta["vehicle"], "name": "V" * 100}}
    ld = read_ld(write_ld(dataclasses.replace(lap, meta=meta), tmp_path / "t.ld"))
    h = ld["head"]
    assert h["driver"] == "Juergen Mueller at 25 degC"
    assert h["vehicle"] == "V" * 63 and ld["vehicle"]["id"] == "V" * 63  # 64-byte fields, NUL-terminated
    assert h["venue"] == ld["venue"]["name"] == "Unknown"  # i2 shows no data with an empty venue


def test_a_channel_that_does_not_fit_is_one_line_and_nothing_is_written(lap, tmp_path):
    units = {**lap.units, "speed": "metres per second"}
    out = tmp_path / "bad.ld"
    with pytest.raises(RecordingError) as e:
        write_ld(dataclasses.replace(lap, units=units), out)
    assert "channel speed: its unit 'metres per second' does not fit MoTeC's 11-character" in str(e.value)
    assert "\n" not in str(e.value) and not out.exists() and not list(tmp_path.iterdir())
    with pytest.raises(RecordingError, match="too few to give MoTeC a frequency"):
        ld_bytes(dataclasses.replace(lap, t=lap.t[:1], channels={k: v[:1] for k, v in lap.channels.items()}))


def _refused(capsys, argv: list[str], *words: str) -> None:
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("dil: error: ") and "Traceback" not in err, err
    for w in words:
        assert w in err, err


def test_dil_export_ld_beside_the_csv_and_its_refusals(lap, tmp_path, capsys):
    ld, csv = tmp_path / "lap.ld", tmp_path / "lap.csv"
    assert main(["export", str(GOLDEN), "--ld", str(ld), "--csv", str(csv), "--rate", "100"]) == 0
    out = capsys.readouterr().out
    assert f"-> {csv} at 100 Hz" in out and f"-> {ld} (MoTeC .ld" in out
    got = read_ld(ld)
    assert {c["freq"] for c in got["channels"]} == {100} and csv.read_text().startswith('"Format","MoTeC CSV')
    first = ld.read_bytes()
    _refused(capsys, ["export", str(GOLDEN)], "give --csv OUT, --ld OUT.ld or both")
    _refused(capsys, ["export", str(GOLDEN), "--ld", str(ld)], f"--ld {ld}: exists; add --force")
    _refused(capsys, ["export", str(GOLDEN), "--ld", str(GOLDEN), "--force"], "is an input of this command")
    other = tmp_path / "new.ld"
    _refused(capsys, ["export", str(GOLDEN), "--ld", str(other), "--csv", str(other)], "is also another output")
    _refused(capsys, ["export", str(GOLDEN), "--ld", str(other), "--csv", str(tmp_path / "c.csv"), "--rate", "12.5"],
             "--rate: a MoTeC .ld channel's frequency is a whole number of Hz")
    assert not other.exists() and not (tmp_path / "c.csv").exists()  # refused before anything is written
    not_a_lap = tmp_path / "x.mf4"
    not_a_lap.write_text("hello")
    _refused(capsys, ["export", str(not_a_lap), "--ld", str(other)], f"{not_a_lap}: not an MDF4 file")
    (tmp_path / "file").write_text("")
    _refused(capsys, ["export", str(GOLDEN), "--ld", str(tmp_path / "file" / "x.ld")], "cannot write")
    assert ld.read_bytes() == first and not other.exists()
    assert main(["export", str(GOLDEN), "--ld", str(ld), "--force"]) == 0
    assert {c["freq"] for c in read_ld(ld)["channels"]} == {1000, 100}
