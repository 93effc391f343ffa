"""The interactive report without a browser: one self-contained file, its data, --png (issue 17)."""

from __future__ import annotations

import json
import re

import numpy as np
import pytest
import report_laps

from dil_app.analysis import compare as C
from dil_app.analysis import html_report as H


def _data(page: str) -> dict:
    m = re.search(r'<script type="application/json" id="dil-report-data">(.*?)</script>', page, re.S)
    assert m, "no inlined data block"
    return json.loads(m.group(1))


def test_the_page_is_self_contained(tmp_path):
    index = C.write_report(report_laps.comparison(), tmp_path / "rep")
    page = index.read_text(encoding="utf-8")
    # nothing fetched: no script or stylesheet by reference, no URL in any src or href
    assert not re.search(r"<script[^>]*\bsrc\s*=", page, re.I)
    assert not re.search(r"<link[^>]*rel\s*=\s*[\"']?stylesheet", page, re.I)
    assert not re.search(r"\b(src|href)\s*=\s*[\"']?\s*(https?:)?//", page, re.I)
    assert not re.search(r"@import|url\(\s*[\"']?(https?:)?//", page, re.I)
    assert (H.VENDOR / "uPlot.iife.min.js").read_text(encoding="utf-8") in page  # uPlot inlined as shipped
    assert "MIT" in (H.VENDOR / "LICENSE").read_text(encoding="utf-8")
    assert sorted(p.name for p in index.parent.iterdir()) == ["index.html"]  # no PNG without --png
    assert "<img" not in page


def test_the_data_is_the_comparison_on_the_distance_grid(tmp_path):
    cmp = report_laps.comparison()
    data = _data(C.write_report(cmp, tmp_path / "rep").read_text(encoding="utf-8"))
    charts = data["charts"]
    # the delta time, then every plot of dil compare (the synthetic laps have every channel)
    assert [c["title"] for c in charts] == ["Delta time to the reference"] + [t for _n, t, _c, _y in C.PLOTS]
    al = cmp.aligned
    for c in charts:
        assert c["sync"] == "lap" and c["x"] == pytest.approx(al.s.tolist())
        assert c["marks"] == pytest.approx([40.0, 87.0])  # the sector lines inside the lap
        for s in c["series"]:
            assert len(s["values"]) == len(c["x"])
    delta = charts[0]["series"][1]["values"]  # the slow lap, 1.75 s behind at the end
    # 5 significant digits of the largest value: 0.0001 s on a 1.75 s delta
    np.testing.assert_allclose(delta, al.delta[1], rtol=0, atol=1e-4)
    speed = {s["label"]: s["values"] for s in charts[1]["series"]}
    np.testing.assert_allclose(speed["slow"], 3.6 * al.values(1, "speed"), rtol=0, atol=1e-2)
    (tmap,) = data["maps"]
    assert [p["label"] for p in tmap["laps"]] == ["fast", "slow"] and tmap["lap"] == 1  # the other lap first
    np.testing.assert_allclose(tmap["laps"][1]["delta"], al.delta[1], rtol=0, atol=1e-4)
    assert len(tmap["edges"]) == 2


def test_png_writes_the_figures_for_papers_and_links_them(tmp_path):
    index = C.write_report(report_laps.comparison(), tmp_path / "rep", png=True)
    page = index.read_text(encoding="utf-8")
    pngs = sorted(p.name for p in index.parent.glob("*.png"))
    assert pngs == sorted(["delta_time.png", "path.png", *(f"{n}.png" for n, *_ in C.PLOTS)])
    for name in pngs:
        assert (index.parent / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
        assert f'href="{name}"' in page
    assert len(_data(page)["charts"]) == 1 + len(C.PLOTS)  # the page stays interactive


def test_values_are_rounded_and_gaps_are_null():
    assert H.rounded([1234.5678, np.nan, -0.001234, np.inf]) == [1234.6, None, -0.0, None]
    # significant digits of the array's largest value: one resolution for the whole trace
    assert H.rounded([0.0123456, 0.5]) == [0.01235, 0.5]
    assert H.rounded([np.nan]) == [None]
    assert H.thin(10_000, 4000) == slice(None, None, 3) and H.thin(100) == slice(None, None, 1)
    out = H.on_grid(np.array([0.0, 1.0, 2.0, 3.0]), np.array([1.0, 2.0]), np.array([10.0, 20.0]))
    np.testing.assert_array_equal(out, [np.nan, 10.0, 20.0, np.nan])


def test_maneuvers_overlay_channels_against_time(tmp_path):
    co = report_laps.course()
    laps = [report_laps.lap(co, v, n) for v, n in ((14.0, "m1"), (12.0, "m2"))]
    laps = [C.LapTrace(p.path, {**p.meta, "kind": "maneuver"}, p.t, p.channels) for p in laps]
    cmp = C.compare(laps, None, ref=0)
    data = _data(C.write_report(cmp, tmp_path / "rep").read_text(encoding="utf-8"))
    assert data["maps"] == []  # no course, no map
    first, *rest = data["charts"]
    assert first["sync"] == "dist" and all(c["sync"] == "time" and c["xLabel"] == "time [s]" for c in rest)
    slow = max(float(p.t[-1]) for p in laps)
    assert rest[0]["x"][0] == 0.0 and rest[0]["x"][-1] == pytest.approx(slow, abs=0.01)
    fast = rest[0]["series"][0]["values"]
    assert fast[-1] is None and fast[0] is not None  # the faster run ends earlier: a gap, not a value
