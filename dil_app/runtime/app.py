"""``dil drive``'s application: the loop with the people and the adapters around it.

:class:`LiveApp` runs a :class:`~dil_app.runtime.loop.Loop` (paced or not) with the viewer,
the engine sound and the wheel's force feedback as its observers, applies the commands
(controller menu and gains, the blind comparison's stints and ratings, the wheel's buttons)
and keeps the session's figures (:meth:`LiveApp.summary`, ``stats.json``).
"""

from __future__ import annotations

import gc
import math
from collections import deque
from collections.abc import Callable, Iterable
from typing import Any

import numpy as np

from dil_app.driver.live import LiveDriver
from dil_app.errors import DilError
from dil_app.runtime.blind import BlindComparison, WheelRating
from dil_app.runtime.controllers_menu import ControllerMenu, MenuSource, resolve
from dil_app.runtime.live import LiveFrame, LoopStats, Pause, Rate, Reset, SelectController, SetGain
from dil_app.runtime.loop import LapResult, Loop, ObserverTiming, observer
from dil_app.runtime.pacer import Pacer, Unpaced
from dil_app.vehicle import layout as L


class LiveApp:
    """``dil drive``: the loop, paced or not, with the people and the adapters around it.

    The adapters are optional and duck-typed to the contracts (``viewer``: publish, commands,
    set_ghost, ask_rating, set_controllers, close; ``sound``: update_from, underruns, close;
    ``ffb``: update, close; ``poll_message`` where an adapter has one). An adapter call that
    raises is reported once and the adapter dropped: a browser, a sound card or a wheel going
    away never ends the session. ``command_sources`` are extra callables returning queued
    UiCommands (tests, a terminal).

    Args:
        loop: The loop to run (its driver is usually a :class:`~dil_app.driver.live.LiveDriver`:
            the wheel's buttons and the autopilot's learning go through it).
        menu: The :class:`~dil_app.runtime.controllers_menu.ControllerMenu` to switch and tune, or None.
        controller: The menu name of the loop's coupling source (default: the loop's name for it).
        viewer: The browser viewer, or None.
        sound: The engine sound (:class:`~dil_app.adapters.sound_process.SoundProcess`), or None.
        ffb: The wheel's force feedback, or None.
        blind: A :class:`~dil_app.runtime.blind.BlindComparison` to run, or None.
        command_sources: Callables returning queued commands.
        frame_hz: [Hz] Viewer frames.
        ffb_hz: [Hz] Force-feedback updates.
        command_hz: [Hz] How often the commands are polled.
        on_message: Gets each line for the driver (switches, adapters off, blind prompts).
        ask_terminal: Asks for a stint's rating at the terminal (blind comparison).
        on_lap: Gets each lap's result.
        viewer_thread: Unused (kept for callers; the viewer is published inline).
    """

    def __init__(self, loop: Loop, *, menu: ControllerMenu | None = None, controller: str | None = None,
                 viewer=None, sound=None, ffb=None, blind: BlindComparison | None = None,
                 command_sources: Iterable[Callable[[], list]] = (),
                 frame_hz: float = 50.0, ffb_hz: float = 100.0, command_hz: float = 100.0,
                 on_message: Callable[[str], None] | None = None, ask_terminal: Callable[[str], None] | None = None,
                 on_lap: Callable[[LapResult], None] | None = None, viewer_thread: bool = True):
        self.loop = loop
        self.menu = menu
        self.controller = controller or loop.coupling_name
        self.viewer = viewer
        self.sound = sound
        self.ffb = ffb
        self.blind = blind
        self.command_sources = list(command_sources)
        self.on_message = on_message or (lambda m: None)
        self.ask_terminal = ask_terminal
        self.on_lap = on_lap
        self.frames = RateMeter()
        self.frames_total = 0
        self.best: LapResult | None = None
        self._best_s: np.ndarray | None = None  # distance [m] per 100 Hz row of the best lap
        self._best_t: np.ndarray | None = None
        self._lap_s: list[float] = []
        self.adapter_errors: dict[str, str] = {}
        self._wheel_rating: WheelRating | None = None  # a stint being rated with the wheel's buttons
        self.stopped = ""
        self.cpu = 0.0
        self.stats_now = LoopStats(paced=loop.pacer.paced)
        dt = loop.dt
        self._cmd_every = max(int(round(1.0 / (command_hz * dt))), loop.block)
        self._cmd_next = 0
        obs = [observer("stats", int(round(1.0 / dt)), False, self._stats),
               observer("lap_trace", loop.ecu_steps, False, self._trace)]
        if viewer is not None:
            obs.append(observer("viewer", int(round(1.0 / (frame_hz * dt))), True, self._publish))
        if sound is not None:
            obs.append(observer("sound", loop.block, True, self._sound))
        if ffb is not None:
            obs.append(observer("ffb", int(round(1.0 / (ffb_hz * dt))), True, self._ffb))
        loop.observers.extend(obs)
        loop.timings.update({o.name: ObserverTiming() for o in obs})
        loop.on_command = self._command
        self._rev_limit = float(loop.car.P[L.P_REV_LIMIT]) * 60.0 / (2.0 * math.pi)  # [rpm]

    @property
    def wheel_rating(self) -> WheelRating | None:
        """The stint rating being set with the wheel's buttons, if one is asked for."""
        return self._wheel_rating

    # ------------------------------------------------------------------ adapters, guarded
    def _guard(self, name: str, fn: Callable[[], Any]) -> Any:
        try:
            return fn()
        except Exception as e:  # noqa: BLE001 - an adapter failing must not end the session
            msg = f"{name} off: {type(e).__name__}: {e}"
            self.adapter_errors[name] = msg
            self.on_message(msg)
            setattr(self, name, None)
            self.loop.observers = [o for o in self.loop.observers if o.name != name]
            return None

    def frame(self) -> LiveFrame:
        """The loop now, as the viewer shows it (an immutable snapshot)."""
        lp = self.loop
        out = lp.out
        ecu = lp.coupling.live_signals()
        gains = self.menu.gain_dict(self.controller) if self.menu is not None and not self.blind else {}
        best = self.best.total if self.best is not None else math.nan
        delta = math.nan
        ghost = None
        cur = lp.timer.current_lap_time
        if self._best_s is not None and cur is not None:
            delta = cur - float(np.interp(lp.s, self._best_s, self._best_t))
            k = min(int(cur / (lp.ecu_steps * lp.dt)), len(self.best.outputs) - 1)
            g = self.best.outputs[k]
            ghost = (float(g[L.O_X]), float(g[L.O_Y]), float(g[L.O_YAW]))
        name = self.controller
        if self.blind is not None and self.blind.current is not None:
            name = self.blind.current.label
        msg = lp.message or lp.driver.message
        return LiveFrame(t=float(out[L.O_TIME]), out=out.copy(), driver=lp.driver.name,
                         controller=name, gains=gains, ecu=ecu, lap=lp.lap_clock(best, delta),
                         stats=self.stats_now, ghost=ghost, paused=lp.paused, message=msg)

    def _publish(self, lp: Loop) -> None:
        if self.viewer is None:
            return
        # inline, in the loop's slack: a publisher thread was tried and measured worse (a thread
        # of normal priority preempted while holding the GIL stalled the loop by up to 180 ms)
        f = self.frame()
        self._guard("viewer", lambda: self._publish_now(f))

    def _publish_now(self, frame: LiveFrame) -> None:
        self.viewer.publish(frame)
        self.frames.mark(self.loop.k)
        self.frames_total += 1

    def close(self) -> None:
        """Nothing of its own to release (the adapters are the caller's to close)."""

    def _sound(self, lp: Loop) -> None:
        # the adapter makes its cues (rpm, load, limiter, shift, tire slip) from the row and state
        out, S = lp.out, lp.S
        self._guard("sound", lambda: self.sound.update_from(out, S, self._rev_limit))

    def _ffb(self, lp: Loop) -> None:
        self._guard("ffb", lambda: self.ffb.update(lp.out))

    def _trace(self, lp: Loop) -> None:
        self._lap_s.append(lp.s)

    def _stats(self, lp: Loop) -> None:
        self.cpu = lp.pacer.cpu_percent()
        under = int(self.sound.underruns) if self.sound is not None else 0
        for adapter in (self.sound, self.ffb):  # the sound process, the wheel's force feedback: what changed
            poll = getattr(adapter, "poll_message", None)
            msg = poll() if poll is not None else None
            if msg:
                self.on_message(msg)
        self.stats_now = lp.stats(viewer_fps=self.frames.rate(lp.k, lp.dt), audio_underruns=under, cpu=self.cpu)

    # ------------------------------------------------------------------ commands
    def _command(self, cmd) -> bool:
        """The app's part of a command: controller menu, gains, blind ratings. True = handled."""
        lp = self.loop
        if isinstance(cmd, SelectController):
            if self.blind is not None or self.menu is None:
                return True  # blind: the order is the comparison's
            try:
                name = cmd.name if cmd.name in self.menu.names else resolve(cmd.name)
            except DilError as e:  # a bad name from a browser is a message, not the end
                self.on_message(str(e))
                return True
            self.select(name)
            return True
        if isinstance(cmd, SetGain):
            if self.menu is None or self.blind is not None:
                return True
            try:
                src = lp.coupling if isinstance(lp.coupling, MenuSource) else None
                self.menu.set_gain(src, cmd.name, cmd.value)
            except DilError as e:
                self.on_message(str(e))
            return True
        if isinstance(cmd, Rate):
            if self.blind is not None and self.blind.awaiting:
                self._wheel_rating = None  # rated (in the browser, at the terminal or on the wheel)
                nxt = self.blind.rate(cmd)
                if nxt is None:
                    self.on_message(self.blind.reveal())
                    self.stopped = "blind comparison complete"
                else:
                    self._start_stint()
            return True
        return False

    def select(self, name: str) -> None:
        """Switch the coupling source live to menu entry ``name``."""
        if self.menu is None:
            return
        src = self.menu.make(name)
        self.loop.switch_coupling(src, src.name)
        self.controller = src.name
        self.on_message(f"controller: {src.name}" if self.blind is None else "controller changed")

    def _start_stint(self) -> None:
        st = self.blind.current
        self.select(st.controller)
        if self.viewer is not None:
            self._guard("viewer", lambda: self.viewer.set_controllers(self.blind.labels, st.label))
        lp = self.loop
        lp.set_paused(False)
        lp.message = f"blind comparison: stint {st.label} ({self.blind.stint_laps} laps)"
        self.on_message(lp.message)
        if lp.in_lap:
            lp.end_lap("stint change")
        lp.begin_lap()
        self._lap_s = []

    def _live_driver(self) -> LiveDriver | None:
        """The loop's driver if it is the live driver (the wheel's buttons are its)."""
        drv = self.loop.driver
        return drv if isinstance(drv, LiveDriver) else None

    def _wheel_commands(self) -> list:
        """The wheel's buttons as commands (polled here too while paused, so 'pause' can resume)."""
        drv = self._live_driver()
        if drv is None:
            return []
        hc = None
        if self.loop.paused and drv.wheel is not None:
            hc = drv.poll()
            drv.hc = None  # (a stale reading must not drive the next block)
        wr = self._wheel_rating
        if wr is not None:
            # a stint waits for its rating: the wheel's buttons set it (shifts too: nothing drives)
            drv.ui_actions.clear()
            if self.blind is None or not self.blind.awaiting:
                self._wheel_rating = None
                return []
            for a in (hc.actions if hc is not None else ()):
                rate = wr.press(a)
                if rate is not None:
                    self._wheel_rating = None
                    return [rate]
                self.loop.message = wr.prompt()
            return []
        acts = drv.ui_actions
        if not acts:
            return []
        cmds = []
        for a in acts:
            if a == "reset":
                cmds.append(Reset())
            elif a == "pause":
                cmds.append(Pause(not self.loop.paused))
            elif a == "controller_next" and self.menu is not None and self.blind is None:
                names = self.menu.names
                i = names.index(self.controller) if self.controller in names else -1
                cmds.append(SelectController(names[(i + 1) % len(names)]))
        acts.clear()
        return cmds

    def _poll_commands(self) -> None:
        lp = self.loop
        cmds: list = self._wheel_commands()
        if self.viewer is not None:
            got = self._guard("viewer", self.viewer.commands)
            if got:
                cmds.extend(got)
        for src in self.command_sources:
            cmds.extend(src() or ())
        for c in cmds:
            lp.apply(c)

    # ------------------------------------------------------------------ laps
    def _lap_done(self, lap: LapResult) -> None:
        lp = self.loop
        lp.driver.lap_done(lap.finished)  # the live driver's autopilot learns from a lap it drove whole
        if lap.finished and lap.valid and lap.outputs is not None and len(lap.outputs) > 1 and (
                self.best is None or lap.total < self.best.total):
            if self.best is not None:
                self.best.outputs = self.best.ecu = None
            self.best = lap
            s = np.maximum.accumulate(np.asarray(self._lap_s[:len(lap.outputs)], float))
            t = lap.outputs[:len(s), L.O_TIME] - lap.outputs[0, L.O_TIME]
            self._best_s, self._best_t = s, t
            o = lap.outputs
            if self.viewer is not None:
                self._guard("viewer", lambda: self.viewer.set_ghost(o[:, L.O_TIME] - o[0, L.O_TIME], o[:, L.O_X],
                                                                    o[:, L.O_Y], o[:, L.O_YAW]))
        self._lap_s = []
        if lap is not self.best:
            lap.outputs = None  # only the best lap's time series is kept (the ghost); the recorder has all
            lap.ecu = None
        if self.on_lap is not None:
            self.on_lap(lap)
        driven = not lap.reason.startswith(("stint change", "interrupted", "session ended", "reset"))
        if self.blind is not None and driven and self.blind.lap_done(lap.summary()):
            label = self.blind.current.label
            lp.set_paused(True)
            lp.message = f"stint {label} done: rate it (stability, turn-in, predictability, overall)"
            self.on_message(lp.message)
            if self.viewer is not None:
                self._guard("viewer", lambda: self.viewer.ask_rating(label))
            if self.ask_terminal is not None:
                self.ask_terminal(label)
            drv = self._live_driver()
            if drv is not None and drv.wheel is not None:  # and with the wheel's buttons
                self._wheel_rating = WheelRating(label)
                lp.message = self._wheel_rating.prompt()

    # ------------------------------------------------------------------ running
    def run(self, laps: int | None = None, duration: float | None = None,
            stop: Callable[[], bool] | None = None) -> str:
        """Drive until ``laps`` laps are done, ``duration`` [s] simulated, ``stop()`` or a blind end.

        Returns why it ended. Ctrl-C (KeyboardInterrupt) is the caller's to catch: every lap
        completed before is kept in ``loop.laps`` (and recorded).
        """
        lp = self.loop
        pacer = lp.pacer
        lp.on_lap = self._lap_done
        timeout = max(60.0, 4.0 * lp.course.length / 8.0)
        limit_steps = int(round(duration / lp.dt)) if duration is not None else None
        if self.blind is not None:
            self._start_stint()
        elif not lp.in_lap:
            lp.begin_lap()
        lp.warm_up(blocks=500)  # first calls build caches and scenes, not on the clock (observers included)
        if not isinstance(pacer, Unpaced):
            # what exists now lives for the session: move it out of the collector's sight, so a
            # full collection (tens of ms over numba's and numpy's heaps) never lands on a step
            gc.collect()
            gc.freeze()
        pacer.start(lp.k)
        if pacer.notice:  # the raised priority refused or absent on this OS: the driver should know
            self.on_message(pacer.notice)
        try:
            return self._drive(lp, pacer, laps, timeout, limit_steps, stop)
        finally:
            pacer.close()  # real-time scheduling is for the run only: never left to what follows

    def _drive(self, lp: Loop, pacer: Pacer, laps: int | None, timeout: float, limit_steps: int | None,
               stop: Callable[[], bool] | None) -> str:
        done_laps = 0
        while True:
            if lp.k >= self._cmd_next:
                self._cmd_next = lp.k + self._cmd_every
                self._poll_commands()
            if self.stopped:
                return self.stopped
            if stop is not None and stop():
                return "stopped"
            if lp.paused:
                # nothing simulated: keep the viewer and the commands alive at ~50 Hz
                now = pacer.now()
                if self.viewer is not None:
                    self._publish(lp)
                pacer.clock.sleep_until(now + 0.02)
                self._cmd_next = lp.k
                continue
            alive = lp.tick()
            if limit_steps is not None and lp.k >= limit_steps:
                if lp.in_lap and not alive:
                    lp.end_lap()
                return "duration"
            if not alive or lp.out[L.O_TIME] > timeout:
                lap = lp.end_lap()
                if lap.finished:
                    done_laps += 1
                if laps is not None and done_laps >= laps:
                    return "laps"
                if self.stopped:
                    return self.stopped
                lp.begin_lap()  # a new run from the start line (in blind mode it waits there for the rating)

    def summary(self) -> dict[str, Any]:
        """Everything counted, as plain values (stats.json)."""
        lp = self.loop
        f = lp.pacer.figures()
        laps = [lap.summary() for lap in lp.laps]
        best = self.best.summary() if self.best is not None else None
        return {
            "paced": f.paced, "realtime": f.realtime, "wall_s": f.wall_s, "sim_s": lp.k * lp.dt, "steps": lp.k,
            "paced_steps": f.steps,  # the steps run on the clock
            "warm_up_s": (lp.k - f.steps) * lp.dt if f.paced else 0.0,  # [s] simulated before the clock started
            "late_steps": f.late_steps, "missed_steps": f.missed_steps, "worst_late_ms": f.worst_late_ms,
            "late_fraction": f.late_steps / f.steps if f.steps else 0.0, "worst_at_s": f.worst_at_s,
            "stalls": f.stalls, "late_histogram": dict(f.late_histogram),
            "new_runs": f.rebases, "longest_between_runs_ms": f.longest_gap_ms,
            "stall_log": [[round(a, 3), round(b, 3), int(c)] for a, b, c in f.stall_log],
            "tolerance_ms": 1000.0 * lp.pacer.tolerance,
            "cpu_percent": f.cpu_percent, "sleep_s": f.sleep_s,
            "viewer_frames": self.frames_total, "viewer_fps": self.frames_total / f.wall_s if f.wall_s > 0 else 0.0,
            "viewer_clients": _safe(lambda: self.viewer.clients) if self.viewer is not None else 0,
            "audio_underruns": int(self.sound.underruns) if self.sound is not None else 0,
            "block_steps": lp.block,
            "observers": {k: {"calls": v.calls, "mean_ms": 1000.0 * v.total / v.calls if v.calls else 0.0,
                              "worst_ms": 1000.0 * v.worst, "deferred": v.deferred} for k, v in lp.timings.items()},
            "adapter_errors": dict(self.adapter_errors),
            "laps_completed": sum(1 for lap in lp.laps if lap.finished),
            "best_lap": best, "laps": laps,
        }


def _safe(fn: Callable[[], Any]) -> Any:
    try:
        return fn()
    except Exception:  # noqa: BLE001
        return 0




class RateMeter:
    """Events per second over the last second, from the loop's own step count (no clock)."""

    def __init__(self, window_steps: int = 1000):
        self.window = window_steps
        self.marks: deque[int] = deque()

    def mark(self, k: int) -> None:
        """Record one event at model step ``k``."""
        self.marks.append(k)
        while self.marks and self.marks[0] <= k - self.window:
            self.marks.popleft()

    def rate(self, k: int, dt: float) -> float:
        """Return the events per second [1/s] over the last ``window`` steps up to step ``k``.

        Args:
            k: The current model step.
            dt: The model step [s].
        """
        while self.marks and self.marks[0] <= k - self.window:
            self.marks.popleft()
        return len(self.marks) / (self.window * dt)


__all__ = ["LiveApp", "RateMeter"]
