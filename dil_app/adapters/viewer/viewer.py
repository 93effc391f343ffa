"""The browser view of `dil drive`: a viser server showing the course, the car and a dashboard.

The loop calls :meth:`Viewer.publish` at 30-60 Hz with a :class:`~dil_app.runtime.live.LiveFrame`
and drains :meth:`Viewer.commands` between physics blocks; the viewer never calls the loop.
publish() only moves six scene nodes and the followers' cameras; the dashboard text goes out at
``gui_hz`` and the plots at ``plot_hz`` (and only when changed), all inside one
``server.atomic()`` block. Browser callbacks (viser's threads) only queue commands.

Who may control: a client on this machine, or one that presents the token of the printed URL
(:mod:`dil_app.adapters.viewer.access`, which says what is and is not protected); bound
beyond loopback the viewer prints a one-line warning on stderr. Other clients only watch.
"""

from __future__ import annotations

import contextlib
import io
import math
import socket
import sys
import threading
import time
import warnings
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from dil_app.adapters.viewer import scene as sc
from dil_app.adapters.viewer.access import ClientAccess, is_loopback_host, network_warning, new_token, viewer_url
from dil_app.adapters.viewer.cameras import CAMERAS, HeadingFilter
from dil_app.adapters.viewer.dashboard import DashScale, dashboard_html
from dil_app.adapters.viewer.panel import CommandQueue, HeldControls, blind_names, gain_spec
from dil_app.adapters.viewer.plots import PLOTS, PlotBuffer, frame_values
from dil_app.errors import DilError
from dil_app.runtime.live import (LiveFrame, Pause, Rate, Reset, Seek, SelectController, SelectGhost, SetGain,
                                  SetSpeed, Shift, UiCommand)
from dil_app.vehicle import layout as L

# a browser closing mid-frame: viser warns once per queued message until its disconnect
# handler has run; the view carries on either way (issue 6: a closing browser never ends a session)
warnings.filterwarnings("ignore", message=r"Queued a \w+ on a closed connection")

_REGISTER = {"click": lambda h, cb: h.on_click(cb), "update": lambda h, cb: h.on_update(cb),
             "trigger": lambda h, cb: h.on_trigger(cb)}  # viser's public registration per event kind


@dataclass(frozen=True)
class GuiInput:
    """One browser event as the viewer's handlers see it: the control's value and who sent it."""

    value: Any = None
    client_id: int | None = None


RATING_ASPECTS = ("stability", "turn_in", "predictability", "overall")


@dataclass(frozen=True)
class ReplayPanel:
    """A replay's controls (``dil view``): the lead lap's extent, the ghost menu, the speeds.

    With one, the viewer shows a Replay folder (play/pause, speed, a time and a distance
    slider, the ghost) instead of the driving and controller tabs; its controls queue
    :class:`~dil_app.runtime.live.Pause`, ``SetSpeed``, ``Seek`` and ``SelectGhost``.
    """

    duration_s: float  # [s] the lead lap's time slider range
    length_m: float  # [m] the lead lap's distance slider range
    ghosts: tuple[str, ...] = ("(none)",)  # the ghost menu (lap labels and "(none)"), first shown first
    speed: float = 1.0  # [-] the speed shown first
    speeds: tuple[float, ...] = (0.25, 0.5, 1.0, 2.0, 4.0)  # [-] the speed menu


def _slider_max(extent: float, step: float) -> float:
    """A slider's end: ``extent`` rounded up to its ``step`` (at least one step), as the browser shows it."""
    return round(max(math.ceil(extent / step - 1e-9), 1) * step, 6)


def speed_label(x: float) -> str:
    """The speed menu's text for a factor: ``0.25x``."""
    return f"{x:g}x"

# hotkeys (viser command palette): key -> driving control, and one-shot actions
DRIVE_KEYS = {"W": "throttle", "arrowup": "throttle", "S": "brake", "arrowdown": "brake",
              "A": "left", "arrowleft": "left", "D": "right", "arrowright": "right"}
ACTION_KEYS = {"E": ("shift up", Shift(+1)), "Q": ("shift down", Shift(-1)),
               "R": ("reset car to the start", Reset(False)), "T": ("back on the course here", Reset(True))}


