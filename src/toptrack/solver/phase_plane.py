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
from dataclasses import dataclass, field

import numpy as np

from ..limits.base import ProjectedLimits
from .curves import MAX, MIN, Curve, CurveEvent, _invert, acceleration_bounds, integrate_curve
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
    co = limits.evaluate(np.array([s]))
    bd = acceleration_bounds(co, np.array([0.0]))
    names = limits.names
    if bd.static_violation[0] > 0:
        k = int(bd.static_row[0])
        value = float(co.c[0, k])
        bound = float(co.hi[0, k] if value > co.hi[0, k] else co.lo[0, k])
        return (
            math.nan,
            (f"cannot be held at rest: {names[k]} needs {value:.6g}, limit {bound:.6g}"),
            names[k],
        )
    up, lo = float(bd.upper[0]), float(bd.lower[0])
    if up < lo:
        ru, rl = names[int(bd.upper_row[0])], names[int(bd.lower_row[0])]
        return (
            math.nan,
            (f"cannot be held at rest: {ru} allows s̈ ≤ {up:.6g} while {rl} needs s̈ ≥ {lo:.6g}"),
            ru,
        )
    if mode == MAX:
        if not math.isfinite(up):
            return math.nan, "the acceleration is not bounded by any limit", None
        return up, "", names[int(bd.upper_row[0])]
    if not math.isfinite(lo):
        return math.nan, "the deceleration is not bounded by any limit", None
    return lo, "", names[int(bd.lower_row[0])]


def _static_need(limits: ProjectedLimits, s: float, row: str | None, acc: float) -> str:
    """Explain a rest state that cannot move in the wanted direction."""
    co = limits.evaluate(np.array([s]))
    text = f"the path acceleration at rest is limited to {acc:.6g}"
    if row is not None:
        k = limits.names.index(row)
        need = float(co.c[0, k])
        bound = float(co.hi[0, k] if need > 0 else co.lo[0, k])
        text += (
            f" by {row}, which needs {need:.6g} just to hold the system at rest (limit {bound:.6g})"
        )
    return text


def solve_phase_plane(
    limits: ProjectedLimits,
    s_start: float,
    s_end: float,
    *,
    method: str = "verner98",
    rtol: float = 1e-10,
) -> PhasePlaneResult:
    """Minimum-time rest-to-rest motion along the path by the seed paper's algorithm."""
    if limits.m == 0:
        return PhasePlaneResult("infeasible", "no finite limit: the minimum time is zero")
    acc0, why0, lim0 = _rest_check(limits, s_start, MAX)
    if why0:
        return PhasePlaneResult("infeasible", f"at the start: {why0}", location=s_start, limit=lim0)
    if not acc0 > 0:
        return PhasePlaneResult(
            "infeasible",
            "cannot start: " + _static_need(limits, s_start, lim0, acc0),
            location=s_start,
            limit=lim0,
        )
    acc1, why1, lim1 = _rest_check(limits, s_end, MIN)
    if why1:
        return PhasePlaneResult("infeasible", f"at the end: {why1}", location=s_end, limit=lim1)
    if not acc1 < 0:
        return PhasePlaneResult(
            "infeasible",
            "cannot come to rest at the end: " + _static_need(limits, s_end, lim1, acc1),
            location=s_end,
            limit=lim1,
        )
    length = s_end - s_start
    speed = math.sqrt(max(abs(acc0), abs(acc1)) * length)
    atol = rtol * np.array([length, speed])

    backward = integrate_curve(
        limits, 0.0, [s_end, 0.0], MIN, -1, s_start, method=method, rtol=rtol, atol=atol
    )
    if backward.end in ("failed", "infeasible"):
        return PhasePlaneResult(
            "failed",
            f"backward integration: {backward.end_detail}",
            backward=backward,
            location=float(backward.end_y[0]),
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
    )
    result = PhasePlaneResult("failed", "", forward=forward, backward=backward)
    s_f = float(forward.end_y[0])
    if forward.end == "met":
        return _assemble(result)
    if forward.end == "stall":
        row = forward.pieces[-1].active if forward.pieces else None
        name = limits.names[row.row] if row else None
        result.status = "infeasible"
        result.message = (
            f"cannot get past s = {s_f:.10g}: even at maximum acceleration the "
            f"path velocity falls to zero (limited by {name})"
        )
        result.location, result.limit = s_f, name
        return result
    if forward.end == "mvc":
        lo_b = backward.s_range()[0]
        reach = (
            "the backward curve stops at the maximum velocity curve at s = "
            f"{float(backward.end_y[0]):.10g}"
            if backward.end == "mvc"
            else f"the backward curve covers s ≥ {lo_b:.10g}"
        )
        result.status = "not_met"
        result.message = (
            f"the forward curve reaches the maximum velocity curve at s = {s_f:.10g} "
            f"(t = {forward.end_t:.6g} s; {forward.end_detail}) before meeting the backward "
            f"curve; {reach}. The optimum then needs switch points on the maximum velocity "
            "curve, which the seed paper's algorithm does not cover"
        )
        result.location = s_f
        result.limit = limits.names[forward.end_row.row] if forward.end_row else None
        return result
    if forward.end == "path_end":
        result.status = "not_met"
        result.message = (
            f"the forward curve reaches the end of the path (ṡ = "
            f"{float(forward.end_y[1]):.6g}) without meeting the backward curve; "
            f"the backward curve ended by '{backward.end}' at s = "
            f"{float(backward.end_y[0]):.10g}"
        )
        result.location = s_f
        return result
    result.message = f"forward integration: {forward.end_detail or forward.end}"
    result.location = s_f
    return result


def _assemble(result: PhasePlaneResult) -> PhasePlaneResult:
    forward, backward = result.forward, result.backward
    assert forward is not None and backward is not None
    t_fwd = float(forward.end_t)
    s_m, sd_m = float(forward.end_y[0]), float(forward.end_y[1])
    # where the backward curve passes s_m (local backward time tb <= 0)
    steps_b = [(piece, st) for piece in backward.pieces for st in piece.steps]
    hit = None
    for k, (_, st) in enumerate(steps_b):
        lo, hi = sorted((float(st.y0[0]), float(st.y1[0])))
        if lo <= s_m <= hi:
            hit = k
            break
    if hit is None:
        result.status = "failed"
        result.message = "internal: the switch point is not on the backward curve"
        return result
    step_m = steps_b[hit][1]
    tb = float(_invert(step_m, np.array([s_m]))[0][0])
    t_bwd = -tb
    duration = t_fwd + t_bwd
    segments: list[Segment] = []
    for piece in forward.pieces:
        for st in piece.steps:
            segments.append(Segment(st, min(st.t0, st.t1), max(st.t0, st.t1), 0.0, piece.rhs, MAX))
    for k, (piece, st) in enumerate(steps_b):
        if k > hit:
            break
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
