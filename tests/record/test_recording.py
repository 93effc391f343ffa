"""Recordings: MDF4 round trip, metadata, crash journal and a killed writer, CSV export, bad files."""

from __future__ import annotations

import json
import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from dil_app.config.ecu_calibration import load_ecu
from dil_app.config.vehicle_file import load_vehicle
from dil_app.ecu.ecu import SIGNALS, EcuConfig, ecu_columns
from dil_app.record import channels as CH
from dil_app.record.recorder import Recorder, can_log_path, run_metadata
from dil_app.record.recording import (
    RecordingError,
    export_csv,
    read_lap,
    read_laps,
    read_session,
    recover_folder,
    write_lap_mdf,
)
from dil_app.vehicle import layout as L
from dil_app.vehicle.coupling_source import coupling_inputs
from recording_helpers import holds

HERE = Path(__file__).resolve().parents[1]  # tests/


def drive_rows(car, ecu, seconds: float, seed: int = 0):
    """A few seconds of scripted driving with the ECU in the loop, as the recorder would get it:
    (list of (outputs, inputs) blocks of 10 steps, list of ECU rows, initial state)."""
    rng = np.random.default_rng(seed)
    S = car.initial_state(gear=1, x=1.0, y=2.0, yaw=0.3)
    S0 = S.copy()
    ecu.reset()
    U = car.inputs(10, mu=0.8)
    block = car.run(S, U[:1], 1)
    blocks = [(block.copy(), U[:1].copy())]
    ecu_rows = []
    steps = (np.arange(10) + 1) * car.dt
    for k in range(int(seconds * 100)):
        U[:, L.U_THROTTLE] = 0.7
        U[:, L.U_GEAR] = 1 if k < 150 else 2
        U[:, L.U_STEER] = 0.8 * math.sin(k / 40) + 0.01 * rng.standard_normal()
        U[:, L.U_MU:L.U_MU + 4] = 0.8
        t = float(block[-1, L.O_TIME])
        U[:, L.U_CC_CMD] = coupling_inputs(ecu, t, block, t + steps)
        block = car.run(S, U, 1)
        blocks.append((block.copy(), U.copy()))
        ecu_rows.append(ecu.signal_row())
    return blocks, ecu_rows, S0


def record(folder, car, course, ecu, laps: int, seconds: float):
    meta = run_metadata(car=car, course=course, coupling=ecu, driver="autopilot", kind="session",
                        extra={"note": "test"})
    rec = Recorder(folder, meta)
    truth = []
    for n in range(1, laps + 1):
        blocks, erows, S0 = drive_rows(car, ecu, seconds, seed=n)
        rec.begin_lap(n, initial_state=S0)
        for o, u in blocks:
            rec.add(o, u)
        for r in erows:
            rec.add_ecu(r)
        summary = {"number": n, "time": 10.0 + n, "penalty": 2.0, "valid": n % 2 == 1, "finished": True,
                   "sectors": (3.0, 4.0 + n), "cones": 1, "reason": "finished"}
        rec.end_lap(summary)
        truth.append((np.vstack([b[0] for b in blocks]), np.vstack([b[1] for b in blocks]),
                      np.vstack(erows), summary, S0))
    rec.close()
    return rec, meta, truth


@pytest.fixture(scope="module")
def recorded(tmp_path_factory, car, course):
    folder = tmp_path_factory.mktemp("run")
    ecu = load_ecu(car, EcuConfig(controller="ytdc", seed=7))
    rec, meta, truth = record(folder, car, course, ecu, laps=2, seconds=3.0)
    return folder, rec, meta, truth


