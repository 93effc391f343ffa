"""The browser viewer without a browser: geometry, car transforms, commands, ports (issue 6)."""

from __future__ import annotations

import math
import socket

import numpy as np
import pytest
from browser_helpers import wait_until

from dil_app.adapters.viewer import Viewer, check_port
from dil_app.adapters.viewer import scene as sc
from dil_app.adapters.viewer.dashboard import DashScale, dashboard_html, fmt_lap
from dil_app.adapters.viewer.panel import HeldControls, gain_spec
from dil_app.adapters.viewer.plots import PlotBuffer
from dil_app.errors import DilError
from dil_app.runtime.live import (KeyDrive, LapClock, LiveFrame, Pause, Rate, Reset, SelectController, SetGain,
                                  Shift)
from dil_app.vehicle import layout as L


class Clock:
    def __init__(self):
        self.t = 100.0

    def __call__(self):
        return self.t


@pytest.fixture()
def viewer(course, car):
    clock = Clock()
    v = Viewer(course, car, port=0, controllers=["open", "ytdc", "svc"],
               gains={"ytdc": {"ytc_gain": 5000.0, "ydc_gain": (400.0, 0.0, 1000.0)}, "svc": {"gain": 2500.0}},
               clock=clock)
    v.test_clock = clock
    yield v
    v.close()


# --------------------------------------------------------------------------- course geometry


def test_road_mesh_spans_the_road_width_around_the_centre_line(course):
    geo = sc.course_geometry(course, ds=1.0)
    v = geo.road.vertices.astype(float)
    assert np.allclose(v[:, 2], sc.Z_ROAD)
    # the left/right vertex of each pair lies road_width/2 either side of the centre line
    mid = (v[0::2, :2] + v[1::2, :2]) / 2
    width = np.hypot(*(v[0::2, :2] - v[1::2, :2]).T)
    assert np.allclose(width, course.road_width, atol=1e-3)
    smp = sc.course_samples(course, ds=1.0)
    assert smp["s"][0] == pytest.approx(-course.runoff) and smp["s"][-1] == pytest.approx(course.length + course.runoff)
    on_course = (smp["s"] >= 0.0) & (smp["s"] <= course.length)  # the run-off straights aside
    s, d = course.project(mid[on_course, 0], mid[on_course, 1])
    assert np.abs(d).max() < 0.02
    assert np.allclose(s, smp["s"][on_course], atol=0.05)  # the pairs sit at their centre-line points
    s_l, d_l = course.project(v[0::2][on_course, 0], v[0::2][on_course, 1])
    assert np.allclose(d_l, course.road_width / 2, atol=0.02)
    # every road triangle faces up (seen from above counter-clockwise) and is not degenerate
    f = geo.road.faces
    a, b, c = v[f[:, 0]], v[f[:, 1]], v[f[:, 2]]
    nz = np.cross(b - a, c - a)[:, 2]
    assert (nz > 1e-6).all()
    # the road covers the whole course and its run-off
    assert s.min() < 0.01 and s.max() > course.length - 0.01


def test_margins_carry_their_own_friction_band(course):
    geo = sc.course_geometry(course, ds=1.0)
    v = geo.margins.vertices.astype(float)
    assert np.allclose(v[:, 2], sc.Z_MARGIN)
    n = len(v) // 2  # two strips: left then right
    inner = np.concatenate([v[1:n:2], v[n::2]])  # the road-side edges
    smp = sc.course_samples(course)
    keep = (smp["s"] > 1.0) & (smp["s"] < course.length - 1.0)
    s, d = course.project(inner[np.tile(keep, 2), 0], inner[np.tile(keep, 2), 1])
    assert np.allclose(np.abs(d), course.road_width / 2, atol=0.02)
    outer = v[0:n:2][keep]
    _, d_out = course.project(outer[:, 0], outer[:, 1])
    # the outer margin edge sits margin_width beyond the road, except on the inside of the
    # 7.5 m hairpins where it stops short of the centre of curvature
    full = np.isclose(np.abs(d_out), course.road_width / 2 + course.margin_width, atol=0.05)
    assert full.mean() > 0.8
    assert (np.abs(d_out) <= course.road_width / 2 + course.margin_width + 0.05).all()
    assert course.mu_at_offset(course.road_width / 2 + 0.5 * course.margin_width) == course.mu_margin


