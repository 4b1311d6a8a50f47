"""Candidate switch points on the maximum velocity curve (MVC) and the velocity-limit curve.

The optimal profile can touch the boundary of the admissible region only at *switch points*,
from which a backward (minimum-s̈) curve and a forward (maximum-s̈) curve both stay below it:

* **tangent** points of the acceleration MVC, where the extremal trajectory's slope equals the
  MVC's, ``α(s) = MVC(s)·MVC′(s)`` with ``α`` the single admissible s̈ on the MVC — roots of
  that difference going from + to − (Brent's method on a sampling, refined to round-off);
* **kinks** of the MVC, where the pair of rows that sets it changes (located by bisection);
* **breakpoints** of the path (knots) and of the limits (Coulomb friction reversals);
* **velocity** switch points, where the acceleration needed to follow the velocity-limit curve
  comes back above the smallest admissible one, and where the binding velocity limit changes;
* **transitions** between the acceleration MVC and the velocity-limit curve.

Every extremal curve started on the boundary bounds the optimum from above (comparison
principle: the optimal trajectory passes below the starting point), so superfluous candidates
cannot make the result wrong — their curves either leave the admissible region at once or lie
above the optimum.  A missing candidate shows up as a gap in the envelope of the curves.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from functools import partial
from typing import Any, NamedTuple

import numpy as np
from numpy.typing import NDArray

from ..integrate.scalar import brentq_or_bisect
from ..limits.approximation import _COMPILED_POINTS
from ..limits.base import Coefficients, ProjectedLimits
from .curves import compiled_kernel, safe_evaluate
from .jit import kernel_module
from .rows import acceleration_bounds, max_velocity, pair_max_velocity

__all__ = [
    "SAMPLES",
    "Deferred",
    "SwitchPoint",
    "boundary_profile",
    "cusp_blocked",
    "find_cusps",
    "find_switch_points",
    "rest_proved",
    "rest_suspects",
    "sampling",
]

FloatArray = NDArray[np.float64]
_EPS = float(np.finfo(float).eps)

SAMPLES = 250
"""Sampling intervals per path length, at least, in the search for candidates and cusps
(:func:`sampling`)."""

ZERO_SAMPLES = 1000
"""Sampling intervals per path length, at least, in the search for the MVC's zeros
(:func:`sampling` with ``dense=True``)."""

_EXACT_SAMPLES = 1000
"""Sampling intervals per path length where the rows are evaluated directly (no interpolant
tells how finely they vary)."""


def sampling(
    limits: ProjectedLimits, s_start: float, s_end: float, *, dense: bool = False
) -> FloatArray:
    """The points of ``[s_start, s_end]`` on which candidates are sought: a feature is found
    where a sign or a key changes between two of them, then located to round-off.

    On each stretch of the solver's Chebyshev interpolants
    (:class:`toptrack.limits.approximation.ChebyshevLimits`), uniformly spaced, twice as many
    intervals as the interpolant has coefficients (it resolves the rows with that many
    Chebyshev points, spaced up to π/2 times the stretch over that number: a narrow bump of a
    row — a hard stop, a gravity well — makes the fit split the stretch and take more) and
    at least :data:`SAMPLES` per path length; where the rows are evaluated directly,
    :data:`_EXACT_SAMPLES` per path length.  Two changes inside one interval are not seen;
    the envelope then has a gap, and the phase plane samples the gap again on 400 points of
    its own (:func:`toptrack.solver.phase_plane.solve_phase_plane`).

    ``dense=True``: the points on which the MVC's zeros are sought, a multiple of those on
    each stretch (which they include, bitwise) and at least :data:`ZERO_SAMPLES` per path
    length.  Where a smooth, broad bump of a row just crosses its bound, the MVC vanishes on a
    zone as narrow as it likes, and the curves' steps pass over it: 250 intervals missed
    zones 2.5e-3 … 3.8e-3 of the path wide that 1,000 find.  (Until 2026-12-22: 1,000 uniform
    intervals for all of it; the 220-problem review sweep found the same events, statuses
    and retries with 100 uniform intervals for the candidates.)"""
    cache = limits.__dict__.setdefault("_sampling", {})  # (three searches ask for it)
    key = (float(s_start), float(s_end), dense)
    if key not in cache:
        grid = _sampling(limits, s_start, s_end, dense)
        grid.flags.writeable = False
        cache[key] = grid
    out: FloatArray = cache[key]
    return out


def _sampling(limits: ProjectedLimits, s_start: float, s_end: float, dense: bool) -> FloatArray:
    length = s_end - s_start
    stretches = getattr(limits, "stretches", None)
    if not stretches or not length > 0:
        return np.linspace(s_start, s_end, _EXACT_SAMPLES + 1)
    parts = []
    for st in stretches:
        lo, hi = max(float(st.lo), s_start), min(float(st.hi), s_end)
        if not hi > lo:
            continue
        share = (hi - lo) / length
        if st.coef is None:
            count = math.ceil(_EXACT_SAMPLES * share)
        else:
            count = max(math.ceil(SAMPLES * share), 2 * st.coef.shape[0])
        times = max(math.ceil(ZERO_SAMPLES * share / count), 1)
        points = np.linspace(lo, hi, count * times + 1)
        parts.append(points if dense else points[::times])
    if not parts:
        return np.linspace(s_start, s_end, _EXACT_SAMPLES + 1)
    grid = np.unique(np.concatenate([[s_start, s_end], *parts]))
    return grid[(grid >= s_start) & (grid <= s_end)]


@dataclass(frozen=True)
class SwitchPoint:
    s: float
    sd: float
    kind: str
    detail: str = ""
    sdd: float = float("nan")
    """For singular points: the path acceleration of the optimal trajectory through it."""
    side: int = 0
    """For a cusp (``kind == "cusp"``): ``-1`` the half arriving from smaller ``s``, ``+1``
    the half leaving towards larger ``s``.  For a singular point on a knot: the side whose
    singular arc the motion follows (the other side is regular).  ``0`` otherwise."""
    row: int = -1
    """For a singular point off a knot: the row whose inertia vanishes (else -1)."""


@dataclass(frozen=True)
class Deferred:
    """A candidate switch point of the other kinds (a kink, a velocity kink, a transition or
    a velocity switch point) that :func:`find_switch_points` found between the samples
    ``a < b`` and did not locate: the caller locates it (:meth:`locate`) only where the
    curves it has so far do not already lie below ``low``, the smaller of the MVC's values
    at ``a`` and ``b`` — the MVC at such a candidate is near them, a concave corner of it (the
    smaller of two smooth branches) or a smooth point (ṡ, in the path's units per second)."""

    kind: str
    a: float
    b: float
    low: float
    _locate: Callable[[], SwitchPoint | None]

    def locate(self) -> SwitchPoint | None:
        """The candidate as :func:`find_switch_points` makes it without ``deferred`` (``None``
        where it makes none: the MVC not finite or not positive there, beside a cusp)."""
        return self._locate()


def rank(p: SwitchPoint) -> int:
    """Which of coinciding candidates is kept: a singular point or a cusp (it carries the
    crossing slope), then a breakpoint (the lower of the MVC's one-sided values), then the
    others."""
    return 0 if p.kind in ("singular", "cusp") else 1 if p.kind == "breakpoint" else 2


def coincide(p: SwitchPoint, q: SwitchPoint, length: float) -> bool:
    """Whether two candidates are one point (to round-off of ``s`` on a path of ``length``)."""
    return abs(p.s - q.s) <= 1e3 * _EPS * max(abs(p.s), length)


@dataclass
class _Profile:
    s: FloatArray
    mvc_acc: FloatArray
    vlc: FloatArray
    pair: NDArray[np.int64]
    vrow: NDArray[np.int64]
    compiled: bool = False
    """Computed by :func:`toptrack.solver.kernel.profile_points` (every point)."""
    columns: FloatArray | None = None
    """Where compiled: every column of the interpolants at each point (``(N, columns)``)."""

    @property
    def value(self) -> FloatArray:
        return np.asarray(np.minimum(self.mvc_acc, self.vlc), dtype=float)


def boundary_profile(limits: ProjectedLimits, s: FloatArray) -> _Profile:
    """The MVC (acceleration and velocity parts) at the parameters ``s``."""
    kernel = compiled_kernel(limits)
    ss = np.atleast_1d(np.asarray(s, dtype=float))
    if kernel is not None and ss.size and _inside(kernel, ss):
        profile_points = kernel_module().profile_points

        count = ss.size
        acc = np.empty(count)
        vel = np.empty(count)
        pair = np.empty((count, 2), dtype=np.int64)
        vrow = np.empty(count, dtype=np.int64)
        k = kernel
        cols = np.empty((count, k.coef.shape[2]))
        profile_points(
            k.edges, k.coef, k.ndeg, k.m, k.r, k.lo, k.hi, k.elo, k.ehi, ss, acc, pair, vel,
            vrow, cols,
        )  # fmt: skip
        if np.all(np.isfinite(acc) | np.isinf(acc)):  # (NaN: let the direct path decide)
            return _Profile(ss, acc, vel, pair, vrow, compiled=True, columns=cols)
    co = safe_evaluate(limits, s)
    mv = max_velocity(co)
    return _Profile(s, mv.acceleration, mv.velocity, mv.pair, mv.velocity_row)


def rest_suspects(limits: ProjectedLimits, s: FloatArray) -> NDArray[np.bool_]:
    """Where rest (ṡ = 0) may not be admissible at the parameters ``s`` (the MVC vanishes
    there): the compiled :func:`toptrack.solver.kernel.rest_flags` on the interpolants (a
    non-finite coefficient counts), else where :func:`boundary_profile` is not positive."""
    kernel = compiled_kernel(limits)
    ss = np.atleast_1d(np.asarray(s, dtype=float))
    if kernel is not None and ss.size and _inside(kernel, ss):
        rest_flags = kernel_module().rest_flags

        k = kernel
        out = np.zeros(ss.size, dtype=np.int64)
        # (only on the stretches where rest is not proved admissible, Kernel.rest_safe: the
        # flags are 0 on the others; each point is flagged alone, as in one call for all)
        safe = k.rest_safe()
        where = np.clip(np.searchsorted(k.edges, ss, side="right") - 1, 0, safe.size - 1)
        todo = ~safe[where]  # (the stretch of each point as kernel.stretch finds it)
        if np.any(todo):
            part = np.empty(int(np.count_nonzero(todo)), dtype=np.int64)
            rest_flags(k.edges, k.coef, k.ndeg, k.m, k.lo, k.hi, ss[todo], part)
            out[todo] = part
        flags: NDArray[np.bool_] = out != 0
        return flags
    return np.asarray(~(boundary_profile(limits, ss).value > 0))


def rest_proved(limits: ProjectedLimits, s_start: float, s_end: float) -> bool:
    """Whether rest is proved admissible on all of ``[s_start, s_end]`` from the compiled
    kernel's coefficients (:meth:`toptrack.solver.kernel.Kernel.rest_safe` on every
    stretch): :func:`rest_suspects` is then empty on any points there, and the dense
    sampling need not be made."""
    kernel = compiled_kernel(limits)
    if kernel is None or not kernel.edges[0] <= s_start <= s_end <= kernel.edges[-1]:
        return False
    return bool(np.all(kernel.rest_safe()))


def _profile_reusing(limits: ProjectedLimits, s: FloatArray, known: _Profile | None) -> _Profile:
    """:func:`boundary_profile` at ``s``, taking the points ``known`` has from it when both
    are compiled (:func:`toptrack.solver.kernel.profile_points` computes each point alone, so
    the result is bitwise the same; numpy's matrix products depend on the batch, by an ulp)."""
    if known is None or not known.compiled or known.s.size == 0 or s.size == 0:
        return boundary_profile(limits, s)
    idx = np.minimum(np.searchsorted(known.s, s), known.s.size - 1)
    have = known.s[idx] == s
    if not np.any(have):
        return boundary_profile(limits, s)
    fresh = boundary_profile(limits, s[~have]) if not np.all(have) else known
    out = _Profile(
        s,
        np.empty(s.size),
        np.empty(s.size),
        np.empty((s.size, 2), dtype=np.int64),
        np.empty(s.size, dtype=np.int64),
        compiled=known.compiled and fresh.compiled,
    )
    names = ["mvc_acc", "vlc", "pair", "vrow"]
    if known.columns is not None and fresh.columns is not None:
        out.columns = np.empty((s.size, known.columns.shape[1]))
        names.append("columns")
    for name in names:
        column = getattr(out, name)
        column[have] = getattr(known, name)[idx[have]]
        if fresh is not known:
            column[~have] = getattr(fresh, name)
    return out


def _mvc_values(limits: ProjectedLimits, points: list[float]) -> dict[float, tuple[float, float]]:
    """The MVC's acceleration and velocity parts at each of ``points`` (as :func:`_mvc_at`
    gives them): with the compiled MVC, which treats each point alone, in one call."""
    out: dict[float, tuple[float, float]] = {}
    if not points:
        return out
    ss = np.unique(np.array(points, dtype=float))
    prof = boundary_profile(limits, ss)
    if prof.compiled:
        for x, acc, vel in zip(ss.tolist(), prof.mvc_acc.tolist(), prof.vlc.tolist(), strict=True):
            out[x] = (acc, vel)
        return out
    for x in ss.tolist():
        acc, vel, _, _ = _mvc_at(limits, x)
        out[x] = (acc, vel)
    return out


def _mvc_at(limits: ProjectedLimits, s: float) -> tuple[float, float, tuple[int, int], int]:
    p = boundary_profile(limits, np.array([s]))
    return (
        float(p.mvc_acc[0]),
        float(p.vlc[0]),
        (int(p.pair[0, 0]), int(p.pair[0, 1])),
        int(p.vrow[0]),
    )


def _tangent_function(
    limits: ProjectedLimits, s: FloatArray, h: float, known: _Profile | None = None
) -> FloatArray:
    """``α(s) − MVC(s)·MVC′(s)`` on the acceleration MVC: ``α`` the single admissible s̈
    there, ``MVC′`` the central difference (step ``h``) of the branch of the MVC set by the
    pair of rows binding at ``s`` (the smooth curve whose tangency is sought; beside a kink
    the MVC itself is the lower of two branches).  NaN where the MVC is infinite.
    ``known``: the compiled profile at ``s``, if there is one (not computed again)."""
    ss = np.atleast_1d(np.asarray(s, dtype=float))
    kernel = compiled_kernel(limits)
    if kernel is not None and ss.size and _inside(kernel, ss - h) and _inside(kernel, ss + h):
        out = np.empty(ss.size)
        k = kernel
        if known is not None and known.compiled and known.columns is not None:
            tangent_known = kernel_module().tangent_known

            tangent_known(
                k.edges, k.coef, k.ndeg, k.m, k.lo, k.hi, ss, float(h),
                np.ascontiguousarray(known.mvc_acc), np.ascontiguousarray(known.pair),
                np.ascontiguousarray(known.columns), out,
            )  # fmt: skip
            return out
        tangent_values = kernel_module().tangent_values

        tangent_values(k.edges, k.coef, k.ndeg, k.m, k.lo, k.hi, ss, float(h), out)
        return out
    mid = boundary_profile(limits, ss)
    v = mid.mvc_acc
    plus = pair_max_velocity(safe_evaluate(limits, ss + h), mid.pair)
    minus = pair_max_velocity(safe_evaluate(limits, ss - h), mid.pair)
    with np.errstate(invalid="ignore"):
        slope = (plus - minus) / (2 * h)
    co = safe_evaluate(limits, ss)
    bd = acceleration_bounds(co, np.where(np.isfinite(v), v, 0.0))
    alpha = 0.5 * (np.clip(bd.upper, -1e300, 1e300) + np.clip(bd.lower, -1e300, 1e300))
    with np.errstate(invalid="ignore"):  # an infinite MVC: NaN, no tangent point there
        out = np.asarray(alpha - v * slope, dtype=float)
    return np.where(np.isfinite(v) & (mid.pair[:, 0] >= 0), out, np.nan)


def _inside(kernel: Any, s: FloatArray) -> bool:
    """Whether the compiled kernel's stretches cover every point of ``s``."""
    return bool(kernel.edges[0] <= s.min() and s.max() <= kernel.edges[-1])


def _velocity_function(
    limits: ProjectedLimits, s: FloatArray, known: _Profile | None = None
) -> FloatArray:
    """On the velocity-limit curve: (s̈ needed to follow it) − (smallest admissible s̈).
    ``known``: the compiled profile at ``s``, if there is one (its columns are reused)."""
    s = np.atleast_1d(np.asarray(s, dtype=float))
    kernel = compiled_kernel(limits)
    if (
        known is not None
        and known.compiled
        and known.columns is not None
        and kernel is not None
        and np.array_equal(known.s, s)
    ):
        velocity_known = kernel_module().velocity_known

        out = np.empty(s.size)
        k = kernel
        velocity_known(k.m, k.r, k.lo, k.hi, k.elo, k.ehi, np.ascontiguousarray(known.columns), out)
        return out
    if kernel is not None and s.size and _inside(kernel, s):
        velocity_values = kernel_module().velocity_values

        out = np.empty(s.size)
        k = kernel
        velocity_values(k.edges, k.coef, k.ndeg, k.m, k.r, k.lo, k.hi, k.elo, k.ehi, s, out)
        return out
    prof = boundary_profile(limits, s)
    co = safe_evaluate(limits, s)
    v = np.where(np.isfinite(prof.vlc), prof.vlc, 0.0)
    j = np.clip(prof.vrow, 0, None)
    idx = np.arange(len(s))
    if co.e.shape[1] == 0:
        return np.full(len(s), np.nan)
    with np.errstate(divide="ignore", invalid="ignore"):
        need = -co.ed[idx, j] * v * v / co.e[idx, j]
    bd = acceleration_bounds(co, v)
    return np.asarray(need - bd.lower, dtype=float)


def _root(fn: Callable[[float], float], a: float, b: float, xtol: float) -> float:
    """A root of ``fn`` in ``[a, b]``, where a vectorized sampling saw a sign change (Brent's
    method).  Evaluated one point at a time, a value at round-off may come out with the other
    sign (a different order of summation): the crossing is then at that end, to round-off."""
    fa, fb = fn(a), fn(b)
    if fa == 0 or fb == 0 or (fa > 0) == (fb > 0) or math.isnan(fa) or math.isnan(fb):
        return a if abs(fa) <= abs(fb) or math.isnan(fb) else b
    return float(brentq_or_bisect(fn, a, b, xtol=xtol))


def _column_root(
    kernel: Any,
    col: NDArray[np.int64] | None,
    fn: Callable[[float], float],
    i: int,
    grid: FloatArray,
    length: float,
) -> float:
    """:func:`_root` of ``fn``, the column ``col`` of the interpolants, between ``grid[i]``
    and ``grid[i + 1]``: compiled (:func:`toptrack.solver.kernel.column_root`, the same
    iterates) where the bracket is on the kernel's stretches, else (or where the search
    fails) in Python."""
    a, b = float(grid[i]), float(grid[i + 1])
    xtol = 4 * _EPS * max(abs(a), length)
    if kernel is not None and col is not None and kernel.edges[0] <= a and b <= kernel.edges[-1]:
        column_root = kernel_module().column_root

        compiled: Any = column_root
        x = float(compiled(kernel.edges, kernel.coef, kernel.ndeg, col, a, b, xtol))
        if not math.isnan(x):
            return x
    return _root(fn, a, b, xtol)


def _bisect(keys: Callable[[FloatArray], NDArray[Any]], a: float, b: float) -> float:
    """Boundary between ``keys(a)`` and ``keys(b)`` (which differ), to round-off.

    ``keys`` maps points to one value each (vectorized); each pass evaluates it at 31 points
    of the bracket at once and keeps the sub-interval where the value first differs from
    ``a``'s: 5 bits per pass, one batched evaluation instead of five single ones."""
    key_a = keys(np.array([a]))[0]
    for _ in range(80):
        xs = np.linspace(a, b, 33)[1:-1]
        xs = np.unique(xs[(xs > a) & (xs < b)])
        if xs.size == 0:
            break
        differ = np.nonzero(keys(xs) != key_a)[0]
        if differ.size == 0:
            a = float(xs[-1])
        else:
            i = int(differ[0])
            b = float(xs[i])
            a = float(xs[i - 1]) if i > 0 else a
    return 0.5 * (a + b)


def _rows_pair_key(kernel: Any, rows: NDArray[np.int64], m: int) -> Callable[[FloatArray], Any]:
    """The key of the pair setting the MVC of the rows ``rows`` alone at given points
    (compiled, :func:`toptrack.solver.kernel.profile_rows`), numbered as ``pair_key``."""
    profile_rows = kernel_module().profile_rows

    def key(x: FloatArray) -> NDArray[Any]:
        acc, pair = np.empty(x.size), np.empty((x.size, 2), dtype=np.int64)
        k = kernel
        profile_rows(k.edges, k.coef, k.ndeg, k.m, k.lo, k.hi, rows, x, acc, pair)
        return np.asarray(pair[:, 0] * (m + 1) + pair[:, 1])

    return key


def _static_cap(co: Coefficients, lo: FloatArray, hi: FloatArray) -> tuple[float, int]:
    """At a point where every row's ``a`` vanishes: the largest ``ṡ`` with
    ``lo ≤ b ṡ² + d ṡ + c ≤ hi`` for every row (``b, c, d`` from ``co``'s first point), and the
    row at its bound there (``-1`` if none binds: ``inf``, or ``nan`` if no ``ṡ`` is)."""
    b, c, d = co.b[0], co.c[0], co.d[0]
    candidates = [0.0]
    for k in range(b.size):
        for bound in (lo[k], hi[k]):
            if not np.isfinite(bound):
                continue
            roots = np.roots([b[k], d[k], c[k] - bound]) if b[k] or d[k] else np.zeros(0)
            candidates += [float(r.real) for r in roots if abs(r.imag) == 0 and r.real > 0]

    def ok(v: float) -> bool:
        f = b * v * v + d * v + c
        tol = 1e-9 * (np.abs(b) * v * v + np.abs(d) * v + np.abs(c) + np.abs(hi - lo) + 1e-300)
        return bool(np.all((f >= lo - tol) & (f <= hi + tol)))

    feasible = [v for v in candidates if ok(v)]
    if not feasible:
        return float("nan"), -1
    v = max(feasible)
    if ok(2 * v + 1.0) and ok(4 * v + 1e6):  # nothing bounds ṡ there
        return float("inf"), -1
    f = b * v * v + d * v + c
    gap = np.minimum(np.abs(f - lo), np.abs(f - hi)) / (
        np.abs(b) * v * v + np.abs(d) * v + np.abs(c) + 1e-300
    )
    return v, int(np.argmin(gap))


def _bound_size(limits: ProjectedLimits) -> FloatArray:
    """Each second-order row's bound magnitude ``max(|lo|, |hi|)`` over its finite bounds."""
    return np.asarray(
        np.maximum(
            np.where(np.isfinite(limits.hi), np.abs(limits.hi), 0.0),
            np.where(np.isfinite(limits.lo), np.abs(limits.lo), 0.0),
        ),
        dtype=float,
    )


def _rows(co: Coefficients, keep: slice | NDArray[np.bool_]) -> Coefficients:
    """``co`` with only the second-order rows ``keep`` (the first-order rows unchanged)."""
    return Coefficients(
        co.a[:, keep],
        co.b[:, keep],
        co.c[:, keep],
        co.d[:, keep],
        co.lo[:, keep],
        co.hi[:, keep],
        co.e,
        co.elo,
        co.ehi,
        co.ed,
    )


def _one_sided(limits: ProjectedLimits, s: float, side: int, h: float) -> Coefficients:
    """Coefficients just beside ``s`` on ``side`` and at ``s + side·h``, ``s + 2 side·h``."""
    pts = np.array([float(np.nextafter(s, side * np.inf)), s + side * h, s + 2 * side * h])
    return safe_evaluate(limits, pts)


class _FourRows(NamedTuple):
    """The second-order rows' ``a, b, c, d`` at a few points (what :func:`_crossing_slope`
    and the singular-point test read of a :class:`Coefficients`), sliced from a larger
    evaluation without building one."""

    a: FloatArray
    b: FloatArray
    c: FloatArray
    d: FloatArray


def _crossing_slope(
    co: Coefficients | _FourRows, k: int, side: int, h: float, v: float
) -> float | None:
    """``x′ = d(ṡ²)/ds`` along row ``k``'s singular arc through ``(s, v)`` (L'Hôpital):
    ``x′ (a_k′/2 + b_k + d_k/(2ṡ)) = −(b_k′ x + d_k′ ṡ + c_k′)``; ``None`` if undefined.
    ``co`` holds the coefficients at ``s, s + side·h, s + 2 side·h`` for one-sided
    second-order differences (:func:`_one_sided`), or with ``side = 0`` at ``s − h, s, s + h``
    for central ones."""
    row = [getattr(co, f)[:, k] for f in ("a", "b", "c", "d")]
    if side:
        da, db, dc, dd = (side * (-3 * r[0] + 4 * r[1] - r[2]) / (2 * h) for r in row)
    else:
        da, db, dc, dd = ((r[2] - r[0]) / (2 * h) for r in row)
    at = 0 if side else 1
    denom = da / 2 + float(row[1][at]) + float(row[3][at]) / (2 * v)
    if not denom:
        return None
    return float(-(db * v * v + dd * v + dc) / denom)


def cusp_blocked(limits: ProjectedLimits, s: float) -> str | None:
    """At a cusp ``s``: the name of a row that no path velocity satisfies from one side
    (``b ṡ² + d ṡ + c`` outside its bounds for every ``ṡ ≥ 0``; every ``a`` vanishes), or
    "the limits" when no single row is to blame but together they admit no ``ṡ``; ``None``
    when the cusp can be passed."""
    for side in (-1, 1):
        co = safe_evaluate(limits, np.array([float(np.nextafter(s, side * np.inf))]))
        v, _ = _static_cap(co, limits.lo, limits.hi)
        if not np.isnan(v):
            continue
        for k in range(limits.m):
            one = _rows(co, slice(k, k + 1))
            if np.isnan(_static_cap(one, limits.lo[k : k + 1], limits.hi[k : k + 1])[0]):
                return limits.names[k]
        return "the limits"
    return None


def _cusp_halves(limits: ProjectedLimits, s: float, h: float) -> list[SwitchPoint]:
    """The two halves of a *cusp*, where the path's tangent ``q′`` vanishes (a joint-space
    reversal; PCHIP knots where every joint turns).  Every row's ``a = 0`` there, so the
    joints rest and ``ṡ`` may jump at no cost: each side arrives at / leaves with its own
    largest admissible ``ṡ`` (the static bound from that side's ``b, c, d``, which jump where
    ``q″`` does) and its own crossing slope (L'Hôpital with one-sided differences)."""
    out: list[SwitchPoint] = []
    for side in (-1, 1):
        co = _one_sided(limits, s, side, h)
        v, k = _static_cap(co, limits.lo, limits.hi)
        cap = float(co.velocity_cap()[0])
        if not np.isfinite(v) or not v > 0 or k < 0 or cap < v:
            continue
        xp = _crossing_slope(co, k, side, h, v)
        if xp is None:
            continue
        name = "arriving" if side < 0 else "leaving"
        out.append(
            SwitchPoint(
                s,
                v,
                "cusp",
                f"the path reverses in joint space (q′ = 0); {name} at the {limits.names[k]} bound",
                sdd=float(xp / 2),
                side=side,
            )
        )
    return out


def _knot_singular(limits: ProjectedLimits, s: float, k: int, h: float) -> SwitchPoint | None:
    """Row ``k``'s inertia ``a_k`` vanishes exactly at a knot ``s`` (a PCHIP knot where one
    joint turns: q′_j = 0 while q″_j jumps).  From each side the row's static bound gives a
    largest ``ṡ`` (``b_k``, ``c_k``, ``d_k`` of that side); the motion crosses at the smaller
    one, ``ṡ*`` — on that side along the row's singular arc (its one-sided L'Hôpital slope,
    ``side``), on the other side as a regular point (the row is not at its bound there)."""
    found: list[tuple[float, int, Coefficients]] = []
    for side in (-1, 1):
        co = _one_sided(limits, s, side, h)
        v, _ = _static_cap(_rows(co, slice(k, k + 1)), limits.lo[k : k + 1], limits.hi[k : k + 1])
        found.append((v, side, co))
    v, side, co = min(found, key=lambda f: (f[0], f[1]))
    if not (np.isfinite(v) and v > 0):
        return None
    # the row must set the MVC on its binding side, and no other limit may be lower on
    # either side (then the knot's breakpoint candidate, the lower one-sided MVC, stands)
    sides = np.array([float(np.nextafter(s, -np.inf)), float(np.nextafter(s, np.inf))])
    cap = float(np.min(boundary_profile(limits, sides).value))
    if not np.isfinite(cap) or cap < v * (1 - 1e-6):
        return None
    xp = _crossing_slope(co, k, side, h, v)
    if xp is None:
        return None
    # the rows that keep their inertia bound s̈ there: the row's singular arc is followed
    # only as far as they allow; arriving (left) needs s̈ ≥ x′/2, leaving (right) s̈ ≤ x′/2
    # to stay inside the row's bound, so the crossing takes the nearest admissible s̈
    bound = _bound_size(limits)
    usage = np.abs(co.a[0]) / np.where(bound > 0, bound, 1.0)
    live = usage > 1e-8 * float(np.max(usage, initial=0.0))
    masked = _rows(co, live)
    sdd = xp / 2
    if np.any(live):
        bd = acceleration_bounds(masked, np.array([v]))
        lower, upper = float(bd.lower[0]), float(bd.upper[0])
        if side < 0:
            sdd = max(sdd, lower)
            if sdd > upper:
                return None
        else:
            sdd = min(sdd, upper)
            if sdd < lower:
                return None
    return SwitchPoint(
        s,
        v,
        "singular",
        f"a of {limits.names[k]} vanishes at a knot ({'left' if side < 0 else 'right'} side)",
        sdd=sdd,
        side=side,
    )


def find_cusps(limits: ProjectedLimits, s_start: float, s_end: float) -> list[float]:
    """Interior parameters where the path's tangent ``q′`` vanishes in every coordinate
    (to 1e-9 of each coordinate's largest ``|q′|``): common roots of the coordinates' ``q′``,
    found on a sampling that includes the breakpoints and refined by Brent's method."""

    length = s_end - s_start
    if _no_cusp_proved(limits, s_start, s_end):
        return []
    grid = np.unique(np.concatenate([sampling(limits, s_start, s_end), limits.breakpoints]))
    grid = grid[(grid >= s_start) & (grid <= s_end)]
    direct: Callable[[FloatArray], FloatArray] = lambda x: limits.path.evaluate(x)[1]  # noqa: E731
    # the solver's interpolants of q′ where it has them (exact to round-off; an implicit path
    # costs a Newton projection per direct evaluation); on the breakpoints, where PCHIP puts
    # q′_j = 0 exactly, and for the final test of each candidate: the path itself
    fitted = getattr(limits, "tangent", None)

    def dq_of(x: FloatArray) -> FloatArray:
        if fitted is None:
            return direct(x)
        out: FloatArray = fitted(x)
        on_bp = np.isin(x, limits.breakpoints)
        if np.any(on_bp):
            out[on_bp] = direct(x[on_bp])
        return out

    dq = dq_of(grid)
    scale = np.max(np.abs(dq), axis=0)
    # a coordinate whose q′ is round-off next to the others' does not move (its sign changes
    # are noise)
    moving = np.nonzero(scale > 1e-12 * float(np.max(scale, initial=0.0)))[0]
    if moving.size == 0:
        return []
    # a cusp in a sampling interval needs every coordinate's q′ near 0 at one of its ends:
    # within a few times q′'s change over it and its neighbours (q″ is smooth on the scale of
    # three intervals) — a sign change of one coordinate elsewhere is not refined
    change = np.abs(np.diff(dq[:, moving], axis=0))
    local = change.copy()
    local[1:] = np.maximum(local[1:], change[:-1])
    local[:-1] = np.maximum(local[:-1], change[1:])
    ends = np.minimum(np.abs(dq[:-1, moving]), np.abs(dq[1:, moving]))
    possible = np.all(ends <= 4 * local + 1e-9 * scale[moving], axis=1)
    candidates: list[float] = []
    for j in moving:
        col = dq[:, j]
        candidates += [float(x) for x in grid[1:-1][col[1:-1] == 0]]

        def dq_j(x: float, j: int = int(j)) -> float:
            return float(dq_of(np.array([x]))[0, j])

        for i in np.nonzero((np.sign(col[:-1]) * np.sign(col[1:]) < 0) & possible)[0]:
            candidates.append(
                _root(
                    dq_j,
                    float(grid[i]),
                    float(grid[i + 1]),
                    4 * _EPS * max(abs(grid[i]), length),
                )
            )
    out: list[float] = []
    for x in sorted(candidates):
        if not s_start < x < s_end or (out and x - out[-1] <= 1e3 * _EPS * length):
            continue
        tangent = np.abs(limits.path.evaluate(np.array([x]))[1][0])
        if np.all(tangent <= 1e-9 * scale):
            out.append(x)
    return out


_CUSP_CELLS = 16
"""Cells of each stretch on which :func:`_no_cusp_proved` bounds the path's tangent."""
_CUSP_SPLITS = 8
"""Times the cells not proved are halved (at most :data:`_CUSP_CELLS` of them at a time)."""


def _no_cusp_proved(limits: ProjectedLimits, s_start: float, s_end: float) -> bool:
    """Whether the solver's interpolants of ``q′`` (:class:`ChebyshevLimits`) prove that no
    cusp lies on ``[s_start, s_end]``: on each of :data:`_CUSP_CELLS` cells of every stretch
    some coordinate's ``|q′_j|`` stays above ``1e-6·S_j + 1e-9·max S`` (``S_j = Σ_i |c_ij|``
    over the stretches bounds ``|q′_j|`` on the path) — its value at the cell's centre less
    the half-width times ``Σ_i i² |c_ij|`` (Markov's bound of ``T_i′``), and less room for the
    round-off of that value.  :func:`find_cusps` returns only points where the path's own
    ``|q′_j|`` is at most ``1e-9`` of its largest sample, in every coordinate (the fit's
    error, ~1e-14 of ``max S`` at its default tolerance, is far below the margin; a fit
    looser than 1e-10 is not trusted for the proof), so then it finds none, and its
    sampling need not be made."""
    stretches = getattr(limits, "stretches", None)
    n_rows = getattr(limits, "n_rows", None)
    if not stretches or n_rows is None or any(st.coef is None for st in stretches):
        return False
    if not getattr(limits, "tol", 1.0) <= 1e-10:  # (a looser fit: its error nears the margin)
        return False
    if not (stretches[0].lo <= s_start and s_end <= stretches[-1].hi):
        return False
    width = stretches[0].coef.shape[1] - n_rows
    degree = max(st.coef.shape[0] for st in stretches)
    if width <= 0:
        return False
    c = np.zeros((len(stretches), degree, width))  # (every stretch's q′ series, padded)
    for k, st in enumerate(stretches):
        c[k, : st.coef.shape[0]] = st.coef[:, n_rows:]
    if not np.all(np.isfinite(c)):
        return False
    magnitude = np.abs(c)
    size = magnitude.sum(axis=1)  # (stretch, j): a bound of |q′_j| on the stretch
    top = size.max(axis=0)  # (S_j)
    biggest = float(top.max())
    if not biggest > 0:
        return False
    floor = 1e-6 * top + 1e-9 * biggest
    order = np.arange(degree, dtype=float)
    slope = (order * order) @ magnitude  # (stretch, j): a bound of |dq′_j/dx|
    room = 1e-12 * size
    half = 1.0 / _CUSP_CELLS
    low = np.abs(_cusp_basis(degree) @ c)  # (stretch, cell, j)
    low -= (half * slope + room)[:, None, :]
    k_left, p_left = np.nonzero(~(low > floor).any(axis=2))
    if not k_left.size:
        return True
    # (the cells not proved are halved, a few times, at most _CUSP_CELLS of them at once)
    ks = k_left
    centres = -1.0 + half * (2 * p_left + 1)
    for _ in range(_CUSP_SPLITS):
        half *= 0.5
        ks = np.concatenate([ks, ks])
        centres = np.concatenate([centres - half, centres + half])
        cell = np.cos(np.multiply.outer(np.arccos(centres), order))  # (cells, degree)
        value = np.abs(np.einsum("pi,pij->pj", cell, c[ks]))
        keep = ~np.any(value - (half * slope[ks] + room[ks]) > floor, axis=1)
        ks, centres = ks[keep], centres[keep]
        if not ks.size:
            return True
        if ks.size > _CUSP_CELLS:
            return False
    return False


def _cusp_basis(degree: int) -> FloatArray:
    """``T_i`` at the centres of :func:`_no_cusp_proved`'s first cells (cached by degree)."""
    got = _CUSP_BASES.get(degree)
    if got is None:
        centres = -1.0 + (2 * np.arange(_CUSP_CELLS) + 1) / _CUSP_CELLS
        got = np.cos(np.multiply.outer(np.arccos(centres), np.arange(degree, dtype=float)))
        _CUSP_BASES[degree] = got
    return got


_CUSP_BASES: dict[int, FloatArray] = {}
"""The first cells' basis by degree (read, never written after it is made)."""


def _knot_list(limits: ProjectedLimits) -> list[float]:
    """``limits.breakpoints`` as Python floats (cached on the limits object, for the array
    it has: a solve's limits object is not changed while it runs)."""
    bps = limits.breakpoints
    got = limits.__dict__.get("_knots")
    if got is None or got[0] is not bps:
        got = limits.__dict__["_knots"] = (bps, [float(x) for x in np.asarray(bps, dtype=float)])
    knots: list[float] = got[1]
    return knots


def _knot_of_root(
    limits: ProjectedLimits,
    root: float,
    k: int,
    h: float,
    cusps: list[float],
    tiny: float,
    length: float,
) -> float | None:
    """The knot a root of row ``k``'s inertia stands on, or ``None``: one within 1e-9
    ``length``, or one beside it (within ``2h``, not a cusp, where every ``a`` is
    round-off) at which ``|a_k| ≤ tiny`` on the root's side — ``q′_j = 0`` at a PCHIP knot,
    the root found off it by noise."""
    bps = _knot_list(limits)  # (a few knots: Python floats, the same arithmetic)
    on = [x for x in bps if abs(x - root) <= 1e-9 * length]
    if on:
        return on[0]
    near = [
        x
        for x in bps
        if abs(x - root) < 2 * h and not any(abs(x - c) <= 1e-9 * length for c in cusps)
    ]
    if near:
        toward = float(np.nextafter(near[0], root))
        if abs(float(safe_evaluate(limits, np.array([toward])).a[0, k])) <= tiny:
            return near[0]
    return None


class _RootValues:
    """The MVC at candidate singular points and the coefficients beside them
    (:func:`_singular_points`): with a compiled kernel, computed for all candidates in a few
    calls — the compiled MVC and the compiled evaluation at ≤ 32 points treat each point
    alone, so the values are bitwise those of one call per point — else one call per point."""

    def __init__(self, limits: ProjectedLimits, kernel: Any, h: float, cusps: list[float]):
        self.limits, self.kernel, self.h, self.cusps = limits, kernel, h, cusps
        self._mvc: dict[float, tuple[float, float]] = {}
        # (a root's side and its chunk's coefficients with the root's offset in them: its
        # three points are taken out when it is asked for — most roots are not)
        self._beside: dict[float, tuple[int, Coefficients, int]] = {}

    def _stencil(self, root: float) -> tuple[int, FloatArray]:
        """The side of the derivatives along the path and their points: central
        differences, or one-sided (second order, away from it) beside a knot, where
        b = M q″ + … jumps (not beside a cusp, whose own one-sided treatment the root's
        curves join)."""
        h = self.h
        near = [x for x in _knot_list(self.limits) if abs(x - root) < 2 * h]
        beside_cusp = any(abs(root - x) < 2 * h for x in self.cusps)
        side = 0 if beside_cusp or not near else (1 if root > near[0] else -1)
        steps = np.array([0.0, 1.0, 2.0]) * side if side else np.array([-1.0, 0.0, 1.0])
        return side, root + h * steps

    def prepare(self, roots: list[float]) -> None:
        """Compute the values of ``roots`` together (compiled kernel only)."""
        k = self.kernel
        if k is None or not roots:
            return
        self._mvc = _mvc_values(self.limits, roots)
        ss = np.unique(np.array(roots, dtype=float))
        stencils = [self._stencil(float(x)) for x in ss]
        per_call = max(_COMPILED_POINTS // 3, 1)  # (three points a root)
        for i in range(0, ss.size, per_call):
            chunk = stencils[i : i + per_call]
            points = np.concatenate([p for _, p in chunk])
            if not (k.edges[0] <= points.min() and points.max() <= k.edges[-1]):
                continue  # (the compiled evaluation needs every point on the path)
            co = safe_evaluate(self.limits, points)
            for j, (x, (side, _)) in enumerate(zip(ss[i : i + per_call], chunk, strict=True)):
                self._beside[float(x)] = (side, co, 3 * j)

    def mvc(self, root: float) -> float:
        """The MVC at ``root`` (the lower of its parts, as ``_Profile.value``)."""
        parts = self._mvc.get(root)
        acc, vel = parts if parts is not None else _mvc_at(self.limits, root)[:2]
        return float(np.minimum(acc, vel))

    def beside(self, root: float) -> tuple[int, Coefficients | _FourRows]:
        """The stencil's side and the coefficients at its three points."""
        got = self._beside.get(root)
        if got is None:
            side, points = self._stencil(root)
            return side, safe_evaluate(self.limits, points)
        side, co, first = got
        at = slice(first, first + 3)
        return side, _FourRows(co.a[at], co.b[at], co.c[at], co.d[at])


def _singular_points(
    limits: ProjectedLimits,
    grid: FloatArray,
    s_start: float,
    s_end: float,
    cusps: list[float] | None = None,
    columns: FloatArray | None = None,
) -> list[SwitchPoint]:
    """Zero-inertia points: a row's ``a_k(s)`` vanishes where the MVC is set by that row alone
    (``lo ≤ b_k ṡ² + d_k ṡ + c_k ≤ hi``).  The optimal trajectory crosses them with the slope
    from differentiating the row along it (L'Hôpital): with ``x = ṡ²``,
    ``x′ (a_k′/2 + b_k + d_k/(2ṡ)) = −(b_k′ x + d_k′ ṡ + c_k′)``.  ``columns``: the compiled
    interpolants' columns at ``grid`` where a compiled MVC profile has them (``a_k`` is
    column ``k``), instead of evaluating the rows there again."""

    length = s_end - s_start
    if columns is not None and columns.shape[0] == grid.size:
        a_grid = columns[:, : limits.m]
    else:
        a_grid = safe_evaluate(limits, grid).a
    out: list[SwitchPoint] = []
    h = 1e-5 * length
    cusps = [] if cusps is None else cusps
    for x in cusps:
        out += _cusp_halves(limits, x, h)
    # a row's inertia a_k relative to its bound: how much of the bound a unit of s̈ takes;
    # comparable between rows, so a row that is round-off everywhere (a joint that does not
    # move along the path) is told from a genuine zero crossing
    bound = _bound_size(limits)
    with np.errstate(divide="ignore", invalid="ignore"):
        usage = np.where(bound > 0, np.abs(a_grid) / bound, 0.0)
    noise = 1e-10 * float(np.max(usage, initial=0.0))
    kernel = compiled_kernel(limits)
    if kernel is not None:
        kernel_columns = kernel_module().columns

        cols = [np.array([k], dtype=np.int64) for k in range(limits.m)]  # a_k is column k
        one = np.empty(1)
    bps = limits.breakpoints
    if bps.size:  # a row whose inertia changes sign across a knot (q′_j = 0 there)
        around = safe_evaluate(limits, np.concatenate([bps - h, bps + h]))
        a_lo, a_hi = around.a[: bps.size], around.a[bps.size :]
    # every row's exact zeros on the grid, its sign changes between grid points that are
    # more than noise, and its sign changes across a knot, as (point, row) masks at once
    # (elementwise: the same as row by row)
    zeros = a_grid[1:-1] == 0
    sign = np.sign(a_grid)
    changes = (sign[:-1] * sign[1:] < 0) & (np.maximum(usage[:-1], usage[1:]) > noise)
    if bps.size:
        flips = np.sign(a_lo) * np.sign(a_hi) < 0
        big = np.maximum(np.abs(a_lo), np.abs(a_hi)) / np.maximum(bound, 1e-300)
        knot_flips = flips & (big > noise)
    busy = np.any(zeros, axis=0) | np.any(changes, axis=0)
    if bps.size:
        busy |= np.any(knot_flips, axis=0)
    per_row: list[tuple[int, list[float], list[float]]] = []
    for k in np.nonzero(busy)[0].tolist():
        roots = [float(x) for x in grid[1:-1][zeros[:, k]]]  # exact zeros on the grid
        crossings: list[int] = np.nonzero(changes[:, k])[0].tolist()

        def a_k(x: float, k: int = k) -> float:
            if kernel is not None and kernel.edges[0] <= x <= kernel.edges[-1]:
                # (one column of the interpolants, compiled: the root search's ~200 calls
                # cost ~60 µs each through the full evaluation)
                kernel_columns(kernel.edges, kernel.coef, kernel.ndeg, x, cols[k], one)
                return float(one[0])
            return float(safe_evaluate(limits, np.array([x])).a[0, k])

        off_knot = [
            _column_root(kernel, cols[k] if kernel is not None else None, a_k, i, grid, length)
            for i in crossings
        ]
        roots += off_knot
        at_knots: list[float] = []
        if bps.size:
            at_knots = [float(x) for x in bps[knot_flips[:, k]]]
            roots += at_knots  # (after the roots beside knots: see below)
        per_row.append((k, roots, at_knots))
    # the MVC and the coefficients beside each root, for all rows' roots at once
    values = _RootValues(limits, kernel, h, cusps)
    values.prepare(
        [r for _, roots, _ in per_row for r in roots if s_start + 2 * h < r < s_end - 2 * h]
    )
    for k, roots, at_knots in per_row:
        found: list[float] = []  # roots off a knot that are singular points
        done_knots: list[float] = []  # knots whose one-sided singular points are made
        for root in roots:
            if not s_start + 2 * h < root < s_end - 2 * h:
                continue
            if any(abs(root - x) <= 1e-9 * length for x in cusps):
                continue
            # a sign change across a knot that a singular point just beside it explains is
            # that point (a is continuous on a C¹ path; only b = M q″ + … jumps at a knot)
            if root in at_knots and any(1e-9 * length < abs(root - y) <= 2 * h for y in found):
                continue
            knot = _knot_of_root(limits, root, k, h, cusps, noise * bound[k], length)
            if knot is not None:  # on a knot, where b (q″) jumps: one-sided
                if knot in done_knots:
                    continue
                done_knots.append(knot)
                point = _knot_singular(limits, knot, k, h)
                if point is not None:
                    out.append(point)
                continue
            v = values.mvc(root)
            if not (np.isfinite(v) and v > 0):
                continue
            side, c3 = values.beside(root)
            at = 0 if side else 1
            # the MVC there must be the row's own static bound, b v² + d v + c = lo or hi
            b1, c1, d1 = float(c3.b[at, k]), float(c3.c[at, k]), float(c3.d[at, k])
            static = b1 * v * v + d1 * v + c1
            scale = abs(b1 * v * v) + abs(d1 * v) + abs(c1) + 1e-300
            if min(abs(static - limits.hi[k]), abs(static - limits.lo[k])) > 1e-6 * scale:
                continue
            xp = _crossing_slope(c3, k, side, h, v)
            if xp is None:
                continue
            found.append(root)
            out.append(
                SwitchPoint(
                    root,
                    v,
                    "singular",
                    f"a of {limits.names[k]} vanishes",
                    sdd=float(xp / 2),
                    row=int(k),
                )
            )
    return out


def find_switch_points(
    limits: ProjectedLimits,
    s_start: float,
    s_end: float,
    *,
    extra: FloatArray | None = None,
    cusps: list[float] | None = None,
    known: _Profile | None = None,
    deferred: list[Deferred] | None = None,
) -> list[SwitchPoint]:
    """All candidate switch points on ``[s_start, s_end]`` (see the module docstring);
    ``cusps`` from :func:`find_cusps`; ``known``, the MVC already sampled at some of the
    points (a :func:`boundary_profile`, its ``s`` increasing), is not sampled again.  With
    a list ``deferred``, the kinks, velocity kinks, transitions and velocity switch points are
    appended to it unlocated (:class:`Deferred`; their :meth:`Deferred.locate` gives what
    this would have returned for them but for coinciding with another candidate, see
    :func:`rank`) instead of being located and returned."""
    length = s_end - s_start
    # each breakpoint enters as its two one-sided neighbours, so that every sampling interval
    # lies on one stretch (the coefficients may jump at a knot, and a value exactly on it
    # belongs to one side only)
    bps = limits.breakpoints
    grid = np.unique(
        np.concatenate(
            [
                sampling(limits, s_start, s_end),
                np.nextafter(bps, -np.inf),
                np.nextafter(bps, np.inf),
                np.zeros(0) if extra is None else extra,
            ]
        )
    )
    grid = grid[~np.isin(grid, bps)]
    grid = grid[(grid >= s_start) & (grid <= s_end)]
    prof = _profile_reusing(limits, grid, known)
    prof_value = prof.value  # (the MVC on the grid: made once, not per deferred candidate)
    out: list[SwitchPoint] = []
    h = 1e-6 * length

    pending: list[tuple[float, str, str]] = []

    def add(s: float, kind: str, detail: str = "") -> None:
        if s_start < s < s_end:
            pending.append((s, kind, detail))

    def made() -> list[SwitchPoint]:
        """The candidates with the MVC at them (at a breakpoint, where the MVC may jump,
        the lower of its one-sided values), and positive there."""
        points = [s for s, _, _ in pending] + [
            float(np.nextafter(s, side))
            for s, kind, _ in pending
            if kind == "breakpoint"
            for side in (-np.inf, np.inf)
        ]
        mvc = _mvc_values(limits, points)
        done = []
        for s, kind, detail in pending:
            value = min(mvc[s])
            if kind == "breakpoint":
                for side in (-np.inf, np.inf):
                    value = min(value, *mvc[float(np.nextafter(s, side))])
            if np.isfinite(value) and value > 0:
                done.append(SwitchPoint(s, value, kind, detail))
        return done

    def beside_cusp(p: SwitchPoint) -> bool:
        """On a cusp, or inside its bridge (see below)."""
        return any(p.s == x or abs(p.s - x) < h for x in cusps or [])

    def later(kind: str, i: int, where: Callable[[], float | None], detail: str = "") -> None:
        """The candidate of ``kind`` between ``grid[i]`` and ``grid[i + 1]``, which
        ``where()`` locates (``None``: none there): located now, or deferred."""

        def resolve() -> SwitchPoint | None:
            x = where()
            if x is None or not s_start < x < s_end:
                return None
            value = min(_mvc_values(limits, [x])[x])
            p = SwitchPoint(x, value, kind, detail)
            return p if np.isfinite(value) and value > 0 and not beside_cusp(p) else None

        if deferred is None:
            x = where()
            if x is not None:
                add(x, kind, detail)
            return
        ends = prof_value[i : i + 2]
        low = math.nan if np.any(np.isnan(ends)) else float(np.min(ends))  # (NaN: located)
        deferred.append(Deferred(kind, float(grid[i]), float(grid[i + 1]), low, resolve))

    acc_binding = prof.mvc_acc < prof.vlc
    # tangent points of the acceleration MVC (within stretches set by one pair of rows)
    inner = (grid > s_start + h) & (grid < s_end - h)
    g = np.full(grid.shape, np.nan)
    inside = _Profile(
        grid[inner], prof.mvc_acc[inner], prof.vlc[inner], prof.pair[inner], prof.vrow[inner],
        compiled=prof.compiled, columns=None if prof.columns is None else prof.columns[inner],
    )  # fmt: skip
    g[inner] = _tangent_function(limits, grid[inner], h, inside)
    for bp in limits.breakpoints:  # a stencil across a knot sees the MVC's jump, not a slope
        g[np.abs(grid - bp) <= 1.5 * h] = np.nan
    same_pair = np.all(prof.pair[:-1] == prof.pair[1:], axis=1)
    both_acc = acc_binding[:-1] & acc_binding[1:]
    with np.errstate(invalid="ignore"):
        falls = np.isfinite(g[:-1]) & np.isfinite(g[1:]) & (g[:-1] > 0) & (g[1:] <= 0)
    for i in np.nonzero(both_acc & same_pair & falls)[0]:
        try:
            root = float(
                brentq_or_bisect(
                    lambda x: float(_tangent_function(limits, np.array([x]), h)[0]),
                    grid[i],
                    grid[i + 1],
                    xtol=4 * _EPS * max(abs(grid[i]), length),
                )
            )
        except ValueError:  # NaN inside (the MVC infinite to round-off there)
            continue
        add(root, "tangent")

    # kinks: the pair of rows setting the acceleration MVC changes; the binding velocity
    # row changes; the MVC changes between its acceleration and velocity parts
    def pair_key(x: FloatArray) -> NDArray[Any]:
        pair = boundary_profile(limits, x).pair
        return np.asarray(pair[:, 0] * (limits.m + 1) + pair[:, 1])

    def vrow_key(x: FloatArray) -> NDArray[Any]:
        return np.asarray(boundary_profile(limits, x).vrow)

    def binding_key(x: FloatArray) -> NDArray[Any]:
        p = boundary_profile(limits, x)
        return np.asarray(p.mvc_acc < p.vlc)

    both_vel = ~acc_binding[:-1] & ~acc_binding[1:]
    kinks = both_acc & ~same_pair
    vkinks = both_vel & (prof.vrow[:-1] != prof.vrow[1:])
    transitions = acc_binding[:-1] != acc_binding[1:]
    kernel = compiled_kernel(limits)

    no_rows = np.zeros(0, dtype=np.int64)

    def locate(
        mode: int,
        keys: Callable[[FloatArray], NDArray[Any]],
        a: float,
        b: float,
        rows: NDArray[np.int64] = no_rows,
    ) -> float:
        """Where the key ``mode`` of :func:`toptrack.solver.kernel.profile_key` (of the rows
        ``rows`` for mode 0; ``keys`` on the numpy path) changes between ``a`` and ``b``."""
        if kernel is None or not _inside(kernel, np.array([a, b])):
            return _bisect(keys, a, b)
        bisect_key = kernel_module().bisect_key

        k = kernel
        return float(
            bisect_key(
                k.edges, k.coef, k.ndeg, k.m, k.r, k.lo, k.hi, k.elo, k.ehi, rows, mode, a, b
            )
        )

    def kink(i: int) -> float:
        """Where the pair setting the MVC changes between ``grid[i]`` and ``grid[i + 1]``:
        bisected on the MVC of the (at most four) rows of the two pairs alone, which is
        checked on every pair either side of the result; else on every pair."""
        a, b = float(grid[i]), float(grid[i + 1])
        rows = np.unique(np.concatenate([prof.pair[i], prof.pair[i + 1]]))
        if kernel is None or rows.min() < 0 or not _inside(kernel, np.array([a, b])):
            return locate(1, pair_key, a, b)
        kink_locate = kernel_module().kink_locate

        k, out = kernel, np.empty(1)
        status = kink_locate(
            k.edges, k.coef, k.ndeg, k.m, k.r, k.lo, k.hi, k.elo, k.ehi, rows, a, b, length, out
        )
        if status == 0:
            return float(out[0])
        if status == 1:
            return locate(1, pair_key, a, b)
        # (the MVC NaN beside it: the check as boundary_profile makes it, on the direct path)
        x = float(out[0])
        delta = 64 * _EPS * max(abs(x), length)
        ends = np.array([max(x - delta, a), min(x + delta, b)])
        few = _rows_pair_key(kernel, rows, limits.m)(ends)
        if few[0] != few[1] and np.array_equal(pair_key(ends), few):
            return x
        return locate(1, pair_key, a, b)

    for i in np.nonzero(kinks | vkinks | transitions)[0]:
        a, b = float(grid[i]), float(grid[i + 1])
        if kinks[i]:
            later("kink", int(i), partial(kink, int(i)))
        if vkinks[i]:
            later("velocity kink", int(i), partial(locate, 2, vrow_key, a, b))
        if transitions[i]:
            later("transition", int(i), partial(locate, 3, binding_key, a, b))
    # velocity switch points: following the VLC becomes possible again
    vel = ~acc_binding & np.isfinite(prof.vlc)
    if np.any(vel):
        f = _velocity_function(limits, grid, prof)
        with np.errstate(invalid="ignore"):
            rises = (f[:-1] < 0) & (f[1:] >= 0)
        same_vrow = prof.vrow[:-1] == prof.vrow[1:]

        def velocity_root(i: int) -> float | None:
            try:
                return float(
                    brentq_or_bisect(
                        lambda x: float(_velocity_function(limits, np.array([x]))[0]),
                        grid[i],
                        grid[i + 1],
                        xtol=4 * _EPS * max(abs(grid[i]), length),
                    )
                )
            except ValueError:  # NaN inside
                return None

        for i in np.nonzero(vel[:-1] & vel[1:] & same_vrow & rises)[0]:
            later("velocity", int(i), partial(velocity_root, int(i)))
    for bp in limits.breakpoints:
        add(float(bp), "breakpoint")
    out += made()
    out += _singular_points(
        limits, grid, s_start, s_end, cusps, prof.columns if prof.compiled else None
    )
    # at coinciding candidates keep the singular one (it carries the crossing slope), then a
    # breakpoint (it carries the lower of the MVC's one-sided values, where a candidate found
    # just beside a knot carries one side's); a cusp replaces every other candidate there
    out = [p for p in out if p.kind == "cusp" or not any(p.s == x for x in cusps or [])]
    # inside a cusp's bridge (within h of it, where the rows' inertia vanishes and the MVC
    # runs to round-off-sized values) the cusp's halves and bridges make the profile: the
    # MVC's kinks, tangent and velocity points there are round-off (their curves end at once,
    # or chatter between rows for a thousand pieces)
    out = [p for p in out if p.kind in ("cusp", "singular", "breakpoint") or not beside_cusp(p)]
    out.sort(key=lambda p: (p.s, p.kind not in ("singular", "cusp"), p.side))
    unique: list[SwitchPoint] = []
    for p in out:
        if p.kind == "cusp" and unique and unique[-1].kind == "cusp" and p.s == unique[-1].s:
            unique.append(p)  # its other half
        elif not unique or not coincide(p, unique[-1], length):
            unique.append(p)
        elif rank(p) < rank(unique[-1]):
            unique[-1] = p
    return unique
