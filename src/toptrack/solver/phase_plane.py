"""The phase-plane algorithm: the seed paper's method, completed.

The seed paper (§4) integrates forward from the initial state at maximum and backward from the
final state at minimum path acceleration and switches where the two curves meet.  In general
the forward curve may first reach the maximum velocity curve (MVC) or the velocity-limit curve;
then the optimum touches the boundary of the admissible region at *switch points*
(:mod:`.switch_points`), and leaves each of them backward at minimum and forward at maximum
acceleration.  By Miele's argument (eqs. 17–19, ``ω = 1/ṡ² > 0``) the optimum is the *upper
boundary of the admissible region*: every extremal curve started at the initial or final
state or at a point of the MVC bounds it from above (comparison principle), and their lower
envelope is itself admissible.  So toptrack integrates

* the backward curve from the final state and from every candidate switch point,
* the forward curve from the initial state and from every candidate switch point (each
  stopping where it crosses a backward curve: beyond, the backward curve is lower),

except from a candidate that lies above a curve already integrated (the lowest candidates
first): the curves from it stay above that curve and are not on the optimum.  It assembles
the optimal profile as the lower envelope of all of them.  A forward curve and a backward
curve cross at most once (``d(F² − B²)/ds = 2(s̈_max − s̈_min) ≥ 0``), which makes
the assembly exact: each crossing is refined by Brent's method.  A part of the path no curve
covers means a switch point was missed: the sampling is refined there, and if that fails the
result says so (``status: failed``) rather than returning a wrong motion.
"""

from __future__ import annotations

import dataclasses
import itertools
import math
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from ..integrate.scalar import brentq
from ..limits.base import ProjectedLimits
from .curves import (
    MAX,
    MIN,
    Active,
    Curve,
    CurveSet,
    bridge_curve,
    initial_active,
    integrate_curve,
    safe_evaluate,
)
from .rows import acceleration_bounds
from .singular_arc import SeriesArc, series_arc
from .switch_points import (
    Deferred,
    SwitchPoint,
    boundary_profile,
    coincide,
    cusp_blocked,
    find_cusps,
    find_switch_points,
    rank,
    rest_proved,
    rest_suspects,
    sampling,
)
from .time_law import Segment, TimeLaw

__all__ = ["Arc", "PhasePlaneResult", "solve_phase_plane"]

FloatArray = NDArray[np.float64]
_EPS = float(np.finfo(float).eps)


@dataclass(frozen=True)
class Arc:
    """A stretch ``[s_lo, s_hi]`` of the optimal profile that follows one curve."""

    curve: Curve
    s_lo: float
    s_hi: float
    t_lo: float
    """Local time of the curve at ``s_lo``."""
    t_hi: float
    offset: float
    """Global time = local time + offset (to round-off of the local clock)."""
    start: float = 0.0
    """Global time at ``s_lo`` (exact: the sum of the preceding arcs' durations)."""


@dataclass
class PhasePlaneResult:
    """Outcome of the phase-plane algorithm."""

    status: str
    """``optimal``, ``infeasible``, ``failed``."""
    message: str
    curves: list[Curve] = field(default_factory=list)
    arcs: list[Arc] = field(default_factory=list)
    time_law: TimeLaw | None = None
    switch_points: list[SwitchPoint] = field(default_factory=list)
    location: float | None = None
    """Path parameter where an infeasibility or failure was found."""
    limit: str | None = None
    """Name of the binding limit row, when one is to blame."""
    events: list[tuple[float, float, str, str]] = field(default_factory=list)
    """``(t, s, kind, detail)`` along the optimal motion."""

    @property
    def t_forward(self) -> float:
        """Time of the first switch (the seed paper's ``t′``)."""
        switches = [ev[0] for ev in self.events if ev[2] == "switch"]
        return switches[0] if switches else math.nan

    @property
    def t_backward(self) -> float:
        """Time from the first switch to the end (the seed paper's ``t″``)."""
        if self.time_law is None:
            return math.nan
        return self.time_law.duration - self.t_forward

    @property
    def switch_s(self) -> float:
        switches = [ev[1] for ev in self.events if ev[2] == "switch"]
        return switches[0] if switches else math.nan

    @property
    def forward(self) -> Curve | None:
        return self.arcs[0].curve if self.arcs else None

    @property
    def backward(self) -> Curve | None:
        return self.arcs[-1].curve if self.arcs else None


def _rest_check(limits: ProjectedLimits, s: float, mode: int) -> tuple[float, str, str | None]:
    """The extreme path acceleration at rest at ``s`` (``mode``), or why there is none."""
    active, why = initial_active(limits, s, 0.0, mode, mode)
    co = limits.evaluate(np.array([s]))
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
            f"needs {need:.6g} just to hold the system at rest (limit {bound:.6g}; that is "
            "gravity, plus any Coulomb friction to break away)"
        ),
        name,
    )


def _boundary_name(limits: ProjectedLimits, s: float) -> str:
    prof = boundary_profile(limits, np.array([s]))
    if prof.vlc[0] <= prof.mvc_acc[0] and prof.vrow[0] >= 0:
        return f"the {limits.vnames[int(prof.vrow[0])]} limit"
    j, k = (int(x) for x in prof.pair[0])
    if j < 0:
        return "no limit"
    return limits.names[j] if j == k else f"{limits.names[j]} and {limits.names[k]}"


