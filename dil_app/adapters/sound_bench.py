"""Engine-sound figures: render cost per block, ``EngineSound.update()`` cost, latency.

    python -m dil_app.adapters.sound_bench [--preset gsxr600] [--seconds 5] [--driver disk]

1. ``EngineSynth.render`` of one 10 ms block (441 samples at 44.1 kHz), engine orders and
   noise only, and with limiter, shift and tire squeal on as well;
2. ``EngineSound.update()`` called every 2 ms (the real-time loop's physics block) for
   ``--seconds`` through an SDL audio driver (``--driver``, default ``$SDL_AUDIODRIVER`` or
   ``disk`` writing to /dev/null on a machine without a sound card): median, 99th percentile
   and worst call, how many calls render, underruns;
3. latency: ``EngineSound.latency_ms`` (the estimate) and its measured part, the time a
   rendered block waits in the channel queue before it starts playing
   (``EngineSound.block_waiting``).
"""

from __future__ import annotations

import argparse
import os
import time

import numpy as np


def _stats(us: np.ndarray) -> str:
    return f"median {np.median(us):7.1f} us, p99 {np.percentile(us, 99):7.1f} us, max {us.max():8.1f} us"


def bench_render(preset_name: str, blocks: int = 2000) -> None:
    """Print the cost of ``EngineSynth.render`` per 10 ms block, plain and with limiter, shift, squeal."""
    from dil_app.audio import EngineSynth
    from dil_app.config.sound_file import load_sound_preset

    preset = load_sound_preset(preset_name)
    for label, kw in (("orders + noise", {}),
                      ("+ limiter, shift, squeal", {"limiter": True, "shifting": True, "tire_slip": 1.2})):
        synth = EngineSynth(preset, 44100)
        synth.prepare(441)
        cost = np.empty(blocks)
        for k in range(blocks):
            rpm = 4000.0 + 9000.0 * (k % 500) / 500.0
            t = time.perf_counter()
            synth.render(441, rpm, 0.7, **kw)
            cost[k] = time.perf_counter() - t
        us = cost * 1e6
        print(f"render 10 ms block ({label:25s}): {_stats(us)}  = {np.median(us) / 100.0:.2f} % of real time")


def bench_device(preset_name: str, seconds: float) -> None:
    """Call ``EngineSound.update()`` every 2 ms for ``seconds`` [s]; print its cost, underruns and latency."""
    from dil_app.adapters.sound import EngineSound

    snd = EngineSound(preset_name, block_ms=10.0)
    print(snd.message)
    if not snd.available:
        return
    costs, waits = [], []
    queued_at = None
    t0 = due = time.perf_counter()
    while (now := time.perf_counter()) - t0 < seconds:
        rpm = 4000.0 + 9000.0 * (((now - t0) / 3.0) % 1.0)
        if queued_at is not None and not snd.block_waiting:
            waits.append(now - queued_at)  # the block queued last has started playing
            queued_at = None
        blocks = snd.blocks
        a = time.perf_counter()
        snd.update(rpm, 0.7, False, False, 0.0)
        b = time.perf_counter()
        costs.append(b - a)
        if snd.blocks != blocks:
            queued_at = b
        due += 0.002
        time.sleep(max(0.0, due - time.perf_counter()))
    us = np.array(costs) * 1e6
    rendering = us > 30.0
    print(f"update() every 2 ms for {seconds:.0f} s: {_stats(us)}; {100 * rendering.mean():.0f} % of calls "
          f"render a block (median {np.median(us[rendering]) if rendering.any() else 0:.0f} us), "
          f"the others median {np.median(us[~rendering]):.1f} us")
    print(f"blocks {snd.blocks}, underruns {snd.underruns}")
    w = np.array(waits) * 1e3
    print(f"latency: estimate {snd.latency_ms:.1f} ms (worst: wait for the next render + the block playing + "
          f"2 x {1e3 * 256 / snd.rate:.1f} ms SDL buffer); measured queue wait of a rendered block "
          f"median {np.median(w):.1f} ms, max {w.max():.1f} ms (+-2 ms polling)")
    snd.close()


def main(argv: list[str] | None = None) -> int:
    """Run the engine-sound benchmark (``python -m dil_app.adapters.sound_bench``); return the exit status."""
    ap = argparse.ArgumentParser(prog="python -m dil_app.adapters.sound_bench", description=__doc__.splitlines()[0])
    ap.add_argument("--preset", default="gsxr600")
    ap.add_argument("--seconds", type=float, default=5.0)
    ap.add_argument("--driver", default=None, help="SDL audio driver (default $SDL_AUDIODRIVER or disk)")
    args = ap.parse_args(argv)
    driver = args.driver or os.environ.get("SDL_AUDIODRIVER") or "disk"
    os.environ["SDL_AUDIODRIVER"] = driver
    if driver == "disk":
        os.environ.setdefault("SDL_DISKAUDIOFILE", os.devnull)
    bench_render(args.preset)
    bench_device(args.preset, args.seconds)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
