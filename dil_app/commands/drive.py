"""``dil drive``: the real-time driver-in-the-loop application.

Everything that can be wrong with the user's input is checked before the loop starts and
is one line, exit status 2: the vehicle and course files, the controller names, the device
preset (unknown, or naming an axis the wheel does not have), the viewer's port. Once the
loop runs, a browser closing, a device vanishing or a missing sound card only gives a
message; Ctrl-C (or SIGTERM, SIGHUP: :mod:`dil_app.commands.stopping`) ends the session
cleanly: the lap in progress is closed as "interrupted", every completed lap is kept
(recorder closed), ``stats.json`` and ``laps.csv`` are written to the run folder and a
summary printed. A failed write of the recording (disk full) is one message; the session
drives on unrecorded.
"""

from __future__ import annotations

import argparse
import csv
import json
import math
import os
import queue
import signal
import sys
import threading
from pathlib import Path

from dil_app.errors import DilError

BLOCK_STEPS = 2  # model steps per block when driving: inputs polled every 2 ms (issue 6: <= 4 ms)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """The options of ``dil drive``."""
    parser.description = ("The real-time driver-in-the-loop application: the car on the course at "
                          "1 kHz paced against the wall clock, driven by a wheel, the browser's keys or "
                          "(when nobody is at the controls) the autopilot; the viewer URL is printed. "
                          "Ctrl-C ends it, keeping every completed lap and writing stats.json.")
    parser.add_argument("--vehicle", default="fs_racecar", help="vehicle file or shipped name (default fs_racecar)")
    parser.add_argument("--track", default="autocross_2007", help="course file or shipped name (default autocross_2007)")
    parser.add_argument("--controller", default="ytdc",
                        help="controller to start with: open, passive-like, locked, ytc, ydc, ytdc, 'svc (net)', "
                             "'svc (oracle)', fuzzy, legacy-map (default ytdc)")
    parser.add_argument("--ecu", default="internal", choices=("internal", "external"),
                        help="external: hardware in the loop, the ECU on the far end of --can (run `dil ecu` there); "
                             "real time, the car never waits, a command late by the watchdog timeout is the safe state")
    parser.add_argument("--can", default=None, metavar="FILE_OR_SPEC",
                        help="with --ecu external: a CAN YAML or INTERFACE:CHANNEL (default vehicles/ecu/can.yaml)")
    parser.add_argument("--preset", default=None, help="device preset name or file (default: pick by the device's name)")
    parser.add_argument("--no-wheel", action="store_true", help="no wheel or gamepad (keys in the browser, or autopilot)")
    parser.add_argument("--host", default="127.0.0.1", help="viewer address (default 127.0.0.1: this machine only)")
    parser.add_argument("--port", type=int, default=8080, help="viewer port (default 8080)")
    parser.add_argument("--no-viewer", action="store_true", help="no browser view")
    parser.add_argument("--no-sound", action="store_true", help="no engine sound")
    parser.add_argument("--ffb", action=argparse.BooleanOptionalAction, default=True,
                        help="force feedback on the wheel where it supports it (default on)")
    parser.add_argument("--laps", type=int, default=None, help="end after this many completed laps")
    parser.add_argument("--duration", type=float, default=None, help="end after this many seconds driven")
    parser.add_argument("--record", default="runs", metavar="DIR", help="run folders go here (default runs/)")
    parser.add_argument("--no-record", action="store_true", help="no lap recordings (stats and lap times still written)")
    parser.add_argument("--blind", default=None, metavar="A,B[,C]",
                        help="blind comparison of these controllers (stints in a random order under neutral names)")
    parser.add_argument("--stint-laps", type=int, default=3, help="laps per blind stint (default 3)")
    parser.add_argument("--seed", type=int, default=0, help="blind order and sensor noise seed (default 0)")
    parser.add_argument("--unpaced", action="store_true", help="as fast as the machine goes (no real-time pacing)")
    parser.add_argument("--drop-late", action="store_true",
                        help="when more than 50 ms behind, skip steps (counted as missed) instead of catching up")


def _controller_list(text: str) -> list[str]:
    """The controllers of ``--blind A,B[,C]``; an unknown one is blamed on ``--blind``, not ``--controller``."""
    from dil_app.runtime.controllers_menu import resolve

    names = []
    for n in text.split(","):
        if n.strip():
            try:
                names.append(resolve(n.strip()))
            except DilError as e:
                raise DilError(f"--blind: {str(e).removeprefix('--controller: ')}") from None
    return names