def solve_phase_plane(
    limits: ProjectedLimits,
    s_start: float,
    s_end: float,
    *,
    sd_start: float = 0.0,
    sd_end: float = 0.0,
    method: str = "verner98",
    rtol: float = 1e-10,
    where: Callable[[float], str] | None = None,
) -> PhasePlaneResult:
    """Minimum-time motion along the path from ``(s_start, ṡ_start)`` to ``(s_end, ṡ_end)``.

    ``where(s)`` formats a path parameter for messages (default ``"s = …"``).
    """
    at = where or (lambda s: f"s = {s:.10g}")
    if limits.m == 0:
        return PhasePlaneResult(
            "infeasible",
            "no limit bounds the path acceleration: the "
            "minimum time would need infinite accelerations",
        )
    length = s_end - s_start
    ends = boundary_profile(limits, np.array([s_start, s_end]))
    accs = []
    for label, s, sd, mode in (("start", s_start, sd_start, MAX), ("end", s_end, sd_end, MIN)):
        cap = float(ends.value[0 if label == "start" else 1])
        if sd > cap * (1 + 1e3 * max(rtol, _EPS)):
            name = _boundary_name(limits, s)
            return PhasePlaneResult(
                "infeasible",
                f"{label}_velocity {sd:.10g} exceeds the largest admissible path velocity at "
                f"the {label}, {cap:.10g} (limited by {name})",
                location=s,
                limit=name,
            )
        if sd == 0.0:
            acc, why, lim = _rest_check(limits, s, mode)
            if why:
                prefix = (
                    f"at the {label}: "
                    if math.isnan(acc)
                    else (
                        "cannot start: " if label == "start" else "cannot come to rest at the end: "
                    )
                )
                return PhasePlaneResult("infeasible", prefix + why, location=s, limit=lim)
            accs.append(abs(acc))
    # scales for the error control: the path length and a characteristic path velocity
    speed = max([sd_start, sd_end] + [math.sqrt(a * length) for a in accs] + [0.0])
    if not speed > 0:
        finite = ends.value[np.isfinite(ends.value)]
        speed = float(np.max(finite)) if finite.size else 1.0
    atol = rtol * np.array([length, speed])
    first = 0.05 * length / speed

    # cusps (q′ = 0 in every joint: the joints rest, ṡ may jump); a cusp no path velocity
    # can pass (every row's b ṡ² + d ṡ + c outside its bounds for every ṡ) is impassable
    cusps = find_cusps(limits, s_start, s_end)
    for x in cusps:
        blocked = cusp_blocked(limits, x)
        if blocked is not None:
            return PhasePlaneResult(
                "infeasible",
                f"the path reverses in joint space (q′ = 0) at {at(x)}, and no path velocity "
                f"lets {blocked} pass there (it is out of its bounds whatever the motion)",
                location=x,
                limit=blocked,
            )

    # the MVC reaching zero makes the path impassable (a cusp itself is judged above: there
    # the joints rest and ṡ may take any admissible value, 0 excluded or not)
    def off_cusps(x: FloatArray) -> FloatArray:
        if not cusps:
            return x
        near = np.zeros(x.shape, dtype=bool)
        for c in cusps:
            near |= np.abs(x - c) <= 1e-9 * length
        return x[~near]

    grid = off_cusps(sampling(limits, s_start, s_end))
    prof = boundary_profile(limits, grid)
    stops = [_mvc_zero(limits, grid, prof.value, at)]
    # and on the denser sampling of the MVC's zeros, where rest may not be admissible (the
    # MVC computed only there and just before: a smooth bump of a row that just crosses its
    # bound makes a zone as narrow as it likes, which the curves' steps pass over)
    if not rest_proved(limits, s_start, s_end):  # (else no point of it is suspect)
        dense = off_cusps(sampling(limits, s_start, s_end, dense=True))
        if dense.size > grid.size:
            stops.append(_suspected_zero(limits, dense, at))
    zeros = [x for x in stops if x is not None]
    if zeros:  # (the first along the path)
        return min(zeros, key=lambda x: x.location or 0.0)

    delta = 1e-6 * length  # half-width of the bridge through a singular point
    # a point above an extremal curve by more than the curves' error is not on the optimum
    # (comparison principle; ``_above``): their error is ~rtol, allowed 100×, at least 1e-6
    margin = max(1e-6, 1e2 * rtol)
    reach = 64 * _EPS * length
    # the sides of cusps where q″ vanishes too (PCHIP beside a clipped slope): there the
    # motion comes to rest a small gap before (after) the cusp — see _REST_NOISE
    rests = _rest_sides(limits, cusps, s_start, s_end)
    gaps = {key: gap for key, (gap, _) in rests.items()}
    rest_sides = sorted(rests)

    def edge(x: float, side: int) -> float:
        """How far from the cusp ``x`` its own treatment begins on ``side``."""
        return gaps.get((x, side), delta)

    def curve(y0: list[float], mode: int, label: str, meet: CurveSet | None = None) -> Curve:
        direction = 1 if mode == MAX else -1
        limit = s_end if direction > 0 else s_start
        # a curve ends where a cusp's bridge begins: beyond it the rows' inertia vanishes and
        # an extremal curve only runs off to ṡ → ∞ (the cusp's own halves cover the bridge)
        # (or, from inside a rest's gap, where its own bridge begins)
        if direction > 0:
            ahead = [x - edge(x, -1) for x in cusps if x - edge(x, -1) > y0[0]]
            ahead += [x - delta for x in cusps if x - edge(x, -1) <= y0[0] < x - delta]
            limit = min([limit, *ahead])
        else:
            ahead = [x + edge(x, 1) for x in cusps if x + edge(x, 1) < y0[0]]
            ahead += [x + delta for x in cusps if x + delta < y0[0] <= x + edge(x, 1)]
            limit = max([limit, *ahead])
        return integrate_curve(
            limits,
            0.0,
            y0,
            mode,
            direction,
            limit,
            meet=meet,
            label=label,
            method=method,
            rtol=rtol,
            atol=atol,
            first_step=first,
            breakpoints=limits_bps,
        )

    arcs: dict[tuple[float, int, int], SeriesArc | None] = {}
    # (every singular point found so far: an arc stays half-way clear of those known when it
    # is made; one found in a later attempt inside it is harmless — every row but the arc's
    # is strictly inside its bounds along it, arc_check)
    singular_s: list[float] = []

    def arc_of(p: SwitchPoint) -> SeriesArc | None:
        """The analytic arc through a singular point (:mod:`.singular_arc`), or ``None``."""
        key = (p.s, p.side, p.row)
        if key not in arcs:
            arcs[key] = None
            if p.kind == "singular" and p.side == 0:
                halves = [s_start, s_end, *cusps, *(x for x in singular_s if x != p.s)]
                left = min([0.5 * (p.s - y) for y in halves if y < p.s], default=math.inf)
                right = min([0.5 * (y - p.s) for y in halves if y > p.s], default=math.inf)
                left = min([left, *(p.s - y for y in limits_bps if y < p.s)])
                right = min([right, *(y - p.s for y in limits_bps if y > p.s)])
                arcs[key] = series_arc(limits, p, rtol, left, right)
        return arcs[key]

    def start_states(p: SwitchPoint) -> tuple[list[float], list[float]]:
        """Where the backward and forward curves of a switch point start."""
        if p.kind not in ("singular", "cusp"):
            return [p.s, p.sd], [p.s, p.sd]
        arc = arc_of(p)
        if arc is not None:
            return [arc.s_start, float(arc.node[1, 0])], [arc.s_end, float(arc.node[1, -1])]
        x, xp = p.sd * p.sd, 2 * p.sdd
        if p.kind == "singular" and p.side < 0:  # on a knot: singular on the left only
            return [p.s - delta, math.sqrt(max(x - xp * delta, 0.0))], [p.s, p.sd]
        if p.kind == "singular" and p.side > 0:
            return [p.s, p.sd], [p.s + delta, math.sqrt(max(x + xp * delta, 0.0))]
        return (
            [p.s - delta, math.sqrt(max(x - xp * delta, 0.0))],
            [p.s + delta, math.sqrt(max(x + xp * delta, 0.0))],
        )

    # cusps split the envelope; integration steps never straddle them
    if cusps:
        limits_bps = np.unique(np.concatenate([limits.breakpoints, np.asarray(cusps)]))
    else:
        limits_bps = limits.breakpoints
    backward = [curve([s_end, sd_end], MIN, "final state")]
    bridges: list[Curve] = []
    points: list[SwitchPoint] = []
    extra: np.ndarray | None = None
    result = PhasePlaneResult("failed", "")
    early: list[Curve] = []  # forward curves of singular points and cusps (kept)
    later: list[Curve] = []  # forward curves of the other switch points (kept)
    starts: list[Curve] = []  # the initial state's forward curves, one per attempt (kept)
    series: list[Curve] = []  # the analytic arcs through singular points (extremal curves)
    for _attempt in range(3):  # refine the switch-point search where the envelope has a gap
        # (the first search leaves the other kinds of candidates unlocated: most are far above
        # the curves of the singular points, and only those that are not are located; the
        # refinements locate every one, as a candidate skipped wrongly would leave a gap)
        deferred: list[Deferred] | None = [] if _attempt == 0 else None
        if extra is not None:  # (the gap's own sampling: the MVC may vanish inside it)
            stop = _suspected_zero(limits, off_cusps(extra), at)
            if stop is not None:
                return stop
        found = find_switch_points(
            limits, s_start, s_end, extra=extra, cusps=cusps, known=prof, deferred=deferred
        )
        singular_s += [p.s for p in found if p.kind == "singular" and p.s not in singular_s]
        new = [
            p
            for p in found
            if all(abs(p.s - q.s) > 16 * _EPS * length or p.side != q.side for q in points)
        ]
        # singular points and cusps first (their curves are needed unless dominated)
        structural = [
            p
            for p in new
            if p.kind == "singular" or (p.kind == "cusp" and (p.s, p.side) not in rest_sides)
        ]
        # candidates inside a rest's gap are not on the motion (it rests there)

        def resting(p: SwitchPoint) -> bool:
            return p.kind not in ("singular", "cusp") and any(
                0 < (p.s - x) * side < gaps[(x, side)] for x, side in rest_sides
            )

        new = [p for p in new if not resting(p)]
        if _attempt == 0:  # the flat sides of cusps: from and to rest beside them
            for (x, side), (gap, w) in rests.items():
                if side < 0:
                    backward.append(curve([x - gap, 0.0], MIN, "cusp (arriving, from rest)"))
                    bridges.append(bridge_curve(limits, x - gap, 0.0, x, w, "cusp (rest)"))
                else:
                    bridges.append(bridge_curve(limits, x, w, x + gap, 0.0, "cusp (rest)"))
        # every extremal curve bounds the optimum from above (comparison principle): a
        # point strictly above one of them is not on the optimum, and its curves are
        # superfluous — the backward curve of a point above a backward curve stays above it
        # (one ODE), and above a forward one too (its slope, s̈ at its minimum, is the
        # smaller where they would meet), where that curve exists; the forward curve
        # likewise.  Singular points: their backward curves from right to left, each point
        # against the backward curves so far (every one from its right: a point above one
        # is superfluous), then their forward curves (and bridges) from left to right
        # against every curve so far, the analytic arcs through the points included (they
        # are the points' extremal curves; cusps are always kept: ṡ may jump there).
        # (With the points taken lowest first and the other candidates' curves below after
        # them all, as until 2026-12-22, the 220-problem review sweep took 13 % more steps,
        # for the same events.)
        structural.sort(key=lambda p: (p.kind != "cusp", -p.s))
        first_pass = []
        for p in structural:
            if p.kind == "singular" and _above(p, backward, margin, reach):
                continue
            first_pass.append(p)
            if p.side <= 0 or p.kind == "singular":
                backward.append(curve(start_states(p)[0], MIN, f"{p.kind} switch point"))
        so_far = CurveSet(backward)  # (one packing of the backward curves for all of these)
        structural = []
        for p in sorted(first_pass, key=lambda p: (p.kind != "cusp", p.s)):
            if p.kind == "singular" and _above(p, backward + early + series, margin, reach):
                continue
            structural.append(p)
            (sa, va), (sb, vb) = start_states(p)
            arc = arc_of(p)
            if arc is not None:
                bridges.append(arc.curve(limits, "singular point"))
                series.append(bridges[-1])
            elif p.kind == "singular" and va > 0 and vb > 0 and sb > sa:
                bridges.append(bridge_curve(limits, sa, va, sb, vb, "singular point"))
            elif p.kind == "cusp" and p.side < 0 and va > 0:
                bridges.append(bridge_curve(limits, sa, va, p.s, p.sd, "cusp (arriving)"))
            elif p.kind == "cusp" and p.side > 0 and vb > 0:
                bridges.append(bridge_curve(limits, p.s, p.sd, sb, vb, "cusp (leaving)"))
            if p.side >= 0 or p.kind == "singular":
                early.append(curve([sb, vb], MAX, f"{p.kind} switch point", so_far))
        if _attempt == 0:
            early += [
                curve([x + gaps[(x, side)], 0.0], MAX, "cusp (leaving, to rest)", so_far)
                for x, side in rest_sides
                if side > 0
            ]
        # then the initial state's forward curve, and the other candidates (round-off kinks
        # where the MVC is practically infinite, say) from left to right, as Bobrow's sweep:
        # each against every curve so far, its backward curve ending where it meets a
        # forward one (to its left that forward curve is below it: its slope is the larger
        # where they meet), its forward curve where it meets a backward one (the backward
        # curves of the points to its right, taken later, meet it instead, or those points
        # are above it)
        kept = list(structural)
        # (a refinement's own one added: the curves that stopped on the earlier ones keep
        # them, where the new one may stop earlier, at a new point's backward curve)
        starts.append(curve([s_start, sd_start], MAX, "initial state", CurveSet(backward)))
        forward = list(starts)
        bound: CurveSet | None = None  # (the curves so far, packed once until one is added)
        ahead: CurveSet | None = None  # (the forward ones)
        # (a deferred candidate is located only where the curves so far do not lie below the
        # MVC's values beside it by 1 %; one skipped wrongly leaves a gap, which the
        # refinement fills)
        others: list[SwitchPoint | Deferred] = [
            p for p in new if p.kind not in ("singular", "cusp")
        ]
        others += deferred or []
        made: list[SwitchPoint] = []  # (the deferred candidates located)
        beside: dict[int, float] = {}  # (the curves' largest ṡ at a deferred one's a and b)
        order = sorted(others, key=lambda x: (x.a, 0) if isinstance(x, Deferred) else _position(x))
        for n, item in enumerate(order):
            if bound is None:
                bound = CurveSet(
                    [c for c in backward + early + forward + later + series if c.steps()]
                )
                rest = [x for x in order[n:] if isinstance(x, Deferred)]
                if rest:  # (all those still to come in one call)
                    both = bound.velocity_at(np.array([y for x in rest for y in (x.a, x.b)]))
                    beside = dict(
                        zip(map(id, rest), np.max(both.reshape(-1, 2), axis=1), strict=True)
                    )
            if isinstance(item, Deferred):
                top = float(beside[id(item)])
                if np.isfinite(item.low) and item.low > 1.01 * top * (1 + margin):
                    continue  # (NaN where no curve reaches: not skipped)
                located = item.locate()
                if (
                    located is None
                    or resting(located)
                    or any(
                        coincide(located, q, length) and rank(q) <= rank(located)
                        for q in found + made
                    )
                ):
                    continue
                p = located
                made.append(p)
            else:
                p = item
            upper = float(bound.velocity_at(p.s)[0])
            if p.sd > upper * (1 + margin):
                continue
            kept.append(p)
            if ahead is None:
                ahead = CurveSet([c for c in early + forward + later if c.steps()])
            backward.append(curve(start_states(p)[0], MIN, f"{p.kind} switch point", ahead))
            if p.side >= 0:
                meet = CurveSet(backward)
                later.append(curve(start_states(p)[1], MAX, f"{p.kind} switch point", meet))
                ahead = None
            bound = None
        points = sorted(points + kept, key=_position)
        forward += later + early
        # a curve whose integration fails (its right-hand side blows up next to a singular
        # point, say) still bounds the optimum where it exists: only a gap in the envelope
        # makes it matter, and then its reason is reported
        curves = [c for c in backward + forward + bridges if c.steps()]
        result, hole = _assemble(
            limits,
            curves,
            s_start,
            s_end,
            sd_start,
            sd_end,
            rtol,
            at,
            cusps,
            [x + side * gap for (x, side), gap in gaps.items()],
        )
        result.switch_points = points
        if hole is None:
            if rest_sides and result.status == "optimal":
                places = ", ".join(
                    f"{gaps[(x, side)] / length:.2g} of the path "
                    f"{'before' if side < 0 else 'after'} {at(x)}"
                    for x, side in rest_sides
                )
                result.message += (
                    f"; the motion comes to rest {places}, a joint-space reversal where q″ "
                    "vanishes as well (the minimum time is approximated there: 8e-6 … 5e-5 "
                    "relative on the cases measured against a fine-grid reference)"
                )
            return result
        extra = np.linspace(hole[0], hole[1], 401)
    result.status = "failed"
    return result


