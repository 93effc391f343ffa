"""Blind comparison of controllers: stints in a seeded random order under neutral names.

The driver picks two or more controllers of the menu. Each is driven for one stint of
``stint_laps`` laps, in an order drawn from ``np.random.default_rng(seed)`` (the same seed,
the same order), under the names "A", "B", ... given in driving order, so neither the
order nor the name tells which is which. After each stint the driver rates it (1..5 for
stability, turn-in, predictability, overall: a :class:`~dil_app.runtime.live.Rate` from the
viewer's form, typed at the terminal, or set with the wheel's buttons, :class:`WheelRating`). After the last rating the names are revealed and
the results written beside each stint's lap times: ``blind.csv`` (one row per lap) and
``blind.json`` (stints, ratings, laps, the order and seed) in the run folder.

Pure: the loop feeds it laps and ratings; it says which controller to drive next.
"""

from __future__ import annotations

import csv
import json
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from dil_app.errors import DilError
from dil_app.runtime.live import Rate

CRITERIA = ("stability", "turn_in", "predictability", "overall")


@dataclass
class Stint:
    """One stint of a blind comparison: its neutral label, the hidden controller, its laps and rating."""

    label: str  # neutral name shown to the driver
    controller: str  # the menu name (hidden until the reveal)
    laps: list[dict] = field(default_factory=list)  # lap summaries (LapResult.summary())
    rating: Rate | None = None


def parse_rating(text: str) -> Rate:
    """A rating typed at the terminal: four whole numbers 1..5 (stability turn-in predictability overall)."""
    parts = text.replace(",", " ").split()
    try:
        vals = [int(p) for p in parts]
    except ValueError:
        raise DilError(f"rating: expected four whole numbers 1..5, got {text.strip()!r}") from None
    if len(vals) != 4 or not all(1 <= v <= 5 for v in vals):
        raise DilError(f"rating: expected four whole numbers 1..5 ({', '.join(CRITERIA)}), got {text.strip()!r}")
    return Rate(*vals)


class WheelRating:
    """A stint rated with the wheel's buttons, for a driver who cannot let go of the wheel.

    The criteria come one at a time, each starting at 3: shift up / shift down change it
    (1..5), the controller button takes the next; after the last, :meth:`press` returns the
    :class:`Rate`. :meth:`prompt` is the line the dashboard's message shows meanwhile.
    Pure: the app feeds it the wheel's actions.
    """

    START = 3

    def __init__(self, label: str):
        self.label = label
        self.values = [self.START] * len(CRITERIA)
        self.index = 0

    def press(self, action: str) -> Rate | None:
        """Apply one wheel action; return the :class:`Rate` after the last criterion, else None."""
        if action == "shift_up":
            self.values[self.index] = min(5, self.values[self.index] + 1)
        elif action == "shift_down":
            self.values[self.index] = max(1, self.values[self.index] - 1)
        elif action == "controller_next":
            if self.index == len(CRITERIA) - 1:
                return Rate(*self.values)
            self.index += 1
        return None

    def prompt(self) -> str:
        """Return the dashboard line showing the criteria, the current one in brackets."""
        parts = [f"[{n.replace('_', '-')} {v}]" if i == self.index else f"{n.replace('_', '-')} {v}"
                 for i, (n, v) in enumerate(zip(CRITERIA, self.values, strict=True))]
        last = self.index == len(CRITERIA) - 1
        return (f"rate stint {self.label} on the wheel: {'  '.join(parts)}  (shift up/down: change; "
                f"controller button: {'done' if last else 'next'})")


