"""How the recording commands (replay, export, info) show a recorded lap in text."""

from __future__ import annotations

import math


def fmt_time(x: object) -> str:
    """A lap time [s] as ``12.345 s``, or ``DNF`` when it is missing or not finite."""
    return f"{x:.3f} s" if isinstance(x, (int, float)) and math.isfinite(x) else "DNF"


def lap_line(meta: dict) -> str:
    """One line of a lap's metadata: number, time, cone penalty, validity and why it ended."""
    return (f"lap {meta.get('number')}: {fmt_time(meta.get('time'))}"
            + (f" +{meta.get('penalty'):.0f} s cones" if meta.get("penalty") else "")
            + f", {'valid' if meta.get('valid') else 'invalid'}, {meta.get('reason', '')}")
