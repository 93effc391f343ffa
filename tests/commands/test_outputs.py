"""No command overwrites an input, a recording or a shipped file; an existing output needs --force (issue 15)."""

from __future__ import annotations

import hashlib
import os
from pathlib import Path

import pytest

from dil_app.cli import main
from dil_app.commands.outputs import OutputError, check_output, check_output_folder, shipped_roots
from dil_app.config.course_file import TRACKS_DIR
from dil_app.config.sound_file import SOUNDS_DIR
from dil_app.config.vehicle_file import VEHICLES_DIR

ROOT = Path(__file__).resolve().parents[2]
NET = VEHICLES_DIR / "fs_racecar_slip_net.npz"
DATA = VEHICLES_DIR / "training" / "fs_racecar_slip_data.npz"
GOLDEN_LAP = ROOT / "tests" / "data" / "golden_step.mf4"  # the seeded recording (tests/data/README.md)


def _sha(p: Path) -> str:
    return hashlib.sha256(p.read_bytes()).hexdigest()


def _refused(capsys, argv: list[str], *words: str) -> str:
    """``dil argv`` stops with exit status 2 and one line on stderr holding ``words``."""
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("dil: error: ") and "Traceback" not in err, err
    for w in words:
        assert w in err, err
    return err


# ----------------------------------------------------------------------------- the guard


def test_an_input_is_refused_however_it_is_spelled(tmp_path):
    lap = tmp_path / "run" / "lap.csv"
    lap.parent.mkdir()
    lap.write_text("x\n")
    os.symlink(lap, tmp_path / "link.csv")
    os.link(lap, tmp_path / "hard.csv")
    for spelling in (lap, tmp_path / "run" / ".." / "run" / "lap.csv", tmp_path / "link.csv", tmp_path / "hard.csv"):
        with pytest.raises(OutputError, match="is an input of this command"):
            check_output(spelling, inputs=(lap,), force=True, what="--csv")
    with pytest.raises(OutputError, match="is also another output"):
        check_output(tmp_path / "new.png", others=(tmp_path / "new.png",), force=True)
    assert check_output(tmp_path / "new.csv", inputs=(lap, None, "fs_racecar")) == tmp_path / "new.csv"


def test_recordings_are_never_overwritten_even_with_force(tmp_path):
    run = tmp_path / "run"
    run.mkdir()
    for name in ("lap_01.mf4", "lap_02.partial", "lap_02.partial.bad", "can.blf", "session.json", "laps.csv"):
        (run / name).write_text("recorded")
        with pytest.raises(OutputError, match="nothing recorded is overwritten"):
            check_output(run / name, force=True)
    assert check_output(run / "new.csv") == run / "new.csv"  # a new file beside them is not a recording


def test_shipped_folders_are_refused_new_file_or_not(tmp_path):
    import dil_app

    assert set(shipped_roots()) == {VEHICLES_DIR.resolve(), TRACKS_DIR.resolve(), SOUNDS_DIR.resolve(),
                                    Path(dil_app.__file__).resolve().parent}
    for p in (NET, VEHICLES_DIR / "new.csv", TRACKS_DIR / "sweeps" / "results" / "x.csv", SOUNDS_DIR / "x.yaml",
              ROOT / "dil_app" / "adapters" / "presets" / "mine.yaml"):
        with pytest.raises(OutputError, match="shipped"):
            check_output(p, force=True)
    os.symlink(VEHICLES_DIR, tmp_path / "v")
    with pytest.raises(OutputError, match="shipped vehicles/"):
        check_output(tmp_path / "v" / "fs_racecar.yaml", force=True)
    with pytest.raises(OutputError, match="exists; add --force"):  # --ship allows the folder, not the overwrite
        check_output(NET, ship=True)
    assert check_output(VEHICLES_DIR / "new_net.npz", ship=True) == VEHICLES_DIR / "new_net.npz"
    with pytest.raises(OutputError, match="shipped"):
        check_output_folder(TRACKS_DIR / "report", files=("index.html",), force=True)