def test_round_trip_channels_units_metadata(recorded):
    folder, rec, meta, truth = recorded
    assert [p.name for p in rec.paths] == ["lap_01.mf4", "lap_02.mf4"]
    assert not list(folder.glob("*.partial")) and not list(folder.glob("*.tmp"))
    for path, (O, U, E, summary, S0) in zip(rec.paths, truth, strict=True):
        lap = read_lap(path, course="autocross_2007")
        assert lap.meta["format"] == "dil-lap/2"
        # what replay needs, bit for bit: the model-rate time and every input row (float64)
        assert np.array_equal(lap.inputs(), U)
        assert np.array_equal(lap.t, O[:, L.O_TIME])
        assert np.array_equal(lap.ecu_t, E[:, 0])
        # the outputs (float32, some at 100/200 Hz) and ECU signals (float32) exactly as the file keeps them
        assert np.array_equal(lap.outputs(), lap.as_recorded(O))
        assert np.array_equal(lap.ecu_rows(), lap.ecu_as_recorded(E))
        # and the full rows' fingerprint: the lap's own rows reproduce it, one changed bit does not
        assert lap.reproduced_by(O, U, E)
        O2 = O.copy()
        O2[-1, L.O_BETA] = np.nextafter(O2[-1, L.O_BETA], 1.0)
        assert not lap.reproduced_by(O2, U) and not lap.reproduced_by(O, U, E + np.eye(*E.shape) * 1e-9)
        # float32 holds every output: within float32's resolution at the stored samples, x and y
        # (offsets from the lap's first position) to 0.1 mm
        for name, st in lap.stored.items():
            if name in lap.channels:
                i = [c for c, _u in L.output_columns()].index(name)
                truth = O[st.index, i]
                np.testing.assert_allclose(lap.channels[name][st.index], truth, rtol=1.2e-7,
                                           atol=1e-4 if name in ("x", "y") else 1e-30, err_msg=name)
        assert lap.rate_hz("speed") == pytest.approx(100.0) and lap.rate_hz("fx_fl") == pytest.approx(200.0)
        assert lap.rate_hz("u_steer") == pytest.approx(1000.0)
        ts, vs = lap.samples("speed")
        assert np.array_equal(ts, O[::10, L.O_TIME][:len(ts)] if len(O) % 10 == 1 else ts)
        np.testing.assert_allclose(vs, O[lap.stored["speed"].index, L.O_SPEED], rtol=1.2e-7)
        assert set(lap.ecu) == set(SIGNALS)
        names = [n for n, _u in L.output_columns()] + [f"u_{n.lower()}" for n in L.INPUTS.names()]
        assert list(lap.channels) == names
        assert "u_mu_rr" in lap.channels and "mz_fl" in lap.channels
        for name, unit in L.output_columns():
            assert lap.units[name] == unit, name
        assert lap.units["u_steer"] == "rad" and lap.units["u_cc_cmd"] == "MBengt"
        for name, unit in ecu_columns():
            assert lap.units[CH.ecu_mdf_name(name)] == unit
        # metadata: the run's, then the lap's summary
        for k, v in meta.items():
            assert lap.meta[k] == v, k
        for k in ("number", "time", "penalty", "valid", "finished", "cones", "reason"):
            assert lap.meta[k] == summary[k], k
        assert lap.meta["sectors"] == list(summary["sectors"])
        assert lap.summary["initial_state"] == [float(x) for x in S0]
        assert lap.meta["t_start"] == O[0, L.O_TIME] and lap.meta["t_end"] == O[-1, L.O_TIME]
    assert meta["coupling"]["controller"] == "ytdc" and meta["seed"] == 7
    assert meta["vehicle"]["sha256"] == load_vehicle("fs_racecar").sha256
    assert meta["course"]["id"] == "autocross_2007" and len(meta["course"]["sha256"]) == 64
    assert meta["coupling"]["calibration_files"]["controllers"]["sha256"]
    assert meta["note"] == "test" and meta["driver"] == "autopilot" and meta["kind"] == "session"


def test_mdf_carries_comments_header_and_session_file(recorded):
    from asammdf import MDF

    folder, rec, meta, truth = recorded
    mdf = MDF(rec.paths[0])
    try:
        beta = mdf.get("beta")
        assert "slip" in beta.comment and beta.unit == "rad"
        assert "yaw" in mdf.get("ecu_yaw_acc").comment and mdf.get("ecu_yaw_acc").unit == "rad/s^2"
        assert "ytdc" in mdf.header.comment and "autocross" in mdf.header.comment
    finally:
        mdf.close()
    s = read_session(folder)
    assert s["meta"] == meta
    assert [(e["number"], e["file"], e["valid"]) for e in s["laps"]] == [(1, "lap_01.mf4", True),
                                                                        (2, "lap_02.mf4", False)]
    assert s["laps"][0]["time"] == 11.0


