"""The interactive compare report in headless Chromium (Debian's, through Playwright): it loads offline with no
console error, every plot has data, the cursor is linked across all plots, zoom and pan move them together (issue 17)."""

from __future__ import annotations

import os
from pathlib import Path

import browser_helpers
import pytest
import report_laps

pytestmark = browser_helpers.MARKS
playwright = pytest.importorskip("playwright.sync_api", reason="playwright (python) is not installed")

from dil_app.analysis import compare as C  # noqa: E402

SHOTS = Path(os.environ.get("DIL_REPORT_SHOTS", "/tmp/dil_report_shots"))
WAIT = 30_000  # [ms] for the page's script on a loaded machine


@pytest.fixture(scope="module")
def chromium():
    """One headless Chromium for the module (playwright's sync API allows one driver at a time)."""
    with browser_helpers.browser(playwright, browser_helpers.ARGS) as b:
        yield b


def _open(browser, index: Path):
    """``index`` in a new page, once its script is done, with every console message and request kept."""
    pg = browser.new_page(viewport={"width": 1100, "height": 800})
    pg.dil_console, pg.dil_requests = [], []
    pg.on("console", lambda m: pg.dil_console.append((m.type, m.text)))
    pg.on("pageerror", lambda e: pg.dil_console.append(("pageerror", str(e))))
    pg.on("request", lambda r: pg.dil_requests.append(r.url))
    pg.goto(index.as_uri())
    pg.wait_for_function("window.dilReport && window.dilReport.ready === true", timeout=WAIT)
    return pg


@pytest.fixture(scope="module")
def page(chromium, tmp_path_factory):
    """The report of two synthetic laps open in Chromium."""
    pg = _open(chromium, C.write_report(report_laps.comparison(), tmp_path_factory.mktemp("report") / "rep"))
    yield pg
    SHOTS.mkdir(parents=True, exist_ok=True)
    pg.screenshot(path=str(SHOTS / "compare_report.png"), full_page=True)
    pg.close()


def _cursors(pg) -> list:
    return pg.evaluate("dilReport.plots.map(u => [u.cursor.idx, u.cursor.left])")


def _hover(pg, plot: int, fraction: float) -> None:
    over = pg.locator(".u-over").nth(plot)
    over.scroll_into_view_if_needed()
    box = over.bounding_box()
    pg.mouse.move(box["x"] + fraction * box["width"], box["y"] + 0.5 * box["height"])


def _x_scales(pg) -> list:
    return pg.evaluate("dilReport.plots.map(u => [u.scales.x.min, u.scales.x.max])")


def test_loads_offline_with_no_console_error(page):
    assert page.evaluate("typeof uPlot") == "function"
    assert [m for m in page.dil_console if m[0] in ("error", "pageerror", "warning")] == []
    assert all(u.startswith(("file:", "data:")) for u in page.dil_requests), page.dil_requests


def test_every_plot_has_data(page):
    n = page.evaluate("dilReport.plots.length")
    assert n == 1 + len(C.PLOTS)  # the delta time and every channel plot
    sizes = page.evaluate("dilReport.plots.map(u => u.data.slice(1).map(s => s.filter(v => v != null).length))")
    assert all(len(series) >= 2 and min(series) > 100 for series in sizes), sizes  # both laps, every plot
    # drawn, not only given: each plot's canvas has the size of its box
    assert page.evaluate("dilReport.plots.every(u => u.ctx.canvas.width > 300 && u.bbox.height > 50)")
    assert page.evaluate("dilReport.maps.map(m => m.segments)") == [len(report_laps.comparison().aligned.s) - 1]


def test_the_cursor_moves_on_all_plots(page):
    _hover(page, 3, 0.3)
    page.wait_for_function("dilReport.plots.every(u => u.cursor.idx != null)", timeout=WAIT)
    first = _cursors(page)
    _hover(page, 3, 0.7)
    page.wait_for_function(f"dilReport.plots.every(u => u.cursor.idx != null && u.cursor.idx > {first[0][0]})",
                           timeout=WAIT)
    second = _cursors(page)
    idx = {c[0] for c in second}
    assert len(idx) == 1 and len({c[0] for c in first}) == 1  # one place on every plot
    assert all(b[0] > a[0] and b[1] > a[1] >= 0 for a, b in zip(first, second))
    assert page.evaluate("dilReport.maps.map(m => m.idx)") == [second[0][0]]  # the map's markers follow


