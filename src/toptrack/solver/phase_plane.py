"""The seed paper's algorithm (§4) on projected limits.

1. Integrate *backward* in time from the final rest state ``(s_end, 0)`` at minimum path
   acceleration (negative times ``−t''``);
2. integrate *forward* from the initial rest state ``(s_start, 0)`` at maximum path
   acceleration until it meets the backward curve, eq. (20): ``s(t′) = s(−t″)``,
   ``ṡ(t′) = ṡ(−t″)``;
3. the minimum time is ``t₁ = t′ + t″`` and the optimal motion follows the forward curve on
   ``[0, t′]`` and the backward curve on ``[t′, t₁]``.

By Miele's argument (eqs. 17–19: the fundamental function ``ω = 1/ṡ² > 0``) the optimum is the
upper boundary of the admissible region, which is exactly this pair of curves when they meet.
If they do not meet (a curve reaches the maximum velocity curve first) the paper's algorithm
does not apply: the result says where and why.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from ..limits.base import ProjectedLimits
from .curves import (
    MAX,
    MIN,
    Curve,
    CurveEvent,
    _invert,
    acceleration_bounds,
    initial_active,
    integrate_curve,
    safe_evaluate,
)
from .time_law import Segment, TimeLaw

__all__ = ["PhasePlaneResult", "solve_phase_plane"]


@dataclass
class PhasePlaneResult:
    """Outcome of the phase-plane algorithm."""

    status: str
    """``optimal``, ``infeasible``, ``not_met`` (curves do not meet), ``failed``."""
    message: str
    forward: Curve | None = None
    backward: Curve | None = None
    time_law: TimeLaw | None = None
    t_forward: float = math.nan
    """``t′``: time on the forward curve up to the switch (s)."""
    t_backward: float = math.nan
    """``t″``: time on the backward curve from the switch (s)."""
    switch_s: float = math.nan
    switch_sd: float = math.nan
    location: float | None = None
    """Path parameter where an infeasibility or failure was found."""
    limit: str | None = None
    """Name of the binding limit row, when one is to blame."""
    backward_events: list[CurveEvent] = field(default_factory=list)


def _rest_check(limits: ProjectedLimits, s: float, mode: int) -> tuple[float, str, str | None]:
    """The extreme path acceleration at rest at ``s`` (``mode``), or why there is none.

    Returns ``(acceleration, reason, limit)``; ``reason`` is empty when the system can move
    in the wanted direction (acceleration > 0 for MAX, < 0 for MIN).
    """
    active, why = initial_active(limits, s, 0.0, mode)
    co = safe_evaluate(limits, np.array([s]))
    if active is None:
        bd = acceleration_bounds(co, np.array([0.0]))
        if bd.static_violation[0] > 0:
            k = int(bd.static_row[0])
            need = float(co.c[0, k])
            bound = float(co.hi[0, k] if need > co.hi[0, k] else co.lo[0, k])
            return (
                math.nan,
                (f"cannot be held at rest: {limits.names[k]} needs {need:.6g}, limit {bound:.6g}"),
                limits.names[k],
            )
        return math.nan, why, None
    name = limits.names[active.row]
    bound = float(co.hi[0, active.row] if active.side > 0 else co.lo[0, active.row])
    acc = float((bound - co.c[0, active.row]) / co.a[0, active.row])
    if mode * acc > 0:
        return acc, "", name
    need = float(co.c[0, active.row])
    return (
        acc,
        (
            f"the path acceleration at rest is limited to {acc:.6g} by {name}, which "
            f"needs {need:.6g} just to hold the system at rest (limit {bound:.6g})"
        ),
        name,
    )


def solve_phase_plane(
    limits: ProjectedLimits,
    s_start: float,
    s_end: float,
    *,
    method: str = "verner98",
    rtol: float = 1e-10,
    where: Callable[[float], str] | None = None,
) -> PhasePlaneResult:
    """Minimum-time rest-to-rest motion along the path by the seed paper's algorithm.

    ``where(s)`` formats a path parameter for messages (default ``"s = …"``).
    """
    at = where or (lambda s: f"s = {s:.10g}")
    if limits.m == 0:
        return PhasePlaneResult("infeasible", "no finite limit: the minimum time is zero")
    acc0, why0, lim0 = _rest_check(limits, s_start, MAX)
    if why0:
        prefix = "at the start: " if math.isnan(acc0) else "cannot start: "
        return PhasePlaneResult("infeasible", prefix + why0, location=s_start, limit=lim0)
    acc1, why1, lim1 = _rest_check(limits, s_end, MIN)
    if why1:
        prefix = "at the end: " if math.isnan(acc1) else "cannot come to rest at the end: "
        return PhasePlaneResult("infeasible", prefix + why1, location=s_end, limit=lim1)
    length = s_end - s_start
    speed = math.sqrt(max(abs(acc0), abs(acc1)) * length)
    atol = rtol * np.array([length, speed])
    first = 0.05 * length / speed  # a fraction of the motion's own time scale

    backward = integrate_curve(
        limits,
        0.0,
        [s_end, 0.0],
        MIN,
        -1,
        s_start,
        method=method,
        rtol=rtol,
        atol=atol,
        first_step=first,
    )
    s_b = float(backward.end_y[0])
    if backward.end in ("failed", "infeasible"):
        return PhasePlaneResult(
            "failed",
            f"backward integration: {backward.end_detail}",
            backward=backward,
            location=s_b,
        )
    if backward.end == "stall":
        # every state from which the end can still be reached at rest lies below the backward
        # curve, which falls to ṡ = 0 here: from before it, the end is always overshot
        row = backward.pieces[-1].active if backward.pieces else None
        name = limits.names[row.row] if row else None
        return PhasePlaneResult(
            "infeasible",
            f"cannot come to rest at the end: from before {at(s_b)}, even at maximum "
            f"deceleration the end is overshot (limited by {name})",
            backward=backward,
            location=s_b,
            limit=name,
        )
    forward = integrate_curve(
        limits,
        0.0,
        [s_start, 0.0],
        MAX,
        1,
        s_end,
        method=method,
        rtol=rtol,
        atol=atol,
        meet=backward,
        first_step=first,
    )
    result = PhasePlaneResult("failed", "", forward=forward, backward=backward)
    s_f = float(forward.end_y[0])
    result.location = s_f
    if forward.end == "met":
        gap = abs(float(backward.velocity_at(np.array([s_f]))[0]) - float(forward.end_y[1]))
        if gap <= 1e-6 * max(abs(float(forward.end_y[1])), speed * 1e-6):
            return _assemble(result)
        result.status = "not_met"
        result.message = (
            f"the forward curve passes above the start of the backward curve at "
            f"{at(s_f)} (the backward curve ended by '{backward.end}')"
        )
        return result
    if forward.end == "stall":
        row = forward.pieces[-1].active if forward.pieces else None
        name = limits.names[row.row] if row else None
        result.status = "infeasible"
        result.message = (
            f"cannot get past {at(s_f)}: even at maximum acceleration the path "
            f"velocity falls to zero (limited by {name})"
        )
        result.limit = name
        return result
    if forward.end == "mvc":
        reach = (
            f"the backward curve stops at the maximum velocity curve at {at(s_b)}"
            if backward.end == "mvc"
            else f"the backward curve reaches back to {at(backward.s_range()[0])}"
        )
        result.status = "not_met"
        result.message = (
            f"the forward curve reaches the maximum velocity curve at {at(s_f)} "
            f"(t = {forward.end_t:.6g} s; {forward.end_detail}) before meeting the backward "
            f"curve; {reach}. The optimum then needs switch points on the maximum velocity "
            "curve, which the seed paper's algorithm does not cover"
        )
        result.limit = limits.names[forward.end_row.row] if forward.end_row else None
        return result
    if forward.end == "path_end":
        result.status = "not_met"
        result.message = (
            f"the forward curve reaches the end of the path (ṡ = "
            f"{float(forward.end_y[1]):.6g}) without meeting the backward curve, "
            f"which ended by '{backward.end}' at {at(s_b)}"
        )
        return result
    result.message = f"forward integration: {forward.end_detail or forward.end}"
    return result


def _assemble(result: PhasePlaneResult) -> PhasePlaneResult:
    forward, backward = result.forward, result.backward
    assert forward is not None and backward is not None
    t_fwd = float(forward.end_t)
    s_m, sd_m = float(forward.end_y[0]), float(forward.end_y[1])
    # where the backward curve passes s_m (local backward time tb <= 0)
    sigma_m = s_m - backward.origin
    steps_b = [(piece, st) for piece in backward.pieces for st in piece.steps]
    hit = None
    for k, (_, st) in enumerate(steps_b):
        lo, hi = sorted((float(st.y0[0]), float(st.y1[0])))
        if lo <= sigma_m <= hi:
            hit = k
            break
    if hit is None:
        result.status = "failed"
        result.message = "internal: the switch point is not on the backward curve"
        return result
    tb = float(_invert(steps_b[hit][1], np.array([sigma_m]))[0][0])
    t_bwd = -tb
    duration = t_fwd + t_bwd
    segments: list[Segment] = []
    for piece in forward.pieces:
        for st in piece.steps:
            segments.append(Segment(st, min(st.t0, st.t1), max(st.t0, st.t1), 0.0, piece.rhs, MAX))
    for k, (piece, st) in enumerate(steps_b[: hit + 1]):
        lo = tb if k == hit else min(st.t0, st.t1)
        hi = max(st.t0, st.t1)
        if hi > lo:
            segments.append(Segment(st, lo, hi, duration, piece.rhs, MIN))
    segments = [sg for sg in segments if sg.t_end > sg.t_start]
    result.time_law = TimeLaw(segments)
    result.status = "optimal"
    result.t_forward = t_fwd
    result.t_backward = t_bwd
    result.switch_s = s_m
    result.switch_sd = sd_m
    result.backward_events = [ev for ev in backward.events if ev.t >= tb]
    result.message = "the forward and backward curves meet"
    return result
