"""The session benchmark runs and accounts for its parts (its figures are timing: not asserted)."""

from __future__ import annotations

from dil_app import bench_session as B


def test_session_bench_replays_the_same_laps_and_names_every_part():
    lines: list[str] = []
    figs = {f.name: f for f in B.run(laps=1, repeat=1, say=lines.append, course="acceleration")}
    assert set(figs) == {"physics alone", "session, fixed command", "session, fixed command, Python path",
                         "session, YTDC", "session, SVC (network)",
                         "session, YTDC, Python path", "session, SVC (network), Python path"}
    assert figs["session, fixed command, Python path"].sim_s == figs["session, fixed command"].sim_s
    # the physics replays exactly the steps the fixed-command session ran
    assert figs["physics alone"].sim_s == figs["session, fixed command"].sim_s > 3.0
    assert all(f.wall_s > 0.0 and f.us_per_ms > 0.0 for f in figs.values())
    text = "\n".join(lines)
    for part in ("physics (car.run)", "driver (autopilot)", "ECU: compiled tick (one kernel call)",
                 "ECU: path check", "ECU: sensors", "ECU: CAN link", "ECU: controller", "ECU: estimators",
                 "ECU: output shaping", "lap timer", "rest of the loop tick", "compiled ECU", "Python ECU"):
        assert part in text, part
    assert "x physics" in text and "1.00x" in text


def test_drive_runs_a_fixed_amount_of_session_on_the_compiled_path():
    """--drive (the fixed work callgrind counts over) runs its seconds through the compiled block
    loop with the ECU's compiled tick, and ends by its timeout."""
    from dil_app.runtime import fastloop

    lines: list[str] = []
    before = fastloop.BLOCKS["compiled"]
    steps = B.drive(2.0, "svc", "net", say=lines.append, course="acceleration")
    assert steps == 2001  # the first step's row, then 200 blocks of 10
    assert fastloop.BLOCKS["compiled"] - before == 200
    assert "timeout" in lines[0] and "svc" in lines[0]
