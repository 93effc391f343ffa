"""dil study: the plan, the thesis's numbers, and the report of a small study (every plot it lists exists)."""

from __future__ import annotations

import json
import math
import re

import pytest

from dil_app.analysis import study as S
from dil_app.analysis import thesis_results as TR
from dil_app.cli import main


def test_full_plan_is_the_thesis_study():
    jobs = S.StudyPlan().jobs()
    man = [j for j in jobs if j.kind == "maneuver"]
    ses = {j.config: j.laps for j in jobs if j.kind == "session"}
    assert len(man) == 3 * 2 * 7  # three maneuvers, both sides, seven configurations
    assert {j.maneuver for j in man} == {f"{m}_{s}" for m in S.MANEUVERS for s in S.SIDES}
    # each session as long as the thesis's (table B.2): SVC 52, YTDC 52, passive 55, RWD 53
    assert ses == {"rwd": 53, "passive": 55, "ytdc": 52, "svc-net": 52, "svc-oracle": 52}
    assert jobs[0].kind == "session"  # longest first
    assert {j.laps for j in S.quick_plan(5).jobs() if j.kind == "session"} == {5}


def test_sessions_are_reported_in_table_5_1s_order():
    """The thesis lists passive, RWD, YTDC, SVC (table 5.1); our table and plots follow it."""
    thesis = list(TR.TABLE_5_1)
    ours = [TR.thesis_key(c) for c in S.SESSION_CONFIGS]
    assert [k for k in dict.fromkeys(ours) if k in thesis] == thesis
    res = S.StudyResult(S.StudyPlan(maneuver_configs=()), {}, {
        c: S.SessionRun(S.Job("session", c, laps=1), [{"number": 1, "time": 66.0 + i, "penalty": 0.0,
                        "total": 66.0 + i, "valid": True, "finished": True}], None, None, 1.0)
        for i, c in enumerate(reversed(S.SESSION_CONFIGS))}, 1.0, 1)
    _h, rows = S.table_5_1(res)
    assert [r[0] for r in rows] == [S.CONFIGS[c].label for c in S.SESSION_CONFIGS]


def test_table_5_1_agrees_with_table_b2():
    """The transcription checks itself: table 5.1's best lap is table B.2's minimum, on its lap."""
    for key, best in TR.TABLE_5_1.items():
        laps = TR.TABLE_B2[key]
        assert min(laps) == pytest.approx(best.time, abs=1e-9)
        assert laps.index(min(laps)) + 1 == best.laps
        assert laps[0] == TR.FIRST_LAP


def test_differences_are_stated_plainly():
    p = TR.published_for("step_steer", "ytdc")
    peak = next(x for x in p if x.quantity == "peak_beta")
    assert peak.value == 0.12 and "p. 77" in peak.source
    assert S.difference(peak, 0.06) == "0.06 rad lower (-50 %)"
    assert S.difference(peak, math.nan).startswith("no figure")
    rwd = TR.published_for("corner_exit", "rwd")[0]
    assert S.difference(rwd, "lost control").startswith("agrees")
    assert S.difference(rwd, "completed").startswith("differs")
    svc = next(x for x in TR.published_for("lane_change", "svc-net") if x.quantity == "peak_cpl_command")
    assert S.difference(svc, 80.0, "at most").startswith("within")
    assert S.difference(svc, 640.0, "at most") == "exceeds the bound by 540 MBengt"


def test_progress_estimates_time_left_from_work_done():
    jobs = [S.Job("session", "rwd", laps=4), S.Job("maneuver", "rwd", "step_steer_left")]
    lines: list[str] = []
    prog = S.Progress(jobs, lines.append)
    prog.lap(jobs[0], 1, 70.0)
    assert "1/4 laps" in lines[-1] and "left" in lines[-1]
    assert prog.done_cost == pytest.approx(S.COST_LAP)  # RWD: no ECU
    assert S.Job("session", "svc-net", laps=2).cost == pytest.approx(2 * S.COST_LAP_ECU)


def test_bad_options_are_one_line(capsys):
    assert main(["study", "--configs", "ytdc,warp-drive", "--out", "/nonexistent/x"]) == 2
    err = capsys.readouterr().err
    assert "unknown configuration 'warp-drive'" in err and "Traceback" not in err
    assert main(["study", "--sides", "up"]) == 2
    assert main(["study", "--workers", "0"]) == 2