class _TerminalRater:
    """Blind ratings typed at the terminal: a reader thread turns a line into a Rate command.

    Each answer is tagged with the stint it was asked for and is taken only while that stint
    still waits for its rating: one typed after the stint was rated in the browser or on the
    wheel is dropped (with a note), never given to the next stint. A prompt for a new stint
    while the reader still waits re-asks: the next line is for the new one.
    """

    def __init__(self, blind) -> None:
        self.blind = blind
        self.q: queue.Queue = queue.Queue()
        self._busy = False
        self._label = ""

    def _prompt(self) -> None:
        print(f"rate stint {self._label}: stability turn-in predictability overall, 1..5 each (e.g. 4 3 4 4): ",
              end="", flush=True)

    def ask(self, label: str) -> None:
        self._label = label
        self._prompt()
        if not self._busy:
            self._busy = True
            threading.Thread(target=self._read, daemon=True).start()

    def _read(self) -> None:
        from dil_app.runtime.blind import parse_rating

        while True:
            line = sys.stdin.readline()
            if not line:
                print("\n(no terminal input: rate in the browser)", flush=True)
                break
            try:
                self.q.put((self._label, parse_rating(line)))
                break
            except DilError as e:
                print(f"{e}; again: ", end="", flush=True)
        self._busy = False

    def drain(self) -> list:
        out = []
        while True:
            try:
                label, rate = self.q.get_nowait()
            except queue.Empty:
                return out
            cur = self.blind.current
            if self.blind.awaiting and cur is not None and cur.label == label:
                out.append(rate)
            else:
                print(f"(the rating typed for stint {label} came after it was rated: ignored)", flush=True)