class BlindComparison:
    """The stints of one blind comparison; see the module doc."""

    def __init__(self, controllers: list[str], stint_laps: int = 3, seed: int = 0):
        if len(controllers) < 2:
            raise DilError("--blind: name at least two controllers, e.g. --blind ytdc,open")
        if len(set(controllers)) != len(controllers):
            raise DilError(f"--blind: a controller is named twice ({', '.join(controllers)})")
        if stint_laps < 1:
            raise DilError("--stint-laps: must be at least 1")
        self.controllers = list(controllers)
        self.stint_laps = int(stint_laps)
        self.seed = int(seed)
        order = np.random.default_rng(self.seed).permutation(len(controllers))
        self.stints = [Stint(label=chr(ord("A") + i), controller=self.controllers[j])
                       for i, j in enumerate(order)]
        self.index = 0
        self.awaiting = False  # a stint is done, its rating not in yet

    @property
    def labels(self) -> list[str]:
        """The stints' neutral labels in driving order."""
        return [s.label for s in self.stints]

    @property
    def current(self) -> Stint | None:
        """The stint being driven (None when all are done)."""
        return self.stints[self.index] if self.index < len(self.stints) else None

    @property
    def done(self) -> bool:
        """Whether every stint has been driven."""
        return self.index >= len(self.stints)

    def lap_done(self, summary: dict) -> bool:
        """Count a lap into the current stint; True when the stint is complete (ask for a rating)."""
        st = self.current
        if st is None or self.awaiting:
            return False
        st.laps.append(dict(summary))
        if len(st.laps) >= self.stint_laps:
            self.awaiting = True
        return self.awaiting

    def rate(self, rating: Rate) -> Stint | None:
        """The rating of the stint just driven; returns the next stint (None: all done)."""
        if not self.awaiting:
            return self.current
        for name in CRITERIA:
            v = getattr(rating, name)
            if not (isinstance(v, int) and 1 <= v <= 5):
                raise DilError(f"rating: {name} must be a whole number 1..5, got {v!r}")
        self.stints[self.index].rating = rating
        self.awaiting = False
        self.index += 1
        return self.current

    # ------------------------------------------------------------------ the reveal
    def reveal(self) -> str:
        """Which was which, with mean lap times and ratings (lines for the terminal/viewer)."""
        lines = ["blind comparison: the stints were"]
        for st in self.stints:
            lines.append(f"  {st.label} = {st.controller:16s} laps {_laps_text(st)}   "
                         f"rating {_rating_text(st.rating)}")
        return "\n".join(lines)

    def write(self, folder: str | Path) -> list[Path]:
        """``blind.csv`` (one row per lap, ratings beside) and ``blind.json`` in ``folder``."""
        folder = Path(folder)
        folder.mkdir(parents=True, exist_ok=True)
        pcsv, pjson = folder / "blind.csv", folder / "blind.json"
        with open(pcsv, "w", newline="") as f:
            w = csv.writer(f)
            w.writerow(["stint", "controller", "lap_in_stint", "lap", "time_s", "penalty_s", "total_s", "valid",
                        "finished", *CRITERIA])
            for st in self.stints:
                r = [getattr(st.rating, c) if st.rating else "" for c in CRITERIA]
                for i, lap in enumerate(st.laps, 1):
                    w.writerow([st.label, st.controller, i, lap.get("number", ""), _num(lap.get("time")),
                                _num(lap.get("penalty")), _num(lap.get("total")), lap.get("valid", ""),
                                lap.get("finished", ""), *r])
        doc = {"seed": self.seed, "stint_laps": self.stint_laps, "controllers": self.controllers,
               "order": [st.controller for st in self.stints],
               "stints": [{"label": st.label, "controller": st.controller,
                           "rating": {c: getattr(st.rating, c) for c in CRITERIA} if st.rating else None,
                           "laps": [_clean(lap) for lap in st.laps],
                           "mean_total_s": _mean_total(st)} for st in self.stints]}
        pjson.write_text(json.dumps(doc, indent=2) + "\n")
        return [pcsv, pjson]


def _num(v) -> str:
    return "" if v is None or (isinstance(v, float) and math.isnan(v)) else f"{v:.3f}"


def _clean(lap: dict) -> dict:
    return {k: (None if isinstance(v, float) and math.isnan(v) else v) for k, v in lap.items()}


def _mean_total(st: Stint) -> float | None:
    t = [lap["total"] for lap in st.laps if lap.get("finished") and not math.isnan(lap.get("total", math.nan))]
    return float(np.mean(t)) if t else None


def _laps_text(st: Stint) -> str:
    return " ".join(f"{lap['total']:.2f}" if lap.get("finished") else "DNF" for lap in st.laps) or "-"


def _rating_text(r: Rate | None) -> str:
    if r is None:
        return "none"
    return (f"stability {r.stability}, turn-in {r.turn_in}, predictability {r.predictability}, "
            f"overall {r.overall}")
