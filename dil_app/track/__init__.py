"""Course geometry, scripted maneuvers and lap timing (the files are read by :mod:`dil_app.config`)."""

from dil_app.track.course import Course, Segment
from dil_app.track.timing import LapRecord, LapTimer, TimingEvent

__all__ = ["Course", "LapRecord", "LapTimer", "Segment", "TimingEvent"]
