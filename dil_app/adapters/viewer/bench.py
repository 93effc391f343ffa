"""Benchmark of Viewer.publish(): per-call wall time at a given frame rate, with 0..N browsers.

    .venv/bin/python -m dil_app.adapters.viewer.bench [--seconds 10] [--hz 60] [--browsers 1]

Browsers are headless Chromium (Debian's /usr/bin/chromium through Playwright, software WebGL);
without it the run measures the server side with no client. Prints mean, median, 99th
percentile and worst per-call wall times, how many calls took longer than 2 ms, and the CPU
time of the calling thread (wall time minus the time the thread waited for a core or for the
GIL, which viser's server thread holds while it serialises and sends the messages).
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np

CHROMIUM = "/usr/bin/chromium"
ARGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
        "--disable-component-update", "--disable-sync", "--no-first-run",
        "--use-gl=swiftshader", "--enable-unsafe-swiftshader"]


def _frames(car, course, n: int):
    from dil_app.vehicle import layout as L

    x0, y0, h0 = course.start_pose
    S = car.initial_state(10.0, 2, x0, y0, h0)
    U = car.inputs(n * 17)
    U[:, L.U_THROTTLE] = 0.3
    U[:, L.U_GEAR] = 2
    U[:, L.U_STEER] = 0.5 * np.sin(np.arange(len(U)) * 1e-3)
    return car.run(S, U, every=17)


def run(seconds: float = 10.0, hz: float = 60.0, browsers: int = 1, course_name: str = "autocross_2007") -> dict:
    """Publish ``seconds`` [s] of frames at ``hz`` [1/s] with ``browsers`` clients; return the figures."""
    from dil_app.adapters.viewer import Viewer
    from dil_app.config.course_file import load_course
    from dil_app.config.vehicle_file import load_vehicle
    from dil_app.runtime.live import LapClock, LiveFrame, LoopStats
    from dil_app.vehicle.pack import Car

    car = Car.from_vehicle(load_vehicle("fs_racecar"))
    course = load_course(course_name)
    rows = _frames(car, course, int(seconds * hz) + 1)
    v = Viewer(course, car, port=0, controllers=["open", "ytdc", "svc"],
               gains={"ytdc": {"gain": 5000.0}, "svc": {"gain": 2500.0}})
    pw = browser = None
    pages = []
    try:
        if browsers and Path(CHROMIUM).exists():
            from playwright.sync_api import sync_playwright

            pw = sync_playwright().start()
            browser = pw.chromium.launch(executable_path=CHROMIUM, args=ARGS)
            for _ in range(browsers):
                page = browser.new_context(viewport={"width": 960, "height": 560}).new_page()
                page.goto(v.url)
                pages.append(page)
            end = time.monotonic() + 30.0
            while v.clients < browsers and time.monotonic() < end:
                time.sleep(0.1)
        ecu = {"yaw_ref": 0.2, "slip_rate_est": 0.01}
        times, cpu = [], []
        period = 1.0 / hz
        due = time.perf_counter()
        for i, row in enumerate(rows):
            f = LiveFrame(t=i * period, out=row, driver="bench", controller="ytdc", ecu=ecu,
                          lap=LapClock(number=1, current_s=i * period), stats=LoopStats(viewer_fps=hz))
            a, c = time.perf_counter(), time.thread_time()
            v.publish(f)
            times.append(time.perf_counter() - a)
            cpu.append(time.thread_time() - c)
            due += period
            time.sleep(max(0.0, due - time.perf_counter()))
        clients = v.clients
    finally:
        if browser is not None:
            browser.close()
        if pw is not None:
            pw.stop()
        v.close()
    ms = np.array(times) * 1e3
    cms = np.array(cpu) * 1e3
    return {"cpu_mean_ms": float(cms.mean()), "cpu_p99_ms": float(np.percentile(cms, 99)),"calls": len(ms), "clients": clients, "hz": hz, "mean_ms": float(ms.mean()),
            "median_ms": float(np.median(ms)), "p99_ms": float(np.percentile(ms, 99)),
            "max_ms": float(ms.max()), "over_2ms": int((ms > 2.0).sum())}


def main(argv=None) -> int:
    """Run the viewer benchmark with no browser and with ``--browsers``; print the figures; return 0."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, default=10.0)
    ap.add_argument("--hz", type=float, default=60.0)
    ap.add_argument("--browsers", type=int, default=1)
    ap.add_argument("--course", default="autocross_2007")
    a = ap.parse_args(argv)
    for n in sorted({0, a.browsers}):
        r = run(a.seconds, a.hz, n, a.course)
        print(f"publish() at {r['hz']:.0f} Hz, {r['clients']} browser(s): {r['calls']} calls, "
              f"mean {r['mean_ms']:.3f} ms, median {r['median_ms']:.3f} ms, p99 {r['p99_ms']:.3f} ms, "
              f"max {r['max_ms']:.3f} ms, {r['over_2ms']} over 2 ms; CPU time of the calling thread "
              f"mean {r['cpu_mean_ms']:.3f} ms, p99 {r['cpu_p99_ms']:.3f} ms")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
