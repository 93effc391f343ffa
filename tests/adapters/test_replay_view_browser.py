"""``dil view`` in headless Chromium: recorded frames reach the page, the scrub moves the car, the ghost is drawn (issue 17)."""

from __future__ import annotations

import hashlib
import os
import re
import shutil
import threading
import time
from pathlib import Path

import numpy as np
import browser_helpers
import pytest

pytestmark = browser_helpers.MARKS
playwright = pytest.importorskip("playwright.sync_api", reason="playwright (python) is not installed")

from dil_app.cli import main  # noqa: E402
from dil_app.record.recording import read_lap  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]
GOLDEN = ROOT / "tests" / "data"
VIEW_W, VIEW_H = 960, 560  # small: software WebGL on a loaded 2-core machine
PANEL_W = 345  # the control panel floats at the right; the WebGL notice covers the top left
SCENE = (slice(160, VIEW_H), slice(0, VIEW_W - PANEL_W))
SHOTS = Path(os.environ.get("DIL_VIEWER_SHOTS", "/tmp/dil_viewer_shots"))


_wait = browser_helpers.wait_until


CAMERA, SPEED, GHOST = range(3)  # the page's menus (comboboxes), top to bottom


def _choose(page, menu: int, option: str) -> None:
    """Pick ``option`` in the page's ``menu``-th menu, as a user does: open it, click the option."""
    page.get_by_role("combobox").nth(menu).click()
    page.get_by_role("option", name=option, exact=True).click()


def _stamp(p: Path) -> tuple[str, int]:
    return hashlib.sha256(p.read_bytes()).hexdigest(), p.stat().st_mtime_ns


def _pixels(page):
    """(red car body, translucent blue ghost) pixel masks of the 3D view (scene.COLOURS as three.js renders them)."""
    import io

    from PIL import Image

    png = page.screenshot(timeout=90000)
    SHOTS.mkdir(parents=True, exist_ok=True)
    (SHOTS / "replay_view.png").write_bytes(png)  # the last one looked at, for a failure
    img = np.asarray(Image.open(io.BytesIO(png)).convert("RGB")).astype(int)[SCENE]
    r, g, b = img[..., 0], img[..., 1], img[..., 2]
    return (r > 100) & (r > g + 40) & (r > b + 30), (g >= r + 10) & (b >= r + 25)  # red (pink under the
    # ghost); the ghost (90, 180, 255) at opacity 0.35 over the grey pad (105, 109, 125) renders about (136, 150, 167)


@pytest.fixture(scope="module")
def laps(tmp_path_factory):
    """The golden step steer to the left (the lead) and the same step to the right at 0 MBengt (the ghost)."""
    d = tmp_path_factory.mktemp("view")
    lead = d / "lead.mf4"
    shutil.copy2(GOLDEN / "golden_step.mf4", lead)
    right = d / "golden_step_right.yaml"
    right.write_text((GOLDEN / "golden_step.yaml").read_text().replace("direction: left", "direction: right"))
    assert main(["maneuver", str(right), "--coupling", "0", "--record", str(d / "rec")]) == 0
    ghost = d / "ghost.mf4"
    shutil.move(str(next((d / "rec").glob("*/lap_01.mf4"))), ghost)
    return lead, ghost


@pytest.fixture(scope="module")
def chromium():
    with browser_helpers.browser(playwright, browser_helpers.WEBGL_ARGS) as b:
        yield b