def _mvc_zero(
    limits: ProjectedLimits, grid: FloatArray, value: FloatArray, at: Callable[[float], str]
) -> PhasePlaneResult | None:
    """The infeasible result where the MVC ``value`` sampled at ``grid`` (increasing, no cusp
    on it) is not positive — at its first such point, located by bisection from the sample
    before — or ``None``."""
    zero = np.nonzero(~(value > 0))[0]
    if not zero.size:
        return None
    k = int(zero[0])
    s_z = float(grid[k])
    if k > 0:  # the first point where it vanishes, by bisection
        lo, hi = float(grid[k - 1]), s_z
        for _ in range(100):
            mid = 0.5 * (lo + hi)
            if mid in (lo, hi):
                break
            if boundary_profile(limits, np.array([mid])).value[0] > 0:
                lo = mid
            else:
                hi = mid
        s_z = hi
    name = _boundary_name(limits, s_z)
    return PhasePlaneResult(
        "infeasible",
        f"the maximum velocity curve reaches zero at {at(s_z)}: no admissible "
        f"motion passes there (limited by {name})",
        location=s_z,
        limit=name,
    )


def _suspected_zero(
    limits: ProjectedLimits, points: FloatArray, at: Callable[[float], str]
) -> PhasePlaneResult | None:
    """:func:`_mvc_zero` on ``points`` (increasing, no cusp on them; none at all within
    round-off of a cusp's gap), the MVC computed only where rest may not be admissible
    (:func:`rest_suspects`) and at the point before each of those."""
    if not points.size:
        return None
    suspect = np.nonzero(rest_suspects(limits, points))[0]
    if not suspect.size:
        return None
    near = points[np.unique(np.concatenate([suspect, np.maximum(suspect - 1, 0)]))]
    return _mvc_zero(limits, near, boundary_profile(limits, near).value, at)


