"""EngineSound through a real SDL audio driver: SDL's ``disk`` driver writes what it plays to a file.

SDL2's disk driver (``SDL_AUDIODRIVER=disk``) writes the raw device stream to
``SDL_DISKAUDIOFILE`` and paces itself like a sound card, waiting one buffer's duration per
buffer (``SDL_DISKAUDIODELAY`` unset). Each check runs in a fresh interpreter so the SDL audio
subsystem starts from the environment given and no mixer stays open afterwards.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[2]

FEED = textwrap.dedent("""
    import json, sys, time
    import numpy as np
    from dil_app.adapters.sound import EngineSound

    out = sys.argv[1]
    snd = EngineSound("gsxr600", block_ms=10.0)
    rendered = []  # every pcm block handed to the mixer, in order, with the rpm it was rendered at
    make = snd._sound
    state = {"rpm": 0.0}
    def spy(x):
        rendered.append((state["rpm"], (x * 32767.0).astype(np.int16).tobytes()))
        return make(x)
    snd._sound = spy
    t0 = time.perf_counter()
    due = t0
    costs = []
    while True:
        t = time.perf_counter() - t0
        if t > 2.5:
            break
        state["rpm"] = 4500.0 + 3500.0 * t  # [rpm] rising through the gears' range
        a = time.perf_counter()
        snd.update(state["rpm"], 0.8, False, False)
        costs.append(time.perf_counter() - a)
        due += 0.002  # the physics block of the real-time loop
        time.sleep(max(0.0, due - time.perf_counter()))
    time.sleep(0.1)
    info = {"available": snd.available, "message": snd.message, "underruns": snd.underruns,
            "blocks": snd.blocks, "latency_ms": snd.latency_ms, "rate": snd.rate,
            "block_samples": snd.block_samples, "wall_s": time.perf_counter() - t0,
            "update_us_median": float(np.median(costs) * 1e6)}
    snd.close()
    info["closed_available"] = snd.available
    import pygame
    info["mixer_after_close"] = pygame.mixer.get_init()
    with open(out + ".json", "w") as f:
        json.dump(info, f)
    with open(out + ".pcm", "wb") as f:
        f.write(b"".join(b for _, b in rendered))
    np.save(out + ".rpm", np.array([r for r, _ in rendered]))