def test_cones_start_and_finish_lines(course):
    geo = sc.course_geometry(course)
    assert geo.cones.shape == (len(course.cones), 3)
    assert np.allclose(geo.cones[:, :2], course.cones)
    x0, y0, _ = course.pose(course.start_s)
    c = geo.start_line.vertices.astype(float).mean(0)
    assert math.hypot(c[0] - x0, c[1] - y0) < 0.05
    white, black = geo.finish_line
    xf, yf, _ = course.pose(course.finish_s)
    allv = np.concatenate([white.vertices, black.vertices]).astype(float)
    assert math.hypot(*(allv[:, :2].mean(0) - (xf, yf))) < 0.5
    assert len(white.faces) == len(black.faces)
    cone = sc.cone_mesh()
    assert cone.vertices[:, 2].max() == pytest.approx(sc.CONE_HEIGHT)
    assert cone.faces.max() < len(cone.vertices)


def test_a_cone_maps_cones_keep_their_colours_and_spaced_cones_their_own(course):
    from dil_app.config.course_file import load_course

    fs = load_course("eufs_small_track")  # blue left, yellow right, orange at the start (a cone map's)
    geo = sc.course_geometry(fs)
    assert geo.cone_colours.shape == (len(fs.cones), 3) and geo.cone_colours.dtype == np.uint8
    _, d = fs.project(fs.cones[:, 0], fs.cones[:, 1])
    by = {c: np.array([k == c for k in fs.cone_colours]) for c in ("blue", "yellow", "orange")}
    assert by["blue"].sum() > 10 and by["yellow"].sum() > 10 and by["orange"].sum() >= 2
    assert (d[by["blue"]] > 0).all() and (d[by["yellow"]] < 0).all()  # ISO 8855: + left
    assert (geo.cone_colours[by["blue"]] == sc.COLOURS["cone_blue"]).all()
    assert (geo.cone_colours[by["yellow"]] == sc.COLOURS["cone_yellow"]).all()
    assert (geo.cone_colours[by["orange"]] == sc.COLOURS["cone_orange"]).all()
    # the 2007 course's cones are spaced along its edges: the one traffic-cone colour
    assert set(course.cone_colours) == {"edge"}
    assert (sc.course_geometry(course).cone_colours == sc.COLOURS["cone"]).all()


# --------------------------------------------------------------------------- car transforms


def _row(**kw):
    out = np.zeros(L.O_SIZE)
    for k, v in kw.items():
        if isinstance(v, (list, tuple)):
            idx = getattr(L, f"O_{k.upper()}")
            out[idx:idx + 4] = v
        else:
            out[getattr(L, f"O_{k.upper()}")] = v
    return out


def test_wheel_positions_follow_the_body_yaw(car):
    geom = sc.CarGeometry.from_car(car)
    assert geom.wheelbase == pytest.approx(1.64)  # vehicle file, thesis 4.2.5
    assert geom.front_x - geom.rear_x == pytest.approx(1.64)
    assert geom.track_front == pytest.approx(1.2)
    out = _row(x=10.0, y=-4.0, z=geom.z0, yaw=math.pi / 2)
    pose = sc.car_pose(out, geom)
    # yaw 90 deg: body x points to world +y, body y (left) to world -x
    for i in range(4):
        hx, hy = geom.hardpoints[i]
        assert pose.wheel_positions[i, 0] == pytest.approx(10.0 - hy, abs=1e-9)
        assert pose.wheel_positions[i, 1] == pytest.approx(-4.0 + hx, abs=1e-9)
        assert pose.wheel_positions[i, 2] == pytest.approx(geom.h0[i], abs=1e-9)
    fl, fr, rl = pose.wheel_positions[0], pose.wheel_positions[1], pose.wheel_positions[2]
    assert fl[1] - rl[1] == pytest.approx(1.64)  # wheelbase along the heading
    assert fl[0] - fr[0] == pytest.approx(-1.2)  # left wheel further to -x when heading +y
    assert np.allclose(pose.body_wxyz, [math.cos(math.pi / 4), 0, 0, math.sin(math.pi / 4)])


def _wheel_yaw_and_spin(q):
    w, x, y, z = q
    R = np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
                  [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
                  [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]])
    axle = R @ [0.0, 1.0, 0.0]  # stays horizontal: wheels steer about z and spin about their axle
    fwd = R @ [1.0, 0.0, 0.0]
    return math.atan2(-axle[0], axle[1]), axle, fwd