def test_an_existing_output_needs_force_unless_resumed(tmp_path):
    f = tmp_path / "out.csv"
    f.write_text("old")
    with pytest.raises(OutputError) as e:
        check_output(f, what="--csv")
    assert str(e.value) == f"--csv {f}: exists; add --force to replace it"
    assert check_output(f, force=True) == f and check_output(f, resume=True) == f
    with pytest.raises(OutputError, match="is a folder"):
        check_output(tmp_path, force=True)
    (tmp_path / "rep").mkdir()
    (tmp_path / "rep" / "index.html").write_text("old report")
    with pytest.raises(OutputError) as e:
        check_output_folder(tmp_path / "rep", files=("index.html", "results.pkl"))
    assert str(e.value) == f"--out {tmp_path / 'rep'}: index.html exists; add --force to replace it"
    assert check_output_folder(tmp_path / "rep", files=("index.html",), force=True) == tmp_path / "rep"
    with pytest.raises(OutputError, match="is an input"):
        check_output_folder(tmp_path / "rep", files=("index.html",), inputs=(tmp_path / "rep",), force=True)
    with pytest.raises(OutputError, match="is a file, not a folder"):
        check_output_folder(f, files=("index.html",), force=True)


# ----------------------------------------------------------------------------- the commands


@pytest.fixture
def lap(tmp_path):
    """A run folder: a copy of the golden seeded recording as lap_01.mf4 beside its session.json."""
    run = tmp_path / "run"
    run.mkdir()
    (run / "lap_01.mf4").write_bytes(GOLDEN_LAP.read_bytes())
    (run / "session.json").write_text('{"format": "dil-session/1", "laps": [{"number": 1, "file": "lap_01.mf4"}]}')
    return run / "lap_01.mf4"


def test_export_never_overwrites_the_lap_or_its_session(lap, capsys):
    before = {p.name: _sha(p) for p in lap.parent.iterdir()}
    _refused(capsys, ["export", str(lap), "--csv", str(lap)], "is an input of this command")
    _refused(capsys, ["export", str(lap), "--csv", str(lap), "--force"], "is an input of this command")
    _refused(capsys, ["export", str(lap), "--csv", str(lap.parent / "session.json"), "--force"],
             "is a run's session file")
    assert {p.name: _sha(p) for p in lap.parent.iterdir()} == before
    out = lap.parent.parent / "lap.csv"
    assert main(["export", str(lap), "--csv", str(out), "--rate", "10"]) == 0
    first = out.read_text()
    out.write_text("mine")
    _refused(capsys, ["export", str(lap), "--csv", str(out)], "exists; add --force")
    assert out.read_text() == "mine"
    assert main(["export", str(lap), "--csv", str(out), "--rate", "10", "--force"]) == 0
    assert out.read_text() == first


def test_train_writes_a_new_network_by_default_and_ships_only_when_told(tmp_path, capsys, monkeypatch):
    from dil_app.commands.train import net_paths

    pytest.importorskip("torch")  # dil train says it needs torch before anything else
    monkeypatch.chdir(tmp_path)
    data, out = net_paths(None, None)
    assert Path(data).resolve() == DATA.resolve() and out == str(Path("runs") / "training" / NET.name)
    assert Path(net_paths(None, None, ship=True)[1]).resolve() == NET.resolve()
    sha = _sha(NET)
    _refused(capsys, ["train", "--out", str(NET)], "shipped vehicles/")
    _refused(capsys, ["train", "--out", str(NET), "--force"], "shipped vehicles/")
    _refused(capsys, ["train", "--ship"], "exists; add --force")
    _refused(capsys, ["train", "--ship", "--out", "x.npz"], "--ship or --out")
    _refused(capsys, ["train", "--data", str(DATA), "--out", str(DATA), "--force"], "is an input")
    _refused(capsys, ["train", "--out", "n.npz", "--plot", "n.npz"], "--plot n.npz: is also another output")
    assert _sha(NET) == sha


