"""The suite's hard bounds: a hang is a failure with every thread's stack, never a stalled run."""

from __future__ import annotations

import os
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def _ini() -> dict:
    try:
        import tomllib
    except ModuleNotFoundError:  # Python 3.10
        import tomli as tomllib
    return tomllib.loads((ROOT / "pyproject.toml").read_text())


def test_pytest_timeout_is_a_test_dependency_and_bounds_every_test(pytestconfig):
    cfg = _ini()
    assert any(d.startswith("pytest-timeout") for d in cfg["project"]["optional-dependencies"]["test"])
    opts = cfg["tool"]["pytest"]["ini_options"]
    assert opts["timeout_method"] == "thread" and 0 < float(opts["timeout"]) <= 900
    assert pytestconfig.pluginmanager.hasplugin("timeout"), "pytest-timeout is not installed: pip install -e '.[test]'"
    assert float(pytestconfig.getini("timeout")) == float(opts["timeout"])


class _Item:
    def __init__(self, *marks: str):
        self.marks = {m: getattr(pytest.mark, m).mark for m in marks}

    def get_closest_marker(self, name):
        return self.marks.get(name)

    def add_marker(self, mark):
        self.marks[mark.name] = mark.mark


def test_browser_tests_get_their_own_ceiling(pytestconfig):
    import conftest

    browser, plain, own = _Item("browser"), _Item("slow"), _Item("browser")
    own.marks["timeout"] = pytest.mark.timeout(42).mark
    conftest.pytest_collection_modifyitems(pytestconfig, [browser, plain, own])
    assert browser.get_closest_marker("timeout").args == (conftest.BROWSER_TIMEOUT,)
    assert plain.get_closest_marker("timeout") is None  # the ini's default applies
    assert own.get_closest_marker("timeout").args == (42,)  # a test's own bound is kept


HANG = textwrap.dedent("""
    import threading, time

    def stuck_in_a_helper():
        threading.Event().wait()

    def test_hangs():
        threading.Thread(target=stuck_in_a_helper, name="helper", daemon=True).start()
        time.sleep(600)
""")


def test_a_hung_test_fails_with_the_stacks_of_every_thread(tmp_path):
    (tmp_path / "test_hang.py").write_text(HANG)
    t0 = time.monotonic()
    r = subprocess.run([sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", "-c", str(ROOT / "pyproject.toml"),
                        "--rootdir", str(tmp_path), "-o", "timeout=2", str(tmp_path / "test_hang.py")],
                       cwd=tmp_path, capture_output=True, text=True, timeout=240, env={**os.environ, "PYTHONPATH": str(ROOT)})
    out = r.stdout + r.stderr
    assert r.returncode != 0, out
    assert time.monotonic() - t0 < 200  # ended by the bound, not by this test's own timeout
    assert "Timeout" in out, out[-3000:]
    assert "stuck_in_a_helper" in out and "test_hangs" in out, out[-3000:]  # the helper's stack as well as the test's
