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

ROOT = Path(__file__).resolve().parents[1]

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
    assert 0.9 * 2.5 < played_s < 1.3 * 2.5
    assert 0.9 * 2.5 < info["blocks"] * n / rate < 1.3 * 2.5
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
