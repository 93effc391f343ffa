"""Engine sound out of the speakers: :class:`~dil_app.audio.synth.EngineSynth` through pygame's mixer.

The real-time loop calls :meth:`EngineSound.update_from` every physics block (2 ms) with the
model's last output row and state; the adapter makes the engine's cues from them
(:func:`engine_cues`) and :meth:`EngineSound.update` takes them. Audio goes out in small
blocks (10 ms) on one reserved mixer :class:`pygame.mixer.Channel`: one block playing, at
most one queued (``Channel.queue``). A new block is rendered only when the queue has
emptied, i.e. when the queued block has just started playing, so each block carries the
freshest engine state and the RPM-change-to-sound latency stays at about a mixer buffer and
two blocks (~30 ms; :attr:`EngineSound.latency_ms`). If the channel has gone quiet before
the next block was queued (the loop stalled for more than a block), that is counted in
:attr:`EngineSound.underruns` and playback restarts.

No audio device (no sound card, a bogus ``SDL_AUDIODRIVER``, pygame missing): ``available``
is False and ``message`` says why, naming the SDL driver; every call is then a no-op. A
device error during a session turns the sound off the same way; nothing here raises into the
loop except a bad preset at construction (a :class:`~dil_app.errors.ConfigError`, one line).
"""

from __future__ import annotations

import math
import os
from collections import deque
from pathlib import Path

import numpy as np

from dil_app.audio.preset import Tire
from dil_app.audio.synth import EngineSynth, sound_cues
from dil_app.config.sound_file import load_sound_preset
from dil_app.vehicle import layout as L

RATE = 44100  # [Hz] requested sample rate (the device may give another; the synth follows it)
MIXER_BUFFER = 256  # [samples] SDL buffer: 5.8 ms at 44.1 kHz (pygame's default 512 = 11.6 ms)
CHANNELS = 1  # mono: the engine is one source; a stereo device gets the same signal twice
FULL_SCALE = 32767.0  # int16

os.environ.setdefault("PYGAME_HIDE_SUPPORT_PROMPT", "1")


def engine_cues(out: np.ndarray, state: np.ndarray, rev_limit_rpm: float,
                tire: Tire) -> tuple[float, float, bool, bool, float]:
    """``(rpm, load, limiter, shifting, tire_slip)`` for :meth:`EngineSound.update` from the car.

    Args:
        out: The model's last output row.
        state: The car's state after it (``S``): a shift is under way while the gearbox has
            not reached its target gear or its shift timer runs.
        rev_limit_rpm: [rpm] The engine's rev limit (the limiter sounds within 0.5 % of it,
            with the throttle open).
        tire: The preset's tire (the combined slip is normalised by its force peak, the unit of
            the squeal threshold).

    Returns:
        Engine speed [rpm], throttle [0..1], limiter on, shifting, combined tire slip [-].
    """
    rpm, load, limiter, _gear0, slip = sound_cues(out, rev_limit_rpm, tire)
    shifting = int(state[L.S_GEAR]) != int(state[L.S_GEAR_TARGET]) or float(state[L.S_SHIFT_T]) > 0.0
    return rpm, load, limiter, shifting, slip


def _driver_name() -> str:
    return os.environ.get("SDL_AUDIODRIVER") or "default"


