"""``dil autopilot --line``: the path the autopilot drives, said in the header; a bad one is argparse's error."""

from __future__ import annotations

import re

import pytest

from dil_app.cli import main
from dil_app.commands import autopilot
from dil_app.driver import autopilot as pilot


def test_the_choices_are_the_autopilots_lines():
    assert autopilot.LINES == pilot.LINES


@pytest.mark.slow  # one lap of the 150 m EUFS course on each line
def test_a_lap_on_each_line_and_the_header_says_which(capsys):
    times = {}
    for line in ("band", "min-curvature"):
        assert main(["autopilot", "--track", "eufs_small_track", "--laps", "1", "--no-record", "--line", line]) == 0
        out = capsys.readouterr().out
        header = out.splitlines()[0]
        assert f", line {line}, " in header, header
        # the min-curvature line's own defaults are named; the band line has none
        assert ("understeer lift 15, room learned per place" in header) == (line == "min-curvature"), header
        m = re.search(r"^lap +1 +([0-9.]+) s", out, re.M)
        assert m, out
        times[line] = float(m.group(1))
    assert all(8.0 < t < 20.0 for t in times.values()), times  # a finished lap of 150 m
    assert times["band"] != times["min-curvature"]  # the line reached the driver: another path, another lap


def test_the_default_line_is_the_band():
    import argparse

    p = argparse.ArgumentParser()
    autopilot.add_arguments(p)
    assert p.parse_args([]).line == "band" == pilot.AutopilotParams().line


def test_an_unknown_line_is_argparses_one_error(capsys):
    with pytest.raises(SystemExit) as e:
        main(["autopilot", "--line", "racing", "--laps", "1", "--no-record"])
    assert e.value.code == 2
    err = capsys.readouterr().err
    assert "argument --line: invalid choice: 'racing' (choose from 'band', 'min-curvature')" in err
    assert "Traceback" not in err


def test_with_an_external_ecu_no_default_controller_is_chosen(capsys):
    """The external ECU runs its own controller: the default (YTDC) is not put on the command line
    for it (which the external ECU would refuse as a --controller); the bus is what is missing."""
    assert main(["autopilot", "--ecu", "external", "--laps", "1", "--no-record"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--ecu external needs a bus the external ECU can reach" in err[0], err
