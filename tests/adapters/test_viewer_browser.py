"""The viewer page in headless Chromium (Debian's, through Playwright): course, car, two clients (issue 6)."""

from __future__ import annotations

import os
import threading
import time
from pathlib import Path

import numpy as np
import browser_helpers
import pytest

pytestmark = browser_helpers.MARKS
playwright = pytest.importorskip("playwright.sync_api", reason="playwright (python) is not installed")

from dil_app.adapters.viewer import Viewer  # noqa: E402
from dil_app.config.course_file import load_course  # noqa: E402
from dil_app.config.vehicle_file import load_vehicle  # noqa: E402
from dil_app.runtime.live import KeyDrive, LapClock, LiveFrame, LoopStats  # noqa: E402
from dil_app.vehicle import layout as L  # noqa: E402
from dil_app.vehicle.pack import Car  # noqa: E402

VIEW_W, VIEW_H = 960, 560  # small: software WebGL on a loaded 2-core machine
PANEL_W = 345  # the control panel floats at the right
# regions of the screenshot (rows, columns): the 3D view is the whole page, the WebGL notice
# of software rendering covers the top-left corner and the control panel the right side
SKY = (slice(0, int(0.25 * VIEW_H)), slice(330, VIEW_W - PANEL_W))
LOW = (slice(VIEW_H // 2, VIEW_H), slice(0, VIEW_W - PANEL_W))
CAR = (slice(int(0.45 * VIEW_H), int(0.85 * VIEW_H)), slice(int(0.4 * VIEW_W), VIEW_W - PANEL_W))
SHOTS = Path(os.environ.get("DIL_VIEWER_SHOTS", "/tmp/dil_viewer_shots"))


@pytest.fixture(scope="module")
def chromium():
    """One headless Chromium for the module (playwright's sync API allows one driver at a time)."""
    with browser_helpers.browser(playwright, browser_helpers.WEBGL_ARGS) as b:
        yield b


def _served(make_viewer, hz: float, browser):
    """A viewer (made by ``make_viewer(course, car)``) with the autocross and a car rolling down
    the start straight, fed frames at ``hz`` from a thread, and the browser to look at it."""
    car = Car.from_vehicle(load_vehicle("fs_racecar"))
    course = load_course("autocross_2007")
    x0, y0, h0 = course.start_pose
    S = car.initial_state(8.0, 2, x0, y0, h0)
    U = car.inputs(4000)
    U[:, L.U_THROTTLE] = 0.25
    U[:, L.U_GEAR] = 2
    rows = car.run(S, U, every=33)  # ~30 frames per simulated second
    v = make_viewer(course, car)
    stop = threading.Event()

    def loop():
        i = 0
        while not stop.is_set():
            row = rows[i % len(rows)]
            i += 1
            v.publish(LiveFrame(t=i / 30.0, out=row.copy(), driver="autopilot", controller="ytdc",
                                lap=LapClock(number=1, current_s=i / 30.0), stats=LoopStats(viewer_fps=30.0)))
            stop.wait(1 / hz)

    th = threading.Thread(target=loop, daemon=True)
    th.start()
    yield v, browser
    stop.set()
    th.join(2.0)
    v.close()


@pytest.fixture(scope="module")
def session(chromium):
    """The viewer in the test's process, published at 20 Hz."""
    yield from _served(lambda course, car: Viewer(course, car, port=0, controllers=["open", "ytdc", "svc"],
                                                   gains={"ytdc": {"gain": 5000.0}}), 20.0, chromium)


_wait = browser_helpers.wait_until


def _open(browser, url):
    ctx = browser.new_context(viewport={"width": VIEW_W, "height": VIEW_H})
    page = ctx.new_page()
    # [ms] every action's bound (playwright's default 30 s): software WebGL and the page's scripts
    # on a 2-core machine with other jobs beside took longer than 30 s to settle a hover
    page.set_default_timeout(90000)
    page.goto(url)
    return ctx, page


def _classify(png: bytes):
    """Pixel masks of the sky, road, car body and cones in the screenshot.

    The colours are the scene's (scene.COLOURS) as three.js lights and tone-maps them: asphalt
    (62, 64, 70) renders about (112, 115, 132), the red body (196, 24, 36) about (235, 80, 88),
    the cone orange (255, 106, 0) about (205, 145, 30).
    """
    import io

    from PIL import Image

    img = np.asarray(Image.open(io.BytesIO(png)).convert("RGB")).astype(int)
    r, g, b = img[..., 0], img[..., 1], img[..., 2]
    sky = (b > r + 25) & (b > 90)
    road = (np.abs(r - g) < 12) & (b >= g) & (b - r < 35) & (r > 35) & (r < 150)
    body = (r > 100) & (g < 0.5 * r) & (b < 0.55 * r)
    cone = (r > 100) & (b < 0.3 * r) & (g > 0.5 * r) & (g < 0.85 * r)
    return img, sky, road, body, cone


def _rendered(page, name, timeout=120.0):
    """Screenshot once the scene has faded in (viser fades the canvas in; software GL is slow)."""
    end = time.monotonic() + timeout
    last = -1.0
    while True:
        png = _shot(page, name)
        masks = _classify(png)
        level = float(masks[0][SKY].mean())  # brightness of the sky: rises while fading in
        if (masks[1][SKY].mean() > 0.5 and abs(level - last) < 1.5) or time.monotonic() > end:
            return masks
        last = level
        time.sleep(1.0)


def _shot(page, name):
    SHOTS.mkdir(parents=True, exist_ok=True)
    png = page.screenshot(timeout=90000)
    (SHOTS / f"{name}.png").write_bytes(png)
    return png


def test_page_shows_course_and_car_to_two_clients(session):
    v, browser = session
    ctx1, page1 = _open(browser, v.url)
    assert _wait(lambda: v.clients == 1), "the browser never connected"
    img, sky, road, body, cone = _rendered(page1, "client1_chase")
    assert sky[SKY].mean() > 0.5, "the scene never rendered (no sky)"
    # chase camera: the car in the middle of the view, the road below and around it
    assert road[LOW].mean() > 0.15, "no road in the lower half of the view"
    centre = body[CAR]
    assert centre.mean() > 0.01, "no red car body in the middle of the chase view"
    assert body[SKY].mean() < 0.002  # ... and not in the sky
    assert cone[:, :VIEW_W - PANEL_W].sum() > 20, "no cones along the road"

    ctx2, page2 = _open(browser, v.url)
    assert _wait(lambda: v.clients == 2), "the second browser never connected"
    _, _, road2, body2, _ = _rendered(page2, "client2_chase")
    assert road2[LOW].mean() > 0.15
    assert body2[CAR].mean() > 0.01
    # cameras are per client: the second one goes overhead, the first stays in chase
    view2 = [vw for vw in v._views.values() if vw["client"].client_id == max(v._views)][0]
    view2["dropdown"].value = "overhead"
    time.sleep(2.5)
    _, _, road3, body3, _ = _classify(_shot(page2, "client2_overhead"))
    assert [vw["mode"] for vw in sorted(v._views.values(), key=lambda x: x["client"].client_id)] == [
        "chase", "overhead"]
    assert body3.mean() < centre.mean()  # from 40 m the car is small
    ctx2.close()
    assert _wait(lambda: v.clients == 1), "a closed browser stays counted"
    ctx1.close()
    assert _wait(lambda: v.clients == 0)


def test_hold_button_and_hotkey_drive_from_the_browser(session):
    _hold_and_hotkey(*session)


@pytest.fixture(scope="module")
def process_session(chromium):
    """What `dil drive` runs: the viewer in its own process, fed frames at 30 Hz."""
    from dil_app.adapters.viewer.process import ViewerProcess

    yield from _served(lambda course, car: ViewerProcess(course, car, port=0, controllers=["open", "ytdc"],
                                                          gains={"ytdc": {"gain": 5000.0}}), 30.0, chromium)


def test_viewer_process_shows_the_car_and_sends_commands_back(process_session):
    v, browser = process_session
    ctx, page = _open(browser, v.url)
    assert _wait(lambda: v.clients == 1), "the browser never connected to the viewer process"
    _, sky, road, body, _ = _rendered(page, "process_chase")
    assert sky[SKY].mean() > 0.5 and road[LOW].mean() > 0.15 and body[CAR].mean() > 0.01
    ctx.close()
    assert _wait(lambda: v.clients == 0)
    _hold_and_hotkey(v, browser)
    assert v.dropped < v.sent  # frames reach the child (a few may be dropped while it is busy)


def _hold_and_hotkey(v, browser):
    ctx, page = _open(browser, v.url)
    assert _wait(lambda: v.clients >= 1)
    v.commands()  # drop anything queued so far
    button = page.get_by_role("button", name="Throttle", exact=True)
    button.wait_for(timeout=60000)  # [ms] generous, as _wait: Chromium on a loaded 2-core machine
    button.hover()
    page.mouse.down()
    got = []
    assert _wait(lambda: got.extend(v.commands()) or any(
        isinstance(c, KeyDrive) and c.throttle == 1.0 for c in got), timeout=30.0), got
    page.mouse.up()
    assert _wait(lambda: got.extend(v.commands()) or (
        isinstance(got[-1], KeyDrive) and got[-1].throttle == 0.0), timeout=30.0), got[-3:]
    # a hotkey (viser command palette): A steers left
    page.mouse.click(300, 300)  # focus the 3D view
    got.clear()
    page.keyboard.down("a")
    ok = _wait(lambda: got.extend(v.commands()) or any(
        isinstance(c, KeyDrive) and c.steer > 0.0 for c in got), timeout=30.0)
    page.keyboard.up("a")
    assert ok, got
    assert _wait(lambda: got.extend(v.commands()) or any(
        isinstance(c, KeyDrive) and not c.active for c in got), timeout=30.0), "never handed back"
    ctx.close()


@pytest.fixture(scope="module")
def network_session(chromium):
    """A viewer bound beyond loopback (``--host 0.0.0.0``): a token in its URL."""
    yield from _served(lambda course, car: Viewer(course, car, host="0.0.0.0", port=0, controllers=["open", "ytdc"]),
                       20.0, chromium)


def test_a_remote_browser_may_control_only_with_the_token_in_its_url(network_session):
    """viser's page carries the printed URL's token into its websocket; without it a remote page
    may not control and is told it only watches (the browser's address faked as remote). That a
    refused client's events are dropped: test_viewer.py, over a raw websocket."""
    import socket

    v, browser = network_session
    real = v._peer
    v._peer = lambda client: ("192.0.2.10", real(client)[1])  # every page here looks like another machine
    url = v.url.replace(socket.gethostname(), "127.0.0.1")
    assert "?websocket=ws://127.0.0.1:" in url and url.endswith(f"?token={v.token}")
    for page_url, allowed in ((url.partition("/?websocket=")[0], False), (url, True)):
        ctx, page = _open(browser, page_url)
        assert _wait(lambda: v.clients == 1), "the browser never connected"
        # viser lists a client before our connect handler has admitted it (a race a loaded
        # machine lost once): wait for the handler too
        assert _wait(lambda: bool(v._views) and v.access.known(max(v._views))), "the client was never admitted"
        cid = max(v._views)
        assert v.access.allowed(cid) == allowed
        if not allowed:
            page.get_by_text("View only").first.wait_for(timeout=60000)  # [ms] it is told so
        ctx.close()
        assert _wait(lambda: v.clients == 0)
