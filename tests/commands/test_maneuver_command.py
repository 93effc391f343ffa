"""``dil maneuver``'s coupling when none is named: the car's default, the same as ``dil autopilot`` and ``dil drive``."""

from __future__ import annotations

import argparse

from dil_app.cli import main


def _run(capsys, *argv: str) -> list[str]:
    assert main(["maneuver", "step_steer_left", "--no-record", *argv]) == 0
    return capsys.readouterr().out.splitlines()


def _figures(lines: list[str]) -> list[str]:
    """The figures, without the first line (which says what drives the coupling and why)."""
    return [x for x in lines[1:] if not x.startswith("maneuver ")]


def test_the_haldex_car_runs_the_shipped_controller_by_default_and_says_so(capsys):
    default = _run(capsys)
    assert default[0] == ("maneuver step_steer_left: ECU controller ytdc (slip estimator oracle) "
                          "(the default: the shipped controller, as dil drive)"), default[0]
    named = _run(capsys, "--controller", "ytdc")
    assert named[0] == "maneuver step_steer_left: ECU controller ytdc (slip estimator oracle)"
    assert _figures(default) == _figures(named)  # the default is YTDC itself, bit for bit
    assert any(x.startswith("result     completed") for x in default), default
    assert any(x.startswith("coupling command peak") for x in default)  # the ECU's figures are printed


def test_a_named_fixed_coupling_stays_fixed(capsys):
    """``--coupling 0`` is the open Haldex, as before: the step steer spins there (it completes with YTDC)."""
    lines = _run(capsys, "--coupling", "0")
    assert lines[0] == "maneuver step_steer_left: Haldex command 0 MBengt"
    assert any(x.startswith("result     lost control: spin") for x in lines), lines
    assert not any(x.startswith("coupling command peak") for x in lines)


def test_cars_whose_coupling_takes_no_command_run_without_a_controller(capsys):
    for vehicle, kind in (("fs_racecar_passive", "a viscous centre coupling"), ("fs_racecar_rwd", "no centre coupling")):
        lines = _run(capsys, "--vehicle", vehicle)
        assert lines[0] == f"maneuver step_steer_left: no controller: {kind}, nothing to command", lines[0]
        assert not any(x.startswith("coupling command peak") for x in lines)


def test_maneuver_and_autopilot_pick_the_default_in_one_place():
    """Both commands leave ``--coupling`` unset by default and call the one helper of options.py."""
    import inspect

    from dil_app.commands import autopilot, maneuver

    for module in (maneuver, autopilot):
        p = argparse.ArgumentParser()
        module.add_arguments(p)
        args = p.parse_args(["step_steer_left"] if module is maneuver else [])
        assert args.coupling is None and args.controller is None
        assert "default_coupling_source(" in inspect.getsource(module.run)
