"""Fixtures shared by the test modules: the shipped car and courses, built once per module
(module scope, as each module had them: a test that changes its car cannot leak into another)."""

from __future__ import annotations

import pytest

from dil_app.config.course_file import load_course
from dil_app.config.vehicle_file import load_vehicle
from dil_app.proc import RESET_ON_FORK, base_policy, is_realtime, native_threads
from dil_app.vehicle.pack import Car


@pytest.fixture(scope="module")
def car():
    """The shipped car, ``vehicles/fs_racecar.yaml`` (the thesis car, chapter 4)."""
    return Car.from_vehicle(load_vehicle("fs_racecar"))


@pytest.fixture(scope="module")
def autocross():
    """The 2007 FSAE autocross course (``tracks/autocross_2007``)."""
    return load_course("autocross_2007")


@pytest.fixture(scope="module")
def course(autocross):
    """The default course: the autocross."""
    return autocross


@pytest.fixture(scope="module")
def accel():
    """The 75 m acceleration course."""
    return load_course("acceleration")


def _scheduling() -> dict[int, tuple[int, int]]:
    """(policy, priority) of every thread of this process (Python's and native ones), by kernel thread id."""
    import os
    import threading

    tids = set(native_threads()) | {t.native_id for t in threading.enumerate() if t.native_id is not None}
    out = {}
    for tid in tids:
        try:
            out[tid] = (os.sched_getscheduler(tid), os.sched_getparam(tid).sched_priority)
        except OSError:  # the thread ended meanwhile
            pass
    return out


def _policy_name(policy: int) -> str:
    import os

    names = {getattr(os, n): n for n in ("SCHED_OTHER", "SCHED_FIFO", "SCHED_RR", "SCHED_BATCH", "SCHED_IDLE")
             if hasattr(os, n)}
    return names.get(base_policy(policy), str(policy)) + (" | SCHED_RESET_ON_FORK" if policy & RESET_ON_FORK else "")


@pytest.fixture(autouse=True)
def _scheduling_left_as_found(request):
    """Every test leaves the scheduling as it found it: a thread of the test process left at a
    real-time policy (with or without SCHED_RESET_ON_FORK, which ``sched_getscheduler`` reports
    in the policy) is given its old one back and fails the test that left it (a browser or a
    worker started later would inherit it, and at SCHED_FIFO a software-GL renderer starves the
    whole 2-core machine)."""
    import os

    if not hasattr(os, "sched_getscheduler"):
        yield
        return
    before = _scheduling()
    yield
    after = _scheduling()
    leaked = {tid: v for tid, v in after.items() if v != before.get(tid, (os.SCHED_OTHER, 0)) and is_realtime(v[0])}
    for tid in leaked:
        old = before.get(tid, (os.SCHED_OTHER, 0))
        try:
            os.sched_setscheduler(tid, old[0], os.sched_param(old[1]))
        except OSError:
            pass
    if leaked:
        import threading

        names = {t.native_id: t.name for t in threading.enumerate()}
        what = ", ".join(f"{names.get(tid, tid)} {_policy_name(v[0])} {v[1]}" for tid, v in leaked.items())
        pytest.fail(f"{request.node.nodeid} left threads at real-time scheduling: {what}", pytrace=False)


# ----------------------------------------------------------------------------- hard bounds
# A hang is a failure with a stack, never a stalled run: pytest-timeout (the `test` extra) ends
# any test after [tool.pytest.ini_options] timeout (pyproject.toml, with how it was chosen);
# a browser test gets a ceiling of its own, BROWSER_TIMEOUT, unless it sets one
# (@pytest.mark.timeout). Measured (`--durations`, full suite on this 2-core VM beside other
# work): the slowest browser test 143 s (two clients, software WebGL), 60-64 s on an idle
# machine; the first browser test of a run also starts Chromium and the viewer process, and
# from a cold numba cache it compiles the car's model.
BROWSER_TIMEOUT = 900  # [s] 6.3x the slowest browser test measured under load (143 s)


def pytest_collection_modifyitems(config, items):
    """Give every browser test the browser ceiling (pytest-timeout's marker; nothing without the plugin)."""
    if not config.pluginmanager.hasplugin("timeout"):
        return
    for item in items:
        if item.get_closest_marker("browser") is not None and item.get_closest_marker("timeout") is None:
            item.add_marker(pytest.mark.timeout(BROWSER_TIMEOUT))
