"""The dashboard's line for an external ECU (hardware in the loop): latency, watchdog trips, safe state."""

from __future__ import annotations

import numpy as np

from dil_app.adapters.viewer.dashboard import DashScale, dashboard_html
from dil_app.runtime.live import LiveFrame
from dil_app.vehicle import layout as L


def _frame(ecu):
    return LiveFrame(t=1.0, out=np.zeros(L.O_SIZE), driver="autopilot", controller="external ECU", ecu=ecu)


def test_an_external_ecu_shows_its_latency_and_trips_and_an_internal_one_does_not(car):
    scale = DashScale.from_car(car)
    ok = dashboard_html(_frame({"hil_latency_ms": 1.234, "hil_watchdog_trips": 0.0, "hil_lost": 0.0}), scale)
    assert "external ECU: latency 1.23 ms" in ok and "watchdog trips 0" in ok and "SAFE STATE" not in ok
    lost = dashboard_html(_frame({"hil_latency_ms": float("nan"), "hil_watchdog_trips": 7.0, "hil_lost": 1.0}), scale)
    assert "latency - " in lost and "watchdog trips 7" in lost and "SAFE STATE" in lost
    assert "external ECU:" not in dashboard_html(_frame({"cmd_shaped": 10.0}), scale)
