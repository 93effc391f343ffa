"""Recordings: every run to disk as ASAM MDF4, one file per lap, crash-safe; CSV export; replay.

A run folder (default ``runs/<kind>_<vehicle>_<course>_<UTC time>/``) holds:

* ``lap_NN.mf4``: one lap (:mod:`dil_app.record.recording` describes the channel groups and
  where the metadata sits), written to ``lap_NN.mf4.tmp`` and renamed when complete;
* ``lap_NN.partial``: the crash journal of the lap being driven (:mod:`dil_app.record.journal`);
  left behind only if the program died; ``dil recover DIR`` turns it into a lap file;
* ``session.json``: the run's metadata and one entry per lap (number, file, time, valid,
  finished, reason), rewritten atomically after each lap;
* ``can.blf``: the session's CAN traffic, when logged (:func:`dil_app.record.recorder.can_log_path`).

Writers: :class:`dil_app.record.recorder.Recorder` with :func:`~dil_app.record.recorder.run_metadata`.
Readers: :func:`dil_app.record.recording.read_lap`, ``read_laps``, ``export_csv``; replay in
:mod:`dil_app.runtime.replay`; commands ``dil replay | export | info | recover``.
"""