def test_mdf_layout_rates_precision_constants_and_duplicates(recorded):
    """dil-lap/2 as an MDF4 tool sees it: inputs float64 at 1 kHz, outputs float32 at their rates,
    a never-changing channel only in the metadata, a duplicate stored once."""
    from asammdf import MDF

    folder, rec, meta, truth = recorded
    O, U, E, _summary, _S0 = truth[0]
    mdf = MDF(rec.paths[0])
    try:
        names = set(mdf.channels_db)
        groups = {g.channel_group.acq_name: g for g in mdf.groups}
        assert set(groups) == {"vehicle", "vehicle_200Hz", "vehicle_100Hz", "ecu"}
        steer, speed, fx = mdf.get("u_steer"), mdf.get("speed"), mdf.get("fx_fl")
        assert steer.samples.dtype == np.float64 and len(steer.timestamps) == len(O)
        assert speed.samples.dtype == np.float32 and np.array_equal(speed.timestamps, O[::10, L.O_TIME])
        assert fx.samples.dtype == np.float32 and np.array_equal(fx.timestamps, O[::5, L.O_TIME])
        x = mdf.get("x")  # offsets from the lap's first position
        assert x.samples[0] == 0.0 and x.samples.dtype == np.float32
        assert mdf.get("ecu_yaw_ref").samples.dtype == np.float32
    finally:
        mdf.close()
    storage = read_lap(rec.paths[0]).meta["storage"]
    assert storage["origin"] == [O[0, L.O_X], O[0, L.O_Y]]
    # u_mu_* (0.8 all lap) are metadata, exactly; throttle echoes u_throttle bit for bit: one channel
    assert {"u_mu_fl", "mu_road_rr"} <= set(storage["constants"]) and not {"u_mu_fl", "mu_road_rr"} & names
    assert storage["constants"]["u_mu_fl"] == 0.8
    assert storage["same_as"]["throttle"] == "u_throttle" and "throttle" not in names
    assert np.array_equal(O[:, L.O_THROTTLE], U[:, L.U_THROTTLE])


def test_a_70_s_lap_is_at_most_3_mb(tmp_path):
    """The issue's bound: a 70 s lap driven hard (steering, throttle, brake, gears, YTDC) in at most 3 MB."""
    from dil_app.bench_recording import driven_rows

    rows, ecu, meta = driven_rows(70.0)
    path = write_lap_mdf(tmp_path / "lap_01.mf4", meta, {"number": 1}, rows, ecu)
    assert path.stat().st_size <= 3_000_000
    lap = read_lap(path)
    assert lap.reproduced_by(rows[:, :L.O_SIZE], rows[:, L.O_SIZE:], ecu)


def test_memory_bounded_and_flush_cadence(tmp_path, car, course):
    meta = run_metadata(car=car, course=course, driver="autopilot", kind="session")
    rec = Recorder(tmp_path, meta)
    cap = rec._buf.shape
    S = car.initial_state(gear=1)
    U = car.inputs(10)
    U[:, L.U_THROTTLE] = 0.5
    rec.begin_lap(1, initial_state=S)
    rows = []
    for _ in range(250):  # 2.5 s
        o = car.run(S, U, 1)
        rows.append(o)
        rec.add(o, U)
    assert rec._buf.shape == cap  # one second of rows, however long the lap
    assert rec.flushed_rows == 2000  # handed to the OS every simulated second
    partial = read_lap(tmp_path / "lap_01.partial")
    assert np.array_equal(partial.outputs(), np.vstack(rows)[:2000])
    assert partial.meta["valid"] is False and partial.meta["reason"].startswith("aborted")
    paths = rec.close()  # a lap in progress is kept, marked aborted
    lap = read_lap(paths[0])
    assert len(lap.t) == 2500 and lap.meta["reason"] == "aborted" and lap.meta["valid"] is False
    assert rec.close() == paths  # idempotent