class EngineSound:
    """Engine sound through pygame's mixer; ``available`` False (with ``message``) without a device."""

    def __init__(self, preset: str | Path = "gsxr600", *, block_ms: float = 10.0,
                 rate: int = RATE, buffer: int = MIXER_BUFFER, seed: int = 0) -> None:
        self.preset = load_sound_preset(preset)  # bad preset: ConfigError (user input, one line)
        self.available = False
        self.message = ""
        self.underruns = 0  # blocks the device ran out of (channel idle before the next was queued)
        self.blocks = 0  # blocks queued so far
        self.latency_ms = math.nan  # [ms] estimated RPM-change-to-sound latency
        self.rate = 0
        self.block_samples = 0
        self._pg = None
        self._ch = None
        self._synth: EngineSynth | None = None
        self._keep: deque = deque(maxlen=3)  # the Sounds playing / queued stay referenced
        self._started = False
        self._stereo = False
        if not 1.0 <= block_ms <= 100.0:
            raise ValueError(f"block_ms must be within 1..100 ms, got {block_ms}")
        driver = _driver_name()
        try:
            import pygame
            import pygame.mixer
        except ImportError as e:
            self.message = f"sound off: pygame's mixer is not available ({e})"
            return
        try:
            if pygame.mixer.get_init():
                # opened by someone else (pygame.init() opens it with a 512-sample buffer):
                # reopen with ours; nothing else in the app plays through the mixer
                pygame.mixer.quit()
            pygame.mixer.pre_init(rate, -16, CHANNELS, buffer)
            with _quiet_stderr():  # ALSA's own lines when there is no sound card; our message says it
                pygame.mixer.init(rate, -16, CHANNELS, buffer)
            got = pygame.mixer.get_init()
            if not got:
                raise pygame.error("the mixer did not open")
            freq, fmt, ch = got
            if fmt != -16:
                pygame.mixer.quit()
                self.message = (f"sound off: SDL audio driver '{driver}' gave sample format {fmt}, "
                                "not 16-bit signed")
                return
            pygame.mixer.set_num_channels(max(pygame.mixer.get_num_channels(), 1))
            pygame.mixer.set_reserved(1)  # channel 0 is the engine's alone
            self._ch = pygame.mixer.Channel(0)
        except pygame.error as e:
            try:
                pygame.mixer.quit()
            except pygame.error:
                pass
            self.message = f"sound off: no audio device (SDL audio driver '{driver}'): {e}"
            return
        self._pg = pygame
        self.rate = int(freq)
        self._stereo = ch >= 2
        self._channels = int(ch)
        self.block_samples = max(1, round(block_ms * 1e-3 * self.rate))
        self._synth = EngineSynth(self.preset, self.rate, seed=seed)
        self._synth.prepare(self.block_samples)
        self._fade_in = np.linspace(0.0, 1.0, max(2, round(2e-3 * self.rate)), dtype=np.float32)
        # estimated latency from an RPM change to the sound that follows it: the change waits
        # for the next render (up to one block: the queue frees once per block), that block waits
        # behind the one playing (one block), then goes through SDL's buffer (x2: SDL mixes one
        # buffer while the device plays the previous one). The rpm ramps to the new value across
        # the block, so it is fully reached one block later still.
        self.latency_ms = 1e3 * (2 * self.block_samples + 2 * buffer) / self.rate
        self.available = True
        self.message = (f"sound: {self.preset.name} through SDL audio driver '{driver}', {self.rate} Hz, "
                        f"{1e3 * self.block_samples / self.rate:.0f} ms blocks, "
                        f"~{self.latency_ms:.0f} ms latency")

    # ------------------------------------------------------------------------------------------
    def _sound(self, x: np.ndarray):
        pcm = (x * FULL_SCALE).astype(np.int16)
        if self._stereo:
            pcm = np.repeat(pcm, self._channels)
        snd = self._pg.mixer.Sound(buffer=pcm.tobytes())
        self._keep.append(snd)
        return snd

    def update(self, rpm: float, load: float, limiter: bool, shifting: bool, tire_slip: float = 0.0) -> None:
        """Queue the next block if the mixer needs one (non-blocking; a few us when it does not)."""
        if not self.available:
            return
        ch = self._ch
        try:
            if ch.get_queue() is not None:
                return  # one block playing, one waiting: nothing to do
            n = self.block_samples
            busy = ch.get_busy()
            if not busy:
                if self._started:
                    self.underruns += 1
                # start (or restart): one block plays now, the next one waits behind it; the
                # first fades in over 2 ms so a restart after a gap does not click
                first = self._synth.render(n, rpm, load, limiter, shifting, tire_slip)
                first[: self._fade_in.size] *= self._fade_in[: n]
                ch.play(self._sound(first))
                self._started = True
                self.blocks += 1
            ch.queue(self._sound(self._synth.render(n, rpm, load, limiter, shifting, tire_slip)))
            self.blocks += 1
        except self._pg.error as e:  # the device went away mid-session: sound off, session goes on
            self._shutdown()
            self.message = f"sound off: audio device lost (SDL audio driver '{_driver_name()}'): {e}"

    def update_from(self, out: np.ndarray, state: np.ndarray, rev_limit_rpm: float) -> None:
        """:meth:`update` with the cues of the model's last output row and state (:func:`engine_cues`)."""
        self.update(*engine_cues(out, state, rev_limit_rpm, self.preset.tire))

    @property
    def block_waiting(self) -> bool:
        """True while a rendered block waits in the mixer queue behind the one playing.

        False without a device. It turns False when the waiting block starts to play, which is
        when :meth:`update` renders the next one (the audio bench times that wait).
        """
        if not self.available:
            return False
        try:
            return self._ch.get_queue() is not None
        except self._pg.error:
            return False

    def rest(self) -> None:
        """The feeder stops on purpose (paused): the channel runs dry, and the next start is no underrun."""
        self._started = False

    def _shutdown(self) -> None:
        self.available = False
        if self._pg is not None:
            try:
                if self._ch is not None:
                    self._ch.stop()
                self._pg.mixer.quit()
            except self._pg.error:
                pass
        self._keep.clear()
        self._ch = None
        self._pg = None

    def close(self) -> None:
        """Stop the sound and close the mixer (idempotent)."""
        if self._pg is not None:
            self._shutdown()
            self.message = "sound: closed"


class _quiet_stderr:
    """Silence file descriptor 2 for a moment (C libraries such as ALSA write there directly)."""

    def __enter__(self) -> None:
        import os
        import sys

        try:
            sys.stderr.flush()
            self._saved = os.dup(2)
            devnull = os.open(os.devnull, os.O_WRONLY)
            os.dup2(devnull, 2)
            os.close(devnull)
        except OSError:
            self._saved = None

    def __exit__(self, *exc: object) -> None:
        import os

        if self._saved is not None:
            os.dup2(self._saved, 2)
            os.close(self._saved)