""")


def run_python(code: str, env_extra: dict[str, str], *args: str, timeout: float = 60.0):
    env = {**os.environ, "PYGAME_HIDE_SUPPORT_PROMPT": "1", **env_extra}
    return subprocess.run([sys.executable, "-c", code, *args], cwd=ROOT, env=env, capture_output=True,
                          text=True, timeout=timeout)


def peak_frequency(x: np.ndarray, rate: int, pad: int = 8) -> float:
    n = x.size * pad
    spec = np.abs(np.fft.rfft((x - x.mean()) * np.hanning(x.size), n))
    f = np.fft.rfftfreq(n, 1.0 / rate)
    band = (f > 20.0) & (f < 5000.0)
    return float(f[band][np.argmax(spec[band])])


@pytest.fixture(scope="module")
def disk_run(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("sdl_disk")
    raw = tmp / "device.raw"
    base = str(tmp / "feed")
    r = run_python(FEED, {"SDL_AUDIODRIVER": "disk", "SDL_DISKAUDIOFILE": str(raw)}, base)
    assert r.returncode == 0, r.stderr[-2000:]
    info = json.loads(Path(base + ".json").read_text())
    return info, raw, Path(base + ".pcm").read_bytes(), np.load(base + ".rpm.npy")


def test_disk_driver_plays_the_engine_and_its_pitch_follows_the_speed(disk_run):
    info, raw, rendered, block_rpm = disk_run
    assert info["available"], info["message"]
    assert "'disk'" in info["message"]
    assert info["latency_ms"] <= 50.0  # the goal, from RPM change to sound
    rate, n = info["rate"], info["block_samples"]
    device = raw.read_bytes()
    x = np.frombuffer(device, dtype=np.int16).astype(np.float64)
    # the device played about as much audio as the session lasted: blocks kept coming. (The
    # disk driver waits a whole number of ms per buffer, 5 ms for 256 samples = 5.8 ms, so it
    # plays ~16 % faster than a sound card.)
    sounding = np.flatnonzero(np.abs(x) > 0)
    played_s = (sounding[-1] - sounding[0]) / rate
    # The lower bounds are loose on purpose: the feed and the disk driver are both paced by the
    # wall clock, and beside other jobs (load 10 on 2 cores) the feed rendered 2.0 s of the 2.5 s
    # session. What this checks is that blocks kept coming to the end, not how punctually.
    assert 0.5 * 2.5 < played_s < 1.3 * 2.5
    assert 0.5 * 2.5 < info["blocks"] * n / rate < 1.3 * 2.5
    # the rpm each rendered sample was made from (linear across a block from the previous one)
    prev = np.concatenate(([block_rpm[0]], block_rpm[:-1]))
    frac = np.arange(1, n + 1) / n
    rpm_of_sample = (prev[:, None] + (block_rpm - prev)[:, None] * frac[None, :]).ravel()
    # successive 50 ms windows of what the device wrote: locate each in the rendered stream
    # (the mixer passes one channel at full volume through unchanged), then its dominant
    # frequency must be the firing frequency of the engine speed it was made from
    w = rate // 20
    found, freqs, expect = 0, [], []
    for i in range(sounding[0] + rate // 10, sounding[-1] - w, rate // 10):
        key = device[2 * i:2 * (i + 32)]
        j = rendered.find(key)
        while j >= 0 and j % 2:
            j = rendered.find(key, j + 1)
        if j < 0:
            continue
        found += 1
        j //= 2
        f_fire = np.mean(rpm_of_sample[j:j + w]) / 30.0
        freqs.append(peak_frequency(x[i:i + w], rate))
        expect.append(f_fire)
    assert found >= 15, "the device stream does not contain the rendered blocks"
    np.testing.assert_allclose(freqs, expect, rtol=0.04)
    # and it rose with the engine: from ~150 Hz at 4500 rpm towards ~440 Hz near 13000 rpm
    assert np.all(np.diff(expect) > 0)
    assert expect[0] < 200.0 and expect[-1] > 380.0
    assert info["update_us_median"] < 300.0
    # closed cleanly: no mixer left open
    assert info["closed_available"] is False and info["mixer_after_close"] is None


def test_bogus_audio_driver_is_reported_not_raised():
    code = textwrap.dedent("""
        import json
        from dil_app.adapters.sound import EngineSound
        snd = EngineSound("gsxr600")
        snd.update(9000.0, 1.0, False, False, 0.0)  # a no-op, never an exception
        snd.close()
        import pygame
        print(json.dumps({"available": snd.available, "message": snd.message,
                          "underruns": snd.underruns, "mixer": pygame.mixer.get_init()}))
    """)
    r = run_python(code, {"SDL_AUDIODRIVER": "nonexistent"})
    assert r.returncode == 0, r.stderr[-2000:]
    info = json.loads(r.stdout.strip().splitlines()[-1])
    assert info["available"] is False
    assert "nonexistent" in info["message"] and "no audio device" in info["message"]
    assert "\n" not in info["message"]
    assert info["underruns"] == 0 and info["mixer"] is None


def test_bad_preset_is_a_one_line_config_error(tmp_path):
    code = textwrap.dedent("""
        from dil_app.adapters.sound import EngineSound
        from dil_app.errors import ConfigError
        try:
            EngineSound("gsxr6000")
        except ConfigError as e:
            print("ConfigError:", e)
    """)
    r = run_python(code, {"SDL_AUDIODRIVER": "dummy"})
    assert r.returncode == 0, r.stderr[-2000:]
    assert "no such sound preset (did you mean 'gsxr600'?)" in r.stdout


def test_a_stalled_feeder_is_counted_as_an_underrun():
    code = textwrap.dedent("""
        import json, time
        from dil_app.adapters.sound import EngineSound
        snd = EngineSound("gsxr600")
        for _ in range(300):  # 0.6 s fed every 2 ms
            snd.update(8000.0, 0.5, False, False)
            time.sleep(0.002)
        fed = snd.underruns
        time.sleep(0.2)  # the loop stalls for 200 ms: the channel runs dry
        snd.update(8000.0, 0.5, False, False)
        print(json.dumps({"fed": fed, "after": snd.underruns, "available": snd.available}))
        snd.close()
    """)
    r = run_python(code, {"SDL_AUDIODRIVER": "disk", "SDL_DISKAUDIOFILE": os.devnull})
    assert r.returncode == 0, r.stderr[-2000:]
    info = json.loads(r.stdout.strip().splitlines()[-1])
    assert info["available"]
    assert info["after"] == info["fed"] + 1


# ---------------------------------------------------------------------------------------------
# SoundProcess: the same EngineSound in a child process, fed through shared memory (dil drive)

PROC_FEED = textwrap.dedent("""
    import json, sys, time

    def main():
        from dil_app.adapters.sound_process import SoundProcess, STALE_S

        snd = SoundProcess("gsxr600")
        info = {"available": snd.available, "message": snd.message, "latency_ms": snd.latency_ms,
                "rate": snd.rate}
        def feed(rpm, seconds):
            end = time.perf_counter() + seconds
            while time.perf_counter() < end:
                snd.update(rpm, 0.8, False, False)
                time.sleep(0.002)  # the loop's 2 ms block
        feed(6000.0, 1.0)
        info["underruns_fed"] = snd.underruns
        time.sleep(3 * STALE_S + 0.2)  # the loop pauses: the sound stops, no underrun is counted
        info["blocks_paused"] = snd.blocks
        time.sleep(0.2)
        info["blocks_paused_later"] = snd.blocks
        info["underruns_paused"] = snd.underruns
        feed(9000.0, 1.0)
        time.sleep(0.1)
        info["underruns"] = snd.underruns
        info["blocks"] = snd.blocks
        snd.close()
        info["closed"] = snd.message
        info["child_alive"] = snd._proc.is_alive()
        print(json.dumps(info))

    if __name__ == "__main__":
        main()