def test_front_wheels_steer_and_all_wheels_spin(car):
    geom = sc.CarGeometry.from_car(car)
    yaw = 0.3
    delta = [0.20, 0.17, 0.001, -0.001]
    out = _row(z=geom.z0, yaw=yaw, delta=delta)
    pose = sc.car_pose(out, geom, spin=np.array([0.0, 0.0, 1.0, 0.0]))
    for i in range(4):
        heading, axle, fwd = _wheel_yaw_and_spin(pose.wheel_wxyz[i])
        assert heading == pytest.approx(yaw + delta[i], abs=1e-9)
        assert axle[2] == pytest.approx(0.0, abs=1e-12)
    # the spun rear-left wheel: its forward vector is pitched by the spin (rolling forward
    # turns about +y, so the front of the wheel goes down)
    _, _, fwd = _wheel_yaw_and_spin(pose.wheel_wxyz[2])
    assert fwd[2] == pytest.approx(-math.sin(1.0), abs=1e-9)


def test_suspension_travel_and_roll_move_the_wheels(car):
    geom = sc.CarGeometry.from_car(car)
    travel = [0.01, -0.02, 0.0, 0.005]
    roll = math.radians(2.0)
    out = _row(z=geom.z0, roll=roll, travel=travel)
    pose = sc.car_pose(out, geom)
    for i in range(4):
        hx, hy = geom.hardpoints[i]
        z_hp = geom.z0 + math.cos(0.0) * math.sin(roll) * hy  # model: Z + r20 hx + r21 hy
        assert pose.wheel_positions[i, 2] == pytest.approx(geom.h0[i] + travel[i] + z_hp - geom.z0, abs=1e-12)
    # positive roll (ISO: right side down) lifts the left hardpoints
    assert pose.wheel_positions[0, 2] - travel[0] > pose.wheel_positions[1, 2] - travel[1]


# --------------------------------------------------------------------------- commands


def test_gui_callbacks_queue_ui_commands(viewer):
    assert viewer.commands() == []
    viewer._ctrl.value = "svc"  # set by the viewer itself: no command echo
    assert viewer.commands() == []
    viewer.gui_event("controller", "update", "ytdc")
    viewer.gui_event("ytdc gains/ytc_gain", "update", 7500.0)
    for label in ("Shift up", "Shift down", "Reset car", "Back on course here", "Pause"):
        viewer.gui_event(label)
    viewer.gui_event("key E", "trigger")
    assert viewer.commands() == [SelectController("ytdc"), SetGain("ytc_gain", 7500.0), Shift(+1), Shift(-1),
                                 Reset(False), Reset(True), Pause(True), Shift(+1)]
    assert viewer.commands() == []
    assert viewer._gain_folders["ytdc"].visible and not viewer._gain_folders["svc"].visible


def test_gain_slider_ranges(viewer):
    s = viewer._gain_sliders["ytdc"]
    assert (s["ytc_gain"].min, s["ytc_gain"].max) == (0.0, 15000.0)  # 0 .. 3x calibration
    assert (s["ydc_gain"].min, s["ydc_gain"].max) == (0.0, 1000.0)  # given range
    g = gain_spec("k", -2.0)
    assert (g.lo, g.hi) == (-6.0, 0.0)
    assert gain_spec("k", {"value": 1.0, "min": 0.5, "max": 2.0}).hi == 2.0
    with pytest.raises(DilError, match="gain 'k'"):
        gain_spec("k", (1.0, 3.0, 2.0))
    with pytest.raises(DilError, match="gain 'k'"):
        gain_spec("k", "fast")


def test_hold_buttons_drive_and_letting_go_hands_back(viewer):
    clock = viewer.test_clock
    viewer.gui_event("Throttle", "hold")
    assert viewer.commands() == [KeyDrive(steer=0.0, throttle=1.0, brake=0.0, active=True)]
    for _ in range(10):  # held: repeats at 20 Hz, no new command
        clock.t += 0.05
        viewer.gui_event("Throttle", "hold")
        assert viewer.commands() == []
    viewer.gui_event("Steer left", "hold")
    steer = []
    for _ in range(30):
        clock.t += 0.01
        viewer.gui_event("Steer left", "hold")
        viewer.gui_event("Throttle", "hold")
        steer += [c.steer for c in viewer.commands()]
    assert steer == sorted(steer) and steer[-1] == pytest.approx(viewer.keys.steer_amount)  # ramps to the amount
    assert len(steer) <= 16  # rate-limited to 50 Hz while ramping
    viewer.gui_event("Throttle")  # the click on release
    viewer.gui_event("Steer left")
    cmds = []
    for _ in range(100):
        clock.t += 0.02
        cmds += viewer.commands()
    assert cmds[0].throttle == 0.0 and cmds[0].active
    assert cmds[-1] == KeyDrive(0.0, 0.0, 0.0, active=False)
    assert sum(not c.active for c in cmds) == 1


