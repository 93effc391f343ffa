"""The dashboard (after the thesis's CarMaker Instruments window, 4.3.1): HTML from a LiveFrame.

Pure string building, no viser: rev counter, speed, gear, lap clock with the live delta to the
best lap, throttle / brake / steering bars, the coupling command, the loop statistics and the
frame's message. The viewer sends the result to the browser at about 10 Hz, and only when
the text changed.
"""

from __future__ import annotations

import html
import math
from dataclasses import dataclass

from dil_app.runtime.live import LiveFrame
from dil_app.vehicle import layout as L

GAUGE_START = math.radians(210.0)  # needle angle at 0 rpm, counter-clockwise from +x
GAUGE_SWEEP = math.radians(240.0)  # to full scale, clockwise


@dataclass(frozen=True)
class DashScale:
    """Full scales of the instruments, from the car."""

    rev_limit: float  # [rpm] engine rev limit (vehicle file, engine.rev_limit)
    rev_max: float  # [rpm] rev counter full scale
    steer_max: float  # [rad] steering-wheel travel each way (vehicle file, steering.max_angle)
    coupling_max: float = 5000.0  # [MBengt] thesis 3.7 (0-5000 MBengt)

    @classmethod
    def from_car(cls, car) -> "DashScale":
        """Return the instruments' full scales for ``car`` (rev limit, steering travel: its vehicle file)."""
        vp = car.vehicle.params
        lim = float(vp.engine.rev_limit)
        return cls(rev_limit=lim, rev_max=1000.0 * math.ceil(lim / 1000.0 + 1.0),
                   steer_max=math.radians(float(vp.steering.max_angle)))


def fmt_lap(t: float) -> str:
    """Lap time as m:ss.sss ('--' when not known)."""
    if t is None or not math.isfinite(t):
        return "--"
    m, s = divmod(max(t, 0.0), 60.0)
    return f"{int(m)}:{s:06.3f}" if m else f"{s:.3f}"


def fmt_delta(d: float) -> tuple[str, str]:
    """(text, colour) of the delta to the best lap: green when faster."""
    if d is None or not math.isfinite(d):
        return "--", "#999"
    return f"{d:+.2f}", ("#3ddc84" if d < 0 else "#ff5a5a" if d > 0 else "#ddd")


def _bar(frac: float, colour: str, centred: bool = False) -> str:
    frac = 0.0 if not math.isfinite(frac) else frac
    if centred:  # -1..1 from the middle; + = left (ISO), drawn to the left
        f = max(-1.0, min(1.0, frac))
        w = abs(f) * 50.0
        left = 50.0 - w if f > 0 else 50.0
        inner = f'<div style="position:absolute;left:{left:.1f}%;width:{w:.1f}%;height:100%;background:{colour}"></div>'
        mid = '<div style="position:absolute;left:50%;width:1px;height:100%;background:#888"></div>'
    else:
        f = max(0.0, min(1.0, frac))
        inner = f'<div style="width:{f * 100:.1f}%;height:100%;background:{colour}"></div>'
        mid = ""
    return ('<div style="position:relative;height:9px;background:#2a2d33;border-radius:3px;overflow:hidden">'
            f"{inner}{mid}</div>")