def _position(p: SwitchPoint) -> tuple[float, int]:
    """The order of switch points along the path (on a knot: its left side first)."""
    return p.s, p.side


def _above(p: SwitchPoint, curves: list[Curve], margin: float = 1e-6, reach: float = 0.0) -> bool:
    """Whether the switch point ``p`` lies above (by more than ``margin`` relative: the
    curves' own error) one of ``curves`` that reaches its ``s`` (within ``reach``, of ``s``'s
    units): then it is not on the optimum.  (Each curve whose span holds ``s`` is located
    there alone: packing them all for the envelope's one call costs more, for the one or
    two that reach a point.)"""
    for c in curves:
        if not any(piece.steps for piece in c.pieces):
            continue
        lo, hi = c.s_range()
        if lo - reach <= p.s <= hi + reach:
            upper = c.point(p.s)[1]
            if p.sd > upper * (1 + margin):
                return True
    return False


_REST_NOISE = 1e-9
"""Where the path's tangent vanishes to second order on one side of a cusp (q′ ∝ ε², q″ ∝ ε
at a distance ε: PCHIP beside a knot whose slope the monotonicity limiter clipped to three
times the secant), the optimal arrival is ṡ² ≈ K/ε — unbounded, the joints decelerating to
rest at the cusp at a limit — and the rows' inertia a ∝ ε² carries the round-off of the
path's q′ (a cancellation of O(1) terms), which the force a·s̈ there amplifies like ε⁻².
toptrack lets the motion come to rest a gap ε₀ before the cusp (after it: start from rest)
and bridges the rest with a slow constant-acceleration arc; the joints move by ~ε₀³ there.
The time lost against the optimum grows like ε₀^(3/2), the force's round-off at the rest
like ε₀⁻², so ε₀ is the smallest gap (:func:`_rest_gap`) at which ``ε·max|q′| / |q′(ε₀)|``,
an estimate of the relative round-off of a there, is below this (the dense check allows
1e-9 of a bound; the violations measured at 1e-4 were 0.075–0.6 of that estimate).  Against
the fine-grid reference on three 2-DOF PCHIP cases (tests/test_fine_grid_crosscheck.py and
the review sweep's seeds 24 and 79) the rest costs 7.7e-6 (ε₀ = 2e-4), 1.4e-5 (2.8e-4) and
5.1e-5 (2.3e-3) of the minimum time; the dense check's largest force violation is then
1.6e-10, 3.8e-10 and 2e-12 of the bound."""


def _rest_sides(
    limits: ProjectedLimits, cusps: list[float], s_start: float, s_end: float
) -> dict[tuple[float, int], tuple[float, float]]:
    """The flat sides of the cusps (:func:`_flat_side`) where the motion rests: ``(cusp,
    side) → (gap, ṡ at the cusp of the bridge across it)``, within half the distance to the
    next cusp, breakpoint (a knot, where q″ jumps) or end; a side without a feasible bridge
    keeps the cusp's own treatment.  The bridge takes 3/4 of the force it may (ṡ halved)."""
    marks = [s_start, s_end, *cusps, *limits.breakpoints]
    out: dict[tuple[float, int], tuple[float, float]] = {}
    for x in cusps:
        for side in (-1, 1):
            room = 0.5 * min(abs(y - x) for y in marks if (y - x) * side > 0)
            if not _flat_side(limits, x, side, room):
                continue
            gap = _rest_gap(limits, x, side, room)
            w = 0.5 * _rest_bridge(limits, x + side * gap, x)
            if w > 0:
                out[(x, side)] = (gap, w)
    return out


