"""Headless Chromium for the browser tests: Debian's binary (no browser download), its flags, the
marks every browser test module carries, and one browser per module through Playwright."""

from __future__ import annotations

import time
from contextlib import contextmanager
from pathlib import Path

import pytest

CHROMIUM = "/usr/bin/chromium"
ARGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
        "--disable-component-update", "--disable-sync", "--no-first-run"]
WEBGL_ARGS = [*ARGS, "--use-gl=swiftshader", "--enable-unsafe-swiftshader"]  # software WebGL, no GPU here

MARKS = [
    pytest.mark.browser,
    pytest.mark.skipif(not Path(CHROMIUM).exists(), reason=f"no Chromium at {CHROMIUM} (Debian package 'chromium')"),
]


@contextmanager
def browser(playwright, args=WEBGL_ARGS):
    """One headless Chromium (playwright's sync API allows one driver at a time: one per module)."""
    with playwright.sync_playwright() as p:
        b = p.chromium.launch(executable_path=CHROMIUM, args=args)
        try:
            yield b
        finally:
            b.close()


def wait_until(cond, timeout: float = 60.0, poll: float = 0.1) -> bool:
    """True once ``cond()`` is, False after ``timeout`` [s] (generous by default: software WebGL
    on a loaded 2-core machine)."""
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if cond():
            return True
        time.sleep(poll)
    return False
