"""The recorder of one command's run, opened before the run and closed with its coupling source.

``dil sim``, ``dil autopilot`` and ``dil maneuver``::

    folder = record_folder(args, "maneuver", car, name=maneuver.name)   # None with --no-record
    source, _ = coupling_source(args, car, folder)
    with RecordedRun(folder, lambda: maneuver_metadata(car, maneuver, source), source=source) as rec:
        result = run_maneuver(car, maneuver, source, recorder=rec)         # rec None: not recorded
    if rec is not None:                                                    # closed: the files are there
        print(f"recorded (MDF4) -> {rec.folder}/")

``dil drive`` orders its clean-up by hand (the lap in progress ends, then the recorder closes,
then ``stats.json``): it calls :meth:`RecordedRun.close` where the recorder must be closed.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from types import TracebackType
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from dil_app.record.recorder import Recorder


class RecordedRun:
    """A Recorder in a run folder (or none) and the coupling source, closed together.

    On leaving the ``with`` block, error or not, the coupling source is closed first (an ECU
    ends its CAN link and log), then the recorder: a lap cut short is kept, marked aborted,
    and with ``background`` the last lap's file is waited for. A write that failed during the
    run (the recorder's ``error``) is raised then, as one line.
    """

    def __init__(self, folder: Path | None, meta: Callable[[], dict], *, source: object = None,
                 background: bool = False) -> None:
        """Open the Recorder; the source is closed here if that fails.

        Args:
            folder: The run folder (created by the Recorder), None for no recording.
            meta: Builds the run's metadata; called only when recording.
            source: The run's coupling source, closed on leaving if it has ``close()``.
            background: Write the lap files in a background thread (long sessions).

        Raises:
            RecordingError: The folder cannot be created or written.
        """
        self.source = source
        self.recorder: Recorder | None = None
        self._closed = False
        if folder is None:
            return
        from dil_app.record.recorder import Recorder

        try:
            self.recorder = Recorder(folder, meta(), background=background)
        except BaseException:
            self._close_source()
            raise

    def _close_source(self) -> None:
        getattr(self.source, "close", lambda: None)()

    def close(self) -> None:
        """Close the coupling source, then the recorder; a second call does nothing.

        Raises:
            RecordingStopped: A write of the recording failed during the run (disk full, I/O
                error): what was durable is kept; the one line names the folder and the error.
        """
        if self._closed:
            return
        self._closed = True
        try:
            self._close_source()
        finally:
            if self.recorder is not None:
                self.recorder.close()
                if self.recorder.error is not None:
                    raise self.recorder.error

    def __enter__(self) -> Recorder | None:
        return self.recorder

    def __exit__(self, exc_type: type[BaseException] | None, exc: BaseException | None,
                 tb: TracebackType | None) -> None:
        self.close()