WRITER = r"""
import sys, time, math
sys.path[:0] = [{here!r}, {tests!r}]
import numpy as np
from test_recording import drive_rows
from dil_app.config.vehicle_file import load_vehicle
from dil_app.config.ecu_calibration import load_ecu
from dil_app.ecu.ecu import EcuConfig
from dil_app.record.recorder import Recorder, run_metadata
from dil_app.config.course_file import load_course
from dil_app.vehicle.pack import Car
car = Car.from_vehicle(load_vehicle("fs_racecar"))
course = load_course("autocross_2007")
ecu = load_ecu(car, EcuConfig(controller="ytdc", seed=7))
meta = run_metadata(car=car, course=course, coupling=ecu, driver="autopilot", kind="session")
rec = Recorder({folder!r}, meta)
for n in (1, 2, 3):
    blocks, erows, S0 = drive_rows(car, ecu, 2.5 if n < 3 else 3.5, seed=n)
    rec.begin_lap(n, initial_state=S0)
    for k, (o, u) in enumerate(blocks):
        rec.add(o, u)
        if k:
            rec.add_ecu(erows[k - 1])
    if n < 3:
        rec.end_lap({{"number": n, "time": 60.0 + n, "valid": True, "finished": True, "reason": "finished"}})
print("READY", rec.flushed_rows, flush=True)
time.sleep(600)
"""


def test_killed_writer_keeps_completed_laps_and_recovers_partial(tmp_path, car):
    folder = tmp_path / "run"
    code = WRITER.format(here=str(Path(__file__).resolve().parent), tests=str(HERE), folder=str(folder))
    env = {**os.environ, "PYTHONPATH": str(HERE.parent)}
    proc = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True, env=env, cwd=str(HERE.parent))
    try:
        line = proc.stdout.readline()
        assert line.startswith("READY"), proc.stderr.read()
        flushed = int(line.split()[1])
    finally:
        proc.send_signal(signal.SIGKILL)
        proc.wait(timeout=30)
    assert proc.returncode == -signal.SIGKILL
    ecu = load_ecu(car, EcuConfig(controller="ytdc", seed=7))
    expect = {n: drive_rows(car, ecu, 2.5 if n < 3 else 3.5, seed=n) for n in (1, 2, 3)}
    # completed laps: readable and intact
    laps, skipped = read_laps([folder])
    assert skipped == [] and [lap.meta["number"] for lap in laps] == [1, 2]
    for lap in laps:
        blocks, erows, _ = expect[lap.meta["number"]]
        assert holds(lap, np.vstack([b[0] for b in blocks]))
        assert np.array_equal(lap.ecu_rows(), lap.ecu_as_recorded(np.vstack(erows)))
        assert lap.meta["valid"] is True
    assert [e["number"] for e in read_session(folder)["laps"]] == [1, 2]
    # the lap being written: up to its last flushed block
    assert 3000 <= flushed < 3010  # three simulated seconds handed to the OS, the last half second not yet
    blocks, erows, _ = expect[3]
    full = np.vstack([b[0] for b in blocks])
    part = read_lap(folder / "lap_03.partial")
    assert np.array_equal(part.outputs(), full[:flushed])
    assert np.array_equal(part.ecu_rows(), np.vstack(erows)[:len(part.ecu_t)])
    assert len(part.ecu_t) >= 290
    done = recover_folder(folder)
    assert [p.name for p, _ in done] == ["lap_03.mf4"]
    lap3 = read_lap(folder / "lap_03.mf4")
    assert holds(lap3, full[:flushed])
    assert lap3.meta["valid"] is False and "aborted" in lap3.meta["reason"]
    assert not list(folder.glob("*.partial"))
    assert [e["number"] for e in read_session(folder)["laps"]] == [1, 2, 3]


def test_lap_finished_but_not_converted_is_recovered_whole(tmp_path, car, course):
    """Killed between the journal's END record and the MDF4 rename: the lap comes back complete."""
    ecu = load_ecu(car, EcuConfig(controller="ytdc"))
    rec = Recorder(tmp_path, run_metadata(car=car, course=course, coupling=ecu, driver="autopilot",
                                          kind="session"))
    blocks, erows, S0 = drive_rows(car, ecu, 1.5)
    rec.begin_lap(4, initial_state=S0)
    for o, u in blocks:
        rec.add(o, u)
    for r in erows:
        rec.add_ecu(r)
    rec._flush()
    rec._journal.write_summary({"number": 4, "time": 61.5, "valid": True, "finished": True,
                                "reason": "finished"})
    rec._journal.close()
    (tmp_path / "lap_04.mf4.tmp").write_bytes(b"MDF     half a file")  # the conversion that was cut short
    done = recover_folder(tmp_path)
    lap = read_lap(done[0][0])
    assert lap.meta["valid"] is True and lap.meta["time"] == 61.5
    assert holds(lap, np.vstack([b[0] for b in blocks]))