def _rest_gap(limits: ProjectedLimits, x: float, side: int, room: float) -> float:
    """The gap before (``side`` −1) or after (+1) the cusp ``x`` where the motion rests: the
    smallest of ``1e-4 · 2^(k/2)`` of the path (k = 0 … 12, at most ``room``) where the
    round-off estimate of :data:`_REST_NOISE` holds (the largest where none does)."""
    path = limits.path
    length = float(path.s_end - path.s_start)
    ladder = np.minimum(1e-4 * length * 2.0 ** (np.arange(13) / 2.0), room)
    scale = float(np.max(np.abs(path.evaluate(np.linspace(path.s_start, path.s_end, 257))[1])))
    dq = np.max(np.abs(path.evaluate(x + side * ladder)[1]), axis=1)
    with np.errstate(divide="ignore"):
        ok = np.nonzero(_EPS * scale / dq <= _REST_NOISE)[0]
    return float(ladder[ok[0]] if ok.size else ladder[-1])


def _flat_side(limits: ProjectedLimits, x: float, side: int, room: float) -> bool:
    """Whether ``q″`` vanishes with ``q′`` on ``side`` of the cusp ``x``: it changes by more
    than its own size within 1e-4 of the path (at most ``room``; where it is ∝ ε — elsewhere
    it is nearly constant there)."""
    length = float(limits.path.s_end - limits.path.s_start)
    reach = min(1e-4 * length, room)
    at = np.array([float(np.nextafter(x, side * np.inf)), x + side * reach])
    ddq = limits.path.evaluate(at)[2]
    return bool(np.max(np.abs(ddq[0])) < np.max(np.abs(ddq[1] - ddq[0])))


def _rest_bridge(limits: ProjectedLimits, s_rest: float, s_cusp: float) -> float:
    """The largest ``ṡ`` at the cusp ``s_cusp`` of a constant-acceleration arc from (or to)
    rest at ``s_rest`` whose rows all stay within their bounds (at 33 points; the cusp's
    own side at its end), or 0 if none."""
    u = np.linspace(0.0, 1.0, 33)
    at = s_rest + u * (s_cusp - s_rest)
    at[-1] = float(np.nextafter(s_cusp, s_rest))
    co = safe_evaluate(limits, at)
    width = abs(s_cusp - s_rest)
    sign = 1.0 if s_cusp > s_rest else -1.0  # (toward the cusp, or away from it, forward)

    def fits(w: float) -> bool:
        x = w * w * u[:, None]
        val = co.a * (sign * w * w / (2 * width)) + co.b * x + co.d * np.sqrt(x) + co.c
        return bool(np.all((val <= co.hi) & (val >= co.lo)))

    if not fits(0.0):
        return 0.0
    hi = 1.0
    while fits(hi) and hi < 1e150:
        hi *= 2.0
    lo = 0.0 if not fits(hi / 2) else hi / 2
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        if fits(mid):
            lo = mid
        else:
            hi = mid
    return lo


def _envelope(
    curves: list[Curve], s_start: float, s_end: float, tol: float
) -> tuple[list[tuple[int, float, float]], tuple[float, float] | None]:
    """Lower envelope of the curves on ``[s_start, s_end]`` as ``(curve, s_lo, s_hi)`` pieces,
    or the first gap ``(s_a, s_b)`` no curve covers."""
    spans = [c.s_range() for c in curves]
    # curves end at located events: coverage is judged to round-off of the parameter
    slack = 64 * _EPS * max(abs(s_start), abs(s_end), tol)
    points = [s_start, s_end]
    for c, (lo, hi) in zip(curves, spans, strict=True):
        if hi > lo:
            points += [c.origin + float(st.y0[0]) for st in c.steps()] + [lo, hi]
    raw = np.unique(np.clip(np.asarray(points), s_start, s_end))
    keep = [float(raw[0])]
    for x in raw[1:]:
        if x - keep[-1] > slack:
            keep.append(float(x))
    keep[-1] = float(s_end)
    pts = np.asarray(keep)

    def velocity(idx: int, x: float) -> float:
        """``ṡ`` of curve ``idx`` at ``x``, taken on its span (it covers it to round-off)."""
        lo, hi = spans[idx]
        return curves[idx].point(min(max(x, lo), hi))[1]

    # the lowest covering curve at each interval's midpoint wins it (the first one on ties)
    for _round in range(8):
        a_pts, b_pts = pts[:-1], pts[1:]
        mids = 0.5 * (a_pts + b_pts)
        table = np.full((len(curves), mids.size), np.inf)
        for i, (c, (lo, hi)) in enumerate(zip(curves, spans, strict=True)):
            cover = (lo - slack <= a_pts) & (b_pts <= hi + slack) & (hi > lo)
            if np.any(cover):
                v = c.velocity_at(mids[cover])
                table[i, cover] = np.where(np.isfinite(v), v, np.inf)
        gaps = np.nonzero(np.all(np.isinf(table), axis=0))[0]
        if gaps.size:
            k = int(gaps[0])
            return [], (float(a_pts[k]), float(b_pts[k]))
        best: list[int] = [int(i) for i in np.argmin(table, axis=0)]
        # The intervals are the curves' steps, and one step may hold a crossing: a third
        # curve lower than the winner at an end of its interval.  That shows where the
        # winner changes from one interval to the next without the two meeting (the pieces
        # below would jump there): only there are the ends looked at, and such an interval
        # is split at the crossing.  (Where the two meet, a third curve dipping below them
        # around the meeting point is not looked for; the forward curves stop at the first
        # backward one they meet, so that takes a curve integrated after the meeting.
        # Looking at every interval's ends found it, at 2-5x the envelope's cost.)
        splits: list[float] = []
        for i in range(len(best) - 1):
            if best[i] == best[i + 1]:
                continue
            x = float(pts[i + 1])
            va, vb = velocity(best[i], x), velocity(best[i + 1], x)
            if not abs(va - vb) > 1e-9 * max(abs(va), abs(vb)):
                continue  # (they meet there)
            (la, ha), (lb, hb) = spans[best[i]], spans[best[i + 1]]
            x0, x1 = max(float(mids[i]), la, lb), min(float(mids[i + 1]), ha, hb)
            pair = _Gap(curves[best[i]], curves[best[i + 1]])
            if x0 < x1 and pair(x0) < 0 < pair(x1):
                continue  # (they cross nearby: found below, on the same condition)
            for j, own, v_own in ((i, best[i], va), (i + 1, best[i + 1], vb)):
                for other in np.nonzero(np.isfinite(table[:, j]))[0]:
                    if other == own or not v_own > velocity(int(other), x):
                        continue
                    x0, x1 = sorted((float(mids[j]), x))
                    x0 = max(x0, spans[own][0], spans[other][0])
                    x1 = min(x1, spans[own][1], spans[other][1])
                    gap = _Gap(curves[own], curves[other])
                    if x0 < x1 and gap(x0) * gap(x1) < 0:
                        y = float(
                            brentq(gap, x0, x1, xtol=4 * _EPS * max(abs(x0), tol), rtol=4 * _EPS)
                        )
                        if np.min(np.abs(pts - y)) > slack and all(
                            abs(y - z) > slack for z in splits
                        ):
                            splits.append(y)
        if not splits or _round == 7:
            break
        pts = np.unique(np.concatenate([pts, splits]))
    pieces: list[tuple[int, float, float]] = []
    start = float(pts[0])
    for i in range(len(best)):
        if i + 1 < len(best) and best[i + 1] == best[i]:
            continue
        end = float(pts[i + 1])
        if i + 1 < len(best):
            ca, cb = curves[best[i]], curves[best[i + 1]]
            m0, m1 = 0.5 * (pts[i] + pts[i + 1]), 0.5 * (pts[i + 1] + pts[i + 2])
            la, ha = spans[best[i]]
            lb, hb = spans[best[i + 1]]
            # where both cover: a crossing, also when one of them ends inside (a curve that
            # stopped at another one may have passed below a third, integrated after it)
            x0, x1 = max(m0, la, lb), min(m1, ha, hb)
            if x0 < x1:
                diff = _Gap(ca, cb)
                if diff(x0) < 0 < diff(x1):
                    end = float(
                        brentq(diff, x0, x1, xtol=4 * _EPS * max(abs(x0), tol), rtol=4 * _EPS)
                    )
        pieces.append((best[i], start, end))
        start = end
    return pieces, None