def test_hotkeys_without_key_up():
    k = HeldControls()
    k.press("throttle", 0.0, "key")
    assert k.held("throttle", 0.5)  # through the auto-repeat delay
    assert not k.held("throttle", 0.75)  # a tap: released after key_first_hold
    k.press("left", 1.0, "key")
    for i in range(1, 30):  # auto-repeat at 30 Hz
        k.press("left", 1.0 + 0.6 + i / 30, "key")
    t_last = 1.6 + 29 / 30
    assert k.held("left", t_last + 0.1)
    assert not k.held("left", t_last + 0.2)  # released soon after the repeats stop
    k.press("right", 5.0, "key")
    assert not k.held("left", 5.0)  # opposite keys cancel


def test_rating_form_returns_a_rate_command(viewer):
    assert not viewer._rating.visible
    viewer.ask_rating("B")
    assert viewer._rating.visible and "stint B" in viewer._rating_md.content
    for name, value in zip(("stability", "turn_in", "predictability", "overall"), (4, 2, 5, 3)):
        viewer._rating_sliders[name].value = value
    viewer.gui_event("Submit rating")
    assert viewer.commands() == [Rate(stability=4, turn_in=2, predictability=5, overall=3)]
    assert not viewer._rating.visible


def test_blind_mode_hides_controller_names_and_gains(viewer):
    viewer.set_controllers(["A", "B"], "A")
    assert tuple(viewer._ctrl.options) == ("A", "B") and viewer._ctrl.value == "A"
    assert not any(f.visible for f in viewer._gain_folders.values())
    viewer.gui_event("controller", "update", "B")
    assert viewer.commands() == [SelectController("B")]


def test_publish_moves_the_car_and_integrates_wheel_spin(viewer, car):
    geom = viewer.geom
    out = _row(x=5.0, y=1.0, z=geom.z0, yaw=0.1, omega=[10.0, 10.0, 20.0, 20.0], speed=2.5)
    viewer.publish(LiveFrame(t=1.0, out=out, driver="test", controller="ytdc"))
    viewer.publish(LiveFrame(t=1.1, out=out, driver="test", controller="ytdc", lap=LapClock(number=1)))
    assert np.allclose(viewer._car.position, [5.0, 1.0, geom.z0])
    assert viewer._spin == pytest.approx([1.0, 1.0, 2.0, 2.0])
    assert np.allclose(viewer._wheels[0].position, viewer._pose.wheel_positions[0])
    assert viewer._ctrl.value == "ytdc"
    assert not viewer._ghost_node.visible
    viewer.set_ghost(np.array([0.0, 10.0]), np.array([0.0, 100.0]), np.array([0.0, 0.0]), np.zeros(2))
    viewer.test_clock.t += 1.0
    viewer.publish(LiveFrame(t=1.2, out=out, driver="test", controller="ytdc",
                             lap=LapClock(number=1, current_s=2.5)))
    assert viewer._ghost_node.visible and viewer._ghost_node.position[0] == pytest.approx(25.0)
    assert viewer.commands() == []  # showing a frame never makes commands


# --------------------------------------------------------------------------- ports, url


def test_port_in_use_is_one_line_dil_error(course, car):
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        s.listen(1)
        port = s.getsockname()[1]
        with pytest.raises(DilError) as e:
            Viewer(course, car, port=port, controllers=["open"], gains={})
        assert str(e.value) == f"viewer: port {port} on 127.0.0.1 is already in use (--port)"
        with pytest.raises(DilError, match="already in use"):
            check_port("127.0.0.1", port)
    with pytest.raises(DilError, match="not a TCP port"):
        check_port("127.0.0.1", 70000)
    with pytest.raises(DilError, match="cannot listen on host 'no-such-host.invalid'"):
        check_port("no-such-host.invalid", 8080)