def rev_counter_svg(rpm: float, scale: DashScale, size: int = 132) -> str:
    """An analogue rev counter: 240 deg scale, red above the rev limit, needle and figure."""
    c, r = size / 2, size / 2 - 8
    frac = max(0.0, min(1.0, (rpm if math.isfinite(rpm) else 0.0) / scale.rev_max))

    def pt(f, rr):
        a = GAUGE_START - f * GAUGE_SWEEP
        return c + rr * math.cos(a), c - rr * math.sin(a)

    def arc(f0, f1, colour, width):
        x0, y0 = pt(f0, r)
        x1, y1 = pt(f1, r)
        large = 1 if (f1 - f0) * GAUGE_SWEEP > math.pi else 0
        return (f'<path d="M{x0:.1f},{y0:.1f} A{r:.1f},{r:.1f} 0 {large} 1 {x1:.1f},{y1:.1f}" '
                f'stroke="{colour}" stroke-width="{width}" fill="none"/>')

    red = scale.rev_limit / scale.rev_max
    parts = [arc(0.0, red, "#555b66", 6), arc(red, 1.0, "#e03131", 6)]
    for k in range(int(scale.rev_max // 1000) + 1):
        f = k * 1000.0 / scale.rev_max
        x0, y0 = pt(f, r - 5)
        x1, y1 = pt(f, r - (12 if k % 2 == 0 else 9))
        parts.append(f'<line x1="{x0:.1f}" y1="{y0:.1f}" x2="{x1:.1f}" y2="{y1:.1f}" stroke="#ccc" stroke-width="1.5"/>')
        if k % 2 == 0:
            tx, ty = pt(f, r - 22)
            parts.append(f'<text x="{tx:.1f}" y="{ty + 4:.1f}" fill="#aaa" font-size="10" text-anchor="middle">{k}</text>')
    nx, ny = pt(frac, r - 10)
    colour = "#ff4040" if rpm >= scale.rev_limit - 50.0 else "#ffb020"
    parts.append(f'<line x1="{c:.1f}" y1="{c:.1f}" x2="{nx:.1f}" y2="{ny:.1f}" stroke="{colour}" stroke-width="3" '
                 'stroke-linecap="round"/>')
    parts.append(f'<circle cx="{c:.1f}" cy="{c:.1f}" r="5" fill="#ddd"/>')
    parts.append(f'<text x="{c:.1f}" y="{c + 30:.1f}" fill="#eee" font-size="15" font-weight="600" '
                 f'text-anchor="middle">{rpm:.0f}</text>')
    parts.append(f'<text x="{c:.1f}" y="{c + 43:.1f}" fill="#888" font-size="9" text-anchor="middle">rpm x1000</text>')
    return (f'<svg width="{size}" height="{size - 14}" viewBox="0 0 {size} {size - 14}" '
            'xmlns="http://www.w3.org/2000/svg">' + "".join(parts) + "</svg>")


def dashboard_html(frame: LiveFrame, scale: DashScale) -> str:
    """The whole dashboard as one HTML block."""
    o = frame.out
    rpm = float(o[L.O_ENGINE_RPM])
    kmh = float(o[L.O_SPEED]) * 3.6
    gear = int(round(float(o[L.O_GEAR])))
    gear_txt = "N" if gear == 0 else str(gear)
    lap = frame.lap
    st = frame.stats
    d_txt, d_col = fmt_delta(lap.delta_s)
    thr, brk = float(o[L.O_THROTTLE]), float(o[L.O_BRAKE])
    steer = float(o[L.O_STEER_WHEEL]) / scale.steer_max if scale.steer_max > 0 else 0.0
    cpl = float(o[L.O_CPL_COMMAND])
    lap_no = f"lap {lap.number}" if lap.number else "out lap"
    valid = "" if lap.valid else ' <span style="color:#ff5a5a">(invalid)</span>'
    row = 'style="display:flex;align-items:center;gap:6px;margin:2px 0"'
    lab = 'style="width:52px;color:#9aa;font-size:11px"'
    val = 'style="width:64px;text-align:right;font-variant-numeric:tabular-nums;font-size:11px"'
    late_col = "#ff5a5a" if st.late_steps or st.missed_steps else "#9aa"
    msg = html.escape(frame.message) if frame.message else ""
    paused = ' <span style="color:#ffb020;font-weight:700">PAUSED</span>' if frame.paused else ""
    return (
        '<div style="font-family:system-ui,sans-serif;color:#e8e8e8;background:#17191d;padding:8px;'
        'border-radius:8px;font-size:12px">'
        '<div style="display:flex;align-items:center;justify-content:space-between">'
        f"{rev_counter_svg(rpm, scale)}"
        '<div style="text-align:center;min-width:70px">'
        f'<div style="font-size:46px;font-weight:800;line-height:1;color:#ffd43b">{gear_txt}</div>'
        '<div style="color:#888;font-size:10px">gear</div>'
        f'<div style="font-size:26px;font-weight:700;margin-top:6px;font-variant-numeric:tabular-nums">{kmh:.0f}</div>'
        '<div style="color:#888;font-size:10px">km/h</div></div></div>'
        '<div style="display:grid;grid-template-columns:1fr 1fr;gap:2px 10px;margin:6px 0;'
        'font-variant-numeric:tabular-nums">'
        f'<div><span style="color:#9aa">{lap_no}</span>{valid}</div>'
        f'<div style="text-align:right;font-size:16px;font-weight:700">{fmt_lap(lap.current_s)}</div>'
        f'<div><span style="color:#9aa">last</span> {fmt_lap(lap.last_s)}</div>'
        f'<div style="text-align:right"><span style="color:#9aa">best</span> {fmt_lap(lap.best_s)}</div>'
        f'<div><span style="color:#9aa">{html.escape(lap.delta_label)}</span></div>'
        f'<div style="text-align:right;font-size:16px;font-weight:700;color:{d_col}">{d_txt}</div></div>'
        f'<div {row}><span {lab}>throttle</span><div style="flex:1">{_bar(thr, "#40c057")}</div>'
        f'<span {val}>{thr * 100:.0f} %</span></div>'
        f'<div {row}><span {lab}>brake</span><div style="flex:1">{_bar(brk, "#fa5252")}</div>'
        f'<span {val}>{brk * 100:.0f} %</span></div>'
        f'<div {row}><span {lab}>steer</span><div style="flex:1">{_bar(steer, "#4dabf7", centred=True)}</div>'
        f'<span {val}>{math.degrees(float(o[L.O_STEER_WHEEL])):+.0f} deg</span></div>'
        f'<div {row}><span {lab}>coupling</span><div style="flex:1">{_bar(cpl / scale.coupling_max, "#fab005")}</div>'
        f'<span {val}>{cpl:.0f} MBengt</span></div>'
        f'<div style="margin-top:5px;color:#9aa;font-size:11px">{html.escape(frame.controller)} &middot; '
        f"{html.escape(frame.driver)}{paused}</div>"
        f'<div style="color:{late_col};font-size:10.5px;font-variant-numeric:tabular-nums">'
        f"late {st.late_steps} (worst {st.worst_late_ms:.2f} ms) &middot; missed {st.missed_steps} &middot; "
        f"view {st.viewer_fps:.0f} fps &middot; audio underruns {st.audio_underruns} &middot; "
        f"CPU {st.cpu_percent:.0f} % &middot; {'paced' if st.paced else 'unpaced'}</div>"
        + _hil_line(frame.ecu)
        + (f'<div style="margin-top:4px;color:#ffd43b;font-weight:600">{msg}</div>' if msg else "")
        + "</div>"
    )


def _hil_line(ecu: dict) -> str:
    """An external ECU's command latency and watchdog trips (hardware in the loop); "" otherwise."""
    if not ecu or "hil_watchdog_trips" not in ecu:
        return ""
    lat, trips = ecu.get("hil_latency_ms", math.nan), int(ecu["hil_watchdog_trips"])
    col = "#ff5a5a" if ecu.get("hil_lost") else ("#ffb020" if trips else "#9aa")
    lat_txt = f"{lat:.2f} ms" if math.isfinite(lat) else "-"
    state = " &middot; SAFE STATE (no command)" if ecu.get("hil_lost") else ""
    return (f'<div style="color:{col};font-size:10.5px;font-variant-numeric:tabular-nums">'
            f"external ECU: latency {lat_txt} &middot; watchdog trips {trips}{state}</div>")


__all__ = ["DashScale", "dashboard_html", "rev_counter_svg", "fmt_lap", "fmt_delta"]