def check_port(host: str, port: int) -> None:
    """Raise DilError if ``host:port`` cannot be listened on (viser would silently pick another)."""
    if not 0 <= int(port) <= 65535:
        raise DilError(f"viewer: port {port} is not a TCP port (0-65535) (--port)")
    try:
        infos = socket.getaddrinfo(host, port, type=socket.SOCK_STREAM, flags=socket.AI_PASSIVE)
    except socket.gaierror as exc:
        raise DilError(f"viewer: cannot listen on host '{host}': {exc.strerror} (--host)") from None
    family, _, _, _, addr = infos[0]
    with socket.socket(family, socket.SOCK_STREAM) as s:
        s.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)  # as asyncio's server does
        try:
            s.bind(addr)
        except OSError as exc:
            if exc.errno in (98, 48, 10048):  # EADDRINUSE on Linux, macOS, Windows
                raise DilError(f"viewer: port {port} on {host} is already in use (--port)") from None
            raise DilError(f"viewer: cannot listen on {host}:{port}: {exc.strerror} (--host/--port)") from None


def _set_pose(handle, position, wxyz) -> None:
    """Move a scene node (position [m], wxyz) in two messages.

    Does what the handle's ``position``/``wxyz`` setters do in viser 1.1 (store the pose, queue
    SetPositionMessage and SetOrientationMessage through the scene's owner-stamping queue)
    without their ``np.allclose`` no-change test, which costs more than the rest of publish();
    falls back to the public setters if viser's internals differ.
    """
    try:
        from viser import _messages

        impl = handle._impl
        p = (float(position[0]), float(position[1]), float(position[2]))
        q = (float(wxyz[0]), float(wxyz[1]), float(wxyz[2]), float(wxyz[3]))
        queue = impl.api._queue_scene_message
        impl.position[:] = p
        impl.wxyz[:] = q
        queue(_messages.SetPositionMessage(impl.name, p))
        queue(_messages.SetOrientationMessage(impl.name, q))
    except (AttributeError, ImportError, TypeError):
        handle.position = position
        handle.wxyz = wxyz


def _set_camera(camera, position, look_at, up) -> None:
    """Point a client's camera (world position, look-at point, up direction) in three messages.

    The public setters recompute the camera orientation three times per call (SO(3) algebra,
    most of publish()'s cost with a browser connected); the browser does that itself and
    reports its pose back, so store the vectors and queue the messages. Falls back to the
    setters if viser's internals differ.
    """
    try:
        from viser import _messages

        st = camera._state
        p = (float(position[0]), float(position[1]), float(position[2]))
        la = (float(look_at[0]), float(look_at[1]), float(look_at[2]))
        u = (float(up[0]), float(up[1]), float(up[2]))
        queue = st.client._websock_connection.queue_message
        st.position = np.array(p)
        st.look_at = np.array(la)
        st.up_direction = np.array(u)
        queue(_messages.SetCameraPositionMessage(p))
        queue(_messages.SetCameraLookAtMessage(la))
        queue(_messages.SetCameraUpDirectionMessage(u))
    except (AttributeError, ImportError, TypeError):
        camera.position = position
        camera.look_at = look_at
        camera.up_direction = up


@contextlib.contextmanager
def _quiet():
    """Silence viser, which prints a banner and a 'server stopped' line; the app prints the URL itself."""
    sink = io.StringIO()
    with contextlib.redirect_stdout(sink), contextlib.redirect_stderr(sink):
        yield


