"""Python's ``min`` and ``max`` of two floats, for compiled code that must match Python bit for bit.

``min(a, b)`` in Python is ``a`` unless ``b < a`` (and ``max`` unless ``b > a``): with equal
operands of different sign (-0.0, 0.0) or a NaN its choice is not the one a plain ``fmin`` /
``fmax`` makes. The compiled kernels that reproduce Python code (the autopilot's, the lap
timer's) take these instead.
"""

from __future__ import annotations

from numba import njit


@njit(cache=True)
def pymin(a, b):
    """Python's ``min(a, b)``."""
    return b if b < a else a  # noqa: FURB136 - Python's choice between equal operands, spelled out


@njit(cache=True)
def pymax(a, b):
    """Python's ``max(a, b)``; ``max(a, b, c)`` is ``pymax(pymax(a, b), c)``."""
    return b if b > a else a  # noqa: FURB136 - as pymin