def run(args: argparse.Namespace) -> int:
    """The real-time session: checks, adapters, the paced loop, and the clean-up that keeps every lap."""
    from dil_app.config.course_file import load_course
    from dil_app.config.vehicle_file import load_vehicle
    from dil_app.driver.autopilot import Autopilot, AutopilotParams
    from dil_app.driver.live import LiveDriver
    from dil_app.runtime.app import LiveApp
    from dil_app.runtime.blind import BlindComparison
    from dil_app.runtime.controllers_menu import ControllerMenu, resolve
    from dil_app.commands.stopping import StopOnSignal
    from dil_app.record.recording import RecordingError
    from dil_app.runtime.loop import Loop, observer
    from dil_app.runtime.pacer import Pacer, Unpaced
    from dil_app.vehicle.pack import Car

    # ---- everything the user gave, checked before anything runs
    if args.laps is not None and args.laps < 1:
        raise DilError("--laps: must be at least 1")
    if args.duration is not None and not args.duration > 0:
        raise DilError("--duration: must be > 0 s")
    if not 0 < args.port < 65536:
        raise DilError(f"--port: {args.port} is not a port number (1..65535)")
    vehicle = load_vehicle(args.vehicle)
    course = load_course(args.track)
    car = Car.from_vehicle(vehicle)
    controller = resolve(args.controller)
    blind = None
    if args.blind:
        blind = BlindComparison(_controller_list(args.blind), args.stint_laps, args.seed)
    menu = ControllerMenu(car, seed=args.seed)
    if args.ecu == "external":
        if blind is not None:
            raise DilError("--blind: the external ECU runs one controller (dil ecu --controller C)")
        from dil_app.runtime.controllers_menu import MenuSource
        from dil_app.runtime.coupling_builder import build_external_ecu

        def notice(text: str) -> None:
            print(f"dil: {text}", file=sys.stderr, flush=True)

        ext, ext_what = build_external_ecu(car, can=args.can, lockstep=False, notice=notice)
        source = MenuSource("external ECU", ext, lambda _inner: None)
        print(f"dil drive: {ext_what}", flush=True)
    else:
        ext = None
        source = menu.make(blind.current.controller if blind else controller)
    adapters: list = []  # closed at the end, in reverse
    wheel = human = None
    messages: list[str] = []

    def say(msg: str) -> None:
        messages.append(msg)
        print(msg, flush=True)

    try:
        if not args.no_wheel:
            from dil_app.adapters.wheel import WheelInput

            wheel = WheelInput(args.preset, car=car, poll_period=BLOCK_STEPS * car.dt)  # DilError: preset
            adapters.append(wheel)
        try:
            from dil_app.driver.human import HumanDriver

            human = HumanDriver(car)
        except ImportError:  # the device side not installed: the autopilot drives
            say("human driving off: dil_app.driver.human is not available")
        viewer = None
        if not args.no_viewer:
            from dil_app.adapters.viewer.process import ViewerProcess

            # in a process of its own: viser's threads never hold the loop's interpreter lock
            viewer = ViewerProcess(course, car, host=args.host, port=args.port, controllers=menu.names,
                                   gains=menu.viewer_gains())  # DilError: port in use
            adapters.append(viewer)
            if blind is not None:
                viewer.set_controllers(blind.labels, blind.current.label)
        sound = None
        if not args.no_sound:
            from dil_app.adapters.sound_process import SoundProcess

            # in a process of its own: SDL's audio lock is never waited for by the loop
            sound = SoundProcess()
            adapters.append(sound)
            if not sound.available:
                say(sound.message or "sound off")
                sound = None
        ffb = None
        if args.ffb and wheel is not None:
            from dil_app.adapters.ffb import WheelForceFeedback

            # follows the wheel's hot-plug: opened now if a wheel is there, else when one is plugged in
            ffb = WheelForceFeedback(car, wheel)
            adapters.append(ffb)
            if not ffb.available:
                say(ffb.message or "force feedback off")
            if ffb.torque_model.note:  # an old vehicle file: no steering geometry
                say(ffb.torque_model.note)

        # ---- the run folder, the recorder
        from dil_app.commands.recorded_run import RecordedRun
        from dil_app.record.recorder import run_folder, run_metadata

        folder = run_folder(args.record, "drive", car, course)
        folder.mkdir(parents=True, exist_ok=True)

        def meta() -> dict:
            return run_metadata(car=car, course=course, coupling=source.inner, driver="drive", seed=args.seed,
                                kind="drive", extra={"controller": source.name, "blind": bool(blind)})

        recording = RecordedRun(None if args.no_record else folder, meta, background=True)
        adapters.append(recording)  # closed below, once the lap in progress has ended
        recorder = recording.recorder

        pilot = Autopilot(car, course, AutopilotParams())
        driver = LiveDriver(car, course, pilot, wheel=wheel, human=human)
        pacer = Unpaced(car.dt) if args.unpaced else Pacer(car.dt, drop_late=args.drop_late)
        said: set[str] = set()

        def say_once(msg: str) -> None:
            if msg not in said:
                said.add(msg)
                say(msg)

        def recording_check(_loop) -> None:
            # a failed write stops the recording (laps before it kept); the session drives on
            if recorder is not None and recorder.error is not None:
                say_once(f"{recorder.error}; driving on unrecorded")

        loop = Loop(car, course, driver, source, block=BLOCK_STEPS, ecu_steps=10, pacer=pacer,
                    recorder=recorder, coupling_name=source.name,
                    observers=[observer("recording", int(round(1.0 / car.dt)), True, recording_check)])
        rater = _TerminalRater(blind) if blind is not None else None
        laps_csv = folder / "laps.csv"

        def on_lap(lap) -> None:
            recording_check(loop)
            try:
                _append_lap(laps_csv, lap)
            except OSError as e:
                say_once(f"{laps_csv}: cannot write: {e.strerror or e}; lap times only on the terminal")
            if lap.finished:
                flag = "" if lap.valid else "  INVALID"
                cones = f"  cones {lap.cones} (+{lap.penalty:.0f} s)" if lap.cones else ""
                print(f"lap {lap.number:2d}  {lap.time:7.3f} s  {lap.driver}, {_label(lap, blind)}{cones}{flag}",
                      flush=True)
            else:
                print(f"lap {lap.number:2d}  not finished ({lap.reason})", flush=True)

        app = LiveApp(loop, menu=menu, controller=source.name, viewer=viewer, sound=sound, ffb=ffb, blind=blind,
                      command_sources=[rater.drain] if rater else [], on_message=say,
                      ask_terminal=rater.ask if rater else None, on_lap=on_lap)
        who = "autopilot until someone takes the controls" if human else "autopilot"
        print(f"dil drive: {vehicle.params.name} on {course.name} ({course.length:.0f} m), "
              f"controller {'blind: ' + ', '.join(blind.labels) if blind else source.name}, {who}; "
              f"{'unpaced' if args.unpaced else 'real time'}; run folder {folder}", flush=True)
        if viewer is not None:
            print(f"viewer: {viewer.url}", flush=True)
        if wheel is not None:
            hc = wheel.poll()
            print(f"wheel: {hc.device or 'none plugged in (hot-plug works)'}", flush=True)
        print("Ctrl-C ends the session", flush=True)

        # Ctrl-C, SIGTERM (a supervisor, `timeout`, `kill`) or SIGHUP (the terminal gone) asks
        # the loop to stop between two blocks (never in the middle of writing a lap): the
        # session's normal end, exit 0. A second one interrupts at once, the clean-up included
        # (every completed lap is durable before it is printed; the line names any journal
        # left for `dil recover`), exit 128 + signum
        stop = StopOnSignal("drive session", where=None if args.no_record else folder, stop_is_error=False)
        why = "interrupted"
        with stop:
            try:
                why = app.run(laps=args.laps, duration=args.duration, stop=stop)
                if why == "stopped":
                    why = f"interrupted ({_signal_label(stop.signum)})"
            except KeyboardInterrupt as e:  # a second signal (SignalInterrupt)
                why = f"interrupted ({_signal_label(stop.signum or getattr(e, 'signum', signal.SIGINT))} twice)"
            finally:
                pacer.close()  # normal scheduling again for the clean-up
                summary = app.summary()  # the loop's figures, before the clean-up's own time
                app.close()
                if loop.in_lap:
                    loop.end_lap("interrupted" if why.startswith("interrupted") else f"session ended ({why})")
                    summary["laps"] = [lap.summary() for lap in loop.laps]
                adapters.remove(recording)
                try:
                    recording.close()
                except RecordingError as e:  # a write failed: the laps before it are kept
                    if f"{e}; driving on unrecorded" not in said:  # said once, when it happened
                        say(str(e))
                summary["ended"] = why
                if ext is not None:  # hardware in the loop: watchdog, command latency, bus load
                    summary["hil"] = ext.stats()
                    print(ext.summary_line(), flush=True)
                summary["run_folder"] = str(folder)
                summary["messages"] = messages[-50:]
                _write_or_say((folder / "stats.json"), json.dumps(_plain(summary), indent=2) + "\n", say)
                if blind is not None:
                    blind.write(folder)
                    print(blind.reveal())
                _print_summary(summary, folder)
    finally:
        if ext is not None:
            ext.close()
        for a in reversed(adapters):
            try:
                a.close()
            except Exception as e:  # noqa: BLE001 - closing must not hide the session's result
                print(f"closing {type(a).__name__}: {e}", file=sys.stderr)
    return 0