""")


def run_script(tmp_path, code: str, env_extra: dict[str, str], timeout: float = 90.0):
    script = tmp_path / "feed_process.py"  # spawn re-imports the main module: it must be a file
    script.write_text(code)
    env = {**os.environ, "PYGAME_HIDE_SUPPORT_PROMPT": "1", **env_extra}
    return subprocess.run([sys.executable, str(script)], cwd=ROOT, env=env, capture_output=True, text=True,
                          timeout=timeout)


def test_sound_process_plays_the_engine_through_the_disk_driver_and_rests_when_not_fed(tmp_path):
    raw = tmp_path / "device.raw"
    r = run_script(tmp_path, PROC_FEED, {"SDL_AUDIODRIVER": "disk", "SDL_DISKAUDIOFILE": str(raw)})
    assert r.returncode == 0, r.stderr[-2000:]
    info = json.loads(r.stdout.strip().splitlines()[-1])
    assert info["available"], info["message"]
    assert "'disk'" in info["message"] and "own process" in info["message"]
    assert info["latency_ms"] <= 50.0
    # paused: no blocks queued while not fed, and the restart is not an underrun
    assert info["blocks_paused_later"] == info["blocks_paused"]
    # the pause adds no underrun (counted while fed only); how many the child misses while fed
    # (the first second, and the second one with the restart) is timing, which a test on a
    # shared 2-core machine cannot bound at 0 (one under a full suite beside it; at a load of 4
    # one run in five missed a block in the second second, which this once counted as the
    # pause's): the zero-underrun figure is the audio bench's (python -m
    # dil_app.adapters.sound_bench); here, a rare miss at most in each
    assert info["underruns_paused"] == info["underruns_fed"]
    assert info["underruns_fed"] <= max(2, 0.02 * info["blocks"]), info
    assert info["underruns"] - info["underruns_paused"] <= max(2, 0.02 * info["blocks"]), info
    assert info["closed"] == "sound: closed" and info["child_alive"] is False
    x = np.frombuffer(raw.read_bytes(), dtype=np.int16).astype(np.float64)
    rate = info["rate"]
    loud = np.abs(x) > 0
    # the stream: about 1 s of sound, a silence of the pause, about 1 s more
    edges = np.flatnonzero(np.diff(loud.astype(np.int8)))
    gaps = [(a, b) for a, b in zip(edges[:-1], edges[1:], strict=False) if not loud[a + 1] and b - a > 0.2 * rate]
    assert len(gaps) == 1, "the sound did not stop once while the loop was not feeding it"
    g0, g1 = gaps[0]
    first, second = x[:g0][loud[:g0]], x[g1 + 1:][loud[g1 + 1:]]
    assert 0.8 * rate < first.size < 1.3 * rate and 0.8 * rate < second.size < 1.3 * rate
    w = rate // 4  # a quarter second from the middle of each part: the firing frequency rpm / 30
    for part, rpm in ((first, 6000.0), (second, 9000.0)):
        mid = part.size // 2
        assert peak_frequency(part[mid - w // 2: mid + w // 2], rate) == pytest.approx(rpm / 30.0, rel=0.03)


def test_sound_process_without_a_device_says_so_in_one_line(tmp_path):
    code = textwrap.dedent("""
        import json

        def main():
            from dil_app.adapters.sound_process import SoundProcess
            snd = SoundProcess("gsxr600")
            snd.update(9000.0, 1.0, False, False, 0.0)  # a no-op, never an exception
            snd.close()
            print(json.dumps({"available": snd.available, "message": snd.message, "underruns": snd.underruns,
                              "alive": snd._proc.is_alive()}))

        if __name__ == "__main__":
            main()
    """)
    r = run_script(tmp_path, code, {"SDL_AUDIODRIVER": "nonexistent"})
    assert r.returncode == 0, r.stderr[-2000:]
    info = json.loads(r.stdout.strip().splitlines()[-1])
    assert info["available"] is False and info["alive"] is False
    assert "nonexistent" in info["message"] and "no audio device" in info["message"]
    assert "\n" not in info["message"] and info["underruns"] == 0


def test_sound_process_ends_when_its_parent_dies_without_closing(tmp_path):
    code = textwrap.dedent("""
        import os

        def main():
            from dil_app.adapters.sound_process import SoundProcess
            snd = SoundProcess("gsxr600")
            snd.update(7000.0, 0.5, False, False)
            print(snd._proc.pid, flush=True)
            os._exit(0)  # killed: no close, no clean-up

        if __name__ == "__main__":
            main()
    """)
    r = run_script(tmp_path, code, {"SDL_AUDIODRIVER": "disk", "SDL_DISKAUDIOFILE": os.devnull})
    assert r.returncode == 0, r.stderr[-2000:]
    pid = int(r.stdout.strip().splitlines()[-1])
    import time

    deadline = time.monotonic() + 10.0
    while time.monotonic() < deadline:
        try:
            os.kill(pid, 0)
        except ProcessLookupError:
            return
        time.sleep(0.05)
    pytest.fail("the sound process outlived its parent")


@pytest.mark.realtime
def test_sound_process_raises_itself_and_sdl_s_audio_thread_with_reset_on_fork(tmp_path):
    """The child at SCHED_FIFO 9 with SCHED_RESET_ON_FORK, and SDL's audio thread with it (the
    kernel resets new threads too, so the child raises it once the mixer has started it); its
    other threads (numpy's, the parent watcher, the queue's feeder) stay at SCHED_OTHER."""
    code = textwrap.dedent("""
        import json, os, subprocess, sys, time

        def main():
            from dil_app.adapters.sound_process import SoundProcess
            snd = SoundProcess("gsxr600")
            snd.update(7000.0, 0.5, False, False)
            time.sleep(0.3)
            pid = snd._proc.pid
            tasks = {}
            for t in os.listdir(f"/proc/{pid}/task"):
                comm = open(f"/proc/{pid}/task/{t}/comm").read().strip()
                tasks[t] = [comm, os.sched_getscheduler(int(t)), os.sched_getparam(int(t)).sched_priority]
            print(json.dumps({"message": snd.message, "pid": pid, "tasks": tasks}))
            snd.close()

        if __name__ == "__main__":
            main()
    """)
    r = run_script(tmp_path, code, {"SDL_AUDIODRIVER": "disk", "SDL_DISKAUDIOFILE": os.devnull})
    assert r.returncode == 0, r.stderr[-2000:]
    info = json.loads(r.stdout.strip().splitlines()[-1])
    if "SCHED_FIFO" not in info["message"]:
        pytest.skip(f"real-time scheduling not allowed here: {info['message']}")
    fifo = os.SCHED_FIFO | os.SCHED_RESET_ON_FORK
    tasks = info["tasks"]
    assert tasks[str(info["pid"])][1:] == [fifo, 9]  # the child's main thread: flag and priority
    sdl = [v for v in tasks.values() if v[0].startswith("SDLAudio")]
    assert sdl and all(v[1:] == [fifo, 9] for v in sdl), tasks
    others = [v for t, v in tasks.items() if t != str(info["pid"]) and not v[0].startswith("SDLAudio")]
    assert others and all(v[1:] == [os.SCHED_OTHER, 0] for v in others), tasks


def test_sound_process_bad_preset_is_a_config_error_before_any_process():
    from dil_app.adapters.sound_process import SoundProcess
    from dil_app.errors import ConfigError

    with pytest.raises(ConfigError, match="no such sound preset"):
        SoundProcess("gsxr6000")