class _Gap:
    """``ṡ`` of one curve less that of another at a path parameter."""

    def __init__(self, a: Curve, b: Curve):
        self.a, self.b = a, b

    def __call__(self, x: float) -> float:
        return self.a.point(x)[1] - self.b.point(x)[1]


def _assemble(
    limits: ProjectedLimits,
    curves: list[Curve],
    s_start: float,
    s_end: float,
    sd_start: float,
    sd_end: float,
    rtol: float,
    at: Callable[[float], str],
    cusps: list[float] | None = None,
    rests: list[float] | None = None,
) -> tuple[PhasePlaneResult, tuple[float, float] | None]:
    """The optimal profile from the curves, or a failure; with the gap no curve covers.
    At ``cusps`` (q′ = 0) the profile may jump; at ``rests`` (beside flat sides of cusps) it
    may reach rest."""
    length = s_end - s_start
    pieces, gap = _envelope(curves, s_start, s_end, length)
    if gap is not None:
        ended = [
            c
            for c in curves
            if abs(c.s_range()[1] - gap[0]) <= 1e-9 * length
            or abs(c.s_range()[0] - gap[1]) <= 1e-9 * length
        ]
        reasons = "; ".join(f"{c.label}: {c.end_detail}" for c in ended if c.end_detail)
        return (
            PhasePlaneResult(
                "failed",
                f"no extremal curve covers {at(gap[0])} … {at(gap[1])} (no switch point found "
                f"there){' — ' + reasons if reasons else ''}",
                curves=curves,
                location=gap[0],
            ),
            gap,
        )
    # every state the checks and the arcs need, located per curve in one call
    on = _Located(curves)
    for (idx, lo, hi), nxt in zip(pieces, [*pieces[1:], None], strict=True):
        c = curves[idx]
        on.need(idx, lo, hi, _clip_to(c, lo, length), _clip_to(c, hi, length))
        if nxt is not None:
            on.need(nxt[0], _clip_to(curves[nxt[0]], hi, length))
    on.need(pieces[0][0], s_start)
    on.need(pieces[-1][0], s_end)
    ends = [on.velocity(idx, x) for idx, lo, hi in pieces for x in (lo, hi)]
    finite = [abs(v) for v in ends if math.isfinite(v)]
    speed_scale = max(max(finite, default=1.0), 1e-300)
    tol = 1e-6 * speed_scale
    # boundary states
    first, last = pieces[0], pieces[-1]
    v0 = on.velocity(first[0], s_start)
    v1 = on.velocity(last[0], s_end)
    for label, want, got, s, idx in (
        ("start", sd_start, v0, s_start, first[0]),
        ("end", sd_end, v1, s_end, last[0]),
    ):
        if want > got + 1e3 * max(rtol, _EPS) * max(want, speed_scale):
            c = curves[idx]
            name = _binding_label(limits, c, s)
            verb = (
                "from which the end can still be reached"
                if label == "start"
                else "that can be reached from the start"
            )
            return PhasePlaneResult(
                "infeasible",
                f"{label}_velocity {want:.10g} is too high: the largest {verb} is {got:.10g} "
                f"(limited by {name})",
                curves=curves,
                location=s,
                limit=name,
            ), None
    # continuity between pieces; a stall inside means the path cannot be passed
    for (ia, _, sa), (ib, _, _) in itertools.pairwise(pieces):
        va = on.velocity(ia, _clip_to(curves[ia], sa, length))
        vb = on.velocity(ib, _clip_to(curves[ib], sa, length))
        jump_ok = any(abs(sa - x) <= 1e-9 * length for x in cusps or [])
        rest_ok = any(abs(sa - x) <= 1e-9 * length for x in rests or [])
        if not (jump_ok or abs(va - vb) <= tol) or not (rest_ok or (va > tol and vb > tol)):
            stalled = [c for c in (curves[ia], curves[ib]) if c.end == "stall"]
            c = stalled[0] if stalled else curves[ia]
            s_x = float(c.end_y[0])
            stall_name = _active_name(limits, c)
            if c.direction > 0:
                msg = (
                    f"cannot get past {at(s_x)}: even at maximum acceleration the path "
                    f"velocity falls to zero (limited by {stall_name})"
                )
            else:
                msg = (
                    f"cannot come to rest at the end: from before {at(s_x)}, even at maximum "
                    f"deceleration the end is overshot (limited by {stall_name})"
                )
            if not stalled:
                msg = f"the profile is discontinuous at {at(sa)} ({va:.6g} vs {vb:.6g})"
                offset = max(abs(s_start), abs(s_end)) / length
                if offset * _EPS > 1e-10:
                    msg += (
                        f"; the progress variable is offset by {offset:.3g} path lengths, so s "
                        f"carries only about {offset * _EPS:.1g} relative precision: "
                        "shift s (or the knots) closer to zero"
                    )
                return PhasePlaneResult("failed", msg, curves=curves, location=sa), None
            return PhasePlaneResult(
                "infeasible", msg, curves=curves, location=s_x, limit=stall_name
            ), None
    arcs: list[Arc] = []
    clock = 0.0
    for idx, lo, hi in pieces:
        c = curves[idx]
        # a crossing located within round-off beyond the curve's own end is its end
        t_lo = on.time(idx, _clip_to(c, lo, length))
        t_hi = on.time(idx, _clip_to(c, hi, length))
        arcs.append(Arc(c, lo, hi, t_lo, t_hi, clock - t_lo, clock))
        clock += t_hi - t_lo
    segments: list[Segment] = []
    for arc in arcs:
        for piece in arc.curve.pieces:
            for st in piece.steps:
                lo_t = max(min(st.t0, st.t1), arc.t_lo)
                hi_t = min(max(st.t0, st.t1), arc.t_hi)
                # skip overlaps of round-off length (a piece boundary met by arc.t_lo)
                if hi_t - lo_t > 16 * _EPS * max(abs(lo_t), abs(hi_t), clock):
                    start = arc.start + (lo_t - arc.t_lo)
                    segments.append(Segment(st, lo_t, hi_t, start, piece.rhs, arc.curve.mode))
    bad = [sg for sg in segments if not (math.isfinite(sg.t_start) and math.isfinite(sg.t_end))]
    if bad or not segments:
        where = f" from {at(float(bad[0].rhs.origin + bad[0].step.y0[0]))} on" if bad else ""
        return PhasePlaneResult(
            "failed",
            f"the assembled time law is not finite{where} (an extremal curve's clock "
            "could not be located)",
            curves=curves,
            arcs=arcs,
            location=float(bad[0].rhs.origin + bad[0].step.y0[0]) if bad else None,
        ), None
    result = PhasePlaneResult(
        "optimal",
        "the extremal curves form a continuous profile",
        curves=curves,
        arcs=arcs,
        time_law=TimeLaw(segments),
    )
    result.events = _events(limits, arcs)
    return result, None


