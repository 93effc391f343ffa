"""Interactive charts for the HTML reports: uPlot inlined, data inlined as JSON, no network.

:class:`dil_app.analysis.report.Report` places the blocks made here (:class:`Chart`,
:class:`TrackMap`, a :func:`toolbar`) in its page; :func:`page_assets` is what it inlines
once per page: uPlot's CSS and JS (``vendor/uplot/``, uPlot 1.6.32, MIT, its licence beside
it), the charts' data as one JSON block and the script below. The page needs no file beside
it and makes no request, so it opens offline from ``file://`` or a mail attachment.

In the page:

* every chart of one ``sync`` group shares a cursor (uPlot's ``cursor.sync``): hovering one
  moves the cursor, the legend values and the track map's markers on all of them;
* zoom: drag across a chart to zoom into that stretch; the mouse wheel zooms about the
  cursor; shift + drag or shift + wheel pans; a double click (or "reset") shows everything.
  Charts of one ``zoom`` group (by default their ``sync`` group) zoom and pan together;
* the toolbar of a group pans (◀ ▶), zooms out (−), resets, and zooms to a sector;
* the track map draws each lap's line on the course coloured by its delta time to the
  reference or by its speed (a toggle), one lap at a time (a menu), with a marker per lap at
  the cursor's distance.

``window.dilReport`` exposes the uPlot instances (``plots``) and the maps (``maps``) for
the browser test (``tests/analysis/test_report_browser.py``).
"""

from __future__ import annotations

import html
import json
import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from dil_app.errors import DilError

UPLOT_VERSION = "1.6.32"
VENDOR = Path(__file__).with_name("vendor") / "uplot"
MAX_POINTS = 6000  # per chart: a finer grid is thinned by striding (1 m on a 1.5 km course is 1500)
SIGNIFICANT = 5  # digits kept of each value in the page's JSON (float32 holds ~7)
# matplotlib's tab10, so the interactive charts and the --png figures colour laps alike
PALETTE = ("#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b", "#e377c2", "#7f7f7f",
           "#bcbd22", "#17becf")


def color(i: int) -> str:
    """Return the colour of the ``i``-th lap or run (matplotlib's ``C{i}``)."""
    return PALETTE[i % len(PALETTE)]


@dataclass
class Series:
    """One line of a chart: ``values`` on the chart's ``x`` (NaN = no value there)."""

    label: str
    values: np.ndarray
    color: str = ""
    dash: bool = False
    width: float = 1.3


@dataclass
class Chart:
    """An interactive x-y chart (uPlot): series on one x array, cursor shared with its ``sync`` group."""

    title: str
    x_label: str
    y_label: str
    x: np.ndarray
    series: list[Series]
    sync: str = "x"  # charts with the same key share the cursor
    zoom: str = ""  # charts with the same key zoom and pan together (default: the sync key)
    y_range: tuple[float, float] | None = None  # fixed y axis (default: fitted to the data shown)
    marks: Sequence[float] = ()  # x of dashed vertical lines (sector lines)
    caption: str = ""
    png: str = ""  # the file name of the same figure as PNG (``--png``), linked under the chart
    height: int = 220


@dataclass
class MapLap:
    """One lap on the track map: its path on the chart grid and the two colourings."""

    label: str
    x: np.ndarray  # [m]
    y: np.ndarray  # [m]
    delta: np.ndarray  # [s] delta time to the reference (+ behind)
    speed: np.ndarray  # [km/h]
    color: str = ""


@dataclass
class TrackMap:
    """A plan view of the course with the laps' lines coloured by delta time or speed."""

    laps: list[MapLap]
    edges: list[tuple[np.ndarray, np.ndarray]] = field(default_factory=list)  # road edges (x, y) [m]
    sync: str = "x"  # the charts whose cursor moves the markers (their x is this map's grid)
    lap: int = 0  # the lap coloured first
    caption: str = ""


def rounded(a: np.ndarray | Sequence[float], digits: int = SIGNIFICANT) -> list[float | None]:
    """``a`` as a JSON-ready list: ``digits`` significant digits, NaN and inf as None (a gap)."""
    a = np.asarray(a, float)
    finite = np.isfinite(a)
    if not finite.any():
        return [None] * len(a)
    top = float(np.max(np.abs(a[finite])))
    decimals = digits - 1 - (math.floor(math.log10(top)) if top > 0 else 0)
    r = np.round(np.where(finite, a, 0.0), max(0, decimals))
    return [float(v) if ok else None for v, ok in zip(r.tolist(), finite.tolist())]