def test_drag_zooms_and_shift_drag_pans_all_plots_together(page):
    whole = _x_scales(page)
    over = page.locator(".u-over").nth(1)
    over.scroll_into_view_if_needed()
    box = over.bounding_box()
    y = box["y"] + 0.5 * box["height"]
    page.mouse.move(box["x"] + 0.25 * box["width"], y)
    page.mouse.down()
    page.mouse.move(box["x"] + 0.5 * box["width"], y, steps=5)
    page.mouse.up()
    page.wait_for_function("dilReport.plots.every(u => u.scales.x.max - u.scales.x.min < 60)", timeout=WAIT)
    zoomed = _x_scales(page)
    assert len({tuple(z) for z in zoomed}) == 1  # one range on every plot
    lo, hi = zoomed[0]
    assert whole[0][0] < lo < hi < whole[0][1] and hi - lo == pytest.approx(0.25 * (whole[0][1] - whole[0][0]), rel=0.1)
    page.keyboard.down("Shift")
    page.mouse.move(box["x"] + 0.6 * box["width"], y)
    page.mouse.down()
    page.mouse.move(box["x"] + 0.4 * box["width"], y, steps=5)
    page.mouse.up()
    page.keyboard.up("Shift")
    panned = _x_scales(page)
    assert len({tuple(z) for z in panned}) == 1
    assert panned[0][0] > lo and panned[0][1] - panned[0][0] == pytest.approx(hi - lo, rel=1e-6)  # moved on, same width
    page.locator(".dil-tools button", has_text="reset").click()
    assert _x_scales(page) == whole


def test_the_map_colours_by_speed_on_the_toggle(page):
    by_delta = page.evaluate("dilReport.maps[0].range")
    assert by_delta[0] == -by_delta[1] and by_delta[1] == pytest.approx(1.753, abs=0.01)  # the slow lap's delta
    page.locator("input[value=speed]").check()
    page.wait_for_function("dilReport.maps[0].by === 'speed'", timeout=WAIT)
    lo, hi = page.evaluate("dilReport.maps[0].range")
    assert lo == pytest.approx(0.7 * 12.0 * 3.6, rel=0.02) and hi == pytest.approx(12.0 * 3.6, rel=0.02)  # km/h
    assert page.evaluate("dilReport.maps[0].segments") > 100


def test_study_figures_share_a_cursor_per_maneuver(chromium, tmp_path):
    """A small study's page (the step steer, YTDC and SVC): figures 5.8-5.10 and 5.13 with data, one cursor."""
    from dil_app.cli import main

    out = tmp_path / "study"
    assert main(["study", "--quick", "--maneuvers", "step_steer", "--configs", "ytdc,svc-net", "--no-sessions",
                 "--workers", "1", "--out", str(out)]) == 0
    assert list(out.glob("*.png")) == []  # no --png
    pg = _open(chromium, out / "index.html")
    try:
        titles = pg.evaluate("dilReport.plots.map(u => u.root.querySelector('.u-title').textContent)")
        assert [t.split(":")[0] for t in titles] == ["Figure 5.8", "Figure 5.9", "Figure 5.10", "Figure 5.13"]
        sizes = pg.evaluate("dilReport.plots.map(u => u.data.slice(1).map(s => s.filter(v => v != null).length))")
        assert [len(s) for s in sizes] == [2, 2, 2, 2] and min(min(s) for s in sizes) > 100, sizes
        _hover(pg, 0, 0.5)
        pg.wait_for_function("dilReport.plots.every(u => u.cursor.idx != null)", timeout=WAIT)
        at = pg.evaluate("dilReport.plots.map(u => u.data[0][u.cursor.idx])")
        assert max(at) - min(at) < 0.02  # the same time on every figure of the maneuver (their grids differ)
        assert [m for m in pg.dil_console if m[0] in ("error", "pageerror", "warning")] == []
        assert all(u.startswith(("file:", "data:")) for u in pg.dil_requests), pg.dil_requests
    finally:
        pg.close()