class _Located:
    """Times and velocities of curves at the path parameters asked for, located with one
    :meth:`Curve.locate` call per curve where its inversion is compiled (point by point, so
    each value is the one a call for that point alone gives); else one call per point.  (The
    values are looked up by the parameter's value: a NaN is never found and is located
    alone; 0.0 and −0.0 share an entry, which locates the same either way.)"""

    def __init__(self, curves: list[Curve]):
        self.curves = curves
        self.wanted: dict[int, list[float]] = {}
        self.found: dict[int, dict[float, tuple[float, float]]] = {}

    def need(self, idx: int, *s: float) -> None:
        self.wanted.setdefault(idx, []).extend(s)

    def _at(self, idx: int, s: float) -> tuple[float, float]:
        if idx in self.wanted:
            xs = self.wanted.pop(idx)
            c = self.curves[idx]
            if c.compiled_locate():
                t, v, _ = c.locate(np.array(xs))
                self.found[idx] = dict(
                    zip(xs, zip(t.tolist(), v.tolist(), strict=True), strict=True)
                )
        hit = self.found.get(idx, {}).get(s)
        if hit is not None:
            return hit
        return self.curves[idx].point(s)

    def time(self, idx: int, s: float) -> float:
        return self._at(idx, s)[0]

    def velocity(self, idx: int, s: float) -> float:
        return self._at(idx, s)[1]


def _clip_to(curve: Curve, s: float, length: float) -> float:
    """``s`` moved onto the curve's range when it lies within round-off (1e-9 of the path's
    length) beyond one of its ends (a crossing located just outside where a curve starts)."""
    c_lo, c_hi = curve.s_range()
    if c_lo - 1e-9 * length <= s < c_lo:
        return c_lo
    if c_hi < s <= c_hi + 1e-9 * length:
        return c_hi
    return s


def _active_at(curve: Curve, t: float, inside: float | None = None) -> Active:
    """The active row of ``curve`` at its time ``t``; with ``inside``, of the piece that goes
    on from ``t`` toward ``inside`` (at a change of the active row, the one on that side:
    an arc of the envelope that begins or ends there has that piece)."""
    for piece in curve.pieces:
        for st in piece.steps:
            lo, hi = min(st.t0, st.t1), max(st.t0, st.t1)
            if not lo <= t <= hi:
                continue
            if inside is None or inside == t or (hi > t if inside > t else lo < t):
                return piece.active
    if inside is not None:
        return _active_at(curve, t)
    return curve.pieces[-1].active if curve.pieces else Active(-1, 0)


def _active_name(limits: ProjectedLimits, curve: Curve) -> str | None:
    if not curve.pieces:
        return None
    active = curve.pieces[-1].active
    return limits.vnames[active.row] if active.order == 1 else limits.names[active.row]


def _binding_label(limits: ProjectedLimits, curve: Curve, s: float) -> str:
    t = curve.point(s)[0]
    active = _active_at(curve, t)
    if active.row < 0:
        return "the limits"
    return active.label(limits)


@dataclass(frozen=True)
class _Stretch:
    """A stretch of the envelope as its events see it: an arc, or one half of a series arc
    through a singular point (:mod:`.singular_arc`), which holds its row at the bound from
    the minimum of ``s̈`` before the point, from the maximum after it."""

    curve: Curve
    mode: int
    first: Active
    last: Active
    s_hi: float
    t_lo: float
    t_hi: float
    offset: float


def _stretches(arcs: list[Arc]) -> list[_Stretch]:
    out: list[_Stretch] = []
    for arc in arcs:
        c = arc.curve
        if c.through is None:
            first, last = _active_at(c, arc.t_lo, arc.t_hi), _active_at(c, arc.t_hi, arc.t_lo)
            out.append(_Stretch(c, c.mode, first, last, arc.s_hi, arc.t_lo, arc.t_hi, arc.offset))
            continue
        t_point, s_point, row = c.through
        if arc.s_lo < s_point:
            t_hi = min(arc.t_hi, t_point)
            s_hi = min(arc.s_hi, s_point)
            out.append(_Stretch(c, MIN, row, row, s_hi, arc.t_lo, t_hi, arc.offset))
        if arc.s_hi > s_point:
            t_lo = max(arc.t_lo, t_point)
            out.append(_Stretch(c, MAX, row, row, arc.s_hi, t_lo, arc.t_hi, arc.offset))
    return out


