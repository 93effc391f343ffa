"""A small HTML report writer: sections, paragraphs, tables, interactive charts and PNG plots.

The report is an adapter at the edge: the analysis code hands it finished numbers, charts
(:class:`dil_app.analysis.html_report.Chart`, :class:`~dil_app.analysis.html_report.TrackMap`:
uPlot and the data inlined, so ``index.html`` stands alone and opens offline) and matplotlib
figures; it writes ``index.html`` and one PNG per figure into one folder, and knows every PNG
it wrote (:attr:`Report.plots`), so a test can check that each exists.
Figures are made with :func:`figure` (a ``matplotlib.figure.Figure`` on the Agg canvas,
no pyplot state, safe in worker processes and on a headless machine).
"""

from __future__ import annotations

import html
import math
import os
import re
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from dil_app.errors import DilError, require_extra

CSS = """body{font-family:system-ui,sans-serif;margin:2em auto;max-width:1200px;color:#222}
table{border-collapse:collapse;margin:0.5em 0 1.5em}td,th{border:1px solid #bbb;padding:2px 8px;text-align:right}
th{background:#eee}td:first-child,th:first-child{text-align:left}caption{text-align:left;font-weight:bold;padding:4px 0}
figure{display:inline-block;margin:0.5em}figcaption{font-size:90%;max-width:560px}img{max-width:560px}
.note{color:#555;font-size:90%}"""


def figure(width: float = 7.0, height: float = 4.0, rows: int = 1, cols: int = 1, sharex: bool = True):
    """A new Agg figure and its axes (one Axes, or an array for rows x cols)."""
    Figure = require_extra("matplotlib.figure", "a PNG figure", "plot").Figure
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    fig = Figure(figsize=(width, height), dpi=100)
    FigureCanvasAgg(fig)
    axes = fig.subplots(rows, cols, sharex=sharex, squeeze=True)
    return fig, axes


def fmt(v: Any, digits: int = 3) -> str:
    """A table cell: numbers with ``digits`` decimals, nan/None as an en dash."""
    if v is None:
        return "–"
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, (int,)) and not isinstance(v, bool):
        return str(v)
    try:
        x = float(v)
    except (TypeError, ValueError):
        return str(v)
    return "–" if not math.isfinite(x) else f"{x:.{digits}f}"


def text_table(headers: Sequence[str], rows: Sequence[Sequence[Any]], title: str = "") -> str:
    """The same table as plain aligned text for the terminal (cells already strings or numbers)."""
    cells = [[str(h) for h in headers]] + [[c if isinstance(c, str) else fmt(c) for c in r] for r in rows]
    widths = [max(len(r[i]) for r in cells if i < len(r)) for i in range(len(headers))]
    lines = [title] if title else []
    for k, r in enumerate(cells):
        lines.append("  ".join(c.ljust(w) if i == 0 else c.rjust(w) for i, (c, w) in enumerate(zip(r, widths))))
        if k == 0:
            lines.append("  ".join("-" * w for w in widths))
    return "\n".join(lines)


def _slug(name: str) -> str:
    return re.sub(r"[^A-Za-z0-9_.-]+", "_", name).strip("_") or "plot"


