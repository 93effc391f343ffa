"""Headless, unpaced runs of the model from a scripted input file (``dil sim``), and the
recording metadata of the headless scripted runs (``dil sim``, ``dil maneuver``)."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from dil_app.config.inputs_file import InputScript
from dil_app.errors import ConfigError, SimulationError
from dil_app.record.csv_writer import CsvWriter
from dil_app.track.maneuver import Maneuver
from dil_app.vehicle import layout as L
from dil_app.vehicle.coupling_source import CouplingSource
from dil_app.vehicle.pack import Car

BLOCK_S = 1.0  # [s] simulated time per compiled call; output is flushed after each


@dataclass(frozen=True)
class SimSummary:
    """What :func:`simulate_script` ran and wrote."""

    steps: int
    rows: int
    sim_time: float  # [s]
    out: str


def simulate_script(car: Car, script: InputScript, out: str | Path, script_file: str = "",
                    recorder=None, stop: Callable[[], bool] | None = None) -> SimSummary:
    """Run ``script`` on ``car`` and write the outputs at ``script.output_rate`` to ``out``.

    ``recorder``: a :class:`~dil_app.record.recorder.Recorder` (metadata from :func:`sim_metadata`)
    that receives every model step as lap 1; the model then runs at its full rate and the CSV
    takes every ``every``-th row (the same rows ``car.run(..., every)`` gives).

    ``stop`` is asked after each block (1 s simulated): when it says so, or when the recorder's
    write failed (its ``error``), the run ends there, its rows so far written and the recorded
    lap ended "interrupted". A run cut short by an exception is recorded as "aborted".
    """
    dt = car.dt
    every = max(1, int(round(1.0 / (script.output_rate * dt))))
    if abs(every * dt * script.output_rate - 1.0) > 1e-6:
        raise ConfigError(script_file, "output_rate", f"must divide the model rate {1 / dt:.0f} Hz")
    U = script.to_inputs(dt, int(car.P[L.P_NGEARS]), script_file)
    S = car.initial_state(speed=script.start.speed, gear=script.start.gear)
    block = max(every, int(round(BLOCK_S / dt)) // every * every)
    if recorder is not None:
        recorder.begin_lap(1, initial_state=S.copy())
    status = "aborted"  # until the run ends one way or another
    steps = 0
    try:
        with CsvWriter(out) as w:
            for start in range(0, len(U), block):
                if start and ((stop is not None and stop()) or getattr(recorder, "error", None) is not None):
                    status = "interrupted"
                    break
                Ub = U[start:start + block]
                try:
                    if recorder is None:
                        w.write(car.run(S, Ub, every))
                        steps += len(Ub)
                        continue
                    full = car.run(S, Ub, 1)
                except SimulationError as e:
                    status = f"diverged: {e}"
                    if recorder is not None:
                        recorder.add(e.outputs, Ub[:len(e.outputs)])
                        w.write(e.outputs[every - 1::every])
                    else:
                        w.write(e.outputs)
                    raise
                recorder.add(full, Ub)
                w.write(full[every - 1::every])
                steps += len(Ub)
            else:
                status = "completed"
            return SimSummary(steps=steps, rows=w.rows, sim_time=steps * dt, out=str(out))
    finally:
        if recorder is not None:
            ok = status == "completed"
            recorder.end_lap({"number": 1, "time": len(U) * dt, "penalty": 0.0, "valid": ok,
                              "finished": ok, "sectors": [], "cones": 0, "reason": status})


def sim_metadata(car: Car, script_file: str | Path) -> dict:
    """Run metadata of a ``dil sim`` recording (the Haldex command is in the input rows)."""
    from dil_app.record.recorder import file_info, run_metadata

    return run_metadata(car=car, coupling=None, driver=f"script: {script_file}", kind="sim",
                        extra={"inputs_file": file_info(script_file), "tick_first_rows": 0})


def maneuver_metadata(car: Car, maneuver: Maneuver, coupling: CouplingSource) -> dict:
    """Run metadata of a maneuver recording (``driver`` "maneuver: <name>", ``kind`` "maneuver").

    ``tick_first_rows`` 0: the coupling source is ticked before the first model step (with
    :func:`dil_app.runtime.replay.rest_row`), which a closed-loop replay repeats.
    """
    from dil_app.record.recorder import file_info, run_metadata

    return run_metadata(car=car, coupling=coupling, driver=f"maneuver: {maneuver.name}", kind="maneuver",
                        extra={"maneuver": maneuver.name, "direction": maneuver.direction,
                               "maneuver_file": file_info(getattr(maneuver, "path", None) or None),
                               "road_mu": maneuver.road_mu, "tick_first_rows": 0})