def thin(n: int, most: int = MAX_POINTS) -> slice:
    """Return the stride that keeps at most ``most`` of ``n`` points (every point if fewer)."""
    return slice(None, None, max(1, math.ceil(n / most)))


def on_grid(x_new: np.ndarray, x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """``y(x)`` interpolated onto ``x_new`` (``x`` increasing), NaN outside ``x``'s range."""
    x = np.asarray(x, float)
    y = np.asarray(y, float)
    out = np.interp(x_new, x, y) if len(x) else np.full(len(x_new), np.nan)
    if len(x):
        out[(x_new < x[0]) | (x_new > x[-1])] = np.nan
    return out


def _chart_json(c: Chart, cid: str) -> dict:
    x = np.asarray(c.x, float)
    keep = thin(len(x))
    for s in c.series:
        if len(s.values) != len(x):
            raise ValueError(f"chart {c.title!r}: series {s.label!r} has {len(s.values)} values for {len(x)} x")
    lo = [float(v) for v in c.marks if len(x) and x[0] < v < x[-1]]
    return {"id": cid, "title": c.title, "xLabel": c.x_label, "yLabel": c.y_label,
            "sync": c.sync, "zoom": c.zoom or c.sync, "height": c.height,
            "yRange": None if c.y_range is None else [float(c.y_range[0]), float(c.y_range[1])],
            "marks": lo, "x": rounded(x[keep], 7),
            "series": [{"label": s.label, "color": s.color or color(i), "dash": bool(s.dash), "width": s.width,
                        "values": rounded(np.asarray(s.values, float)[keep])} for i, s in enumerate(c.series)]}


def _map_json(m: TrackMap, mid: str) -> dict:
    return {"id": mid, "sync": m.sync, "lap": int(m.lap),
            "edges": [[rounded(ex, 6), rounded(ey, 6)] for ex, ey in m.edges],
            "laps": [{"label": p.label, "color": p.color or color(i), "x": rounded(p.x, 6), "y": rounded(p.y, 6),
                      "delta": rounded(p.delta), "speed": rounded(p.speed)} for i, p in enumerate(m.laps)]}


def chart_block(c: Chart, cid: str) -> str:
    """The chart's place in the page (its data goes into :func:`page_assets`)."""
    cap = html.escape(c.caption)
    if c.png:
        cap += (" " if cap else "") + f'<a href="{html.escape(c.png)}">PNG</a>'
    return (f'<figure class="dil-box"><div class="dil-chart" id="{cid}"></div>'
            + (f"<figcaption>{cap}</figcaption>" if cap else "") + "</figure>")


def map_block(m: TrackMap, mid: str) -> str:
    """The track map's place in the page: the canvas, the colouring toggle and the lap menu."""
    options = "".join(f'<option value="{i}"{" selected" if i == m.lap else ""}>{html.escape(p.label)}</option>'
                      for i, p in enumerate(m.laps))
    cap = f"<figcaption>{html.escape(m.caption)}</figcaption>" if m.caption else ""
    return (f'<figure class="dil-box dil-map" id="{mid}"><div class="dil-map-bar">colour by '
            f'<label><input type="radio" name="{mid}-by" value="delta" checked> delta time</label> '
            f'<label><input type="radio" name="{mid}-by" value="speed"> speed</label> &nbsp; lap '
            f'<select class="dil-map-lap">{options}</select> <span class="dil-map-scale"></span></div>'
            f'<canvas class="dil-map-canvas"></canvas>{cap}</figure>')


def toolbar(sync: str, sectors: Sequence[tuple[str, float, float]] = ()) -> str:
    """Buttons that pan, zoom out, reset and zoom to each sector (name, from, to) the charts of ``sync``."""
    g = html.escape(sync)
    secs = "".join(f'<button data-group="{g}" data-from="{a:.3f}" data-to="{b:.3f}">{html.escape(n)}</button>'
                   for n, a, b in sectors)
    return (f'<div class="dil-tools" data-group="{g}"><button data-group="{g}" data-act="left">◀</button>'
            f'<button data-group="{g}" data-act="right">▶</button>'
            f'<button data-group="{g}" data-act="out">−</button>'
            f'<button data-group="{g}" data-act="reset">reset</button>{secs}'
            '<span class="note"> drag: zoom · wheel: zoom · shift + drag / wheel: pan · double click: reset</span>'
            '</div>')


def _vendor(name: str) -> str:
    try:
        return (VENDOR / name).read_text(encoding="utf-8")
    except OSError as e:
        raise DilError(f"{VENDOR / name}: uPlot for the interactive report is missing ({e.strerror}); "
                       "reinstall dil-app") from None


def page_assets(charts: Sequence[tuple[Chart, str]], maps: Sequence[tuple[TrackMap, str]]) -> tuple[str, str]:
    """(the ``<head>`` styles, the end-of-body scripts) for a page with these charts and maps."""
    data = {"charts": [_chart_json(c, cid) for c, cid in charts], "maps": [_map_json(m, mid) for m, mid in maps]}
    blob = json.dumps(data, separators=(",", ":"), allow_nan=False).replace("</", "<\\/")
    head = f"<style>{_vendor('uPlot.min.css')}</style><style>{CSS}</style>"
    body = (f'<script type="application/json" id="dil-report-data">{blob}</script>\n'
            f"<script>/* uPlot {UPLOT_VERSION}, MIT licence (dil_app/analysis/vendor/uplot/LICENSE) */\n"
            f"{_vendor('uPlot.iife.min.js')}</script>\n<script>{SCRIPT}</script>")
    return head, body


CSS = """.dil-box{display:block;margin:0.4em 0}.dil-chart{width:100%}
.dil-tools{position:sticky;top:0;background:#fff;z-index:5;padding:4px 0;border-bottom:1px solid #ddd}
.dil-tools button{margin-right:4px}.dil-map-canvas{width:100%;max-width:760px;height:560px;border:1px solid #ddd}
.dil-map-bar{font-size:90%;padding:2px 0}.dil-map-scale{font-size:85%;color:#444}"""

SCRIPT = r"""
(function () {
  "use strict";
  var D = JSON.parse(document.getElementById("dil-report-data").textContent);
  var R = window.dilReport = {plots: [], maps: [], groups: {}, zooms: {}};
  var linking = false;

  function num(v) { return v == null ? "–" : (+v.toPrecision(4)).toString(); }
  function extent(c) { return [c.x[0], c.x[c.x.length - 1]]; }

  function setX(list, min, max) {
    linking = true;
    try { list.forEach(function (u) { u.setScale("x", {min: min, max: max}); }); } finally { linking = false; }
  }
  function clampX(u, min, max) {
    var e = u.dilExtent, w = max - min, full = e[1] - e[0];
    if (w >= full) return [e[0], e[1]];
    if (min < e[0]) { min = e[0]; max = min + w; }
    if (max > e[1]) { max = e[1]; min = max - w; }
    return [min, max];
  }
  function zoomTo(u, min, max) {
    var r = clampX(u, min, max);
    setX(R.zooms[u.dilZoom], r[0], r[1]);
  }

  function marksPlugin(marks) {
    return {hooks: {draw: function (u) {
      if (!marks.length) return;
      var ctx = u.ctx, top = u.bbox.top, h = u.bbox.height;
      ctx.save(); ctx.strokeStyle = "#999"; ctx.setLineDash([4, 4]); ctx.lineWidth = 1;
      marks.forEach(function (m) {
        var x = Math.round(u.valToPos(m, "x", true));
        if (x < u.bbox.left || x > u.bbox.left + u.bbox.width) return;
        ctx.beginPath(); ctx.moveTo(x, top); ctx.lineTo(x, top + h); ctx.stroke();
      });
      ctx.restore();
    }}};
  }

  function interact(u) {
    u.over.addEventListener("wheel", function (e) {
      e.preventDefault();
      var min = u.scales.x.min, max = u.scales.x.max, w = max - min;
      if (e.shiftKey || Math.abs(e.deltaX) > Math.abs(e.deltaY)) {
        var d = (e.shiftKey ? e.deltaY : e.deltaX) > 0 ? 0.1 * w : -0.1 * w;
        zoomTo(u, min + d, max + d);
      } else {
        var at = u.posToVal(e.clientX - u.over.getBoundingClientRect().left, "x");
        var f = e.deltaY < 0 ? 0.8 : 1.25;
        zoomTo(u, at - (at - min) * f, at + (max - at) * f);
      }
    }, {passive: false});
    // shift + drag pans: caught before uPlot's drag-to-zoom sees the press
    u.root.addEventListener("mousedown", function (e) {
      if (!e.shiftKey || e.button !== 0) return;
      e.stopPropagation(); e.preventDefault();
      var x0 = e.clientX, min0 = u.scales.x.min, max0 = u.scales.x.max;
      var perPx = (max0 - min0) / u.over.getBoundingClientRect().width;
      function move(ev) { var d = -(ev.clientX - x0) * perPx; zoomTo(u, min0 + d, max0 + d); }
      function up() { window.removeEventListener("mousemove", move); window.removeEventListener("mouseup", up); }
      window.addEventListener("mousemove", move); window.addEventListener("mouseup", up);
    }, true);
    u.over.addEventListener("dblclick", function () { zoomTo(u, u.dilExtent[0], u.dilExtent[1]); });
  }

  function makeChart(c) {
    var el = document.getElementById(c.id);
    var series = [{label: c.xLabel, value: function (u, v) { return num(v); }}];
    c.series.forEach(function (s) {
      series.push({label: s.label, stroke: s.color, width: s.width, dash: s.dash ? [6, 4] : undefined,
                   points: {show: false}, value: function (u, v) { return num(v); }});
    });
    var data = [c.x].concat(c.series.map(function (s) { return s.values; }));
    var opts = {
      title: c.title, width: Math.max(320, el.clientWidth || 900), height: c.height,
      cursor: {sync: {key: c.sync}, drag: {x: true, y: false, setScale: true}},
      scales: {x: {time: false}, y: c.yRange ? {range: c.yRange} : {}},
      axes: [{label: c.xLabel}, {label: c.yLabel}],
      series: series,
      plugins: [marksPlugin(c.marks)],
      hooks: {
        setScale: [function (u, key) {
          if (key !== "x" || linking || !R.ready) return;
          var others = R.zooms[u.dilZoom].filter(function (o) { return o !== u; });
          setX(others, u.scales.x.min, u.scales.x.max);
        }],
        setCursor: [function (u) { R.maps.forEach(function (m) { if (m.sync === u.dilSync) m.mark(u.cursor.idx); }); }]
      }
    };
    var u = new uPlot(opts, data, el);
    u.dilSync = c.sync; u.dilZoom = c.zoom; u.dilExtent = extent(c); u.dilId = c.id;
    (R.groups[c.sync] = R.groups[c.sync] || []).push(u);
    (R.zooms[c.zoom] = R.zooms[c.zoom] || []).push(u);
    R.plots.push(u);
    interact(u);
  }

  // colour scales: speed low (purple-blue) to high (yellow); delta ahead (blue) - level (yellow) - behind (red),
  // no grey in either: grey is the other laps' lines
  var SPEED = [[68, 1, 84], [59, 82, 139], [33, 145, 140], [94, 201, 98], [253, 231, 37]];
  var DELTA = [[33, 102, 172], [103, 169, 207], [240, 200, 80], [239, 138, 98], [178, 24, 43]];
  function ramp(stops, f) {
    f = Math.max(0, Math.min(1, f)) * (stops.length - 1);
    var i = Math.min(stops.length - 2, Math.floor(f)), t = f - i, a = stops[i], b = stops[i + 1];
    return "rgb(" + [0, 1, 2].map(function (k) { return Math.round(a[k] + t * (b[k] - a[k])); }).join(",") + ")";
  }

  function makeMap(m) {
    var box = document.getElementById(m.id), cv = box.querySelector("canvas");
    var scaleEl = box.querySelector(".dil-map-scale"), sel = box.querySelector("select");
    var M = {sync: m.sync, lap: m.lap, by: "delta", idx: null, segments: 0, id: m.id};
    var xs = [], ys = [];
    m.laps.forEach(function (p) { xs = xs.concat(p.x); ys = ys.concat(p.y); });
    m.edges.forEach(function (e) { xs = xs.concat(e[0]); ys = ys.concat(e[1]); });
    xs = xs.filter(function (v) { return v != null; }); ys = ys.filter(function (v) { return v != null; });
    var x0 = Math.min.apply(null, xs), x1 = Math.max.apply(null, xs);
    var y0 = Math.min.apply(null, ys), y1 = Math.max.apply(null, ys);
    var base = document.createElement("canvas");
    var dpr = window.devicePixelRatio || 1, W, H, k, ox, oy;
    function px(x, y) { return [ox + (x - x0) * k, oy + (y1 - y) * k]; }
    function polyline(ctx, X, Y) {
      var open = false;
      ctx.beginPath();
      for (var i = 0; i < X.length; i++) {
        if (X[i] == null || Y[i] == null) { open = false; continue; }
        var p = px(X[i], Y[i]);
        if (open) ctx.lineTo(p[0], p[1]); else { ctx.moveTo(p[0], p[1]); open = true; }
      }
      ctx.stroke();
    }
    function drawBase() {
      W = Math.max(200, cv.clientWidth || 700); H = Math.max(200, cv.clientHeight || 500);
      base.width = cv.width = Math.round(W * dpr); base.height = cv.height = Math.round(H * dpr);
      var pad = 12;
      k = Math.min((W - 2 * pad) / Math.max(1e-9, x1 - x0), (H - 2 * pad) / Math.max(1e-9, y1 - y0));
      ox = (W - k * (x1 - x0)) / 2; oy = (H - k * (y1 - y0)) / 2;
      var ctx = base.getContext("2d");
      ctx.setTransform(dpr, 0, 0, dpr, 0, 0); ctx.clearRect(0, 0, W, H);
      ctx.lineWidth = 1; ctx.strokeStyle = "#bbb";
      m.edges.forEach(function (e) { polyline(ctx, e[0], e[1]); });
      ctx.strokeStyle = "#ddd"; ctx.lineWidth = 1.5;
      m.laps.forEach(function (p, i) { if (i !== M.lap) polyline(ctx, p.x, p.y); });
      var p = m.laps[M.lap], v = M.by === "delta" ? p.delta : p.speed;
      var fin = v.filter(function (a) { return a != null; });
      var lo = Math.min.apply(null, fin), hi = Math.max.apply(null, fin);
      if (M.by === "delta") { var a = Math.max(Math.abs(lo), Math.abs(hi), 1e-3); lo = -a; hi = a; }
      if (!(hi > lo)) hi = lo + 1;
      ctx.lineWidth = 4; ctx.lineCap = "round"; M.segments = 0;
      for (var i = 1; i < p.x.length; i++) {
        if (p.x[i] == null || p.x[i - 1] == null || v[i] == null) continue;
        var q0 = px(p.x[i - 1], p.y[i - 1]), q1 = px(p.x[i], p.y[i]);
        ctx.strokeStyle = ramp(M.by === "delta" ? DELTA : SPEED, (v[i] - lo) / (hi - lo));
        ctx.beginPath(); ctx.moveTo(q0[0], q0[1]); ctx.lineTo(q1[0], q1[1]); ctx.stroke();
        M.segments++;
      }
      scaleEl.textContent = M.by === "delta"
        ? "blue: ahead of the reference, yellow: level, red: behind (" + num(lo) + " .. " + num(hi) + " s)"
        : "blue: slow, yellow: fast (" + num(lo) + " .. " + num(hi) + " km/h)";
      M.range = [lo, hi];
      render();
    }
    function render() {
      var ctx = cv.getContext("2d");
      ctx.setTransform(1, 0, 0, 1, 0, 0); ctx.clearRect(0, 0, cv.width, cv.height); ctx.drawImage(base, 0, 0);
      ctx.setTransform(dpr, 0, 0, dpr, 0, 0);
      if (M.idx == null) return;
      m.laps.forEach(function (p) {
        if (p.x[M.idx] == null) return;
        var q = px(p.x[M.idx], p.y[M.idx]);
        ctx.beginPath(); ctx.arc(q[0], q[1], 5, 0, 2 * Math.PI);
        ctx.fillStyle = p.color; ctx.fill(); ctx.strokeStyle = "#000"; ctx.lineWidth = 1; ctx.stroke();
      });
    }
    M.mark = function (i) { if (i === M.idx) return; M.idx = i; render(); };
    M.redraw = drawBase;
    box.querySelectorAll("input[type=radio]").forEach(function (r) {
      r.addEventListener("change", function () { if (r.checked) { M.by = r.value; drawBase(); } });
    });
    sel.addEventListener("change", function () { M.lap = +sel.value; drawBase(); });
    drawBase();
    R.maps.push(M);
  }

  D.charts.forEach(makeChart);
  D.maps.forEach(makeMap);
  document.querySelectorAll(".dil-tools button").forEach(function (b) {
    b.addEventListener("click", function () {
      var list = R.zooms[b.dataset.group] || R.groups[b.dataset.group] || [];
      if (!list.length) return;
      var u = list[0], min = u.scales.x.min, max = u.scales.x.max, w = max - min, act = b.dataset.act;
      if (b.dataset.from !== undefined) zoomTo(u, +b.dataset.from, +b.dataset.to);
      else if (act === "left") zoomTo(u, min - 0.25 * w, max - 0.25 * w);
      else if (act === "right") zoomTo(u, min + 0.25 * w, max + 0.25 * w);
      else if (act === "out") zoomTo(u, min - w / 2, max + w / 2);
      else zoomTo(u, u.dilExtent[0], u.dilExtent[1]);
    });
  });
  window.addEventListener("resize", function () {
    R.plots.forEach(function (u) {
      var w = document.getElementById(u.dilId).clientWidth;
      if (w > 0 && Math.abs(w - u.width) > 2) u.setSize({width: w, height: u.height});
    });
    R.maps.forEach(function (m) { m.redraw(); });
  });
  R.ready = true;
})();
"""
