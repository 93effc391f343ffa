"""``dil recover``: reading past a damaged journal block, verifying before the journal goes, never overwriting."""

from __future__ import annotations

import struct
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from dil_app.record import recording as R
from dil_app.record.journal import MAGIC, TAG_VEH, read_journal
from dil_app.record.recorder import Recorder, run_metadata
from dil_app.record.recording import read_lap, read_session, recover_folder
from dil_app.vehicle import layout as L
from recording_helpers import same_rows

ROOT = Path(__file__).resolve().parents[2]
REC = struct.Struct("<4sIII")  # the journal's record header: tag, rows, cols, crc32(payload)


def _journal(folder: Path, car, course, blocks: int = 500) -> tuple[Path, np.ndarray]:
    """A journal of ``blocks`` 10-step blocks (one VEH record per simulated second), as a crash leaves it."""
    rec = Recorder(folder, run_metadata(car=car, course=course, driver="autopilot", kind="session"))
    S = car.initial_state(gear=1)
    U = car.inputs(10)
    U[:, L.U_THROTTLE] = 0.5
    rec.begin_lap(1, initial_state=S.copy())
    rows = []
    for _ in range(blocks):
        o = car.run(S, U, 1)
        rows.append(np.hstack([o, U]))
        rec.add(o, U)
    rec._journal.flush()  # noqa: SLF001 - the bytes a killed process leaves behind
    return folder / "lap_01.partial", np.vstack(rows)


def _records(data: bytes) -> list[tuple[int, bytes, int]]:
    """(offset, tag, rows) of each record after the header."""
    (n,) = struct.unpack_from("<I", data, len(MAGIC))
    pos = len(MAGIC) + 4 + n + 4
    out = []
    while pos + REC.size <= len(data):
        tag, rows, cols, _crc = REC.unpack_from(data, pos)
        out.append((pos, tag, rows))
        pos += REC.size + (rows if tag == b"END " else rows * cols * 8)
    return out


@pytest.fixture
def damaged(tmp_path, car, course):
    """A journal of 5 VEH records whose third record's payload has one flipped byte."""
    path, rows = _journal(tmp_path, car, course)
    data = bytearray(path.read_bytes())
    veh = [(pos, r) for pos, tag, r in _records(bytes(data)) if tag == TAG_VEH]
    assert len(veh) == 5 and all(r == 1000 for _p, r in veh)
    pos = veh[2][0]
    data[pos + REC.size + 4000] ^= 0xFF
    path.write_bytes(bytes(data))
    return path, rows


def test_a_damaged_block_in_the_middle_is_read_past(damaged):
    path, rows = damaged
    c = read_journal(path)
    assert c.skipped_blocks == 1 and c.skipped_rows == 1000 and not c.whole
    assert np.array_equal(c.veh, np.vstack([rows[:2000], rows[3000:]]))  # the records after it too
    assert "1 damaged block skipped (~1000 rows)" in c.problem


def test_recover_keeps_the_journal_when_a_block_was_skipped(damaged):
    path, rows = damaged
    folder = path.parent
    done = recover_folder(folder)
    assert [p.name for p, _ in done] == ["lap_01.mf4"]
    line = done[0][1]
    assert line.startswith("4000 rows, aborted lap") and "1 damaged block skipped (~1000 rows)" in line
    assert "journal kept as lap_01.partial.bad" in line and "\n" not in line
    lap = read_lap(folder / "lap_01.mf4")
    assert same_rows(lap, np.vstack([rows[:2000], rows[3000:]]))
    assert lap.meta["valid"] is False and "damaged block" in lap.meta["reason"]
    assert (folder / "lap_01.partial.bad").read_bytes()[:8] == MAGIC  # the journal, untouched, renamed
    assert not (folder / "lap_01.partial").exists() and not list(folder.glob("*.tmp"))
    assert [e["file"] for e in read_session(folder)["laps"]] == ["lap_01.mf4"]
    assert recover_folder(folder) == []  # the kept journal is not converted again