def _signal_label(signum: int | None) -> str:
    """"Ctrl-C" for SIGINT, else the signal's name (as stats.json's ``ended`` says it)."""
    from dil_app.commands.stopping import signal_name

    return "Ctrl-C" if signum in (None, signal.SIGINT) else signal_name(signum)


def _write_or_say(path: Path, text: str, say) -> None:
    """Write a small file of the session's; a full disk is one message, not a traceback."""
    try:
        path.write_text(text)
    except OSError as e:
        say(f"{path}: cannot write: {e.strerror or e}")


def _label(lap, blind) -> str:
    if blind is None:
        return lap.controller
    for st in blind.stints:
        if st.controller == lap.controller:
            return f"stint {st.label}"
    return "?"


def _append_lap(path: Path, lap) -> None:
    """One line per lap, written at once (nothing lost on Ctrl-C)."""
    new = not path.exists()
    with open(path, "a", newline="") as f:
        w = csv.writer(f)
        if new:
            w.writerow(["lap", "time_s", "penalty_s", "total_s", "valid", "finished", "cones", "reason", "driver",
                        "controller", "sectors_s"])
        w.writerow([lap.number, _n(lap.time), _n(lap.penalty), _n(lap.total), lap.valid, lap.finished, lap.cones,
                    lap.reason, lap.driver, lap.controller, " ".join(f"{x:.3f}" for x in lap.sectors)])
        f.flush()
        os.fsync(f.fileno())


def _n(v: float) -> str:
    return "" if v is None or math.isnan(v) else f"{v:.3f}"


def _plain(x):
    if isinstance(x, float) and not math.isfinite(x):
        return None
    if isinstance(x, dict):
        return {k: _plain(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_plain(v) for v in x]
    return x


def _print_summary(s: dict, folder: Path) -> None:
    print(f"session ended: {s['ended']}; {s['laps_completed']} laps completed"
          + (f", best {s['best_lap']['total']:.3f} s" if s.get("best_lap") else ""))
    warm = s["warm_up_s"]
    print(f"  {s['sim_s']:.1f} s simulated in {s['wall_s']:.1f} s wall ({'paced' if s['paced'] else 'unpaced'}"
          + (f"; the first {warm:.1f} s a warm-up off the clock" if warm > 0 else "") + "); "
          f"steps late {s['late_steps']} of {s['paced_steps'] if s['paced'] else s['steps']} "
          f"(> {s['tolerance_ms']:.1f} ms), "
          f"missed {s['missed_steps']}, worst lateness {s['worst_late_ms']:.2f} ms")
    if s.get("late_histogram"):
        bands = ", ".join(f"{band} {n}" for band, n in s["late_histogram"].items())
        print(f"  late steps by lateness: {bands}; in {s.get('stalls', 0)} stalls")
    if s.get("new_runs") and s["paced"]:
        print(f"  {s['new_runs']} new runs from the line or resumes, each on a schedule of its own (no step is due "
              f"between runs); the longest set-up between runs took {s['longest_between_runs_ms']:.0f} ms")
    print(f"  scheduling {s.get('realtime', '')}; viewer {s['viewer_fps']:.1f} frames/s, audio underruns {s['audio_underruns']}, "
          f"CPU {s['cpu_percent']:.0f} % of one core")
    print(f"  stats -> {folder / 'stats.json'}, lap times -> {folder / 'laps.csv'}")