def test_binds_localhost_and_prints_nothing(course, car, capsys):
    v = Viewer(course, car, port=0, controllers=["open"], gains={})
    try:
        assert v.url == f"http://127.0.0.1:{v.port}" and v.port > 0
        assert v.clients == 0
        with socket.create_connection(("127.0.0.1", v.port), timeout=2):
            pass
    finally:
        v.close()
    out = capsys.readouterr()
    assert out.out == "" and out.err == ""


# --------------------------------------------------------------------------- dashboard, plots


def test_dashboard_shows_the_instruments(car):
    out = _row(engine_rpm=9876.0, speed=20.0, gear=3, throttle=0.5, brake=0.0, cpl_command=2500.0)
    f = LiveFrame(t=3.0, out=out, driver="keyboard", controller="svc (net)",
                  lap=LapClock(number=2, current_s=12.3456, last_s=62.5, best_s=61.0, delta_s=-0.42),
                  message="wheel unplugged: stopping")
    html = dashboard_html(f, DashScale.from_car(car))
    assert ">3<" in html and ">72<" in html  # gear, km/h
    assert "12.346" in html and "1:02.500" in html and "1:01.000" in html
    assert "-0.42" in html and "#3ddc84" in html  # faster than best: green
    assert "2500 MBengt" in html and "svc (net)" in html and "wheel unplugged" in html
    assert "9876" in html
    assert fmt_lap(float("nan")) == "--"


def test_plot_buffer_keeps_the_last_window():
    b = PlotBuffer(2, window_s=10.0, min_dt=0.02)
    for k in range(2000):  # 20 s at 100 Hz
        b.append(k * 0.01, [k, -k])
    t, v = b.window()
    assert t[-1] == 0.0 and t[0] >= -10.0 - 1e-9 and t[0] < -9.9
    assert np.all(np.diff(t) > 0)
    assert np.allclose(v[:, 0], -v[:, 1]) and v[-1, 0] == 1998
    b.append(0.0, [0, 0])  # time went back: a new session
    t, v = b.window()
    assert len(t) == 1


# --------------------------------------------------------------------------- who may drive


def test_client_access_policy():
    from dil_app.adapters.viewer.access import ClientAccess, is_loopback, is_loopback_host, token_in, viewer_url

    assert all(is_loopback(a) for a in ("127.0.0.1", "127.5.0.1", "::1", "::ffff:127.0.0.1", "localhost"))
    assert not any(is_loopback(a) for a in ("192.0.2.10", "0.0.0.0", "::", "::ffff:192.0.2.1", "", None, "x"))
    assert is_loopback_host("127.0.0.1") and is_loopback_host("localhost") and not is_loopback_host("0.0.0.0")
    assert token_in("/?token=abc") == "abc" and token_in("/") is None and token_in(None) is None
    url = viewer_url("192.0.2.10", 8080, "T0k-_")
    assert url == "http://192.0.2.10:8080/?websocket=ws://192.0.2.10:8080/?token=T0k-_"
    assert viewer_url("127.0.0.1", 8080, None) == "http://127.0.0.1:8080"
    a = ClientAccess("secret")
    assert a.admit(1, "127.0.0.1", "/") and a.allowed(1)  # this machine: no token needed
    assert not a.admit(2, "192.0.2.10", "/") and not a.allowed(2)
    assert not a.admit(3, "192.0.2.10", "/?token=wrong") and a.admit(4, "192.0.2.10", "/?token=secret")
    assert a.admit(5, None, "/?token=secret") and not a.admit(10, None, "/")  # unknown peer: only the token counts
    assert not ClientAccess(None).admit(6, "192.0.2.10", "/?token=secret")  # loopback bind: none from outside
    assert not a.allowed(99) and not a.known(99)  # never admitted: no control
    a.forget(4)
    assert not a.known(4)


@pytest.fixture()
def net_viewer(course, car, capsys):
    v = Viewer(course, car, host="0.0.0.0", port=0, controllers=["open", "ytdc"],
               gains={"ytdc": {"ytc_gain": 5000.0}})
    yield v
    v.close()


