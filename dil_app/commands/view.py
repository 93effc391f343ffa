"""``dil view RUN_FOLDER|LAP.mf4 ...`` (and ``dil replay LAP.mf4 ... --view``): recorded laps in the browser view.

The recording itself is shown, nothing is simulated: the first lap is the lead, driven from its
recorded outputs (car pose, dashboard, plots), the others are the ghosts (one at a time, chosen
in the Replay folder), aligned by distance along the course, the dashboard's delta the ghost's
time at the lead's distance minus the lead's (:mod:`dil_app.analysis.replay_view`). A run folder
is its laps in order. The laps are read once, read-only, and nothing is written anywhere. The
URL is printed; Ctrl-C, SIGTERM or SIGHUP end it (exit 0, as ``dil drive``).
"""

from __future__ import annotations

import argparse
import time
from collections.abc import Callable

from dil_app.errors import DilError

FRAME_HZ = 30.0  # [1/s] frames published to the view (the live app publishes at 30-60 Hz)


def add_view_options(parser: argparse.ArgumentParser) -> None:
    """The options ``dil view`` and ``dil replay --view`` share."""
    parser.add_argument("--port", type=int, default=8080, help="viewer port (default 8080; 0 = any free port)")
    parser.add_argument("--host", default="127.0.0.1", help="viewer host (default 127.0.0.1, this machine only)")
    parser.add_argument("--speed", type=float, default=1.0, help="replay speed to start with, 0.25-4 (default 1)")
    parser.add_argument("--track", default=None,
                        help="course to show and align on (default: the one the lead lap names; maneuvers: test_area)")
    parser.add_argument("--paused", action="store_true", help="start paused at the lap's start")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """The arguments of ``dil view``."""
    parser.add_argument("laps", nargs="+", metavar="RUN_FOLDER|LAP",
                        help="lap files (.mf4, .partial, lap_NN.csv) or run folders (their laps in order); "
                             "the first lap is the lead, the others ghosts")
    add_view_options(parser)


def run(args: argparse.Namespace) -> int:
    """Serve the recorded laps in the browser view until a signal."""
    from dil_app.commands.stopping import StopOnSignal

    session = ViewSession.open(args.laps, port=args.port, host=args.host, speed=args.speed, track=args.track)
    try:
        print(f"view: {session.url}", flush=True)
        for line in session.describe():
            print(f"  {line}", flush=True)
        print("  Ctrl-C ends it", flush=True)
        with StopOnSignal("view", stop_is_error=False) as stop:
            session.serve(stop, play=not args.paused)
    finally:
        session.close()
    return 0


def _load(paths, track: str | None):
    """(laps, skipped, course or None) for ``paths``; DilError if no lap can be shown."""
    from dil_app.analysis import compare as C
    from dil_app.config.course_file import load_course

    files = C.expand(paths)
    if not files:
        raise DilError("view: no lap given")
    try:
        first = C.read_one(files[0])  # the lead: its error is the command's
    except DilError:
        raise
    except Exception as e:  # noqa: BLE001 - a foreign file may break any parser: one line
        raise DilError(f"{files[0]}: unreadable ({type(e).__name__}: {' '.join(str(e).split())[:120]})") from None
    maneuver = C.is_maneuver(first)
    rcourse = (first.meta or {}).get("course") or {}
    if track:
        course = load_course(track)
    elif maneuver or not (rcourse.get("path") or C.lap_course([first])):
        course = None
    else:
        course = load_course(rcourse.get("path") or C.lap_course([first]))
    laps, skipped = C.read_for_compare(files[1:], course)
    return [first, *laps], skipped, course