def test_train_data_never_replaces_the_shipped_data(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    sha = _sha(DATA)
    _refused(capsys, ["train-data", "--out", str(DATA)], "shipped vehicles/")
    _refused(capsys, ["train-data", "--ship"], "exists; add --force")
    laps = tmp_path / "lap.csv"
    laps.write_text("x\n")
    _refused(capsys, ["train-data", "--laps", str(laps), "--out", str(laps), "--force"], "is an input")
    Path("runs/training").mkdir(parents=True)
    Path("runs/training/fs_racecar_slip_data.npz").write_bytes(b"earlier data")
    _refused(capsys, ["train-data"], "runs/training/fs_racecar_slip_data.npz: exists; add --force")
    assert _sha(DATA) == sha


def test_sim_maneuver_and_latency_outputs(tmp_path, capsys):
    inputs = ROOT / "tracks" / "inputs" / "demo.yaml"
    mine = tmp_path / "inputs.yaml"
    mine.write_bytes(inputs.read_bytes())
    _refused(capsys, ["sim", "--inputs", str(mine), "--out", str(mine), "--force", "--no-record"], "is an input")
    out = tmp_path / "sim.csv"
    out.write_text("earlier run")
    _refused(capsys, ["sim", "--out", str(out), "--no-record"], "exists; add --force")
    _refused(capsys, ["sim", "--out", str(VEHICLES_DIR / "fs_racecar.yaml"), "--force", "--no-record"], "is an input")
    _refused(capsys, ["maneuver", "step_steer_left", "--out", str(out), "--no-record"], "exists; add --force")
    _refused(capsys, ["maneuver", "step_steer_left", "--record", str(VEHICLES_DIR)], "--record", "shipped")
    blf = tmp_path / "old.blf"
    blf.write_bytes(b"an earlier CAN log")
    _refused(capsys, ["maneuver", "step_steer_left", "--no-record", "--controller", "ytdc", "--can-log", str(blf),
                      "--force"], "--can-log", "is a CAN log")
    _refused(capsys, ["latency", "--duration", "0.01", "--json", str(out)], "--json", "exists")
    assert out.read_text() == "earlier run" and blf.read_bytes() == b"an earlier CAN log"


def test_report_folders_need_force_to_replace_a_report(tmp_path, lap, capsys):
    rep = tmp_path / "rep"
    rep.mkdir()
    (rep / "index.html").write_text("earlier report")
    (rep / "scorecard.json").write_text("{}")
    (rep / "results.pkl").write_text("earlier results")
    _refused(capsys, ["compare", str(lap), "--out", str(rep)], "index.html exists; add --force")
    _refused(capsys, ["compare", str(lap.parent), "--out", str(lap.parent), "--force"], "is an input")
    _refused(capsys, ["study", "--out", str(rep)], "index.html exists")
    _refused(capsys, ["validate", "--out", str(rep)], "scorecard.json exists")
    _refused(capsys, ["evaluate-estimator", "--out", str(VEHICLES_DIR / "plots")], "shipped vehicles/")
    (rep / "corner_exit_left.png").write_text("earlier plot")
    _refused(capsys, ["evaluate-estimator", "--out", str(rep)], "corner_exit_left.png exists")
    assert (rep / "index.html").read_text() == "earlier report"


def test_sweep_resumes_its_own_table_but_never_writes_its_inputs(tmp_path, capsys):
    sweep = tmp_path / "s.yaml"
    sweep.write_bytes((TRACKS_DIR / "sweeps" / "mass_sensitivity.yaml").read_bytes())
    _refused(capsys, ["sweep", str(sweep), "--out", str(sweep)], "is an input")
    _refused(capsys, ["sweep", "mass_sensitivity", "--out", str(TRACKS_DIR / "sweeps" / "results" / "x.csv")],
             "shipped tracks/")
    png = tmp_path / "mine.png"
    png.write_text("a plot of mine")
    _refused(capsys, ["sweep", str(sweep), "--out", str(tmp_path / "t.csv"), "--plot", str(png)],
             "--plot", "exists; add --force")
    # an existing table of the same sweep is resumed, not refused: its default plot is redrawn with it
    table = tmp_path / "t.csv"
    table.write_text("resumed")
    (tmp_path / "t.png").write_text("the table's plot")
    assert check_output(table, inputs=(sweep,), resume=True) == table
    assert check_output(tmp_path / "t.png", others=(table,), resume=True) == tmp_path / "t.png"


def test_calibrate_refuses_an_existing_preset_before_the_walk_through(tmp_path, capsys):
    mine = tmp_path / "wheel.yaml"
    mine.write_text("name: mine\n")
    _refused(capsys, ["calibrate", "--out", str(mine)], "exists; add --force")
    _refused(capsys, ["calibrate", "--out", str(ROOT / "dil_app" / "adapters" / "presets" / "g25.yaml"), "--force"],
             "shipped dil_app/")
    assert mine.read_text() == "name: mine\n"