def test_truncated_journal_reads_up_to_last_complete_block(tmp_path, car, course):
    rec = Recorder(tmp_path, run_metadata(car=car, course=course, driver="autopilot", kind="session"))
    S = car.initial_state(gear=1)
    U = car.inputs(10)
    rec.begin_lap(1, initial_state=S)
    rows = []
    for _ in range(300):
        o = car.run(S, U, 1)
        rows.append(o)
        rec.add(o, U)
    rec._journal.flush()
    p = tmp_path / "lap_01.partial"
    data = p.read_bytes()
    p.write_bytes(data[:-5000])  # the last block half written
    lap = read_lap(p)
    assert holds(lap, np.vstack(rows)[:2000])
    assert "cut short" in lap.meta["reason"]


def test_bad_files_one_line(tmp_path, recorded):
    folder, rec, meta, truth = recorded
    good = rec.paths[0]
    cases = {}
    (tmp_path / "text.mf4").write_text("not a recording\n")
    cases["text.mf4"] = "not an MDF4 file"
    data = good.read_bytes()
    (tmp_path / "cut.mf4").write_bytes(data[: len(data) // 2])
    cases["cut.mf4"] = "truncated"
    from asammdf import MDF, Signal

    foreign = MDF(version="4.10")
    foreign.append([Signal(np.arange(5.0), np.arange(5.0) / 10, name="rpm")])
    foreign.save(tmp_path / "foreign.mf4", overwrite=True)
    foreign.close()
    cases["foreign.mf4"] = "not a dil-app recording"
    # a dil-app file with channels missing: written from the same metadata without two of them
    missing = MDF(version="4.10")
    missing.append([Signal(truth[0][0][:, L.O_SPEED], truth[0][0][:, L.O_TIME], name="speed")])
    missing.attach(json.dumps({**meta, "format": "dil-lap/1", "rows": len(truth[0][0])}).encode(),
                   file_name="dil_meta.json")
    missing.save(tmp_path / "missing.mf4", overwrite=True)
    missing.close()
    cases["missing.mf4"] = "missing channels x, y"
    (tmp_path / "junk.partial").write_bytes(b"garbage")
    cases["junk.partial"] = "not a dil-app lap journal"
    for name, problem in cases.items():
        with pytest.raises(RecordingError) as e:
            read_lap(tmp_path / name)
        msg = str(e.value)
        assert msg.startswith(str(tmp_path / name)) and problem in msg and "\n" not in msg, msg
    with pytest.raises(RecordingError, match="recorded on course 'autocross_2007', not 'skidpad'"):
        read_lap(good, course="skidpad")
    laps, skipped = read_laps([good, tmp_path / "cut.mf4", tmp_path / "foreign.mf4"])
    assert len(laps) == 1 and [p.name for p, _ in skipped] == ["cut.mf4", "foreign.mf4"]
    # the CLI: one line on stderr, exit 2, no traceback
    for name in ("cut.mf4", "foreign.mf4"):
        r = subprocess.run([sys.executable, "-m", "dil_app.cli", "info", str(tmp_path / name)],
                           capture_output=True, text=True, cwd=str(HERE.parent))
        assert r.returncode == 2 and r.stderr.count("\n") == 1 and "Traceback" not in r.stderr, r.stderr


def _motec(path: Path):
    lines = path.read_text().splitlines()
    k = next(i for i, s in enumerate(lines) if s.startswith('"time"'))
    head = dict(tuple(x.strip('"') for x in s.split(",", 1)) for s in lines[:k] if s)
    names = [x.strip('"') for x in lines[k].split(",")]
    units = [x.strip('"') for x in lines[k + 1].split(",")]
    data = np.loadtxt(path, delimiter=",", skiprows=k + 4, ndmin=2)
    return head, names, units, data


def test_export_csv_motec_and_plain(tmp_path, recorded):
    folder, rec, meta, truth = recorded
    lap = read_lap(rec.paths[0])
    head, names, units, data = _motec(export_csv(lap, tmp_path / "lap.csv", rate_hz=100))
    assert head["Format"] == "MoTeC CSV File" and head["Vehicle"] == meta["vehicle"]["name"]
    assert head["Sample Rate"] == "100.000"
    assert names[:2] == ["time", "x"] and "u_steer" in names and "ecu_cmd_shaped" in names
    assert units[names.index("speed")] == "m/s" and units[names.index("ecu_cmd_shaped")] == "MBengt"
    n = len(lap.t)
    assert len(data) == int(math.floor((lap.t[-1] - lap.t[0]) * 100 + 1e-9)) + 1
    idx = np.arange(0, n, 10)[: len(data)]  # 100 Hz from 1 kHz: every tenth row
    np.testing.assert_allclose(data[:, names.index("speed")], lap.channels["speed"][idx], rtol=1e-9)
    np.testing.assert_allclose(data[:, names.index("time")], lap.t[idx], rtol=1e-9, atol=1e-12)
    # the ECU channel holds the latest tick at or before each row
    j = names.index("ecu_cmd_shaped")
    ok = ~np.isnan(data[:, j])
    tick = np.searchsorted(lap.ecu_t, data[ok, 0] + 1e-9, side="right") - 1
    np.testing.assert_allclose(data[ok, j], lap.ecu["cmd_shaped"][tick], rtol=1e-9)
    from dil_app.record.csv_writer import read_csv

    cols, plain = read_csv(export_csv(lap, tmp_path / "plain.csv", style="plain"))
    assert cols[:3] == ["time", "x", "y"] and len(plain) == n
    np.testing.assert_allclose(plain[:, cols.index("u_throttle")], lap.channels["u_throttle"], rtol=1e-9)


def test_can_log_path_and_metadata(tmp_path, car, course):
    from dil_app.config.can_file import load_can_config

    folder = tmp_path / "run"
    folder.mkdir()
    log = can_log_path(folder)
    assert log == folder / "can.blf"
    ecu = load_ecu(car, EcuConfig(controller="ytdc", can=load_can_config(log_file=str(log))))
    meta = run_metadata(car=car, course=course, coupling=ecu, driver="autopilot", kind="session")
    rec = Recorder(folder, meta)
    assert meta["can_log"] == str(log) and read_session(folder)["can_log"] == str(log)
    S = car.initial_state(gear=1)
    U = car.inputs(10)
    rec.begin_lap(1, initial_state=S)
    block = car.run(S, U[:1], 1)
    rec.add(block, U[:1])
    for _ in range(20):
        U[:, L.U_CC_CMD] = coupling_inputs(ecu, float(block[-1, L.O_TIME]), block,
                                           block[-1, L.O_TIME] + (np.arange(10) + 1) * car.dt)
        block = car.run(S, U, 1)
        rec.add(block, U)
        rec.add_ecu(ecu.signal_row())
    rec.end_lap({"number": 1, "time": math.nan, "valid": False, "finished": False, "reason": "test"})
    rec.close()
    ecu.close()
    import can

    frames = list(can.BLFReader(str(log)))
    assert len(frames) > 20  # the bus traffic of the run, beside its lap
    assert read_lap(folder / "lap_01.mf4").meta["can_log"] == str(log)


def test_background_writer_finishes_every_lap_on_close(tmp_path, car, course):
    ecu = load_ecu(car, EcuConfig(controller="ytdc"))
    rec = Recorder(tmp_path, run_metadata(car=car, course=course, coupling=ecu, driver="autopilot",
                                          kind="session"), background=True)
    expect = []
    for n in (1, 2, 3):
        blocks, erows, S0 = drive_rows(car, ecu, 1.2, seed=n)
        rec.begin_lap(n, initial_state=S0)
        for o, u in blocks:
            rec.add(o, u)
        for r in erows:
            rec.add_ecu(r)
        path = rec.end_lap({"number": n, "time": 1.0, "valid": True, "finished": True})
        assert path == tmp_path / f"lap_{n:02d}.mf4"
        expect.append(np.vstack([b[0] for b in blocks]))
    paths = rec.close()
    assert [p.name for p in paths] == ["lap_01.mf4", "lap_02.mf4", "lap_03.mf4"]
    for p, O in zip(paths, expect, strict=True):
        assert holds(read_lap(p), O)
    assert not list(tmp_path.glob("*.partial"))
    assert [e["number"] for e in read_session(tmp_path)["laps"]] == [1, 2, 3]


@pytest.mark.realtime
def test_background_conversion_runs_in_a_worker_of_ordinary_priority(tmp_path, car, course):
    """The paced loop runs SCHED_FIFO: a recorder made from it must not give its converter that policy,
    and the conversion must happen in another process (it holds the interpreter lock for ~1 s a lap)."""
    import os

    try:
        old = (os.sched_getscheduler(0), os.sched_getparam(0).sched_priority)
        os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(5))
    except (AttributeError, OSError) as e:
        pytest.skip(f"real-time scheduling not allowed here: {e}")
    try:
        rec = Recorder(tmp_path, run_metadata(car=car, course=course, driver="autopilot", kind="session"),
                       background=True)
        rec._warm.result(timeout=120)
    finally:
        os.sched_setscheduler(0, old[0], os.sched_param(old[1]))
    (pid,) = rec._procs._processes.keys()
    assert pid != os.getpid()
    assert os.sched_getscheduler(pid) == os.SCHED_OTHER
    assert os.getpriority(os.PRIO_PROCESS, pid) >= 10  # niced below the interactive work
    blocks, _erows, S0 = drive_rows(car, load_ecu(car, EcuConfig(controller="ytdc")), 0.5, seed=4)
    rec.begin_lap(1, initial_state=S0)
    for o, u in blocks:
        rec.add(o, u)
    rec.end_lap({"number": 1, "time": 0.5, "valid": True, "finished": True})
    rec.close()
    assert holds(read_lap(tmp_path / "lap_01.mf4"), np.vstack([b[0] for b in blocks]))
    assert read_lap(tmp_path / "lap_01.mf4").summary["t_end"] == pytest.approx(blocks[-1][0][-1, L.O_TIME])
    assert read_session(tmp_path)["laps"][0]["finished"] is True
    deadline = time.monotonic() + 10.0
    while time.monotonic() < deadline:  # the worker ends with the recorder
        try:
            os.kill(pid, 0)
        except ProcessLookupError:
            break
        time.sleep(0.05)
    else:
        pytest.fail("the conversion worker outlived its recorder")


def test_record_options_open_a_recorder_or_none(tmp_path, car, course):
    import argparse

    from dil_app.commands.options import add_record_options, record_folder
    from dil_app.commands.recorded_run import RecordedRun

    p = argparse.ArgumentParser()
    add_record_options(p)
    meta = run_metadata(car=car, course=course, driver="autopilot", kind="session")
    assert p.parse_args([]).record == "runs"
    assert record_folder(p.parse_args(["--no-record"]), "session", car, course) is None
    with RecordedRun(None, lambda: pytest.fail("no metadata without a recording")) as rec:
        assert rec is None
    closed = []

    class Source:
        def close(self):
            closed.append(rec.lap_open)  # the source is closed before the recorder

    folder = record_folder(p.parse_args(["--record", str(tmp_path)]), "session", car, course)
    with pytest.raises(KeyboardInterrupt), RecordedRun(folder, lambda: meta, source=Source()) as rec:
        assert rec.folder.parent == tmp_path and rec.folder.name.startswith("session_fs_racecar_autocross_2007_")
        assert read_session(rec.folder)["meta"] == meta
        S, U = car.initial_state(gear=1), car.inputs(10)
        rec.begin_lap(1, initial_state=S)
        rec.add(car.run(S, U, 1), U)
        raise KeyboardInterrupt
    assert closed == [True] and not rec.lap_open  # the lap cut short is kept, marked aborted
    assert read_session(rec.folder)["laps"][0]["reason"] == "aborted"
    with pytest.raises(RecordingError, match="cannot create the recording folder"):
        Recorder(rec.folder / "session.json" / "x", meta)  # a file where a folder should be