class ViewSession:
    """A viewer and a replay player, and the loop between them (:meth:`serve`)."""

    def __init__(self, player, viewer, course, skipped=(), clock: Callable[[], float] = time.monotonic,
                 notes=()) -> None:
        """Tie ``player`` to ``viewer``; see :meth:`open`."""
        from dil_app.runtime.live import Pause, Seek, SelectGhost, SetSpeed

        self.player, self.viewer, self.course, self.skipped = player, viewer, course, list(skipped)
        self.notes = list(notes)
        self.clock = clock
        self.frames = 0
        p = player
        seek = {"time": p.seek_time, "distance": p.seek_distance}
        # the viewer's commands, by type (the others, e.g. a hotkey's camera, are the viewer's own)
        self._handlers = {
            Pause: lambda c, now: p.clock.pause(now) if c.paused else p.clock.play(now),
            SetSpeed: lambda c, now: p.clock.set_speed(now, c.factor),
            Seek: lambda c, now: seek[c.by](now, c.value),
            SelectGhost: lambda c, now: p.select_ghost(c.name),
        }

    @classmethod
    def open(cls, paths, *, port: int = 8080, host: str = "127.0.0.1", speed: float = 1.0,
             track: str | None = None, clock: Callable[[], float] = time.monotonic) -> ViewSession:
        """Read the laps (read-only), build the player and start the viewer on ``host:port``."""
        from dil_app.adapters.viewer.viewer import ReplayPanel, Viewer
        from dil_app.analysis.replay_view import ReplayClock, ReplayPlayer
        from dil_app.config.course_file import load_course
        from dil_app.config.vehicle_file import load_vehicle
        from dil_app.vehicle.pack import Car

        ReplayClock._checked(speed)  # a bad --speed before anything is read
        laps, skipped, course = _load(paths, track)
        player = ReplayPlayer(laps, course, speed=speed)
        lead = laps[0]
        vpath = ((lead.meta or {}).get("vehicle") or {}).get("path") or "fs_racecar"
        notes = []
        try:
            car = Car.from_vehicle(load_vehicle(vpath))
        except DilError as e:  # the view needs only the car's shape: say so and show the shipped one
            notes.append(f"note: the car is drawn as the shipped fs_racecar ({e})")
            car = Car.from_vehicle(load_vehicle("fs_racecar"))
        shown = course if course is not None else load_course("test_area")
        panel = ReplayPanel(duration_s=player.lead.duration, length_m=player.lead.length,
                            ghosts=tuple(player.ghost_names), speed=speed)
        viewer = Viewer(shown, car, host=host, port=port, title="dil view", replay=panel, clock=clock)
        return cls(player, viewer, course, skipped, clock, notes)

    @property
    def url(self) -> str:
        """The viewer's URL."""
        return self.viewer.url

    def describe(self) -> list[str]:
        """One line per lap shown (lead, ghosts) and per file skipped."""
        lines = []
        for i, lp in enumerate(self.player.laps):
            role = "lead " if i == 0 else "ghost"
            t = f"{lp.time_s:.3f} s" if lp.time_s == lp.time_s else f"{lp.duration:.3f} s recorded"
            lines.append(f"{role} {lp.label}: {t}, {lp.length:.0f} m, {lp.controller or '-'}")
        lines += [f"skipped {p}: {why}" for p, why in self.skipped] + self.notes
        return lines

    def step(self) -> None:
        """Apply the browser's commands, then publish the frame of now."""
        now = self.clock()
        for cmd in self.viewer.commands():
            fn = self._handlers.get(type(cmd))
            if fn is not None:
                try:
                    fn(cmd, now)
                except DilError:
                    pass  # a value no control offers (a stale ghost name): the view carries on
        self.viewer.publish(self.player.frame(now))
        self.frames += 1

    def serve(self, stop: Callable[[], bool], play: bool = True, hz: float = FRAME_HZ) -> None:
        """Publish frames at ``hz`` until ``stop()`` is true."""
        if play:
            self.player.clock.play(self.clock())
        period = 1.0 / hz
        while not stop():
            t0 = time.monotonic()
            self.step()
            time.sleep(max(0.0, period - (time.monotonic() - t0)))

    def close(self) -> None:
        """Stop the viewer."""
        self.viewer.close()


__all__ = ["ViewSession", "add_arguments", "add_view_options", "run"]
