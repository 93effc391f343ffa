"""The viewer in a process of its own, so that the browser can never stall the physics.

Measured with the viewer in the loop's process (60 s paced, one headless Chromium): most
``publish`` calls cost 0.6 ms of CPU, but some took 10-33 ms and 839 of 60 000 steps were
late, the worst by 48 ms. The time went to viser's own threads, not to our code: msgpack
serialisation of scene and plot messages (and of the whole course mesh when a browser
connects) holds the interpreter lock, and the loop waits for it. In a child process those
threads share no lock with the loop; what is left in the loop is ``Queue.put_nowait`` of a
small frame (about 2 kB pickled, done by the queue's feeder thread).

:class:`ViewerProcess` has the :class:`~dil_app.adapters.viewer.Viewer` interface the loop
calls (``url``, ``publish``, ``commands``, ``set_ghost``, ``ask_rating``,
``set_controllers``, ``clients``, ``close``). Frames go through a queue of two and are
dropped, and counted, when the viewer falls behind; control calls and the browser's
commands are never dropped. The child builds its own course and car from their files
(it needs the geometry only), runs at ordinary scheduling and exits when the parent goes away
(:func:`dil_app.proc.child_start`).
"""

from __future__ import annotations

import multiprocessing as mp
import os
import queue
import signal
import time
from pathlib import Path
from urllib.parse import urlsplit

from dil_app.errors import DilError
from dil_app.proc import child_args, child_start

START_TIMEOUT = 90.0  # [s] a cold child imports numpy, viser and the course (estimated, with margin)


class ViewerProcess:
    """The viewer run in a child process, with the :class:`~dil_app.adapters.viewer.Viewer` interface."""

    def __init__(self, course, car, *, host: str = "127.0.0.1", port: int = 8080,
                 controllers: list[str] | None = None, gains: dict | None = None,
                 start_timeout: float = START_TIMEOUT) -> None:
        from dil_app.adapters.viewer.viewer import check_port

        if port:
            check_port(host, port)  # the one-line error before a process is spent on it
        course_file = getattr(course, "path", None)
        vehicle_file = getattr(getattr(car, "vehicle", None), "path", None)
        if not course_file or not vehicle_file:
            raise DilError("viewer: the course and the vehicle must come from files to be shown in a viewer process")
        ctx = mp.get_context("spawn")  # no copy of the loop's state, threads or scheduling
        self._frames = ctx.Queue(maxsize=2)
        self._control = ctx.Queue()
        self._back = ctx.Queue()
        self._proc = ctx.Process(
            target=_serve, name="dil-viewer", daemon=True,
            args=(str(course_file), str(vehicle_file), host, int(port), list(controllers or []), dict(gains or {}),
                  self._frames, self._control, self._back, *child_args()))
        self._proc.start()
        self._frames.put(None)  # starts the queue's feeder thread now, not inside the paced loop
        self.dropped = 0  # frames not shown because the viewer was behind
        self.sent = 0
        self._clients = 0
        self._cmds: list = []
        self._closed = False
        kind, payload = "error", f"viewer: the viewer process did not start within {start_timeout:.0f} s"
        end = time.monotonic() + start_timeout
        while time.monotonic() < end:
            try:
                kind, payload = self._back.get(timeout=0.2)
                break
            except queue.Empty:
                if not self._proc.is_alive():
                    kind, payload = "error", f"viewer: the viewer process exited at start (code {self._proc.exitcode})"
                    break
        if kind == "error":
            self.close()
            raise DilError(str(payload))
        self.url = str(payload)
        self.port = int(urlsplit(self.url).port or port)  # the URL may carry the token after the port

    # ------------------------------------------------------------------ the loop's calls
    def publish(self, frame) -> None:
        """Queue ``frame`` for the child; drop (and count) it when the queue is full."""
        if self._closed:
            return
        try:
            self._frames.put_nowait(frame)
            self.sent += 1
        except queue.Full:
            self.dropped += 1

    def commands(self) -> list:
        """Return the browser commands the child sent since the last call."""
        self._drain()
        out, self._cmds = self._cmds, []
        return out

    def _drain(self) -> None:
        """What the child sent back: browser commands (kept until ``commands``) and the client count."""
        while True:
            try:
                kind, payload = self._back.get_nowait()
            except (queue.Empty, OSError, ValueError):
                return
            if kind == "cmd":
                self._cmds.append(payload)
            elif kind == "clients":
                self._clients = int(payload)

    def set_ghost(self, t, x, y, yaw) -> None:
        """Show the best lap (time into the lap [s], position [m], yaw [rad]) as a line and a ghost car."""
        self._call("set_ghost", t, x, y, yaw)

    def ask_rating(self, stint_label: str) -> None:
        """Ask the browser to rate stint ``stint_label``."""
        self._call("ask_rating", stint_label)

    def set_controllers(self, names: list[str], current: str) -> None:
        """Set the controller menu's ``names`` and the ``current`` one."""
        self._call("set_controllers", list(names), current)

    @property
    def clients(self) -> int:
        """The number of browsers connected, as the child last reported."""
        self._drain()  # the child reports the count with the commands (which stay queued)
        return self._clients

    def close(self) -> None:
        """Ask the child to close and wait for it (terminate it if it does not exit); idempotent."""
        if self._closed:
            return
        self._closed = True
        try:
            self._control.put(("close", ()))
        except (OSError, ValueError):
            pass
        self._proc.join(10.0)
        if self._proc.is_alive():
            self._proc.terminate()
            self._proc.join(5.0)
        for q in (self._frames, self._control, self._back):
            q.cancel_join_thread()  # never wait at exit for a child that is gone
            q.close()

    def _call(self, name: str, *args) -> None:
        if not self._closed:
            self._control.put((name, args))


def _serve(course_file: str, vehicle_file: str, host: str, port: int, controllers: list[str], gains: dict,
           frames, control, back, parent: int, by_main_thread: bool = False) -> None:
    """The child: one Viewer, fed the newest frame, its commands sent back."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C belongs to the parent, which closes us
    # ordinary scheduling (a browser it serves must not compete with the loop), and gone with
    # the parent even while it starts (viser's import and the course take seconds; the serving
    # loop below also looks at its parent every pass)
    child_start(parent, by_main_thread)
    try:
        from dil_app.adapters.viewer.viewer import Viewer
        from dil_app.config.course_file import load_course
        from dil_app.config.vehicle_file import load_vehicle
        from dil_app.vehicle.pack import Car

        course = load_course(Path(course_file))
        car = Car.from_vehicle(load_vehicle(vehicle_file))
        viewer = Viewer(course, car, host=host, port=port, controllers=controllers, gains=gains)
    except DilError as e:
        back.put(("error", str(e)))
        return
    except Exception as e:  # noqa: BLE001 - reported to the parent as one line
        back.put(("error", f"viewer: could not start: {type(e).__name__}: {e}"))
        return
    back.put(("ready", viewer.url))
    clients = -1
    try:
        while os.getppid() == parent:
            stop = False
            while True:
                try:
                    name, args = control.get_nowait()
                except queue.Empty:
                    break
                if name == "close":
                    stop = True
                    break
                getattr(viewer, name)(*args)
            if stop:
                break
            frame = None
            try:
                frame = frames.get(timeout=0.005)
                while True:  # only the newest frame matters
                    frame = frames.get_nowait()
            except queue.Empty:
                pass
            if frame is not None:
                viewer.publish(frame)
            for cmd in viewer.commands():
                back.put(("cmd", cmd))
            n = viewer.clients
            if n != clients:
                clients = n
                back.put(("clients", n))
    finally:
        viewer.close()