def test_a_network_viewer_warns_and_a_client_without_the_token_cannot_drive(net_viewer, capsys):
    from dil_app.adapters.viewer.access import token_in

    v = net_viewer
    err = capsys.readouterr().err.strip().splitlines()
    assert err == [f"viewer on 0.0.0.0:{v.port} accepts driving input from the network; "
                   "clients need the token in the URL"]
    assert v.token and len(v.token) >= 20
    assert token_in(v.url.partition("?websocket=")[2]) == v.token and f":{v.port}/" in v.url
    v.access.admit(7, "192.0.2.10", "/")  # another machine, no token (the address faked at the boundary)
    v.access.admit(8, "192.0.2.11", f"/?token={v.token}")  # another machine with the token
    v.access.admit(9, "127.0.0.1", "/")  # this machine
    for cid in (7,):
        v.gui_event("Throttle", "hold", client_id=cid)
        v.gui_event("Reset car", client_id=cid)
        v.gui_event("key E", "trigger", client_id=cid)
        v.gui_event("controller", "update", "ytdc", client_id=cid)
        v.gui_event("ytdc gains/ytc_gain", "update", 7000.0, client_id=cid)
    assert v.commands() == []  # no KeyDrive either: the throttle was never pressed
    v.gui_event("key E", "trigger", client_id=8)
    v.gui_event("Reset car", client_id=9)
    assert v.commands() == [Shift(+1), Reset(False)]


def test_a_loopback_viewer_needs_no_token(viewer, capsys):
    assert viewer.token is None and "?" not in viewer.url and capsys.readouterr().err == ""
    viewer.gui_event("Reset car")
    assert viewer.commands() == [Reset(False)]


def _connect(v, path="/"):
    """A raw websocket client speaking viser's protocol (no browser); its id once the viewer admitted it."""
    import time as _time

    import viser
    from websockets.sync.client import connect

    before = set(v._views)
    from viser._messages import ViewerCameraMessage

    ws = connect(f"ws://127.0.0.1:{v.port}{path}", subprotocols=[f"viser-v{viser.__version__}"],
                 open_timeout=30, max_size=None)
    # viser counts a client as connected at its first camera report, as a browser sends at once
    _send(ws, ViewerCameraMessage(wxyz=(1.0, 0.0, 0.0, 0.0), position=(0.0, 0.0, 10.0), fov=1.0, near=0.05,
                                  far=1500.0, image_height=480, image_width=640, look_at=(0.0, 0.0, 0.0),
                                  up_direction=(0.0, 0.0, 1.0)))
    end = _time.monotonic() + 30
    while _time.monotonic() < end:
        new = set(v._views) - before
        if new and v.access.known(next(iter(new))):
            return ws, next(iter(new))
        _time.sleep(0.02)
    raise AssertionError("the viewer saw no client")


def _send(ws, message) -> None:
    import msgspec

    ws.send(msgspec.msgpack.encode(message.as_serializable_dict()))


def _wait(cond, timeout=30.0) -> bool:
    return wait_until(cond, timeout, poll=0.02)


def test_real_connections_are_admitted_by_address_and_token(net_viewer, monkeypatch):
    """Over a real websocket: the peer address and the handshake's path reach the policy; a refused
    client's slider is set back and its events dropped, its own camera key still works."""
    from viser._messages import CommandTriggerMessage, GuiUpdateMessage

    v = net_viewer
    seen = {}
    real_peer = v._peer

    def peer(client):
        seen[client.client_id] = real_peer(client)
        addr, path = seen[client.client_id]
        return ("192.0.2.10" if addr == "127.0.0.1" else addr), path  # this test's clients look remote

    monkeypatch.setattr(v, "_peer", peer)
    slider = v._controls["ytdc gains/ytc_gain"]
    ws_no, no = _connect(v)
    ws_tok, tok = _connect(v, f"/?token={v.token}")
    try:
        assert seen[no] == ("127.0.0.1", "/") and seen[tok] == ("127.0.0.1", f"/?token={v.token}")
        assert not v.access.allowed(no) and v.access.allowed(tok)
        t0 = slider.update_timestamp
        _send(ws_no, GuiUpdateMessage(slider._impl.uuid, {"value": 9000.0}))
        _send(ws_no, CommandTriggerMessage(v._hotkeys["C"]._impl.uuid))  # its own camera: allowed
        assert _wait(lambda: v._views[no]["mode"] != "chase")
        assert _wait(lambda: slider.update_timestamp > t0 and slider.value == 5000.0)  # set back
        assert v.commands() == []
        _send(ws_tok, GuiUpdateMessage(slider._impl.uuid, {"value": 6000.0}))
        assert _wait(lambda: slider.value == 6000.0)
        assert _wait(lambda: SetGain("ytc_gain", 6000.0) in v.commands())
    finally:
        ws_no.close()
        ws_tok.close()