class Viewer:
    """The browser view of one driving session (see the module docstring).

    ``gains`` maps a controller name to its live-tunable gains; each gain is a number (slider
    0..3x, or 3x..0 when negative) or ``(value, min, max)`` / ``{"value", "min", "max"}``.
    """

    def __init__(self, course, car, *, host: str = "127.0.0.1", port: int = 8080,
                 controllers: list[str] | None = None, gains: dict[str, dict[str, float]] | None = None,
                 title: str = "dil drive", gui_hz: float = 10.0, plot_hz: float = 5.0,
                 clock: Callable[[], float] = time.monotonic, token: str | None = None,
                 replay: ReplayPanel | None = None) -> None:
        import viser  # the browser is an adapter: only this module needs viser

        check_port(host, port)
        self._clock = clock
        self._replay = replay
        self.course = course
        self.geom = sc.CarGeometry.from_car(car)
        self.scale = DashScale.from_car(car)
        self.queue = CommandQueue()
        self.keys = HeldControls()
        self._lock = threading.Lock()
        self._controllers = list(controllers or [])
        self._gain_specs = {c: {n: gain_spec(n, v) for n, v in (g or {}).items()} for c, g in (gains or {}).items()}
        self._gui_period = 1.0 / gui_hz
        self._plot_period = 1.0 / plot_hz
        self._last_gui = -math.inf
        self._last_plot = -math.inf
        self._dash_text = ""
        self._frame: LiveFrame | None = None
        self._last_t: float | None = None
        self._spin = np.zeros(4)
        self._heading = HeadingFilter()
        self._ghost: tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray] | None = None
        self._plot_buf = PlotBuffer(sum(len(p.series) for p in PLOTS))
        self._ecu_shown: bool | None = None
        self._views: dict[int, dict] = {}  # client id -> {"client", "mode", "fov"}
        self._closed = False
        self.publish_calls = 0
        self._suppress = 0  # >0 while the viewer itself sets GUI values (their callbacks are ignored)

        with _quiet():
            self.server = viser.ViserServer(host=host, port=port, label=title, verbose=False)
        bound = self.server.get_port()
        if port and bound != port:  # lost a race for the port: never serve somewhere else
            with _quiet():
                self.server.stop()
            raise DilError(f"viewer: port {port} on {host} is already in use (--port)")
        self.host, self.port = host, bound
        # beyond loopback: a loud line, and a token every client not on this machine must present
        self.token = None if is_loopback_host(host) else (token or new_token())
        self.access = ClientAccess(self.token)
        self._accepted: dict[str, object] = {}  # update controls: the value last taken (set back when refused)
        if self.token is not None:
            print(network_warning(host, bound), file=sys.stderr, flush=True)
        self.url = viewer_url(host, bound, self.token)

        self._build_scene()
        self._build_gui(title)
        self.server.on_client_connect(self._on_connect)
        self.server.on_client_disconnect(self._on_disconnect)

    # ------------------------------------------------------------------ scene

    def _build_scene(self) -> None:
        srv, geo = self.server, sc.course_geometry(self.course)
        scene = srv.scene
        scene.set_up_direction("+z")
        scene.configure_default_lights(True, cast_shadow=True)
        scene.configure_fog(120.0, 450.0, color=(200, 214, 228))
        scene.set_background_image(self._sky(), format="jpeg")
        cx, cy = geo.ground_centre
        gx, gy = geo.ground_size
        scene.add_box("/course/ground", color=sc.COLOURS["outside"], dimensions=(gx, gy, 0.02),
                      position=(cx, cy, sc.Z_OUTSIDE - 0.01), cast_shadow=False, receive_shadow=True,
                      material="standard", flat_shading=False)
        scene.add_grid("/course/grid", width=gx, height=gy, position=(cx, cy, sc.Z_OUTSIDE + 0.002),
                       cell_size=5.0, section_size=25.0, cell_color=(94, 136, 71), section_color=(104, 146, 80),
                       fade_distance=150.0, shadow_opacity=0.0, plane_opacity=0.0)
        if len(geo.margins.faces):
            scene.add_mesh_simple("/course/margins", geo.margins.vertices, geo.margins.faces,
                                  color=sc.COLOURS["margin"], side="double", cast_shadow=False)
        scene.add_mesh_simple("/course/road", geo.road.vertices, geo.road.faces, color=sc.COLOURS["road"],
                              side="double", cast_shadow=False)
        scene.add_mesh_simple("/course/edge_lines", geo.edge_lines.vertices, geo.edge_lines.faces,
                              color=sc.COLOURS["edge_line"], side="double", cast_shadow=False)
        scene.add_mesh_simple("/course/start_line", geo.start_line.vertices, geo.start_line.faces,
                              color=sc.COLOURS["start_line"], side="double", cast_shadow=False)
        if geo.finish_line is not None:
            white, black = geo.finish_line
            scene.add_mesh_simple("/course/finish_white", white.vertices, white.faces,
                                  color=sc.COLOURS["start_line"], side="double", cast_shadow=False)
            scene.add_mesh_simple("/course/finish_black", black.vertices, black.faces,
                                  color=sc.COLOURS["finish_line"], side="double", cast_shadow=False)
        if geo.sector_lines is not None:
            scene.add_mesh_simple("/course/sectors", geo.sector_lines.vertices, geo.sector_lines.faces,
                                  color=sc.COLOURS["sector_line"], side="double", cast_shadow=False)
        if len(geo.cones):
            cone = sc.cone_mesh()
            n = len(geo.cones)
            scene.add_batched_meshes_simple("/course/cones", cone.vertices, cone.faces,
                                            batched_wxyzs=np.tile([1.0, 0.0, 0.0, 0.0], (n, 1)),
                                            batched_positions=geo.cones, batched_colors=geo.cone_colours,
                                            cast_shadow=True, receive_shadow=False, lod="off")
        self._course_geo = geo

        # the car: one frame at the body CG with the body parts as children; the wheels are
        # separate frames in the world (their carriers slide in world z, as in the model)
        x0, y0, h0 = self.course.start_pose
        self._car = scene.add_frame("/car", show_axes=False, position=(x0, y0, self.geom.z0),
                                    wxyz=sc.quat_zyx(h0))
        for name, (mesh, colour) in sc.car_meshes(self.geom).items():
            scene.add_mesh_simple(f"/car/{name}", mesh.vertices, mesh.faces, color=colour,
                                  flat_shading=True, cast_shadow=True, receive_shadow=True)
        self._wheels = []
        wheel = sc.wheel_meshes(self.geom)
        for i, corner in enumerate(L.CORNERS):
            fr = scene.add_frame(f"/wheels/{corner}", show_axes=False)
            for name, (mesh, colour) in wheel.items():
                scene.add_mesh_simple(f"/wheels/{corner}/{name}", mesh.vertices, mesh.faces, color=colour,
                                      flat_shading=name == "rim", cast_shadow=True)
            self._wheels.append(fr)
        # the ghost of the best lap: the body alone, translucent, hidden until there is one
        self._ghost_node = scene.add_frame("/ghost", show_axes=False, visible=False)
        for name in ("chassis", "pods", "wings"):
            mesh, _ = sc.car_meshes(self.geom)[name]
            scene.add_mesh_simple(f"/ghost/{name}", mesh.vertices, mesh.faces, color=sc.COLOURS["ghost"],
                                  opacity=0.35, cast_shadow=False, receive_shadow=False)
        self._best_line = None
        self._place_car(None)
        ini = self.server.initial_camera
        ini.near, ini.far = 0.05, 1500.0
        c, s = math.cos(h0), math.sin(h0)
        ini.position = (x0 - 6.0 * c, y0 - 6.0 * s, 2.3)
        ini.look_at = (x0 + 4.0 * c, y0 + 4.0 * s, 0.4)

    @staticmethod
    def _sky() -> np.ndarray:
        """A vertical sky gradient as a small image (the scene background)."""
        t = np.linspace(0.0, 1.0, 64)[:, None, None]
        top, low = np.array([92, 142, 206], float), np.array([214, 226, 238], float)
        img = (top * (1 - t) + low * t).repeat(8, axis=1)
        return img.astype(np.uint8)

    def _place_car(self, frame: LiveFrame | None) -> None:
        if frame is None:  # standing on the start line at design ride height
            x0, y0, h0 = self.course.start_pose
            out = np.zeros(L.O_SIZE)
            out[L.O_X], out[L.O_Y], out[L.O_Z], out[L.O_YAW] = x0, y0, self.geom.z0, h0
        else:
            out = frame.out
        pose = sc.car_pose(out, self.geom, self._spin)
        _set_pose(self._car, pose.body_position, pose.body_wxyz)
        for i, fr in enumerate(self._wheels):
            _set_pose(fr, pose.wheel_positions[i], pose.wheel_wxyz[i])
        self._pose = pose

    # ------------------------------------------------------------------ GUI

    def _bind(self, name: str, handle, kind: str, fn: Callable[[GuiInput], object], control: bool = True) -> None:
        """Call ``fn`` on ``kind`` events of ``handle`` from a browser, and on :meth:`gui_event` ``name``.

        ``kind`` is ``click``, ``hold`` (repeated at 20 Hz while held), ``update`` (a new value)
        or ``trigger`` (a hotkey). Events viser sends for values the viewer set itself (no
        client) are ignored, as are events after :meth:`close`. A ``control`` (all but the
        camera key) is taken only from a client that may control (:attr:`access`); from
        another, its event is dropped and a slider it moved is set back.
        """
        self._handlers[(name, kind)] = fn
        self._controls[name] = handle
        self._is_control[(name, kind)] = control
        if kind == "update":
            self._accepted[name] = getattr(handle, "value", None)

        def cb(event):
            client = getattr(event, "client", None)
            value = getattr(event.target, "value", None)
            if client is None or self._closed:
                if kind == "update" and client is None:
                    self._accepted[name] = value  # the viewer's own setting (or a set-back)
                return None
            if control and not self._may_control(client):
                if kind == "update" and value != self._accepted.get(name):
                    handle.value = self._accepted.get(name)  # every browser shows the value in force again
                return None
            if kind == "update":
                self._accepted[name] = value
            return fn(GuiInput(value, client.client_id))

        if kind == "hold":
            handle.on_hold(cb, callback_hz=20.0)
        else:
            _REGISTER[kind](handle, cb)

    def gui_event(self, name: str, kind: str = "click", value=None, client_id: int = 0):
        """Deliver one browser event to the control ``name`` (what a browser's message does).

        The handlers are the ones :meth:`_bind` gave viser; a ``value`` is first set on the
        control as the browser's would be. The port for tests and scripted sessions, so that
        neither reaches into viser's private API. The id of a connected client that may only
        watch is refused as its browser would be; any other id is the caller's own.
        """
        fn = self._handlers.get((name, kind))
        if fn is None:
            known = ", ".join(sorted(f"{n} ({k})" for n, k in self._handlers))
            raise DilError(f"viewer: no control '{name}' with {kind} events (known: {known})")
        if self._is_control[(name, kind)] and self.access.known(client_id) and not self.access.allowed(client_id):
            return None  # a connected client that may only watch (an id no browser has: the caller's own)
        if value is not None:
            self._controls[name].value = value  # its echo has no client: ignored
        return fn(GuiInput(value, client_id))

    def _build_gui(self, title: str) -> None:
        gui = self.server.gui
        gui.configure_theme(dark_mode=True, control_width="medium", show_share_button=False, show_logo=False,
                            brand_color=sc.COLOURS["body"])
        gui.set_panel_label(title)
        self._handlers: dict[tuple[str, str], Callable[[GuiInput], object]] = {}
        self._is_control: dict[tuple[str, str], bool] = {}
        self._controls: dict[str, object] = {}
        self._buttons: dict[str, object] = {}
        self._hotkeys: dict[str, object] = {}
        # blind comparison rating: hidden until asked
        self._rating = gui.add_folder("Rate the stint", visible=False, order=0)
        with self._rating:
            self._rating_md = gui.add_markdown("")
            self._rating_sliders = {a: gui.add_slider(a.replace("_", "-"), min=1, max=5, step=1, initial_value=3)
                                    for a in RATING_ASPECTS}
            for a, sl in self._rating_sliders.items():  # only who may control sets a rating
                self._bind(f"rate {a}", sl, "update", lambda _e: None)
            submit = self._buttons["Submit rating"] = gui.add_button("Submit rating", color="green")
            self._bind("Submit rating", submit, "click", lambda _e: self._submit_rating())
        self._dash = gui.add_html(dashboard_html(self._blank_frame(), self.scale), order=2)
        if self._replay is not None:
            self._build_replay_gui(gui, self._replay)
        tabs = gui.add_tab_group(order=3)
        if self._replay is None:
            self._build_drive_tabs(gui, tabs)
        self._build_info_tabs(gui, tabs)
        cmd = self._hotkeys["P"] = gui.add_command("pause / resume", hotkey="P")
        self._bind("key P", cmd, "trigger", lambda _e: self._toggle_pause())
        cmd = self._hotkeys["C"] = gui.add_command("next camera", hotkey="C")
        self._bind("key C", cmd, "trigger", self._next_camera, control=False)  # each client's own view

    def _build_replay_gui(self, gui, rp: ReplayPanel) -> None:
        """The Replay folder: play/pause, speed, time and distance sliders, the ghost."""
        with gui.add_folder("Replay", order=2.5):
            self._pause = self._buttons["Play"] = gui.add_button("Play", color="green")
            self._bind("Play", self._pause, "click", lambda _e: self._toggle_pause())
            labels = [speed_label(x) for x in rp.speeds]
            first = speed_label(rp.speed) if speed_label(rp.speed) in labels else labels[0]
            self._speed = gui.add_dropdown("speed", options=labels, initial_value=first)
            self._bind("speed", self._speed, "update",
                       lambda e: self.queue.put(SetSpeed(float(str(e.value).rstrip("x")))))
            self._time_slider = gui.add_slider("time [s]", min=0.0, max=_slider_max(rp.duration_s, 0.01), step=0.01,
                                               initial_value=0.0, hint="time into the lead lap")
            self._bind("time [s]", self._time_slider, "update", lambda e: self.queue.put(Seek(float(e.value), "time")))
            self._dist_slider = gui.add_slider("distance [m]", min=0.0, max=_slider_max(rp.length_m, 0.1), step=0.1,
                                               initial_value=0.0, hint="distance along the course from the lead lap's start")
            self._bind("distance [m]", self._dist_slider, "update",
                       lambda e: self.queue.put(Seek(float(e.value), "distance")))
            ghosts = list(rp.ghosts) or ["(none)"]
            self._ghost_menu = gui.add_dropdown("ghost", options=ghosts, initial_value=ghosts[0])
            self._bind("ghost", self._ghost_menu, "update", lambda e: self.queue.put(SelectGhost(str(e.value))))

    def _build_drive_tabs(self, gui, tabs) -> None:
        """The live session's Drive and Controller tabs and its driving hotkeys."""
        with tabs.add_tab("Drive"):
            gui.add_markdown("Hold to drive, or keys **W A S D** / arrows; **E**/**Q** shift, "
                             "**R** reset, **T** back on course here, **P** pause.")
            for label, control in (("Throttle", "throttle"), ("Brake", "brake"),
                                   ("Steer left", "left"), ("Steer right", "right")):
                b = self._buttons[label] = gui.add_button(label, color="gray")
                self._bind(label, b, "hold", lambda _e, c=control: self.keys.press(c, self._clock(), "button"))
                self._bind(label, b, "click", lambda _e, c=control: self.keys.release(c))
            self._key_steer = gui.add_slider("key steering", min=0.1, max=1.0, step=0.05,
                                             initial_value=self.keys.steer_amount, hint="fraction of full lock")
            self._bind("key steering", self._key_steer, "update",
                       lambda e: setattr(self.keys, "steer_amount", float(e.value)))
            for label, ui, colour in (("Shift up", Shift(+1), None), ("Shift down", Shift(-1), None),
                                      ("Reset car", Reset(False), "orange"),
                                      ("Back on course here", Reset(True), None)):
                b = self._buttons[label] = gui.add_button(label, color=colour)
                self._bind(label, b, "click", lambda _e, u=ui: self.queue.put(u))
            self._pause = self._buttons["Pause"] = gui.add_button("Pause", color="yellow")
            self._bind("Pause", self._pause, "click", lambda _e: self._toggle_pause())
        with tabs.add_tab("Controller"):
            opts = self._controllers or ["(none)"]
            self._ctrl = gui.add_dropdown("controller", options=opts, initial_value=opts[0])
            self._bind("controller", self._ctrl, "update", lambda e: self._select(str(e.value)))
            self._gain_folders: dict[str, object] = {}
            self._gain_sliders: dict[str, dict[str, object]] = {}
            for cname, specs in self._gain_specs.items():
                folder = gui.add_folder(f"{cname} gains", visible=cname == opts[0])
                self._gain_folders[cname] = folder
                self._gain_sliders[cname] = {}
                with folder:
                    for gname, spec in specs.items():
                        sl = gui.add_slider(gname, min=spec.lo, max=spec.hi, step=spec.step, initial_value=spec.value)
                        self._bind(f"{cname} gains/{gname}", sl, "update",
                                   lambda e, g=gname: self.queue.put(SetGain(g, float(e.value))))
                        self._gain_sliders[cname][gname] = sl
        for key, control in DRIVE_KEYS.items():
            cmd = self._hotkeys[key] = gui.add_command(f"drive: {control}", hotkey=key)
            self._bind(f"key {key}", cmd, "trigger", lambda _e, c=control: self.keys.press(c, self._clock(), "key"))
        for key, (label, ui) in ACTION_KEYS.items():
            cmd = self._hotkeys[key] = gui.add_command(label, hotkey=key)
            self._bind(f"key {key}", cmd, "trigger", lambda _e, u=ui: self.queue.put(u))

    def _build_info_tabs(self, gui, tabs) -> None:
        """The Plots and Course tabs (live and replay)."""
        with tabs.add_tab("Plots"):
            self._plots = []
            for p in PLOTS:
                data = tuple(np.zeros(2) for _ in range(len(p.series) + 1))
                h = gui.add_uplot(data, self._series(p, ecu=False), title=p.title, height=150, aspect=2.0,
                                  scales={"x": {"time": False}}, legend={"show": True})
                self._plots.append(h)
        with tabs.add_tab("Course"):
            c = self.course
            gui.add_markdown(
                f"**{c.name}**, {c.length:.0f} m, {'closed' if c.closed else 'open'}, {len(c.cones)} cones  \n"
                f"road {c.road_width:.1f} m, mu {c.mu_road:.2f} (dark)  \n"
                f"margins {c.margin_width:.1f} m each side, mu {c.mu_margin:.2f} (sand)  \n"
                f"outside mu {c.mu_outside:.2f} (grass)  \n"
                "start: white line; finish: chequered; sectors: yellow")

    def _series(self, p, ecu: bool) -> tuple[dict, ...]:
        return ({"label": "t [s]"},) + tuple(
            {"label": s.label, "stroke": s.colour, "width": 1.5, "show": (ecu or not s.ecu)} for s in p.series)

    def _blank_frame(self) -> LiveFrame:
        return LiveFrame(t=0.0, out=np.zeros(L.O_SIZE), driver="", controller="")

    def _select(self, name: str) -> None:
        if name in self._controllers:
            self.queue.put(SelectController(name))
            self._show_gains(name)

    def _show_gains(self, name: str) -> None:
        for cname, folder in self._gain_folders.items():
            folder.visible = cname == name

    def _toggle_pause(self) -> None:
        f = self._frame
        self.queue.put(Pause(not (f.paused if f is not None else False)))

    def _submit_rating(self) -> None:
        vals = {a: int(round(float(s.value))) for a, s in self._rating_sliders.items()}
        self.queue.put(Rate(**vals))
        self._rating.visible = False

    # ------------------------------------------------------------------ clients and cameras

    def _peer(self, client) -> tuple[str | None, str | None]:
        """(IP address, websocket request path) of a client's connection; (None, None) if unknown.

        viser keeps no public handle on a client's connection: its websocket server's table
        of live connections is read (private API, viser 1.1). Unknown means not loopback and
        no token: such a client only watches.
        """
        try:
            conn = self.server._websock_server._live_connections[client.client_id]
            return str(conn.remote_address[0]), str(conn.request.path)
        except (AttributeError, KeyError, IndexError, TypeError):
            return None, None

    def _admit(self, client) -> bool:
        address, path = self._peer(client)
        return self.access.admit(client.client_id, address, path)

    def _may_control(self, client) -> bool:
        if not self.access.known(client.client_id):
            self._admit(client)
        return self.access.allowed(client.client_id)

    def _on_connect(self, client) -> None:
        if not self._admit(client):
            client.add_notification("View only", "This viewer takes driving input only from its own machine or "
                                    "with the token of the URL it printed; you can watch.",
                                    with_close_button=True, color="yellow")
        with self._lock:
            view = {"client": client, "mode": "chase", "fov": None}
            self._views[client.client_id] = view
        client.camera.near = 0.05
        client.camera.far = 1500.0
        dd = client.gui.add_dropdown("camera", options=tuple(CAMERAS), initial_value="chase", order=1)

        def changed(event, v=view):
            v["mode"] = str(event.target.value)
            v["fov"] = None
        dd.on_update(changed)
        view["dropdown"] = dd
        if self._pose is not None:
            self._aim(view, self._pose)

    def _on_disconnect(self, client) -> None:
        with self._lock:
            self._views.pop(client.client_id, None)
        self.access.forget(client.client_id)

    def _next_camera(self, event: GuiInput) -> None:
        view = self._views.get(event.client_id)
        if view is not None:
            names = list(CAMERAS)
            view["dropdown"].value = names[(names.index(view["mode"]) + 1) % len(names)]

    def _aim(self, view: dict, pose) -> None:
        fn = CAMERAS.get(view["mode"])
        if fn is None:
            return
        heading = self._heading.value if self._heading.value is not None else float(self.course.start_pose[2])
        cv = fn(pose, heading, self.geom)
        cam = view["client"].camera
        try:
            if view["fov"] != cv.fov:
                cam.fov = cv.fov
                view["fov"] = cv.fov
            _set_camera(cam, cv.position, cv.look_at, cv.up)
        except (AssertionError, ValueError):  # camera not reported yet / degenerate: next frame
            pass

    @property
    def clients(self) -> int:
        """Browsers connected now."""
        return len(self.server.get_clients())

    # ------------------------------------------------------------------ the loop's calls

    def publish(self, frame: LiveFrame) -> None:
        """Show one frame. Non-blocking; costs well under 2 ms with a few browsers."""
        if self._closed:
            return
        now = self._clock()
        self.publish_calls += 1
        self._frame = frame
        t = float(frame.t)
        if self._last_t is not None and 0.0 <= t - self._last_t < 0.5:
            self._spin = (self._spin + np.asarray(frame.out[L.O_OMEGA:L.O_OMEGA + 4]) * (t - self._last_t)) % (
                2 * math.pi)
        self._last_t = t
        self._heading.update(t, float(frame.out[L.O_YAW]))
        self._plot_buf.append(t, frame_values(frame))
        with self._lock:
            views = list(self._views.values())
        with self.server.atomic():
            self._place_car(frame)
            self._place_ghost(frame)
            for v in views:
                self._aim(v, self._pose)
            if now - self._last_gui >= self._gui_period:
                self._last_gui = now
                self._update_gui(frame)
            if now - self._last_plot >= self._plot_period and views:
                self._last_plot = now
                self._update_plots(frame)

    def _place_ghost(self, frame: LiveFrame) -> None:
        pos = frame.ghost
        if pos is None and self._ghost is not None and frame.lap.number > 0:
            t, x, y, yaw = self._ghost
            ct = frame.lap.current_s
            if t[0] <= ct <= t[-1]:
                pos = (float(np.interp(ct, t, x)), float(np.interp(ct, t, y)),
                       float(np.interp(ct, t, np.unwrap(yaw))))
        if pos is None:
            self._ghost_node.visible = False
            return
        self._ghost_node.visible = True
        _set_pose(self._ghost_node, (pos[0], pos[1], self.geom.z0), sc.quat_zyx(pos[2]))

    def _update_gui(self, frame: LiveFrame) -> None:
        text = dashboard_html(frame, self.scale)
        if text != self._dash_text:
            self._dash_text = text
            self._dash.content = text
        label = ("Play" if self._replay is not None else "Resume") if frame.paused else "Pause"
        if self._pause.label != label:
            self._pause.label = label
        if self._replay is not None:
            self._update_replay(frame)
            return
        cur = frame.controller
        if cur in self._ctrl.options and self._ctrl.value != cur:
            self._ctrl.value = cur  # its echo has no client: ignored (_bind)
            self._show_gains(cur)
        sliders = self._gain_sliders.get(cur, {})
        for g, v in frame.gains.items():
            sl = sliders.get(g)
            if sl is not None and abs(float(sl.value) - float(v)) > 1e-9 * max(1.0, abs(float(v))):
                spec = self._gain_specs[cur][g]
                sl.value = min(max(float(v), spec.lo), spec.hi)

    def _update_replay(self, frame: LiveFrame) -> None:
        """Move the replay's sliders to the frame shown (their echoes have no client: ignored)."""
        for sl, v in ((self._time_slider, frame.lap.current_s), (self._dist_slider, frame.lap.distance_m)):
            v = min(max(float(v), float(sl.min)), float(sl.max))
            if abs(float(sl.value) - v) >= 0.5 * float(sl.step):
                sl.value = v

    def _update_plots(self, frame: LiveFrame) -> None:
        t, v = self._plot_buf.window()
        if len(t) < 2:
            return
        ecu = bool(frame.ecu)
        col = 0
        for p, h in zip(PLOTS, self._plots):
            cols = []
            for s in p.series:
                y = v[:, col]
                col += 1
                cols.append(np.nan_to_num(y, nan=0.0) if (s.ecu and not ecu) else np.where(np.isfinite(y), y, 0.0))
            if self._ecu_shown != ecu:
                h.series = self._series(p, ecu)
            h.data = (t,) + tuple(cols)
        self._ecu_shown = ecu

    def commands(self) -> list[UiCommand]:
        """UiCommands the browsers queued since the last call (keyboard driving included)."""
        kd = self.keys.update(self._clock())
        if kd is not None:
            self.queue.put(kd)
        return self.queue.drain()

    def set_ghost(self, t: np.ndarray, x: np.ndarray, y: np.ndarray, yaw: np.ndarray) -> None:
        """The best lap: time into the lap [s], position [m] and yaw [rad] (drawn as a line and a ghost car)."""
        t, x, y, yaw = (np.asarray(a, float).ravel() for a in (t, x, y, yaw))
        if not (len(t) == len(x) == len(y) == len(yaw)) or len(t) < 2:
            raise DilError("viewer: set_ghost needs four arrays of the same length (>= 2 samples)")
        self._ghost = (t, x, y, yaw)
        step = max(1, len(t) // 1500)
        pts = np.column_stack([x[::step], y[::step], np.full(len(x[::step]), sc.Z_LINES + 0.004)])
        segs = np.stack([pts[:-1], pts[1:]], axis=1)
        self._best_line = self.server.scene.add_line_segments("/course/best_lap", segs, sc.COLOURS["best_line"],
                                                              thickness=0.08)

    def ask_rating(self, stint_label: str) -> None:
        """Blind comparison: show the four 1-5 ratings and a submit button; the answer comes as Rate."""
        self._rating_md.content = f"**How was stint {stint_label}?** 1 = poor, 5 = excellent"
        for s in self._rating_sliders.values():
            s.value = 3
        self._rating.visible = True

    def set_controllers(self, names: list[str], current: str) -> None:
        """Replace the controller menu (blind mode passes neutral names: A, B, ...)."""
        names = list(names) or blind_names(1)
        self._controllers = names
        self._ctrl.options = names
        if current in names:
            self._ctrl.value = current
        self._show_gains(current if current in self._gain_specs else "")

    def close(self) -> None:
        """Stop the viser server; idempotent."""
        if self._closed:
            return
        self._closed = True
        with _quiet():
            self.server.stop()


__all__ = ["Viewer", "ReplayPanel", "speed_label", "check_port", "DRIVE_KEYS", "ACTION_KEYS", "RATING_ASPECTS"]
