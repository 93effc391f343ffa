"""``dil info PATH``: a recording's metadata and channels (a lap file, a crash journal or a run folder)."""

from __future__ import annotations

import argparse
from pathlib import Path

from dil_app.commands.lap_text import fmt_time, lap_line


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """The arguments of ``dil info``."""
    parser.add_argument("path", help="a lap file, a crash journal, or a run folder")
    parser.add_argument("--channels", action="store_true", help="one line per channel with unit and description")


def run(args: argparse.Namespace) -> int:
    """Print a recording's metadata and channels (a lap file, a .partial journal, or a run folder)."""
    from dil_app.record.recorder import describe_meta
    from dil_app.record.recording import RecordingError, read_lap, read_session

    p = Path(args.path)
    if p.is_dir():
        s = read_session(p)
        if not s:
            raise RecordingError(p, "no session.json: not a dil-app run folder")
        print(describe_meta(s.get("meta", {})))
        laps = s.get("laps", [])
        print(f"{len(laps)} laps" + (f"; CAN log {s['can_log']}" if s.get("can_log") else ""))
        for e in laps:
            print(f"  lap {e['number']:3d}  {fmt_time(e.get('time')):>10s}  "
                  f"{'valid  ' if e.get('valid') else 'invalid'}  {e.get('file')}  {e.get('reason', '')}")
        partial = sorted(p.glob("*.partial"))
        if partial:
            print(f"{len(partial)} unfinished lap journal(s): {', '.join(x.name for x in partial)} "
                  f"(dil recover {p})")
        return 0
    lap = read_lap(p)
    print(describe_meta(lap.meta))
    print(lap_line(lap.meta) + (f"; sectors {', '.join(f'{x:.3f}' for x in lap.meta.get('sectors') or [])}"
                                 if lap.meta.get("sectors") else ""))
    t = lap.t
    print(f"{len(t)} model-rate samples, t {t[0]:.3f} .. {t[-1]:.3f} s"
          + (f"; {len(lap.ecu_t)} ECU samples" if lap.ecu_t is not None else "; no ECU"))
    if args.channels:
        from dil_app.record import channels as CH

        for name, unit, text in CH.output_channels() + CH.input_channels():
            print(f"  {name:16s} [{lap.units.get(name, unit)}]  {text}")
        if lap.ecu:
            for name, unit, text in CH.ecu_channels():
                print(f"  {CH.ecu_mdf_name(name):16s} [{unit}]  {text}")
    else:
        print(f"channels: {', '.join(lap.channels)}" + (f"; ECU: {', '.join(lap.ecu)}" if lap.ecu else ""))
    return 0