def _events(limits: ProjectedLimits, arcs: list[Arc]) -> list[tuple[float, float, str, str]]:
    out: list[tuple[float, float, str, str]] = []
    for arc in arcs:
        for ev in arc.curve.events:
            if arc.t_lo < ev.t < arc.t_hi:
                first, second = (
                    (ev.before, ev.after) if arc.curve.direction > 0 else (ev.after, ev.before)
                )
                out.append(
                    (
                        ev.t + arc.offset,
                        ev.s,
                        "saturation",
                        f"{first.label(limits)} → {second.label(limits)}",
                    )
                )
    modes = {MAX: "maximum", MIN: "minimum"}
    zero_inertia = "progress acceleration through a zero-inertia point"
    parts = _stretches(arcs)
    for k, (left, right) in enumerate(itertools.pairwise(parts)):
        a, b = left.last, right.first
        t = left.t_hi + left.offset
        if left.curve is right.curve:  # the two halves of a series arc: at its point
            out.append(
                (
                    t,
                    left.s_hi,
                    "switch",
                    f"minimum → maximum {zero_inertia} ({a.label(limits)} → {b.label(limits)})",
                )
            )
            continue
        if b.order == 0 and right.curve.label.startswith("cusp"):
            if a.order == 0:  # from the arriving half to the leaving half: one event
                continue
            nxt = [x for x in parts[k + 2 :] if x.first.order != 0]
            after = nxt[0].first if nxt else b
            arriving = right.curve.label.endswith("(arriving)")
            out.append(
                (
                    t + (right.t_hi - right.t_lo) if arriving else t,
                    right.s_hi if arriving else left.s_hi,
                    "cusp",
                    "the path reverses in joint space (q′ = 0): the joints come to rest and "
                    f"the path velocity may jump ({a.label(limits)} → {after.label(limits)})",
                )
            )
            continue
        if b.order == 0:  # entering the bridge through a singular point: one event for both
            after = parts[k + 2].first if k + 2 < len(parts) else b
            out.append(
                (
                    t,
                    left.s_hi,
                    "switch",
                    f"{modes[left.mode]} → maximum {zero_inertia} "
                    f"({a.label(limits)} → {after.label(limits)})",
                )
            )
            continue
        if a.order == 0:
            continue
        if a == b:
            continue  # another curve, the same saturated limit: nothing changes
        if a.order == 1 or b.order == 1 or left.mode == right.mode:
            kind, detail = "saturation", f"{a.label(limits)} → {b.label(limits)}"
        else:
            kind = "switch"
            detail = (
                f"{modes[left.mode]} → {modes[right.mode]} progress "
                f"acceleration ({a.label(limits)} → {b.label(limits)})"
            )
        out.append((t, left.s_hi, kind, detail))
    out.sort(key=lambda e: e[0])
    if not arcs:
        return out
    extent = max(max(abs(a.s_lo), abs(a.s_hi)) for a in arcs)
    return _net_saturations(out, 64 * _EPS * extent)


def _net_saturations(
    events: list[tuple[float, float, str, str]], slack: float
) -> list[tuple[float, float, str, str]]:
    """``events`` with each run of saturations at one point (consecutive, ``s`` within
    ``slack``) that go back and forth between limits as its net change, from the one limit
    it leaves to the one it reaches: curves that change their active limit at the same point,
    located on each to round-off, with the envelope passing from one to another there
    (``v1 → a4 upper``, ``a4 upper → v1``, ``v1 → a4 upper`` at one s; with three curves
    the times of their changes may also come out of order: ``v4 → a2 upper`` twice, then
    ``a2 upper → v4``).  Each group of the run's changes connected through the limits they
    share is netted, at its first change, when its changes, in some order, chain into one
    sequence of limits (an Euler path of the graph whose edges they are: connected, every
    limit entered as often as left but the first, left once more, and the last) that
    repeats a limit and ends elsewhere than it began.  A group without a repeated limit
    (``a1 upper → v1 limit``, ``v1 limit → a2 lower``: the limit touched at one point), that
    ends where it began (``a1 upper → v1 limit → a1 upper``) or whose changes do not chain
    is kept as it is, and so are changes of other limits at the same point."""

    def transition(ev: tuple[float, float, str, str]) -> list[str] | None:
        parts = ev[3].split(" → ")
        return parts if ev[2] == "saturation" and len(parts) == 2 else None

    runs: list[list[tuple[float, float, str, str]]] = []
    for ev in events:
        run = runs[-1] if runs else None
        if (
            run is not None
            and abs(ev[1] - run[-1][1]) <= slack
            and transition(run[-1]) is not None
            and transition(ev) is not None
        ):
            run.append(ev)
            continue
        runs.append([ev])
    out: list[tuple[float, float, str, str]] = []
    for run in runs:
        if len(run) == 1:
            out.extend(run)
            continue
        # (each group of changes that share limits on its own: a change of other limits at
        # the same point neither blocks nor joins its netting)
        edges = [tr for tr in map(transition, run) if tr is not None]
        group = _groups(edges)
        nets = {
            g: _net_change([e for e, h in zip(edges, group, strict=True) if h == g])
            for g in set(group)
            if group.count(g) > 1
        }
        done: set[int] = set()  # (the groups whose net change is out)
        for ev, g in zip(run, group, strict=True):
            net = nets.get(g)
            if net is None:
                out.append(ev)
            elif g not in done:
                done.add(g)
                out.append((ev[0], ev[1], "saturation", f"{net[0]} → {net[1]}"))
    return out


def _groups(edges: list[list[str]]) -> list[int]:
    """For each change ``[from, to]`` of ``edges``, a label shared by the changes connected to
    it through the limits they share (the connected components of their graph)."""
    parent: dict[str, str] = {}

    def root(x: str) -> str:
        while parent[x] != x:
            x = parent[x]
        return x

    for a, b in edges:
        parent.setdefault(a, a)
        parent.setdefault(b, b)
        parent[root(a)] = root(b)
    roots: dict[str, int] = {}
    return [roots.setdefault(root(a), len(roots)) for a, _ in edges]


def _net_change(edges: list[list[str]]) -> tuple[str, str] | None:
    """``(first, last)`` of the sequence of limits that the changes ``edges`` (``[from,
    to]`` each) chain into, in some order, when it repeats a limit and ends elsewhere than
    it began; ``None`` otherwise (:func:`_net_saturations`)."""
    balance: dict[str, int] = {}
    for a, b in edges:
        balance[a] = balance.get(a, 0) + 1
        balance[b] = balance.get(b, 0) - 1
    first = [x for x, v in balance.items() if v == 1]
    last = [x for x, v in balance.items() if v == -1]
    if (
        len(first) != 1
        or len(last) != 1
        or sum(v != 0 for v in balance.values()) != 2
        or len(set(_groups(edges))) != 1
        or len(edges) + 1 <= len(balance)
    ):
        return None
    return first[0], last[0]


def concatenate(results: list[PhasePlaneResult], stops: list[float]) -> PhasePlaneResult:
    """Join rest-to-rest solutions of consecutive pieces of a path that stops at ``stops``
    (the parameters between the pieces): the first piece that is not optimal decides the
    outcome; otherwise the time laws are chained, each piece starting when the previous one
    has come to rest."""
    for r in results:
        if r.status != "optimal":
            return r
    clock = 0.0
    curves: list[Curve] = []
    arcs: list[Arc] = []
    segments: list[Segment] = []
    switch_points: list[SwitchPoint] = []
    events: list[tuple[float, float, str, str]] = []
    for k, r in enumerate(results):
        assert r.time_law is not None
        if k > 0:
            events.append((clock, stops[k - 1], "stop", "corner of the path: the motion rests"))
        curves.extend(r.curves)
        switch_points.extend(r.switch_points)
        arcs.extend(
            dataclasses.replace(a, offset=a.offset + clock, start=a.start + clock) for a in r.arcs
        )
        segments.extend(
            dataclasses.replace(sg, start=sg.start + clock, piece=k) for sg in r.time_law.segments
        )
        events.extend((t + clock, s, kind, detail) for t, s, kind, detail in r.events)
        clock += r.time_law.duration
    return PhasePlaneResult(
        "optimal",
        f"the extremal curves form a continuous profile on each of {len(results)} pieces "
        "(the motion rests at the corners between them)",
        curves=curves,
        arcs=arcs,
        time_law=TimeLaw(segments),
        switch_points=switch_points,
        events=events,
    )