def test_a_cut_short_last_block_is_recovered_and_its_journal_kept(tmp_path, car, course):
    path, rows = _journal(tmp_path, car, course, blocks=300)
    data = path.read_bytes()
    path.write_bytes(data[:-5000])  # the last record half written
    done = recover_folder(tmp_path)
    lap = read_lap(tmp_path / "lap_01.mf4")
    assert same_rows(lap, rows[:2000])
    assert "cut short" in done[0][1] and "journal kept as lap_01.partial.bad" in done[0][1]
    assert (tmp_path / "lap_01.partial.bad").read_bytes() == data[:-5000]


def test_a_whole_journal_is_removed_once_its_lap_is_verified(tmp_path, car, course):
    path, rows = _journal(tmp_path, car, course, blocks=200)
    done = recover_folder(tmp_path)
    assert done == [(tmp_path / "lap_01.mf4", "2000 rows, aborted lap up to t = 2.000 s")]
    assert not path.exists() and not list(tmp_path.glob("*.bad"))
    assert same_rows(read_lap(done[0][0]), rows)


def test_the_journal_survives_when_the_recovered_lap_does_not_verify(tmp_path, car, course, monkeypatch):
    path, _rows = _journal(tmp_path, car, course, blocks=200)
    before = path.read_bytes()
    write = R.write_lap_mdf

    def short(p, meta, summary, veh, ecu, compression=R.COMPRESSION):  # a conversion that loses rows
        return write(p, meta, summary, veh[:-10], ecu, compression)

    monkeypatch.setattr(R, "write_lap_mdf", short)
    done = recover_folder(tmp_path)
    assert done == [(path, "left as is: the recovered lap did not verify (1990 of 2000 rows read back)")]
    assert path.read_bytes() == before
    assert not (tmp_path / "lap_01.mf4").exists() and not list(tmp_path.glob("*.tmp"))


def test_an_existing_lap_file_is_never_overwritten(tmp_path, car, course):
    path, _rows = _journal(tmp_path, car, course, blocks=200)
    (tmp_path / "lap_01.mf4").write_bytes(b"someone else's lap")
    done = recover_folder(tmp_path)
    assert done[0][0] == path and "lap_01.mf4 exists and holds other data" in done[0][1]
    assert (tmp_path / "lap_01.mf4").read_bytes() == b"someone else's lap" and path.exists()
    r = subprocess.run([sys.executable, "-m", "dil_app.cli", "recover", str(tmp_path)], capture_output=True,
                       text=True, cwd=str(ROOT))
    assert r.returncode == 1 and "left as is" in r.stdout and r.stderr == ""
    # converted before the crash: the same data, so the journal is redundant and goes
    (tmp_path / "lap_01.mf4").unlink()
    first = recover_folder(tmp_path)[0][0]
    twin = _journal(tmp_path / "again", car, course, blocks=200)[0]
    (tmp_path / "again" / "lap_01.mf4").write_bytes(first.read_bytes())
    done = recover_folder(tmp_path / "again")
    assert done[0][1] == "2000 rows, already converted: journal removed" and not twin.exists()


def test_a_damaged_record_header_is_read_past_by_its_next_tag(tmp_path, car, course):
    path, rows = _journal(tmp_path, car, course)
    data = bytearray(path.read_bytes())
    veh = [pos for pos, tag, _r in _records(bytes(data)) if tag == TAG_VEH]
    data[veh[1]:veh[1] + 4] = b"\x00\x01\x02\x03"  # the tag of the second record
    data[veh[3] + 4:veh[3] + 8] = struct.pack("<I", 999_999)  # a row count running past the end
    path.write_bytes(bytes(data))
    c = read_journal(path)
    assert c.skipped_blocks == 2 and c.skipped_rows == 2000
    assert np.array_equal(c.veh, np.vstack([rows[:1000], rows[2000:3000], rows[4000:]]))