class Report:
    """An HTML page in ``folder`` (``index.html``) with its PNG plots beside it."""

    def __init__(self, folder: str | Path, title: str):
        self.folder = Path(folder)
        try:
            self.folder.mkdir(parents=True, exist_ok=True)
        except OSError as e:
            raise DilError(f"{folder}: cannot create the report folder ({e.strerror})") from None
        self.title = title
        self._body: list[str] = []
        self.plots: list[Path] = []  # every PNG this report references, in order
        self.charts: list = []  # (html_report.Chart, element id), in page order
        self.maps: list = []  # (html_report.TrackMap, element id)

    def section(self, title: str, level: int = 2) -> None:
        """Add a heading of ``level`` (``<h2>`` by default)."""
        self._body.append(f"<h{level}>{html.escape(title)}</h{level}>")

    def text(self, text: str, note: bool = False) -> None:
        """Add a paragraph (styled as a note if ``note``)."""
        cls = ' class="note"' if note else ""
        self._body.append(f"<p{cls}>{html.escape(text)}</p>")

    def table(self, headers: Sequence[str], rows: Sequence[Sequence[Any]], caption: str = "") -> None:
        """Add a table of ``rows`` under ``headers``; numbers are formatted with :func:`fmt`."""
        out = ["<table>"]
        if caption:
            out.append(f"<caption>{html.escape(caption)}</caption>")
        out.append("<tr>" + "".join(f"<th>{html.escape(str(h))}</th>" for h in headers) + "</tr>")
        for r in rows:
            out.append("<tr>" + "".join(f"<td>{html.escape(c if isinstance(c, str) else fmt(c))}</td>"
                                         for c in r) + "</tr>")
        out.append("</table>")
        self._body.append("\n".join(out))

    def plot(self, fig, name: str, caption: str = "") -> Path:
        """Save ``fig`` as ``<name>.png`` and show it in the page; returns the PNG path."""
        path = self.save_png(fig, name)
        cap = f"<figcaption>{html.escape(caption)}</figcaption>" if caption else ""
        self._body.append(f'<figure><img src="{html.escape(path.name)}" alt="{html.escape(name)}">{cap}</figure>')
        return path

    def save_png(self, fig, name: str) -> Path:
        """Save ``fig`` as ``<name>.png`` beside the page without showing it (a chart links it); returns the path."""
        path = self.folder / f"{_slug(name)}.png"
        if path in self.plots:
            raise ValueError(f"plot name {name!r} used twice in one report")
        fig.tight_layout()
        fig.savefig(path)
        self.plots.append(path)
        return path

    def links(self, names: Sequence[str]) -> None:
        """Add a line of links to files beside the page (the PNG figures)."""
        self._body.append("<p>" + " · ".join(f'<a href="{html.escape(n)}">{html.escape(n)}</a>' for n in names)
                          + "</p>")

    def chart(self, chart) -> str:
        """Add an interactive chart (:class:`dil_app.analysis.html_report.Chart`); returns its element id."""
        from dil_app.analysis.html_report import chart_block

        cid = f"chart{len(self.charts)}"
        self.charts.append((chart, cid))
        self._body.append(chart_block(chart, cid))
        return cid

    def track_map(self, track_map) -> str:
        """Add a track map (:class:`dil_app.analysis.html_report.TrackMap`); returns its element id."""
        from dil_app.analysis.html_report import map_block

        mid = f"map{len(self.maps)}"
        self.maps.append((track_map, mid))
        self._body.append(map_block(track_map, mid))
        return mid

    def toolbar(self, sync: str, sectors: Sequence[tuple[str, float, float]] = ()) -> None:
        """Add the pan / zoom / reset / sector buttons of the charts of ``sync``."""
        from dil_app.analysis.html_report import toolbar

        self._body.append(toolbar(sync, sectors))

    def write(self) -> Path:
        """Write ``index.html`` (to a temporary name, then rename) and return its path."""
        head = tail = ""
        if self.charts or self.maps:
            from dil_app.analysis.html_report import page_assets

            head, tail = page_assets(self.charts, self.maps)
        page = ("<!DOCTYPE html>\n<html><head><meta charset=\"utf-8\"><link rel=\"icon\" href=\"data:,\">"
                f"<title>{html.escape(self.title)}</title><style>{CSS}</style>{head}</head><body>\n"
                f"<h1>{html.escape(self.title)}</h1>\n" + "\n".join(self._body) + f"\n{tail}\n</body></html>\n")
        path = self.folder / "index.html"
        tmp = path.with_suffix(".html.tmp")
        tmp.write_text(page, encoding="utf-8")
        os.replace(tmp, path)
        return path
