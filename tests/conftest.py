"""Fixtures shared by the test modules: the shipped car and courses, built once per module
(module scope, as each module had them: a test that changes its car cannot leak into another)."""

from __future__ import annotations

import pytest

from dil_app.config.vehicle_file import load_vehicle
from dil_app.track.course import load_course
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