def test_a_recorded_lap_plays_scrubs_and_shows_its_ghost_in_the_browser(laps, chromium):
    from dil_app.commands.view import ViewSession

    before = [_stamp(p) for p in laps]
    rec, grec = read_lap(laps[0]), read_lap(laps[1])
    s = ViewSession.open(list(laps), port=0)  # what `dil view lead.mf4 ghost.mf4 --port 0 --paused` serves
    v, player = s.viewer, s.player
    stop = threading.Event()
    th = threading.Thread(target=s.serve, args=(stop.is_set,), kwargs={"play": False}, daemon=True)
    th.start()
    ctx = chromium.new_context(viewport={"width": VIEW_W, "height": VIEW_H})
    ctx.set_default_timeout(120000)  # [ms] a click waits for the page, which software WebGL keeps busy under load
    try:
        page = ctx.new_page()
        page.goto(s.url)
        assert _wait(lambda: v.clients == 1), "the browser never connected"
        play = page.get_by_role("button", name="Play", exact=True)
        play.wait_for(timeout=90000)  # [ms]
        time_slider = page.get_by_role("slider").nth(0)
        assert time_slider.get_attribute("aria-valuemax") == "1.5"  # the lead lap's 1.5 s
        assert _wait(lambda: _pixels(page)[0].mean() > 0.01, 90.0), "no red car in the chase view"

        # play at 0.25x from the browser: frames arrive, the car moves, the page's slider follows
        _choose(page, SPEED, "0.25x")
        assert _wait(lambda: player.clock.speed == 0.25, 30.0), "the speed menu never reached the replay"
        start = v._car.position.copy()
        play.click()
        assert _wait(lambda: float(time_slider.get_attribute("aria-valuenow")) > 0.0, 60.0), "no frame reached the page"
        assert _wait(lambda: np.hypot(*(v._car.position[:2] - start[:2])) > 1.0, 30.0), "the car never moved"
        # the one button, labelled Pause while it plays; on a slow page the 6 s lap may have ended
        # (paused at its end, labelled Play) before the click: then the click plays it again, the next pauses
        toggle = page.locator("button").filter(has_text=re.compile(r"^(Play|Pause)$"))
        for _ in range(3):
            if not player.clock.playing:
                break
            toggle.click()
            _wait(lambda: not player.clock.playing, 10.0)
        assert not player.clock.playing, "Pause never reached the replay"

        # the scrub: a click at 70 % of the time slider puts the car where it was recorded then
        track = page.locator(".mantine-Slider-root").nth(0)
        track.scroll_into_view_if_needed()
        bb = track.bounding_box()
        page.mouse.click(bb["x"] + 0.7 * bb["width"], bb["y"] + bb["height"] / 2)
        assert _wait(lambda: abs(player.clock.at(0.0) - 1.05) < 0.1, 30.0), player.clock
        t = player.clock.at(0.0)
        i = int(np.searchsorted(rec.t - rec.t[0], t, side="right") - 1)
        want = np.array([rec.channels["x"][i], rec.channels["y"][i]])
        assert _wait(lambda: np.allclose(v._car.position[:2], want, atol=1e-6), 10.0), (v._car.position, want)
        assert abs(float(time_slider.get_attribute("aria-valuenow")) - t) < 0.011

        # the ghost: at the lead's distance, where the right-hand step was; drawn, and gone with "(none)"
        s_lead = float(player.lead.s[i])
        tg = player.ghost.time_at(s_lead)
        gx, gy = np.interp(tg, grec.t - grec.t[0], grec.channels["x"]), np.interp(tg, grec.t - grec.t[0],
                                                                                   grec.channels["y"])
        assert v._ghost_node.visible and np.allclose(v._ghost_node.position[:2], [gx, gy], atol=1e-6)
        assert gy < -1.0 < 1.0 < v._car.position[1]  # one turned left, the other right
        page.get_by_text("ghost - lead").first.wait_for(timeout=30000)  # the dashboard's delta
        _choose(page, CAMERA, "overhead")  # both cars in view
        time.sleep(3.0)
        assert _wait(lambda: _pixels(page)[1].sum() > 150, 60.0), "no ghost drawn"
        with_ghost = _pixels(page)[1].sum()
        _choose(page, GHOST, "(none)")
        assert _wait(lambda: not v._ghost_node.visible, 30.0), "the ghost menu never reached the view"
        time.sleep(3.0)
        assert _wait(lambda: _pixels(page)[1].sum() < 0.2 * with_ghost, 60.0), "the ghost stays drawn"
    finally:
        ctx.close()
        stop.set()
        th.join(10.0)
        s.close()
    assert [_stamp(p) for p in laps] == before  # a replay never writes into what it reads