@pytest.mark.slow
def test_small_study_report_contains_every_plot_it_lists(tmp_path, capsys):
    out = tmp_path / "study"
    rc = main(["study", "--quick", "--maneuvers", "step_steer", "--configs", "ytdc,svc-net", "--laps", "2",
               "--workers", "2", "--png", "--out", str(out)])
    text = capsys.readouterr().out
    assert rc == 0, text
    page = (out / "index.html").read_text()
    listed = sorted(set(re.findall(r'<a href="([^"]+\.png)"', page)))
    on_disk = sorted(p.name for p in out.glob("*.png"))
    assert listed == on_disk  # every PNG it links exists, and it links every PNG it wrote (--png)
    data = json.loads(re.search(r'id="dil-report-data">(.*?)</script>', page, re.S).group(1))
    titles = [c["title"] for c in data["charts"]]  # the same figures, interactive
    for number in ("5.8", "5.9", "5.10", "5.13"):
        (chart,) = [c for c in data["charts"] if c["title"].startswith(f"Figure {number}:")]
        assert chart["sync"] == "step_steer_left"  # one cursor for the step steer's figures
        assert all(sum(v is not None for v in s["values"]) > 100 for s in chart["series"])
    assert any(t.startswith("Figure 5.15:") for t in titles) and any("lap-time progression" in t for t in titles)
    for name in on_disk:
        assert (out / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
        assert (out / name).stat().st_size > 5000  # a drawn figure, not an empty canvas
    # figures 5.8-5.10 and 5.13 of the step steer, 5.15 from the SVC-network session, the progression
    for fig in ("fig_5_8_left", "fig_5_9_left", "fig_5_10_left", "fig_5_13_left", "fig_5_15",
                "lap_progression", "best_laps_delta"):
        assert f"{fig}.png" in listed
    assert not any(n.startswith(("fig_5_1_", "fig_5_3_")) for n in listed)  # maneuvers not run: not drawn
    # the thesis's numbers beside ours, the difference, and the tables printed to the terminal
    assert "65.955" in page and "65.810" in page and "0.12 rad" in page and "12.8 m/s^2" in page
    assert "table 5.1 equivalent" in text and "Lap-time progression" in text and "left |" in text
    assert re.search(r"Yaw Target & Damping Control\s+65\.955\s+48\s+7\d\.\d{3}\s+[12]\s", text)
    assert "study wall time" in text
    # the report rebuilds from the saved results without running anything
    again = tmp_path / "again"
    assert main(["study", "--from-results", str(out / "results.pkl"), "--out", str(again)]) == 0
    assert list(again.glob("*.png")) == []  # no --png: the interactive page alone
    assert json.loads(re.search(r'id="dil-report-data">(.*?)</script>', (again / "index.html").read_text(),
                                re.S).group(1))["charts"] == data["charts"]
    assert main(["study", "--from-results", str(out / "results.pkl"), "--out", str(again)]) == 2  # a report there
    assert "index.html exists; add --force" in capsys.readouterr().err
    assert main(["study", "--from-results", str(out / "index.html"), "--out", str(again), "--force"]) == 2
    assert "not a study results file" in capsys.readouterr().err  # refused for what it is


def test_repeated_sessions_nudge_the_autopilot_and_table_the_spread(capsys):
    """--repeat N: each session config N times, run k with the learning rate x (1 + 1e-3 k) (an
    override given on the command line is nudged, not replaced); the noise table shows each run's
    best lap, the mean and the spread."""
    plan = S.StudyPlan(maneuvers=(), session_configs=("rwd", "ytdc"), laps=2, repeats=3,
                       overrides=(("autopilot.learn_rate", 0.2, ()),))
    jobs = [j for j in plan.jobs() if j.kind == "session"]
    assert len(jobs) == 6 and {j.repeat for j in jobs} == {0, 1, 2}
    rate = {(j.config, j.repeat): dict(j.overrides)["autopilot.learn_rate"] for j in jobs}
    assert rate[("rwd", 0)] == 0.2 and rate[("rwd", 2)] == pytest.approx(0.2 * 1.002)
    assert "repeat 2" in next(j for j in jobs if j.repeat == 2).name
    with pytest.raises(S.DilError, match="--repeat"):
        S.StudyPlan(repeats=0).validate()

    def run(config, k, best):
        laps = [{"number": i + 1, "time": t, "penalty": 0.0, "total": t, "valid": True, "finished": True}
                for i, t in enumerate((70.0, best))]
        return S.SessionRun(S.Job("session", config, laps=2, repeat=k), laps, None, None, 1.0)

    res = S.StudyResult(plan, {}, {"rwd": run("rwd", 0, 66.0), "ytdc": run("ytdc", 0, 66.4)}, 1.0, 1,
                        repeats={"rwd": [run("rwd", 1, 66.2), run("rwd", 2, 65.9)],
                                 "ytdc": [run("ytdc", 1, 66.3), run("ytdc", 2, 66.5)]})
    h, rows = S.noise_table(res)
    assert h[1:4] == ["run 1 [s]", "run 2 [s]", "run 3 [s]"] and h[-2] == "spread [s]"
    rwd = rows[0]
    assert rwd[0] == S.CONFIGS["rwd"].label and rwd[1:4] == ["66.000", "66.200", "65.900"]
    assert rwd[4] == "66.033" and rwd[5] == "0.300" and rwd[6] == "2, 2, 2"
    assert "noise floor" in S.format_tables(res)
    assert main(["validate", "--repeat", "2"]) == 2
    assert "add --sessions" in capsys.readouterr().err


@pytest.mark.slow
def test_repeats_reach_the_study_result():
    plan = S.StudyPlan(maneuvers=(), session_configs=("rwd",), laps=1, repeats=2)
    res = S.run_study(plan, workers=1, say=None)
    assert set(res.sessions) == {"rwd"} and len(res.repeats["rwd"]) == 1
    assert res.repeats["rwd"][0].job.repeat == 1 and res.sessions["rwd"].job.repeat == 0
    _h, rows = S.noise_table(res)
    assert len(rows) == 1 and rows[0][1] != "no valid lap"
