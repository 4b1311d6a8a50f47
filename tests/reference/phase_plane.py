"""Independent reference: rest-to-rest minimum time on explicitly given path rows.

Does not import toptrack.  The rows are closed-form functions ``s -> (a, b, c)`` with
``|a s̈ + b ṡ² + c| ≤ C``.  The forward (maximum s̈) and backward (minimum s̈) curves are
integrated in time with scipy's DOP853 (small maximum step, so the kinks of min/max are
resolved by the step-size control rather than by events), the backward curve first; the
forward integration stops where it meets the backward curve (a scipy event on
ṡ_backward(s) − ṡ, with ṡ_backward(s) found by inverting the backward curve's dense output
with Brent's method).  Valid when the two curves meet once below the maximum velocity curve.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

Row = Callable[[float], tuple[float, float, float]]


def accel_bounds(
    rows: Sequence[Row], limits: Sequence[float], s: float, sd: float
) -> tuple[float, float]:
    """(smallest, largest) admissible s̈ at (s, ṡ)."""
    lo, hi = -np.inf, np.inf
    for row, lim in zip(rows, limits, strict=True):
        a, b, c = row(s)
        rest = b * sd * sd + c
        u1, u2 = sorted(((-lim - rest) / a, (lim - rest) / a))
        lo, hi = max(lo, u1), min(hi, u2)
    return lo, hi


def min_time(
    rows: Sequence[Row],
    limits: Sequence[float],
    s0: float,
    s1: float,
    rtol: float = 1e-12,
    max_step: float = 2e-3,
) -> tuple[float, float, float]:
    """``(t1, t_switch, s_switch)`` of the rest-to-rest minimum-time motion."""

    def backward(_t: float, y: np.ndarray) -> list[float]:
        return [y[1], accel_bounds(rows, limits, y[0], y[1])[0]]

    def forward(_t: float, y: np.ndarray) -> list[float]:
        return [y[1], accel_bounds(rows, limits, y[0], y[1])[1]]

    def reach_start(_t: float, y: np.ndarray) -> float:
        return y[0] - s0

    reach_start.terminal = True  # type: ignore[attr-defined]
    back = solve_ivp(
        backward,
        (0.0, -1e4),
        [s1, 0.0],
        method="DOP853",
        rtol=rtol,
        atol=1e-14,
        max_step=max_step,
        dense_output=True,
        events=reach_start,
    )
    tb, sb = back.t, back.y[0]

    def backward_at(s: float) -> tuple[float, float]:
        i = int(np.clip(np.searchsorted(-sb, -s), 1, len(tb) - 1))
        t = brentq(lambda tt: back.sol(tt)[0] - s, tb[i - 1], tb[i], xtol=1e-15)
        return float(back.sol(t)[1]), float(t)

    def meet(_t: float, y: np.ndarray) -> float:
        if y[0] <= sb[-1] or y[0] >= s1:
            return 1.0
        return backward_at(y[0])[0] - y[1]

    meet.terminal = True  # type: ignore[attr-defined]
    meet.direction = -1  # type: ignore[attr-defined]
    fwd = solve_ivp(
        forward,
        (0.0, 1e4),
        [s0, 0.0],
        method="DOP853",
        rtol=rtol,
        atol=1e-14,
        max_step=max_step,
        events=meet,
    )
    t_switch = float(fwd.t_events[0][0])
    s_switch = float(fwd.y_events[0][0][0])
    return t_switch - backward_at(s_switch)[1], t_switch, s_switch
