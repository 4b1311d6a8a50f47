"""The compiled inner loop of an extremal curve (issue 6: speed).

An extremal curve spends almost all of its time in three places: Verner 9(8) steps of
``d/dt (σ, ṡ) = (ṡ, s̈)`` with one row at its bound, the re-steps of each step's continuous
extension (:mod:`toptrack.integrate.rk`), and the scan of every row's slack on that extension
for the next change of the active row (:mod:`toptrack.solver.curves`).  Written in numpy they
cost ~40–110 µs of interpreter work per right-hand side, for a few flops each.

This module does the same arithmetic, in the same order of decisions, compiled by numba
(``cache=True``: the machine code is kept on disk beside this file, so the one-time compile of
a few seconds happens once per installation, not per process) — with one difference: away from
events a step's continuous extension is Verner's own (ten more stages, :func:`extension_nodes`)
at ``rtol ≤ 1e-8`` and a Hermite interpolant of three re-steps (:func:`hermite_nodes`) at looser
tolerances, instead of fifteen re-steps; and a clear crossing of a limit or of another curve
on those is located on direct re-steps to where its function vanishes (:func:`exact_root`,
two or three of them), not on fifteen re-steps to every anchor.  Numba's cache sees changes to
this file only: the Verner tableau and the Chebyshev–Lobatto anchors are baked into the
machine code as constants, and Brent's iteration (:mod:`toptrack.integrate.scalar`) is
compiled into it, so after editing either of those modules remove
``toptrack/solver/__pycache__/kernel.*.nb[ic]`` (or touch this file).  It works on the Chebyshev
interpolants of :class:`toptrack.limits.approximation.ChebyshevLimits` (evaluated by
Clenshaw's recurrence) and knows nothing of robots.  Everything that is not per-step
arithmetic — which row becomes active at an event, why a curve ends, where exactly another
curve is crossed (``meet``) — stays in :func:`toptrack.solver.curves.integrate_curve`, which
takes the steps of a piece from :func:`run_steps`: runs of :func:`step_scan` in one call, up to
the first step with an event or with another curve at or below it on its extension.

The switch-point search (:mod:`toptrack.solver.switch_points`) uses the same interpolants
here for its sampling of the MVC (:func:`profile_points`), its tangent and velocity functions
(:func:`tangent_values`, :func:`velocity_values`) and the bisection of its kinks
(:func:`bisect_key`).

This module (and numba with it) is imported only when a curve is first integrated, so
``import toptrack`` stays light; without numba, with ``TOPTRACK_NO_JIT=1`` in the
environment, or with ``jit="off"`` (:mod:`toptrack.solver.jit`) the pure-numpy path is used,
with the same results to a tenth of the tolerance (the numpy path's steps use exact re-steps
for their continuous extension and hold a knot's value past it, see :func:`accel`).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any, TypeVar, cast

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..integrate.rk import DENSE_NODES, DENSE_WEIGHTS, Step
from ..integrate.scalar import BRENT_WORK, brent_advance, brent_work
from ..integrate.tableaus import VERNER98, VERNER98_DENSE
from .jit import jit_enabled

__all__ = [
    "KIND_BREAKPOINT",
    "KIND_PATH_END",
    "KIND_ROW",
    "KIND_STALL",
    "KIND_VROW",
    "Kernel",
    "KernelPiece",
    "KernelStep",
    "bisect_key",
    "curve_locate",
    "envelope_velocity",
    "first_failure",
    "invert_one",
    "mvc_pairs",
    "mvc_point",
    "pair_mvc",
    "profile_points",
    "profile_rows",
    "rest_flags",
    "run_steps",
    "tangent_values",
    "velocity_known",
    "velocity_values",
]

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]

KIND_ROW, KIND_VROW, KIND_STALL, KIND_PATH_END, KIND_BREAKPOINT = 0, 1, 2, 3, 4
_CHEB, _CHEB_W = DENSE_NODES, DENSE_WEIGHTS  # (the anchors of every step's extension)
_DENSE = _CHEB.size - 1
_TAB_A = np.ascontiguousarray(VERNER98.a)
_TAB_B = np.ascontiguousarray(VERNER98.b)
_TAB_E = np.ascontiguousarray(VERNER98.e)
_TAB_C = np.ascontiguousarray(VERNER98.c)
_ORDER = VERNER98.order
_MARGIN = 1.0 / 16.0  # extrapolation allowed beyond the path's ends, in stretch lengths
# interior points of the Hermite continuous extension (Chebyshev–Lobatto points of degree 4)
_HERMITE_THETA = 0.5 - 0.5 * np.cos(np.pi * np.arange(1, 4) / 4.0)
# (re-steps from the step's first stage, then f at their ends, and at the step's end)
_HERMITE_EVALS = _HERMITE_THETA.size * VERNER98.b.size + 1
# the continuous extension of Verner's pair: its ten extra stages and their weights at the
# anchors (toptrack.integrate.tableaus.VERNER98_DENSE)
_EXT_A = np.ascontiguousarray(VERNER98_DENSE.a)
_EXT_W = np.ascontiguousarray(VERNER98_DENSE.weights)
_EXT_EVALS = VERNER98_DENSE.a.shape[0]
# on the Hermite anchors an event function (or a crossing) within this many rtol of its size
# on the step is decided on the exact re-steps (the anchors differ by ≲ 0.1 of the error scale)
_SUSPECT = 16.0
# at rtol ≤ _EXTENSION_RTOL an event-free step's anchors are Verner's continuous extension
# instead (10 evaluations instead of 49; within ~1.4–1.7 error scales of the exact re-steps
# at rtol 1e-10 … 1e-8, ~0.1 for Hermite's, so the margin is 30× theirs): see extension_nodes
_EXTENSION_RTOL = 1e-8
_SUSPECT_EXTENSION = 480.0

_EPS = float(np.finfo(float).eps)
_NOISE = 64.0 * _EPS

_F = TypeVar("_F", bound=Callable[..., Any])
try:
    import numba

    _njit: Any = numba.njit(cache=True, error_model="numpy", nogil=True)
    HAVE_NUMBA = True
except ImportError:  # pragma: no cover - numba is a dependency
    _njit = None
    HAVE_NUMBA = False


def _jit(fn: _F) -> _F:
    """Compile ``fn`` with numba (machine code cached on disk), or leave it as Python."""
    return cast(_F, _njit(fn)) if _njit is not None else fn


def _inline(fn: _F) -> _F:
    """:func:`_jit`, inlined into its compiled callers (numba's ``inline="always"``): for
    the small functions of the event scan's inner loop, called ~600 times a step."""
    if _njit is None:
        return fn
    return cast(_F, numba.njit(cache=True, error_model="numpy", nogil=True, inline="always")(fn))


_brent_work = _jit(brent_work)
_brent_advance = _jit(brent_advance)
eps = _EPS
noise = _NOISE
tab_a, tab_b, tab_e, tab_c = _TAB_A, _TAB_B, _TAB_E, _TAB_C
ext_a, ext_w = _EXT_A, _EXT_W
extension_rtol = _EXTENSION_RTOL
suspect_hermite, suspect_extension = _SUSPECT, _SUSPECT_EXTENSION
cheb, cheb_w = _CHEB, _CHEB_W
order = _ORDER
margin = _MARGIN
EXTEND = 0.25
"""How far past a window's edge (a breakpoint) the right-hand side continues the window's
last stretch, in widths of that stretch (see :func:`accel`)."""
nan = math.nan
inf = math.inf


@_jit
def stretch(edges: FloatArray, s: float) -> int:
    n = edges.size - 1
    if s >= edges[n]:
        return n - 1
    if s < edges[0]:
        return 0
    lo, hi = 0, n
    while hi - lo > 1:
        mid = (lo + hi) // 2
        if edges[mid] <= s:
            lo = mid
        else:
            hi = mid
    return lo


@_jit
def position(edges: FloatArray, s: float) -> tuple[int, float]:
    """The stretch ``k`` of ``s`` and its position ``x`` on it (−1 … 1 inside)."""
    k = stretch(edges, s)
    lo, hi = edges[k], edges[k + 1]
    return k, (2.0 * s - (lo + hi)) / (hi - lo)


@_jit
def columns(
    edges: FloatArray,
    coef: FloatArray,
    ndeg: IntArray,
    s: float,
    cols: IntArray,
    out: FloatArray,
) -> None:
    """Clenshaw's recurrence for the columns ``cols`` at ``s`` (NaN far off the path): four
    columns' recurrences interleaved at a time (independent chains, ~2.5× faster than one
    after the other; each column's arithmetic is the same)."""
    k, x = position(edges, s)
    if not (abs(x) <= 1.0 + 2.0 * margin):
        for i in range(cols.size):
            out[i] = nan
        return
    clenshaw(coef, ndeg[k], k, x, cols, out)


@_jit
def clenshaw(coef: FloatArray, n: int, k: int, x: float, cols: IntArray, out: FloatArray) -> None:
    """Stretch ``k``'s Chebyshev series (``n`` terms) of the columns ``cols`` at ``x``."""
    nc = cols.size
    x2 = 2.0 * x
    for i0 in range(0, nc, 4):
        c0 = cols[i0]
        c1 = cols[min(i0 + 1, nc - 1)]
        c2 = cols[min(i0 + 2, nc - 1)]
        c3 = cols[min(i0 + 3, nc - 1)]
        a1 = a2 = b1 = b2 = d1 = d2 = e1 = e2 = 0.0
        for j in range(n - 1, 0, -1):
            ta = x2 * a1 - a2 + coef[k, j, c0]
            a2 = a1
            a1 = ta
            tb = x2 * b1 - b2 + coef[k, j, c1]
            b2 = b1
            b1 = tb
            tc = x2 * d1 - d2 + coef[k, j, c2]
            d2 = d1
            d1 = tc
            td = x2 * e1 - e2 + coef[k, j, c3]
            e2 = e1
            e1 = td
        out[i0] = x * a1 - a2 + coef[k, 0, c0]
        if i0 + 1 < nc:
            out[i0 + 1] = x * b1 - b2 + coef[k, 0, c1]
        if i0 + 2 < nc:
            out[i0 + 2] = x * d1 - d2 + coef[k, 0, c2]
        if i0 + 3 < nc:
            out[i0 + 3] = x * e1 - e2 + coef[k, 0, c3]


@_jit
def basis(edges: FloatArray, ndeg: IntArray, s: float, t: FloatArray) -> int:
    """The Chebyshev basis ``T_j(x)`` at ``s`` in ``t[:n]`` (three-term recurrence; ``x`` the
    position of ``s`` on its stretch): returns the stretch ``k``, and −1 (``t`` untouched)
    far off the path, where the interpolants are NaN."""
    k, x = position(edges, s)
    if not (abs(x) <= 1.0 + 2.0 * margin):
        return -1
    n = ndeg[k]
    t[0] = 1.0
    if n > 1:
        t[1] = x
    x2 = 2.0 * x
    for j in range(2, n):
        t[j] = x2 * t[j - 1] - t[j - 2]
    return k


@_jit
def column_root(
    edges: FloatArray,
    coef: FloatArray,
    ndeg: IntArray,
    col: IntArray,
    a: float,
    b: float,
    xtol: float,
) -> float:
    """``switch_points._root`` of the column ``col`` (one index) between ``a`` and ``b``,
    compiled: its values from :func:`columns` (bitwise the Python search's ``a_k``), an end
    where they do not change sign or one is 0 (the nearer to zero, ``a`` on a tie), else
    Brent's method (:func:`~toptrack.integrate.scalar.brentq`, ``rtol = 4ε``, 100
    iterations).  NaN where the Python search would raise (a NaN value inside, no
    convergence): the caller runs it to say so."""
    out = np.empty(1)
    columns(edges, coef, ndeg, a, col, out)
    fa = out[0]
    columns(edges, coef, ndeg, b, col, out)
    fb = out[0]
    if fa == 0.0 or fb == 0.0 or (fa > 0.0) == (fb > 0.0) or math.isnan(fa) or math.isnan(fb):
        return a if abs(fa) <= abs(fb) or math.isnan(fb) else b
    w = np.empty(BRENT_WORK)
    _brent_work(w, a, b, fa, fb, xtol, 4.0 * eps)
    for _ in range(100):
        if _brent_advance(w):
            return float(w[1])
        columns(edges, coef, ndeg, w[1], col, out)
        if math.isnan(out[0]):
            return nan
        w[4] = out[0]
    return nan


@_jit
def every_column(
    edges: FloatArray, coef: FloatArray, ndeg: IntArray, s: float, out: FloatArray
) -> None:
    """Every column at ``s`` (NaN far off the path): the basis (:func:`basis`), then the sum
    ``Σ_j T_j c_j`` over contiguous rows of ``coef`` — vectorized over the columns, ~3× faster
    than Clenshaw's recurrence per column: the event scan's form.  Each column's value is
    bitwise that of :func:`some_columns` (the same products, summed in the same order); it
    differs from :func:`columns` and :func:`all_columns` at round-off, which is why the
    switch-point search, whose sampling and bisections must agree, uses those."""
    t = np.empty(coef.shape[1])
    k = basis(edges, ndeg, s, t)
    ncol = coef.shape[2]
    if k < 0:
        for i in range(ncol):
            out[i] = nan
        return
    for i in range(ncol):
        out[i] = 0.0
    for j in range(ndeg[k]):
        tj = t[j]
        for i in range(ncol):
            out[i] += tj * coef[k, j, i]


@_jit
def all_columns(
    edges: FloatArray, coef: FloatArray, ndeg: IntArray, s: float, out: FloatArray
) -> None:
    """:func:`columns` for every column: Clenshaw's recurrence over contiguous rows of
    ``coef`` (each column's arithmetic that of :func:`columns`, so the MVC sampled here and
    the MVC of a few rows, :func:`profile_rows` and :func:`pair_mvc`, agree bitwise)."""
    ncol = coef.shape[2]
    all_columns_with(edges, coef, ndeg, s, out, np.empty(ncol), np.empty(ncol))


@_jit
def all_columns_with(
    edges: FloatArray,
    coef: FloatArray,
    ndeg: IntArray,
    s: float,
    out: FloatArray,
    c1: FloatArray,
    c2: FloatArray,
) -> None:
    """:func:`all_columns` with the scratch rows ``c1``, ``c2`` (one column each) given: a
    loop over many points allocates them once."""
    k, x = position(edges, s)
    ncol = coef.shape[2]
    if not (abs(x) <= 1.0 + 2.0 * margin):
        for i in range(ncol):
            out[i] = nan
        return
    x2 = 2.0 * x
    for i in range(ncol):
        c1[i] = 0.0
        c2[i] = 0.0
    # two terms a pass, the two partial sums trading places (b_j into c2, then b_j−1 into
    # c1): the same arithmetic as one term a pass with its copy, half the memory traffic
    j = ndeg[k] - 1
    while j >= 2:
        for i in range(ncol):
            c2[i] = x2 * c1[i] - c2[i] + coef[k, j, i]
        for i in range(ncol):
            c1[i] = x2 * c2[i] - c1[i] + coef[k, j - 1, i]
        j -= 2
    if j == 1:
        for i in range(ncol):
            tmp = x2 * c1[i] - c2[i] + coef[k, 1, i]
            c2[i] = c1[i]
            c1[i] = tmp
    for i in range(ncol):
        out[i] = x * c1[i] - c2[i] + coef[k, 0, i]


@_jit
def points_every_column(
    edges: FloatArray, coef: FloatArray, ndeg: IntArray, s: FloatArray, out: FloatArray
) -> None:
    """:func:`every_column` at each of the points ``s`` (into the rows of ``out``): the
    interpolated rows at a few points for the Python side (``ChebyshevLimits.evaluate``),
    ~30× cheaper than numpy there and bitwise the values the event scan sees."""
    for i in range(s.size):
        every_column(edges, coef, ndeg, s[i], out[i])


@_jit
def some_columns(
    edges: FloatArray,
    coef: FloatArray,
    ndeg: IntArray,
    s: float,
    cols: IntArray,
    out: FloatArray,
) -> None:
    """:func:`every_column` for the columns ``cols`` only, bitwise the same values (an event
    located on one event function must see the values the scan of all of them saw)."""
    t = np.empty(coef.shape[1])
    k = basis(edges, ndeg, s, t)
    if k < 0:
        for i in range(cols.size):
            out[i] = nan
        return
    for i in range(cols.size):
        col = cols[i]
        acc = 0.0
        for j in range(ndeg[k]):
            acc += t[j] * coef[k, j, col]
        out[i] = acc


@_jit
def clip(s: float, wlo: float, whi: float) -> float:
    if s < wlo:
        return wlo
    if s > whi:
        return whi
    return s


@_jit
def accel(
    edges: FloatArray,
    coef: FloatArray,
    ndeg: IntArray,
    acols: IntArray,
    order_: int,
    bound: float,
    origin: float,
    wlo: float,
    whi: float,
    sigma: float,
    sd: float,
    buf: FloatArray,
) -> float:
    """``s̈`` with the active row at its bound (``order_ = 2``: columns a, b, c, d of the
    row; ``1``: columns e, e′ of the followed velocity row — ``bound`` is then that row's
    bound B, ``e ṡ = B``, which only :func:`on_velocity_limit` uses).

    Beyond the window ``[wlo, whi]`` (the stretch between two breakpoints the curve is on)
    the window's last stretch's series is continued, up to :data:`EXTEND` of its width (NaN
    further: the step shrinks): a step across a breakpoint sees one smooth right-hand side,
    and the breakpoint is located as an event (the step is cut there; its part before the
    knot depends on the continuation only through the smoothness the step's error control
    checks)."""
    if not active_values(edges, coef, ndeg, acols, origin, wlo, whi, sigma, buf):
        return nan
    if order_ == 2:
        return float((bound - buf[1] * sd * sd - buf[3] * sd - buf[2]) / buf[0])
    return float(-buf[1] * sd * sd / buf[0])


@_jit
def active_values(
    edges: FloatArray,
    coef: FloatArray,
    ndeg: IntArray,
    acols: IntArray,
    origin: float,
    wlo: float,
    whi: float,
    sigma: float,
    buf: FloatArray,
) -> bool:
    """The active columns ``acols`` at ``s = origin + σ`` into ``buf``, as :func:`accel`
    takes them (the window's last stretch continued beyond it); ``False`` where they are
    NaN (``σ`` NaN, or further than :data:`EXTEND` beyond the window)."""
    s = origin + sigma
    if math.isnan(s):
        return False
    if wlo <= s <= whi:
        columns(edges, coef, ndeg, s, acols, buf)
        return True
    k, x = position(edges, clip(s, wlo, whi))
    lo, hi = edges[k], edges[k + 1]
    x = (2.0 * s - (lo + hi)) / (hi - lo)
    if abs(x) <= 1.0 + 2.0 * EXTEND:
        clenshaw(coef, ndeg[k], k, x, acols, buf)
        return True
    return False


@_jit
def on_velocity_limit(
    edges: FloatArray,
    coef: FloatArray,
    ndeg: IntArray,
    acols: IntArray,
    bound: float,
    origin: float,
    wlo: float,
    whi: float,
    sigma: float,
    sd: float,
    buf: FloatArray,
) -> float:
    """``ṡ`` on the followed velocity limit at ``σ``: ``bound / e`` of the row (columns
    ``acols`` = e, e′), the state projected back onto the curve ``e ṡ = bound`` its ODE
    ``s̈ = −e′ṡ²/e`` keeps only to the integrator's error (which would leave the limit
    violated by ~rtol); ``sd`` itself where that is not a finite ``ṡ ≥ 0``."""
    if not active_values(edges, coef, ndeg, acols, origin, wlo, whi, sigma, buf):
        return sd
    e = buf[0]
    if e == 0.0:
        return sd
    v = bound / e
    return v if (math.isfinite(v) and v >= 0.0) else sd


@_jit
def project_points(
    edges: FloatArray,
    coef: FloatArray,
    ndeg: IntArray,
    acols: IntArray,
    bound: float,
    origin: float,
    wlo: float,
    whi: float,
    y: FloatArray,
    first: int,
) -> None:
    """Every state ``y[:, i]`` (``(2, N)``, ``i ≥ first``) of a piece following a velocity
    limit onto it (:func:`on_velocity_limit`): the continuous extension's values between its
    anchors too, whose interpolation of ``ṡ = bound / e`` is off it by up to ~1e-9 on long
    steps."""
    buf = np.empty(acols.size)
    for i in range(first, y.shape[1]):
        y[1, i] = on_velocity_limit(
            edges, coef, ndeg, acols, bound, origin, wlo, whi, y[0, i], y[1, i], buf
        )


@_jit
def project_nodes(
    edges: FloatArray,
    coef: FloatArray,
    ndeg: IntArray,
    acols: IntArray,
    order_: int,
    bound: float,
    origin: float,
    wlo: float,
    whi: float,
    node: FloatArray,
) -> None:
    """On a piece following a velocity limit (``order_ = 1``), every anchor but the first
    (the step's start: a projected end, or where the piece began on the limit — to the
    event's noise allowance) onto the limit (:func:`on_velocity_limit`)."""
    if order_ == 1:
        project_points(edges, coef, ndeg, acols, bound, origin, wlo, whi, node, 1)


@_jit
def accel_points(
    edges: FloatArray,
    coef: FloatArray,
    ndeg: IntArray,
    acols: IntArray,
    order_: int,
    bound: float,
    origin: float,
    wlo: float,
    whi: float,
    sigma: FloatArray,
    sd: FloatArray,
    out: FloatArray,
) -> None:
    """:func:`accel` at each state ``(σ[i], ṡ[i])``."""
    buf = np.empty(4)
    for i in range(sigma.size):
        out[i] = accel(
            edges, coef, ndeg, acols, order_, bound, origin, wlo, whi, sigma[i], sd[i], buf
        )


@_jit
def dense_points(node: FloatArray, t0: float, h: float, t: FloatArray, out: FloatArray) -> None:
    """:func:`dense` at the times ``t`` of the step ``[t0, t0 + h]`` (``out`` is ``(2, N)``):
    ``rk.barycentric`` compiled."""
    st = np.empty(2)
    for i in range(t.size):
        dense(node, (t[i] - t0) / h, st)
        out[0, i] = st[0]
        out[1, i] = st[1]


@_jit
def rk(
    edges: FloatArray,
    coef: FloatArray,
    ndeg: IntArray,
    acols: IntArray,
    order_: int,
    bound: float,
    origin: float,
    wlo: float,
    whi: float,
    ys: float,
    yv: float,
    h: float,
    out: FloatArray,
    buf: FloatArray,
    kk: FloatArray,
    first: int,
) -> None:
    """One Verner 9(8) step from ``(σ, ṡ) = (ys, yv)``: ``out = (σ₁, ṡ₁, err_σ, err_ṡ)``.
    ``first = 1``: ``kk[0]`` already holds the first stage, ``(ṡ, s̈)`` at the start (it does
    not depend on ``h``: a re-step from the same state, the same values bitwise)."""
    stages = tab_b.size
    for i in range(first, stages):
        ss = 0.0
        sv = 0.0
        for j in range(i):
            aij = tab_a[i, j]
            if aij != 0.0:
                ss += aij * kk[j, 0]
                sv += aij * kk[j, 1]
        zs = ys + h * ss
        zv = yv + h * sv
        kk[i, 0] = zv
        kk[i, 1] = accel(edges, coef, ndeg, acols, order_, bound, origin, wlo, whi, zs, zv, buf)
    bs = 0.0
    bv = 0.0
    es = 0.0
    ev = 0.0
    for i in range(stages):
        bs += tab_b[i] * kk[i, 0]
        bv += tab_b[i] * kk[i, 1]
        es += tab_e[i] * kk[i, 0]
        ev += tab_e[i] * kk[i, 1]
    out[0] = ys + h * bs
    out[1] = yv + h * bv
    out[2] = h * es
    out[3] = h * ev


@_jit
def rk_nodes(
    edges: FloatArray,
    coef: FloatArray,
    ndeg: IntArray,
    acols: IntArray,
    order_: int,
    bound: float,
    origin: float,
    wlo: float,
    whi: float,
    ys: float,
    yv: float,
    h: float,
    y1s: float,
    y1v: float,
    out: FloatArray,
) -> None:
    """The continuous extension's anchors: re-steps to the Chebyshev–Lobatto points."""
    buf = np.empty(4)
    kk = np.empty((tab_b.size, 2))
    res = np.empty(4)
    out[0, 0] = ys
    out[1, 0] = yv
    for j in range(1, cheb.size - 1):
        rk(
            edges,
            coef,
            ndeg,
            acols,
            order_,
            bound,
            origin,
            wlo,
            whi,
            ys,
            yv,
            cheb[j] * h,
            res,
            buf,
            kk,
            0 if j == 1 else 1,  # (the first stage once: the same start for every re-step)
        )
        out[0, j] = res[0]
        out[1, j] = res[1]
    out[0, cheb.size - 1] = y1s
    out[1, cheb.size - 1] = y1v
    project_nodes(edges, coef, ndeg, acols, order_, bound, origin, wlo, whi, out)


@_jit
def dense(node: FloatArray, theta: float, out: FloatArray) -> None:
    """Barycentric interpolation of the anchors at ``θ`` ∈ [0, 1]."""
    num0 = 0.0
    num1 = 0.0
    den = 0.0
    for j in range(cheb.size):
        diff = theta - cheb[j]
        if diff == 0.0:
            out[0] = node[0, j]
            out[1] = node[1, j]
            return
        w = cheb_w[j] / diff
        num0 += w * node[0, j]
        num1 += w * node[1, j]
        den += w
    out[0] = num0 / den
    out[1] = num1 / den


@_inline
def active_sdd(
    co: FloatArray, m: int, r: int, k: int, order_: int, bound: float, sd: float
) -> float:
    """``s̈`` of the active row ``k`` at its bound (``order_ = 2``; on a followed velocity
    limit, ``1``: ``−e′ ṡ² / e``) from every column's values ``co`` at the point."""
    if order_ == 2:
        return float((bound - co[m + k] * sd * sd - co[3 * m + k] * sd - co[2 * m + k]) / co[k])
    return float(-co[4 * m + r + k] * sd * sd / co[4 * m + k])


@_inline
def bound_size(lo: float, hi: float) -> float:
    """The larger magnitude of a row's finite bounds (0 if neither is)."""
    bnd = 0.0
    if math.isfinite(hi):
        bnd = abs(hi)
    if math.isfinite(lo) and abs(lo) > bnd:
        bnd = abs(lo)
    return bnd


@_inline
def row_value(
    co: FloatArray, m: int, j: int, sdd: float, sd: float, bnd: float
) -> tuple[float, float]:
    """Second-order row ``j``'s ``a s̈ + b ṡ² + d ṡ + c`` at the point, and its round-off
    scale (:data:`noise` × the terms' magnitudes and ``bnd``, :func:`bound_size`)."""
    a = co[j]
    b = co[m + j]
    c = co[2 * m + j]
    d = co[3 * m + j]
    au = a * sdd
    bv = b * sd * sd
    dv = d * sd
    val = au + bv + dv + c
    return val, noise * (abs(au) + abs(bv) + abs(dv) + abs(c) + bnd)


@_inline
def event_value(
    kind: int,
    j: int,
    side: int,
    value: float,
    val: float,
    nz: float,
    co: FloatArray,
    m: int,
    lo: FloatArray,
    hi: FloatArray,
    elo: FloatArray,
    ehi: FloatArray,
    direction: int,
    s_limit: float,
    s: float,
    sd: float,
) -> float:
    """One event function (kind, row ``j``, side, value) at the point: ``val`` and ``nz``
    are :func:`row_value` of a second-order row (``kind`` 0; unused otherwise)."""
    if kind == 0:
        if side > 0:
            return float(hi[j] - val + nz)
        return float(val - lo[j] + nz)
    if kind == 1:
        ev = co[4 * m + j] * sd
        if side > 0:
            bnd = ehi[j]
            return float(bnd - ev + noise * (abs(ev) + abs(bnd)))
        bnd = elo[j]
        return float(ev - bnd + noise * (abs(ev) + abs(bnd)))
    if kind == 2:
        return sd
    if kind == 3:
        return (s_limit - s) if direction > 0 else (s - s_limit)
    return (value - s) if direction > 0 else (s - value)


@_jit
def event_values(
    edges: FloatArray,
    coef: FloatArray,
    ndeg: IntArray,
    m: int,
    r: int,
    lo: FloatArray,
    hi: FloatArray,
    elo: FloatArray,
    ehi: FloatArray,
    active_row: int,
    order_: int,
    bound: float,
    origin: float,
    wlo: float,
    whi: float,
    kinds: IntArray,
    rows: IntArray,
    sides: IntArray,
    values: FloatArray,
    direction: int,
    s_limit: float,
    sigma: float,
    sd: float,
    co: FloatArray,
    out: FloatArray,
    only: int,
) -> None:
    """Every event function at ``(σ, ṡ)`` (``only ≥ 0``: just that one); ``≤ 0`` is an
    event.  Row slacks carry their round-off scale, as in ``curves._Events``.  (The scan of
    a step's anchors, :func:`scan_events`, computes each row's value once for its two
    sides, with the same functions.)"""
    s = origin + sigma
    k = active_row
    if only < 0:
        every_column(edges, coef, ndeg, clip(s, wlo, whi), co)
    elif kinds[only] <= 1:  # one row: its columns and the active row's
        j = rows[only]
        need = np.empty(8, dtype=np.int64)
        if kinds[only] == 0:
            need[0], need[1], need[2], need[3] = j, m + j, 2 * m + j, 3 * m + j
        else:
            need[0], need[1], need[2], need[3] = 4 * m + j, 4 * m + j, 4 * m + j, 4 * m + j
        if order_ == 2:
            need[4], need[5], need[6], need[7] = k, m + k, 2 * m + k, 3 * m + k
        else:
            need[4], need[5], need[6], need[7] = 4 * m + k, 4 * m + r + k, 4 * m + k, 4 * m + k
        vals = np.empty(8)
        some_columns(edges, coef, ndeg, clip(s, wlo, whi), need, vals)
        for i in range(8):
            co[need[i]] = vals[i]
    else:  # stall, path end, breakpoint: no coefficients
        out[only] = event_value(
            kinds[only], rows[only], sides[only], values[only], 0.0, 0.0, co, m, lo, hi, elo,
            ehi, direction, s_limit, s, sd,
        )  # fmt: skip
        return
    sdd = active_sdd(co, m, r, k, order_, bound, sd)
    first = 0 if only < 0 else only
    last = kinds.size if only < 0 else only + 1
    for i in range(first, last):
        val = nz = 0.0
        if kinds[i] == 0:
            j = rows[i]
            val, nz = row_value(co, m, j, sdd, sd, bound_size(lo[j], hi[j]))
        out[i] = event_value(
            kinds[i], rows[i], sides[i], values[i], val, nz, co, m, lo, hi, elo, ehi,
            direction, s_limit, s, sd,
        )  # fmt: skip


@_jit
def event_at(
    edges: FloatArray,
    coef: FloatArray,
    ndeg: IntArray,
    m: int,
    r: int,
    lo: FloatArray,
    hi: FloatArray,
    elo: FloatArray,
    ehi: FloatArray,
    active_row: int,
    order_: int,
    bound: float,
    origin: float,
    wlo: float,
    whi: float,
    kinds: IntArray,
    rows: IntArray,
    sides: IntArray,
    values: FloatArray,
    direction: int,
    s_limit: float,
    node: FloatArray,
    theta: float,
    e: int,
    co: FloatArray,
    g: FloatArray,
    st: FloatArray,
) -> float:
    """Event ``e`` on the continuous extension at ``θ`` (NaN → +inf: no information) — on
    a piece following a velocity limit its state projected onto the limit, as
    :class:`KernelStep` evaluates it, so that a step cut where the event is located
    (:meth:`KernelStep.truncate`) is where its function vanishes."""
    dense(node, theta, st)
    if order_ == 1:
        acols = np.empty(2, dtype=np.int64)
        acols[0] = 4 * m + active_row
        acols[1] = 4 * m + r + active_row
        buf = np.empty(2)
        st[1] = on_velocity_limit(
            edges, coef, ndeg, acols, bound, origin, wlo, whi, st[0], st[1], buf
        )
    event_values(
        edges,
        coef,
        ndeg,
        m,
        r,
        lo,
        hi,
        elo,
        ehi,
        active_row,
        order_,
        bound,
        origin,
        wlo,
        whi,
        kinds,
        rows,
        sides,
        values,
        direction,
        s_limit,
        st[0],
        st[1],
        co,
        g,
        e,
    )
    v = g[e]
    return inf if math.isnan(v) else v


@_jit
def refine_event(
    edges: FloatArray,
    coef: FloatArray,
    ndeg: IntArray,
    m: int,
    r: int,
    lo: FloatArray,
    hi: FloatArray,
    elo: FloatArray,
    ehi: FloatArray,
    active_row: int,
    order_: int,
    bound: float,
    origin: float,
    wlo: float,
    whi: float,
    kinds: IntArray,
    rows: IntArray,
    sides: IntArray,
    values: FloatArray,
    direction: int,
    s_limit: float,
    node: FloatArray,
    e: int,
    a_th: float,
    b_th: float,
    co: FloatArray,
    col: FloatArray,
    st: FloatArray,
) -> float:
    """Where event ``e`` first becomes ``≤ 0`` in the bracket ``[a_th, b_th]`` of θ (its value
    is ``≤ 0`` at the anchor ``b_th``), as ``curves._first_event``: NaN if it is not ``≤ 0``
    at ``b_th`` on the continuous extension (noise), else Brent's method (scipy's brentq,
    xtol = rtol = 4 ε) from where the event function is defined."""

    def f(theta: float) -> float:
        return event_at(
            edges, coef, ndeg, m, r, lo, hi, elo, ehi, active_row, order_, bound,
            origin, wlo, whi, kinds, rows, sides, values, direction, s_limit, node, theta, e,
            co, col, st,
        )  # fmt: skip

    fa = f(a_th)
    fb = f(b_th)
    if math.isinf(fa) and fb <= 0.0:
        # undefined at the bracket's start: move it to where it is defined
        blo, bhi = a_th, b_th
        for _ in range(80):
            mid = 0.5 * (blo + bhi)
            if math.isinf(f(mid)):
                blo = mid
            else:
                bhi = mid
        a_th = bhi
        fa = f(a_th)
    if not fa > 0.0:
        return a_th
    if not fb <= 0.0:
        return nan
    if fb == 0.0:
        return b_th
    w = np.empty(BRENT_WORK)
    _brent_work(w, a_th, b_th, fa, fb, 4.0 * eps, 4.0 * eps)
    for _ in range(100):
        if _brent_advance(w):
            break
        w[4] = f(w[1])
    return float(w[1])


@_jit
def step_scan(
    edges: FloatArray,
    coef: FloatArray,
    ndeg: IntArray,
    acols: IntArray,
    m: int,
    r: int,
    lo: FloatArray,
    hi: FloatArray,
    elo: FloatArray,
    ehi: FloatArray,
    active_row: int,
    order_: int,
    bound: float,
    origin: float,
    wlo: float,
    whi: float,
    kinds: IntArray,
    rows: IntArray,
    sides: IntArray,
    values: FloatArray,
    direction: int,
    s_limit: float,
    t: float,
    ys: float,
    yv: float,
    h_try: float,
    rtol: float,
    atol0: float,
    atol1: float,
    max_step: float,
    m_origins: FloatArray,
    m_increasing: IntArray,
    m_key_off: IntArray,
    m_keys: FloatArray,
    m_step_off: IntArray,
    m_nodes: FloatArray,
    m_t0s: FloatArray,
    m_hs: FloatArray,
    m_spans: FloatArray,
    m_slacks: FloatArray,
    node: FloatArray,
    result: FloatArray,
) -> int:
    """One accepted adaptive step from ``(t, σ, ṡ)`` with ``|h| = h_try`` first, its
    continuous extension's anchors (``node``, ``(2, 17)``: :func:`extension_nodes` at ``rtol ≤``
    :data:`_EXTENSION_RTOL`, else :func:`hermite_nodes`, or the exact re-steps of
    :func:`rk_nodes` where an event function comes near zero on those, :func:`cheap_margin`)
    and its earliest event.  Where that event is a clear crossing on the cheaper anchors
    (:func:`clear_bracket`: the exact re-steps would bracket the same event between the
    same anchors), it is located on direct re-steps instead (:func:`exact_root`, two or
    three of them instead of fifteen) and the anchors stay the cheaper ones.

    ``result`` = (t₁, σ₁, ṡ₁, next |h|, θ of the event or NaN, event index or -1,
    right-hand-side evaluations, 1 if the anchors are the exact re-steps else 0, [8: set by
    :func:`run_steps`], [9: scratch], 1 if the event was located on a direct re-step else 0,
    σ and ṡ of that re-step).  Returns 0, or 1 if the step size collapsed.
    """
    buf = np.empty(4)
    kk = np.empty((ext_w.shape[1], 2))  # (the pair's stages, then the extension's)
    res = np.empty(4)
    h = h_try
    max_growth = 5.0
    evals = 0
    while True:
        min_h = 16.0 * eps * max(abs(t), abs(h))
        if not h >= min_h or h == 0.0:  # (NaN too; t = 0 gives min_h = 0)
            result[0] = t
            result[1] = ys
            result[2] = yv
            result[6] = evals
            return 1
        # the step as the times represent it (t + hs − t == hs exactly): the step's
        # extension and every later use of t₁ − t₀ see the step the state was computed for
        hs = (t + direction * h) - t
        rk(
            edges,
            coef,
            ndeg,
            acols,
            order_,
            bound,
            origin,
            wlo,
            whi,
            ys,
            yv,
            hs,
            res,
            buf,
            kk,
            0 if evals == 0 else 1,  # (a retry starts where the first try did)
        )
        evals += tab_b.size if evals == 0 else tab_b.size - 1
        if not (
            math.isfinite(res[0])
            and math.isfinite(res[1])
            and math.isfinite(res[2])
            and math.isfinite(res[3])
        ):
            h *= 0.25
            max_growth = 1.0
            continue
        sc0 = atol0 + rtol * max(abs(ys), abs(res[0]))
        sc1 = atol1 + rtol * max(abs(yv), abs(res[1]))
        err = math.sqrt(0.5 * ((res[2] / sc0) ** 2 + (res[3] / sc1) ** 2))
        if err <= 1.0:
            factor = max_growth if err == 0.0 else min(max_growth, 0.9 * err ** (-1.0 / order))
            break
        shrink = 0.9 * err ** (-1.0 / order)
        h *= shrink if shrink > 0.2 else 0.2  # (NaN: 0.2, as Python's max)
        max_growth = 1.0
    y1s, y1v = res[0], res[1]
    if order_ == 1:  # (back onto the velocity limit the piece follows)
        y1v = on_velocity_limit(edges, coef, ndeg, acols, bound, origin, wlo, whi, y1s, y1v, buf)
    result[0] = t + hs
    result[1] = y1s
    result[2] = y1v
    result[3] = min(h * factor, max_step)
    # the continuous extension: Verner's (ten more stages) at tight tolerances, else
    # Hermite anchors (three re-steps); exact re-steps to every anchor where an event
    # function comes near zero on them (see extension_nodes, hermite_nodes), unless it is
    # a clear crossing, located on direct re-steps (clear_bracket, exact_root)
    if rtol <= extension_rtol:
        extension_nodes(
            edges, coef, ndeg, acols, order_, bound, origin, wlo, whi, ys, yv, hs, y1s, y1v,
            node, buf, kk,
        )  # fmt: skip
        evals += _EXT_EVALS
    else:
        hermite_nodes(
            edges, coef, ndeg, acols, order_, bound, origin, wlo, whi, ys, yv, hs, y1s, y1v,
            kk[0, 1], node, buf, kk,
        )  # fmt: skip
        evals += _HERMITE_EVALS
    result[7] = 0.0
    suspect = scan_events(
        edges, coef, ndeg, m, r, lo, hi, elo, ehi, active_row, order_, bound, origin, wlo,
        whi, kinds, rows, sides, values, direction, s_limit, node, result,
        cheap_margin(rtol),
    )  # fmt: skip
    result[10] = 0.0
    if suspect and result[9] >= 1.0:
        # a clear crossing: located on direct re-steps to where its function vanishes
        p1 = int(result[9])
        done = exact_root(
            edges, coef, ndeg, acols, m, r, lo, hi, elo, ehi, active_row, order_, bound,
            origin, wlo, whi, kinds, rows, sides, values, direction, s_limit, m_origins,
            m_increasing, m_key_off, m_keys, m_step_off, m_nodes, m_t0s, m_hs, m_spans,
            m_slacks, ys, yv, hs, node, int(result[5]), cheb[p1 - 1], cheb[p1], result[4], kk,
            1, result, 4, 10,
        )  # fmt: skip
        evals += abs(done) * (tab_b.size - 1)
        suspect = done < 0
    if suspect:
        rk_nodes(
            edges, coef, ndeg, acols, order_, bound, origin, wlo, whi, ys, yv, hs, y1s, y1v,
            node,
        )  # fmt: skip
        evals += (cheb.size - 2) * (tab_b.size - 1) + 1
        result[7] = 1.0
        result[10] = 0.0
        scan_events(
            edges, coef, ndeg, m, r, lo, hi, elo, ehi, active_row, order_, bound, origin,
            wlo, whi, kinds, rows, sides, values, direction, s_limit, node, result, 0.0,
        )  # fmt: skip
    result[6] = evals
    return 0


@_jit
def exact_root(
    edges: FloatArray,
    coef: FloatArray,
    ndeg: IntArray,
    acols: IntArray,
    m: int,
    r: int,
    lo: FloatArray,
    hi: FloatArray,
    elo: FloatArray,
    ehi: FloatArray,
    active_row: int,
    order_: int,
    bound: float,
    origin: float,
    wlo: float,
    whi: float,
    kinds: IntArray,
    rows: IntArray,
    sides: IntArray,
    values: FloatArray,
    direction: int,
    s_limit: float,
    m_origins: FloatArray,
    m_increasing: IntArray,
    m_key_off: IntArray,
    m_keys: FloatArray,
    m_step_off: IntArray,
    m_nodes: FloatArray,
    m_t0s: FloatArray,
    m_hs: FloatArray,
    m_spans: FloatArray,
    m_slacks: FloatArray,
    ys: float,
    yv: float,
    hs: float,
    node: FloatArray,
    e: int,
    a_th: float,
    b_th: float,
    theta: float,
    kk: FloatArray,
    first: int,
    result: FloatArray,
    th_slot: int,
    slot: int,
) -> int:
    """Event ``e`` (``e = −1``: the crossing of the other curves, ``m_…`` as in
    :func:`envelope_velocity`, their lowest ``ṡ`` minus this one's) of a step of size ``hs``
    from ``(σ, ṡ) = (ys, yv)`` located on direct re-steps: the ``θ`` in the bracket
    ``[a_th, b_th]`` (its function above zero at the start, below at the end) where its
    function at the re-step of size ``θ hs`` (projected onto a followed velocity limit)
    vanishes, to ``4 ε (1 + θ)`` as Brent's method on the anchors (:func:`refine_event`,
    :func:`meet_event`).  Newton's iteration from ``theta`` (where it vanishes on the cheaper
    anchors ``node``, whose slope it takes first), then secants; a step leaving the bracket
    bisects it.  ``first = 1``: ``kk[0]`` holds the step's first stage (as :func:`rk`).

    On success ``result[th_slot]`` = θ, ``result[slot]`` = 1 and ``result[slot + 1:slot + 3]``
    the state there, and the number of re-steps is returned; else minus that number (the
    anchors' exact re-steps then decide: a function not finite, or no convergence in 12
    re-steps)."""
    res = np.empty(4)
    buf = np.empty(4)
    co = np.empty(coef.shape[2])
    g = np.empty(kinds.size)
    st = np.empty(2)
    tb = np.empty(1)
    yb = np.empty((2, 1))
    sb = np.empty(1)
    vb = np.empty(1)
    d = 1e-6 * (b_th - a_th)
    if e >= 0:
        slope = (
            event_at(
                edges, coef, ndeg, m, r, lo, hi, elo, ehi, active_row, order_, bound, origin,
                wlo, whi, kinds, rows, sides, values, direction, s_limit, node, theta + d, e,
                co, g, st,
            )
            - event_at(
                edges, coef, ndeg, m, r, lo, hi, elo, ehi, active_row, order_, bound, origin,
                wlo, whi, kinds, rows, sides, values, direction, s_limit, node, theta - d, e,
                co, g, st,
            )
        ) / (2.0 * d)  # fmt: skip
    else:
        slope = (
            _meet_value(
                node, 0.0, hs, theta + d, origin, m_origins, m_increasing, m_key_off, m_keys,
                m_step_off, m_nodes, m_t0s, m_hs, m_spans, m_slacks, tb, yb, sb, vb,
            )
            - _meet_value(
                node, 0.0, hs, theta - d, origin, m_origins, m_increasing, m_key_off, m_keys,
                m_step_off, m_nodes, m_t0s, m_hs, m_spans, m_slacks, tb, yb, sb, vb,
            )
        ) / (2.0 * d)  # fmt: skip
    x = theta
    x_prev = nan
    f_prev = nan
    for n in range(1, 13):
        rk(edges, coef, ndeg, acols, order_, bound, origin, wlo, whi, ys, yv, x * hs, res, buf,
           kk, first if n == 1 else 1)  # fmt: skip
        s1 = res[0]
        v1 = res[1]
        if order_ == 1:
            v1 = on_velocity_limit(edges, coef, ndeg, acols, bound, origin, wlo, whi, s1, v1, buf)
        if e >= 0:
            event_values(
                edges, coef, ndeg, m, r, lo, hi, elo, ehi, active_row, order_, bound, origin,
                wlo, whi, kinds, rows, sides, values, direction, s_limit, s1, v1, co, g, e,
            )  # fmt: skip
            f = g[e]
        else:
            sb[0] = origin + s1
            envelope_velocity(
                sb, m_origins, m_increasing, m_key_off, m_keys, m_step_off, m_nodes, m_t0s,
                m_hs, m_spans, m_slacks, vb,
            )  # fmt: skip
            f = vb[0] - v1
        if not (math.isfinite(f) and math.isfinite(s1) and math.isfinite(v1)):
            return -n
        if f > 0.0:
            a_th = x
        elif f < 0.0:
            b_th = x
        if n > 1 and f != f_prev:
            slope = (f - f_prev) / (x - x_prev)
        x_new = x
        if f != 0.0:
            if not (math.isfinite(slope) and slope != 0.0):
                return -n
            x_new = x - f / slope
        if abs(x_new - x) <= 4.0 * eps * (1.0 + abs(x)):
            result[th_slot] = x
            result[slot] = 1.0
            result[slot + 1] = s1
            result[slot + 2] = v1
            return n
        if not (a_th < x_new < b_th):
            x_new = 0.5 * (a_th + b_th)
        x_prev = x
        f_prev = f
        x = x_new
    return -12


@_jit
def scan_events(
    edges: FloatArray,
    coef: FloatArray,
    ndeg: IntArray,
    m: int,
    r: int,
    lo: FloatArray,
    hi: FloatArray,
    elo: FloatArray,
    ehi: FloatArray,
    active_row: int,
    order_: int,
    bound: float,
    origin: float,
    wlo: float,
    whi: float,
    kinds: IntArray,
    rows: IntArray,
    sides: IntArray,
    values: FloatArray,
    direction: int,
    s_limit: float,
    node: FloatArray,
    result: FloatArray,
    margin: float,
) -> bool:
    """The earliest event on a step's continuous extension (anchors ``node``): θ in
    ``result[4]`` (NaN if none) and its index in ``result[5]`` (-1).  Returns whether any
    event function is within ``margin`` of its largest magnitude on the step above zero,
    at or below it, at an anchor after the start, or NaN at any anchor (where the cheaper
    anchors, Verner's extension or Hermite's, are not to be trusted to decide:
    :func:`step_scan`)."""
    ne = kinds.size
    npt = cheb.size
    g = np.empty((ne, npt))
    co = np.empty(coef.shape[2])
    col = np.empty(ne)
    suspect = False
    val = np.empty(m)
    nzs = np.empty(m)
    bnd = np.empty(m)
    for j in range(m):
        bnd[j] = bound_size(lo[j], hi[j])
    for p in range(npt):
        # (event_values of every event, each row's value once for its two sides)
        sd = node[1, p]
        s = origin + node[0, p]
        every_column(edges, coef, ndeg, clip(s, wlo, whi), co)
        sdd = active_sdd(co, m, r, active_row, order_, bound, sd)
        for j in range(m):
            val[j], nzs[j] = row_value(co, m, j, sdd, sd, bnd[j])
        for e in range(ne):
            j = rows[e]
            kind = kinds[e]
            g[e, p] = event_value(
                kind, j, sides[e], values[e], val[j] if kind == 0 else 0.0,
                nzs[j] if kind == 0 else 0.0, co, m, lo, hi, elo, ehi, direction, s_limit,
                s, sd,
            )  # fmt: skip
    for e in range(ne):
        size = 0.0
        for p in range(npt):
            if math.isfinite(g[e, p]):
                size = max(size, abs(g[e, p]))
        # (not at the step's start, the one anchor both extensions share: a limit the piece
        # has just left sits there, near zero, with nothing for the re-steps to decide)
        if math.isnan(g[e, 0]):
            suspect = True
        for p in range(1, npt):
            if not (g[e, p] > margin * size):
                suspect = True
    st = np.empty(2)
    best_theta = inf
    best_e = -1
    for e in range(ne):
        # at the start of a step a function at or just below zero is an event only if
        # it keeps falling (a limit the piece has just left sits there and moves away)
        skip0 = kinds[e] == 2 or not (g[e, 1] < g[e, 0])
        for j in range(npt):
            if not (g[e, j] <= 0.0):
                continue
            if j == 0 and skip0:
                continue
            if j == 0:
                theta = 0.0
            else:
                theta = refine_event(
                    edges, coef, ndeg, m, r, lo, hi, elo, ehi, active_row, order_,
                    bound, origin, wlo, whi, kinds, rows, sides, values, direction, s_limit,
                    node, e, cheb[j - 1], cheb[j], co, col, st,
                )  # fmt: skip
                if math.isnan(theta):  # the node value was noise: no crossing here
                    continue
            if theta < best_theta:
                best_theta = theta
                best_e = e
            break
    result[4] = best_theta if best_e >= 0 else nan
    result[5] = best_e
    result[9] = clear_bracket(g, best_e, best_theta, margin) if suspect else -1.0
    return suspect


@_jit
def clear_bracket(g: FloatArray, best: int, theta: float, margin: float) -> float:
    """The anchor ``p`` ending the bracket ``[θ_(p−1), θ_p]`` of the earliest event ``best``
    (at ``θ`` on the anchors' values ``g``, ``(events, anchors)``) where the exact re-steps
    to every anchor would find the same event in the same bracket: every function finite
    and above ``margin`` of its size on the step at the anchors before ``θ_p`` (at the start,
    the one anchor both share, ``best``'s above zero and the others' not NaN, falling anchor
    to anchor by more than the margin if at or below zero there); ``best``'s below minus the
    margin at ``θ_p`` and the others' above it.  -1 if there is none: the event is then
    decided on the exact re-steps (:func:`step_scan`)."""
    if best < 0 or margin <= 0.0 or not theta > 0.0:
        return -1.0
    ne, npt = g.shape
    p1 = -1
    for p in range(1, npt):
        if g[best, p] <= 0.0:
            p1 = p
            break
    if p1 < 0 or not (cheb[p1 - 1] <= theta <= cheb[p1]):
        return -1.0
    for e in range(ne):
        size = 0.0
        for p in range(npt):
            if math.isfinite(g[e, p]):
                size = max(size, abs(g[e, p]))
        tol = margin * size
        if math.isnan(g[e, 0]):
            return -1.0
        if e == best:
            if not (g[e, 0] > 0.0 and math.isfinite(g[e, 0])):
                return -1.0
            for p in range(1, p1):
                if not (g[e, p] > tol and math.isfinite(g[e, p])):
                    return -1.0
            if not (g[e, p1] < -tol):
                return -1.0
        else:
            if g[e, 0] <= 0.0 and not (g[e, 1] - g[e, 0] > tol):
                return -1.0  # (whether it is an event at the start depends on the next anchor)
            for p in range(1, p1 + 1):
                if not (g[e, p] > tol):
                    return -1.0
    return float(p1)


@_jit
def cheap_margin(rtol: float) -> float:
    """How near zero, in ``rtol`` of its size on the step, an event function (or a
    crossing) on an event-free step's anchors — Verner's extension at ``rtol ≤``
    :data:`_EXTENSION_RTOL`, else Hermite's — is decided on the exact re-steps instead."""
    return (suspect_extension if rtol <= extension_rtol else suspect_hermite) * rtol


@_jit
def extension_nodes(
    edges: FloatArray,
    coef: FloatArray,
    ndeg: IntArray,
    acols: IntArray,
    order_: int,
    bound: float,
    origin: float,
    wlo: float,
    whi: float,
    ys: float,
    yv: float,
    h: float,
    y1s: float,
    y1v: float,
    out: FloatArray,
    buf: FloatArray,
    kk: FloatArray,
) -> None:
    """The continuous extension's anchors from Verner's order-9 extension of the 9(8) pair
    (:data:`toptrack.integrate.tableaus.VERNER98_DENSE`): ten more stages after the step's
    sixteen (``kk[:16]`` must hold those of the accepted step; ``kk[16:]`` is overwritten),
    then ``y₀ + h Σ wᵢ(θ) kᵢ`` at the interior anchors; the ends are the step's.

    Ten evaluations instead of the Hermite anchors' 49 (:func:`hermite_nodes`), but its error
    is that of a step of the pair, not of its 9th-order re-steps: up to ~1.4 error scales from
    the exact re-steps at rtol 1e-10 and ~1.7 at 1e-8 on the tests' PCHIP arm (~3 at 1e-6,
    where it is not used; ~0.1 for Hermite's). Used at ``rtol ≤`` :data:`_EXTENSION_RTOL`
    only, with the margin :data:`_SUSPECT_EXTENSION` for the exact re-steps near events: at
    looser tolerances the planned motion between the anchors fits its equations of motion
    less well where the steps are long (the dense drift check at rtol 1e-4 passed 42 of 74
    problems first time instead of 57, README)."""
    stages = tab_b.size
    # (rk's stage loop on the extension's rows, written out: one shared function taking the
    # tableau as an argument, not as a compiled-in constant, made rk's re-steps ~20 % slower)
    for e in range(ext_a.shape[0]):
        i = stages + e
        ss = 0.0
        sv = 0.0
        for j in range(i):
            aij = ext_a[e, j]
            if aij != 0.0:
                ss += aij * kk[j, 0]
                sv += aij * kk[j, 1]
        zs = ys + h * ss
        zv = yv + h * sv
        kk[i, 0] = zv
        kk[i, 1] = accel(edges, coef, ndeg, acols, order_, bound, origin, wlo, whi, zs, zv, buf)
    npt = cheb.size
    out[0, 0] = ys
    out[1, 0] = yv
    for p in range(1, npt - 1):
        ss = 0.0
        sv = 0.0
        for i in range(ext_w.shape[1]):
            w = ext_w[p - 1, i]
            if w != 0.0:
                ss += w * kk[i, 0]
                sv += w * kk[i, 1]
        out[0, p] = ys + h * ss
        out[1, p] = yv + h * sv
    out[0, npt - 1] = y1s
    out[1, npt - 1] = y1v
    project_nodes(edges, coef, ndeg, acols, order_, bound, origin, wlo, whi, out)


@_jit
def hermite_nodes(
    edges: FloatArray,
    coef: FloatArray,
    ndeg: IntArray,
    acols: IntArray,
    order_: int,
    bound: float,
    origin: float,
    wlo: float,
    whi: float,
    ys: float,
    yv: float,
    h: float,
    y1s: float,
    y1v: float,
    f0: float,
    out: FloatArray,
    buf: FloatArray,
    kk: FloatArray,
) -> None:
    """The continuous extension's anchors from the Hermite interpolant (degree 9) of the
    values and derivatives at θ = 0, ``_HERMITE_THETA`` and 1: the step's ends, re-steps to
    the three interior points (from the step's first stage, which ``kk[0]`` must hold:
    ``(ṡ, f0)``; the rest of ``kk`` is overwritten), ``f0`` = s̈ at the start.

    Its error is of the step's order (9): on the solver's event-free steps it is within
    ~0.1 of the integrator's error scale ``atol + rtol·|y|`` (``tests/test_kernel.py``) of the
    exact re-steps of :func:`rk_nodes` (which cost 15
    re-steps instead of 3) — which :func:`step_scan` uses instead wherever an event function
    comes within ``_SUSPECT·rtol`` of its size on the step of zero at an anchor after the
    step's start (the anchor both share; and
    :func:`run_steps` where another curve comes as close), so that events and crossings are
    decided and located on those."""
    nh = _HERMITE_THETA.size + 2
    z = np.empty(2 * nh)
    val = np.empty((2, nh))
    der = np.empty((2, nh))
    res = np.empty(4)
    val[0, 0] = ys
    val[1, 0] = yv
    der[0, 0] = h * yv
    der[1, 0] = h * f0
    for i in range(1, nh - 1):
        rk(
            edges, coef, ndeg, acols, order_, bound, origin, wlo, whi, ys, yv,
            _HERMITE_THETA[i - 1] * h, res, buf, kk, 1,
        )  # fmt: skip
        val[0, i] = res[0]
        val[1, i] = res[1]
    val[0, nh - 1] = y1s
    val[1, nh - 1] = y1v
    for i in range(1, nh):
        der[0, i] = h * val[1, i]
        der[1, i] = h * accel(
            edges, coef, ndeg, acols, order_, bound, origin, wlo, whi, val[0, i], val[1, i], buf
        )
    for i in range(nh):
        theta_i = 0.0 if i == 0 else (1.0 if i == nh - 1 else _HERMITE_THETA[i - 1])
        z[2 * i] = theta_i
        z[2 * i + 1] = theta_i
    n2 = 2 * nh
    q = np.empty(n2)
    for c in range(2):
        # Newton's divided differences on the doubled nodes (in place: q[i] = f[z_0..z_i])
        for i in range(n2):
            q[i] = val[c, i // 2]
        for i in range(n2 - 1, 0, -1):  # first order
            if z[i] == z[i - 1]:
                q[i] = der[c, i // 2]
            else:
                q[i] = (q[i] - q[i - 1]) / (z[i] - z[i - 1])
        for j in range(2, n2):
            for i in range(n2 - 1, j - 1, -1):
                q[i] = (q[i] - q[i - 1]) / (z[i] - z[i - j])
        out[c, 0] = val[c, 0]
        out[c, cheb.size - 1] = val[c, nh - 1]
        for p in range(1, cheb.size - 1):
            x = cheb[p]
            acc = q[n2 - 1]
            for i in range(n2 - 2, -1, -1):
                acc = acc * (x - z[i]) + q[i]
            out[c, p] = acc
    project_nodes(edges, coef, ndeg, acols, order_, bound, origin, wlo, whi, out)


@_jit
def run_steps(
    edges: FloatArray,
    coef: FloatArray,
    ndeg: IntArray,
    acols: IntArray,
    m: int,
    r: int,
    lo: FloatArray,
    hi: FloatArray,
    elo: FloatArray,
    ehi: FloatArray,
    active_row: int,
    order_: int,
    bound: float,
    origin: float,
    wlo: float,
    whi: float,
    kinds: IntArray,
    rows: IntArray,
    sides: IntArray,
    values: FloatArray,
    direction: int,
    s_limit: float,
    t: float,
    ys: float,
    yv: float,
    h_try: float,
    rtol: float,
    atol0: float,
    atol1: float,
    max_step: float,
    meet: int,
    m_origins: FloatArray,
    m_increasing: IntArray,
    m_key_off: IntArray,
    m_keys: FloatArray,
    m_step_off: IntArray,
    m_nodes: FloatArray,
    m_t0s: FloatArray,
    m_hs: FloatArray,
    m_spans: FloatArray,
    m_slacks: FloatArray,
    nodes: FloatArray,
    results: FloatArray,
) -> int:
    """Up to ``nodes.shape[0]`` consecutive accepted steps of :func:`step_scan` from
    ``(t, σ, ṡ)``, each continuing from the last with its proposed next size; stops after a
    step with an event, after a step on whose continuous extension another curve (``meet``
    = 1: the curves of :func:`envelope_velocity`'s arrays ``m_…``) is at or below this one
    at an anchor after the start (the caller scans that step for the crossing), or when
    the step size collapses.  Step ``i``'s anchors go to ``nodes[i]`` and its
    :func:`step_scan` result to ``results[i]`` (``results[i, 7]`` = 1 if its anchors are
    the exact re-steps, ``results[i, 8]`` = 1 if the crossing scan is needed — on exact
    anchors, recomputed here if need be; on the cheaper anchors another curve within
    :func:`cheap_margin` of this one counts (:func:`meet_anchor`) — unless it is a clear
    crossing (:func:`clear_meet`, and the step's event, if any, located on a direct
    re-step): then
    ``results[i, 13:17]`` = (its θ, 1, σ and ṡ there), located on direct re-steps by
    :func:`exact_root`; ``results[i, 14]`` = 0 otherwise).  Returns the number of steps
    ``n``, and −(n + 1) if the step size collapsed after them (``results[n, :3]`` then holds
    where)."""
    npt = cheb.size
    other = np.empty(npt)  # (the other curves' ṡ at a step's anchors: meet_anchor)
    for i in range(nodes.shape[0]):
        status = step_scan(
            edges, coef, ndeg, acols, m, r, lo, hi, elo, ehi, active_row, order_, bound,
            origin, wlo, whi, kinds, rows, sides, values, direction, s_limit, t, ys, yv, h_try,
            rtol, atol0, atol1, max_step, m_origins, m_increasing, m_key_off, m_keys,
            m_step_off, m_nodes, m_t0s, m_hs, m_spans, m_slacks, nodes[i], results[i],
        )  # fmt: skip
        if status != 0:
            return -(i + 1)
        results[i, 8] = 0.0
        results[i, 14] = 0.0
        margin = 0.0 if results[i, 7] != 0.0 else cheap_margin(rtol)  # (not exact anchors)
        p1 = -1
        if meet == 1:
            p1 = meet_anchor(
                origin, nodes[i], margin, m_origins, m_increasing, m_key_off, m_keys,
                m_step_off, m_nodes, m_t0s, m_hs, m_spans, m_slacks, other,
            )  # fmt: skip
        if p1 >= 1:
            direct = False
            hs = results[i, 0] - t
            if (
                results[i, 7] == 0.0
                and (results[i, 5] < 0 or results[i, 10] != 0.0)
                and clear_meet(nodes[i], other, p1, margin)
            ):
                # a clear crossing (and no event, or one located on a re-step): located on
                # direct re-steps too
                theta = meet_event(
                    nodes[i], 0.0, hs, origin, m_origins, m_increasing, m_key_off, m_keys,
                    m_step_off, m_nodes, m_t0s, m_hs, m_spans, m_slacks,
                )  # fmt: skip
                if cheb[p1 - 1] <= theta <= cheb[p1]:
                    kk = np.empty((tab_b.size, 2))
                    done = exact_root(
                        edges, coef, ndeg, acols, m, r, lo, hi, elo, ehi, active_row,
                        order_, bound, origin, wlo, whi, kinds, rows, sides, values,
                        direction, s_limit, m_origins, m_increasing, m_key_off, m_keys,
                        m_step_off, m_nodes, m_t0s, m_hs, m_spans, m_slacks, ys, yv, hs,
                        nodes[i], -1, cheb[p1 - 1], cheb[p1], theta, kk, 0, results[i],
                        13, 14,
                    )  # fmt: skip
                    results[i, 6] += abs(done) * (tab_b.size - 1) + 1
                    direct = done > 0
            if direct:
                results[i, 8] = 1.0
            elif results[i, 7] == 0.0:  # the crossing is located on the exact extension
                results[i, 14] = 0.0
                rk_nodes(
                    edges, coef, ndeg, acols, order_, bound, origin, wlo, whi, ys, yv,
                    results[i, 0] - t, results[i, 1], results[i, 2], nodes[i],
                )  # fmt: skip
                results[i, 6] += (npt - 2) * (tab_b.size - 1) + 1
                results[i, 7] = 1.0
                results[i, 10] = 0.0
                scan_events(
                    edges, coef, ndeg, m, r, lo, hi, elo, ehi, active_row, order_, bound,
                    origin, wlo, whi, kinds, rows, sides, values, direction, s_limit,
                    nodes[i], results[i], 0.0,
                )  # fmt: skip
                if (
                    meet_anchor(
                        origin, nodes[i], 0.0, m_origins, m_increasing, m_key_off, m_keys,
                        m_step_off, m_nodes, m_t0s, m_hs, m_spans, m_slacks, other,
                    )
                    >= 1
                ):  # fmt: skip
                    results[i, 8] = 1.0
            else:
                results[i, 8] = 1.0
        if results[i, 5] >= 0 or results[i, 8] != 0.0:
            return i + 1
        t, ys, yv, h_try = results[i, 0], results[i, 1], results[i, 2], results[i, 3]
    return int(nodes.shape[0])


@_jit
def meet_anchor(
    origin: float,
    node: FloatArray,
    margin: float,
    m_origins: FloatArray,
    m_increasing: IntArray,
    m_key_off: IntArray,
    m_keys: FloatArray,
    m_step_off: IntArray,
    m_nodes: FloatArray,
    m_t0s: FloatArray,
    m_hs: FloatArray,
    m_spans: FloatArray,
    m_slacks: FloatArray,
    other: FloatArray,
) -> int:
    """The first anchor ``p ≥ 1`` of a step's anchors ``node`` at which another curve is
    within ``margin`` (relative to ``ṡ``) of them or below them, -1 if none; ``other`` gets
    the other curves' lowest ``ṡ`` at every anchor (NaN where none reaches)."""
    npt = cheb.size
    s_anchor = np.empty(npt)
    for p in range(npt):
        s_anchor[p] = origin + node[0, p]
    envelope_velocity(
        s_anchor, m_origins, m_increasing, m_key_off, m_keys, m_step_off, m_nodes, m_t0s,
        m_hs, m_spans, m_slacks, other,
    )  # fmt: skip
    for p in range(1, npt):
        if not math.isnan(other[p]) and other[p] - node[1, p] <= margin * abs(node[1, p]):
            return p
    return -1


@_inline
def clear_meet(node: FloatArray, other: FloatArray, p: int, margin: float) -> bool:
    """Whether the other curves' first approach (:func:`meet_anchor`: at anchor ``p``,
    their ``ṡ`` ``other``) is a clear crossing that the exact re-steps to every anchor would
    bracket the same (:func:`meet_event`): above this curve at the start, below it by more
    than the margin at ``θ_p``."""
    return (
        math.isfinite(other[0])
        and other[0] - node[1, 0] > 0.0
        and other[p] - node[1, p] < -margin * abs(node[1, p])
    )


@_jit
def rk_start(
    edges: FloatArray,
    coef: FloatArray,
    ndeg: IntArray,
    acols: IntArray,
    order_: int,
    bound: float,
    origin: float,
    wlo: float,
    whi: float,
    t: float,
    ys: float,
    yv: float,
    direction: int,
    rtol: float,
    atol0: float,
    atol1: float,
) -> float:
    """Hairer–Nørsett–Wanner's starting step (NaN: the right-hand side is not finite)."""
    buf = np.empty(4)
    f0s = yv
    f0v = accel(edges, coef, ndeg, acols, order_, bound, origin, wlo, whi, ys, yv, buf)
    if not math.isfinite(f0v):
        return nan
    sc0 = atol0 + abs(ys) * rtol
    sc1 = atol1 + abs(yv) * rtol
    d0 = math.sqrt(0.5 * ((ys / sc0) ** 2 + (yv / sc1) ** 2))
    d1 = math.sqrt(0.5 * ((f0s / sc0) ** 2 + (f0v / sc1) ** 2))
    h0 = 1e-6 if (d0 < 1e-5 or d1 < 1e-5) else 0.01 * d0 / d1
    y1s = ys + h0 * direction * f0s
    y1v = yv + h0 * direction * f0v
    f1s = y1v
    f1v = accel(edges, coef, ndeg, acols, order_, bound, origin, wlo, whi, y1s, y1v, buf)
    d2 = math.sqrt(0.5 * (((f1s - f0s) / sc0) ** 2 + ((f1v - f0v) / sc1) ** 2)) / h0
    if not math.isfinite(d2):
        return h0
    if d1 <= 1e-15 and d2 <= 1e-15:
        h1 = max(1e-6, h0 * 1e-3)
    else:
        h1 = (0.01 / max(d1, d2)) ** (1.0 / (order + 1))
    return min(100.0 * h0, h1)


@_jit
def rk_restep(
    edges: FloatArray,
    coef: FloatArray,
    ndeg: IntArray,
    acols: IntArray,
    order_: int,
    bound: float,
    origin: float,
    wlo: float,
    whi: float,
    ys: float,
    yv: float,
    h: float,
    out: FloatArray,
) -> None:
    buf = np.empty(4)
    kk = np.empty((tab_b.size, 2))
    rk(edges, coef, ndeg, acols, order_, bound, origin, wlo, whi, ys, yv, h, out, buf, kk, 0)
    if order_ == 1:  # (back onto the velocity limit the piece follows)
        out[1] = on_velocity_limit(
            edges, coef, ndeg, acols, bound, origin, wlo, whi, out[0], out[1], buf
        )


@_jit
def first_failure(qa: float, qb: float, qc: float) -> float:
    """Smallest ``v > 0`` after which ``qa v² + qb v + qc`` (≥ 0 at v = 0) becomes negative;
    0 where it is negative at 0; ``inf`` if never (as ``rows._first_failure``)."""
    if qc < 0.0:
        return 0.0
    if not qc >= 0.0:
        return inf
    if qa == 0.0:
        if qb < 0.0:
            return -qc / qb
        return inf
    if math.isinf(qc):
        return inf  # an infinite bound never fails
    disc = qb * qb - 4.0 * qa * qc
    if disc >= 0.0:
        sq = math.sqrt(disc)
        qq = -0.5 * (qb + (sq if qb >= 0.0 else -sq))
        ra = qq / qa
        rb = qc / qq if qq != 0.0 else 0.0
        lo_r = min(ra, rb)
        hi_r = max(ra, rb)
        if qa > 0.0:
            if lo_r > 0.0:
                return lo_r
            if hi_r > 0.0:
                return 0.0
            return inf
        if qa < 0.0:
            return max(hi_r, 0.0)
        return inf
    if qa < 0.0:
        return 0.0
    return inf


@_jit
def _in_range(x: float, y: float, z: float) -> bool:
    """Whether each of ``x, y, z`` is zero or of a magnitude in [1e-70, 1e70]: then the
    differences of such values a pair's quadratic takes are zero or above ~1e-86 and below
    ~1e71, and :func:`first_failure`'s products of them normal numbers (NaN: ``False``)."""
    return _ok(x) and _ok(y) and _ok(z)


@_inline
def _ok(q: float) -> bool:
    return q == 0.0 or 1e-70 <= abs(q) <= 1e70


@_jit
def mvc_point(
    a: FloatArray,
    b: FloatArray,
    c: FloatArray,
    d: FloatArray,
    lo: FloatArray,
    hi: FloatArray,
    i: int,
    work: FloatArray,
    hj: int = -1,
    hk: int = -1,
) -> tuple[float, int, int]:
    """The acceleration MVC at point ``i`` of the rows ``a`` … ``hi`` (``(N, m)``) and the pair
    of rows (lower, upper candidate) that sets it; ``work`` is ``(7, m)`` scratch.

    ``(hj, hk)``: a pair likely to set it (the previous point's), or -1.  Its value ``B``
    then skips every other pair whose quadratic is provably positive on ``[0, B]`` (by more
    than 1e-8 of its terms' size: its failure is above ``B``, to far more than its
    round-off), so it is neither the minimum nor tied with it — the same result, bitwise, as
    without.  Only where :func:`first_failure`'s arithmetic is exact to round-off for every
    pair (:func:`_in_range` of every row's terms: no product under- or overflows, which
    would make it report a failure the quadratic does not have); else the full search."""
    m = a.shape[1]
    bl, bu, inv, pb, pd, pl, pu = work[0], work[1], work[2], work[3], work[4], work[5], work[6]
    for j in range(m):
        aj = a[i, j]
        if aj > 0.0:
            bl[j] = lo[i, j]
            bu[j] = hi[i, j]
        else:
            bl[j] = hi[i, j]
            bu[j] = lo[i, j]
        inv[j] = 1.0 / aj if aj != 0.0 else 0.0
        pb[j] = -b[i, j] * inv[j]
        pd[j] = -d[i, j] * inv[j]
        pl[j] = (bl[j] - c[i, j]) * inv[j]
        pu[j] = (bu[j] - c[i, j]) * inv[j]
    best = inf
    bj = 0
    bk = 0
    cap = inf
    if (
        hj >= 0
        and hk >= 0
        and a[i, hj] != 0.0
        and math.isfinite(bl[hj])
        and a[i, hk] != 0.0
        and math.isfinite(bu[hk])
    ):
        cap = first_failure(pb[hk] - pb[hj], pd[hk] - pd[hj], pu[hk] - pl[hj])
    prune = math.isfinite(cap)
    for j in range(m):  # (every pair's first_failure exact to round-off: _in_range)
        if prune and a[i, j] != 0.0:
            pl_j = pl[j] if math.isfinite(bl[j]) else 0.0
            pu_j = pu[j] if math.isfinite(bu[j]) else 0.0
            prune = _in_range(pb[j], pd[j], pl_j) and _in_range(pu_j, 0.0, 0.0)
    cap2 = cap * cap
    for j in range(m):
        if a[i, j] == 0.0 or not math.isfinite(bl[j]):
            continue
        for k in range(m):
            if a[i, k] == 0.0 or not math.isfinite(bu[k]):
                continue
            qa = pb[k] - pb[j]
            qb = pd[k] - pd[j]
            qc = pu[k] - pl[j]
            if prune and (j != hj or k != hk):
                low = qc + min(qa, 0.0) * cap2 + min(qb, 0.0) * cap
                if low > 1e-8 * (abs(qc) + abs(qa) * cap2 + abs(qb) * cap):
                    continue
            f = first_failure(qa, qb, qc)
            if f < best:
                best = f
                bj = j
                bk = k
    # static rows (a = 0): lo ≤ b v² + d v + c ≤ hi directly
    for j in range(m):
        if a[i, j] != 0.0:
            continue
        f_hi = inf
        f_lo = inf
        if math.isfinite(hi[i, j]):
            f_hi = first_failure(-b[i, j], -d[i, j], hi[i, j] - c[i, j])
        if math.isfinite(lo[i, j]):
            f_lo = first_failure(b[i, j], d[i, j], c[i, j] - lo[i, j])
        f = min(f_hi, f_lo)
        if f < best:
            best = f
            bj = j
            bk = j
    if not math.isfinite(best):
        return best, -1, -1
    return best, bj, bk


@_jit
def mvc_pairs(
    a: FloatArray,
    b: FloatArray,
    c: FloatArray,
    d: FloatArray,
    lo: FloatArray,
    hi: FloatArray,
    acc: FloatArray,
    pair: IntArray,
) -> None:
    """The acceleration MVC at each point (rows of ``a`` … ``hi``, ``(N, m)``) and the pair of
    rows (lower, upper candidate) that sets it: the closed form of ``rows.max_velocity``."""
    work = np.empty((7, a.shape[1]))
    for i in range(a.shape[0]):
        best, bj, bk = mvc_point(a, b, c, d, lo, hi, i, work)
        acc[i] = best
        pair[i, 0] = bj
        pair[i, 1] = bk


@_jit
def invert_one(node: FloatArray, t0: float, h: float, target: float, out: FloatArray) -> None:
    """Time and velocity where ``σ(t) = target`` on a step's continuous extension (anchors
    ``node``, ``σ`` monotone): safeguarded Newton iterations, as ``curves._invert``;
    ``out = (t, ṡ)``."""
    last = cheb.size - 1
    sa = node[0, 0]
    sb = node[0, last]
    t1 = t0 + h
    if sa == sb or target == sa:  # noqa: PLR1714 (numba)
        out[0] = t0
        out[1] = node[1, 0]
        return
    if target == sb:
        out[0] = t1
        out[1] = node[1, last]
        return
    st = np.empty(2)
    span = abs(h)
    t_low = t0 if sa < sb else t1
    t_high = t1 if sa < sb else t0
    t = t0 + (target - sa) / (sb - sa) * h
    for _ in range(60):
        dense(node, (t - t0) / h, st)
        err = st[0] - target
        if err < 0.0:
            t_low = t
        else:
            t_high = t
        newton = t - err / st[1]
        if math.isfinite(newton) and (newton - t_low) * (newton - t_high) <= 0.0:
            t_new = newton
        else:
            t_new = 0.5 * (t_low + t_high)
        done = abs(t_new - t) <= 4.0 * eps * max(span, abs(t))
        t = t_new
        if done:
            break
    dense(node, (t - t0) / h, st)
    out[0] = t
    out[1] = st[1]


@_jit
def step_of(keys: FloatArray, k0: int, k1: int, increasing: int, slack: float, sigma: float) -> int:
    """The step of a curve that ``σ`` falls in (−1 where the curve does not reach it), as
    ``Curve.locate``: the curve's step boundaries ``keys[k0:k1 + 1]`` (σ, ascending;
    ``increasing`` = 0 where the curve runs toward smaller σ), accepting ``σ`` within
    ``slack`` beyond its ends (located events).  The clamped ``σ`` is the caller's to use
    (:func:`clamped`)."""
    sig = clamped(keys, k0, k1, slack, sigma)
    if not (keys[k0] <= sig <= keys[k1]):
        return -1
    n = k1 - k0  # steps
    lo_i, hi_i = k0, k1 + 1  # largest i with keys[i] <= sigma (side="right" − 1)
    while hi_i - lo_i > 1:
        mid = (lo_i + hi_i) // 2
        if keys[mid] <= sig:
            lo_i = mid
        else:
            hi_i = mid
    idx = min(max(lo_i - k0, 0), n - 1)
    return idx if increasing != 0 else n - 1 - idx


@_jit
def clamped(keys: FloatArray, k0: int, k1: int, slack: float, sigma: float) -> float:
    """``σ`` moved onto the curve's end where it lies within ``slack`` beyond it."""
    if sigma < keys[k0] and sigma >= keys[k0] - slack:
        return float(keys[k0])
    if sigma > keys[k1] and sigma <= keys[k1] + slack:
        return float(keys[k1])
    return sigma


@_jit
def curve_locate(
    keys: FloatArray,
    increasing: int,
    slack: float,
    nodes: FloatArray,
    t0s: FloatArray,
    hs: FloatArray,
    sigma: FloatArray,
    t_out: FloatArray,
    v_out: FloatArray,
    i_out: IntArray,
) -> None:
    """``Curve.locate`` compiled: times, velocities and step indices where one curve passes
    each ``σ`` (NaN, NaN, −1 where it does not reach), by :func:`step_of` and
    :func:`invert_one` on the steps' anchors ``nodes``, starts ``t0s`` and sizes ``hs``."""
    res = np.empty(2)
    k1 = keys.size - 1
    for i in range(sigma.size):
        k = _step_or_none(keys, increasing, slack, sigma, i, t_out, v_out, i_out)
        if k < 0:
            continue
        invert_one(nodes[k], t0s[k], hs[k], clamped(keys, 0, k1, slack, sigma[i]), res)
        t_out[i] = res[0]
        v_out[i] = res[1]
        i_out[i] = k


@_jit
def _step_or_none(
    keys: FloatArray,
    increasing: int,
    slack: float,
    sigma: FloatArray,
    i: int,
    t_out: FloatArray,
    v_out: FloatArray,
    i_out: IntArray,
) -> int:
    """The step point ``i`` falls in (:func:`step_of`), or −1 with NaN, NaN, −1 written to
    its outputs (the curve does not reach it)."""
    k = step_of(keys, 0, keys.size - 1, increasing, slack, sigma[i])
    if k < 0:
        t_out[i] = nan
        v_out[i] = nan
        i_out[i] = -1
    return k


@_jit
def constant_locate(
    keys: FloatArray,
    increasing: int,
    slack: float,
    steps: FloatArray,
    sigma: FloatArray,
    t_out: FloatArray,
    v_out: FloatArray,
    i_out: IntArray,
) -> None:
    """:func:`curve_locate` for a curve of constant-acceleration steps (a bridge), in their
    closed form as ``curves._invert`` has it: ``ṡ² = ṡ₀² + 2 u (σ − σ₀)``, ``τ = 2 (σ − σ₀)
    / (ṡ₀ + ṡ)``, the ends exact; ``steps[k] = (σ₀, σ₁, t₀, t₁, ṡ₀, u, ṡ at t₀, ṡ at t₁)``."""
    k1 = keys.size - 1
    for i in range(sigma.size):
        k = _step_or_none(keys, increasing, slack, sigma, i, t_out, v_out, i_out)
        if k < 0:
            continue
        target = clamped(keys, 0, k1, slack, sigma[i])
        sa, sb, t0, t1, sd0, sdd, va, vb = (
            steps[k, 0], steps[k, 1], steps[k, 2], steps[k, 3], steps[k, 4], steps[k, 5],
            steps[k, 6], steps[k, 7],
        )  # fmt: skip
        i_out[i] = k
        if sa == sb:
            t_out[i] = t0
            v_out[i] = va
            continue
        rise = target - sa
        x = sd0 * sd0 + 2.0 * sdd * rise
        if not (x >= 0.0 or math.isnan(x)):  # (np.maximum(x, 0.0))
            x = 0.0
        v = math.sqrt(x)
        tau = 2.0 * rise / (sd0 + v) if sd0 + v > 0 else 0.0
        if target == sa:
            t_out[i] = t0
            v_out[i] = va
        elif target == sb:
            t_out[i] = t1
            v_out[i] = vb
        else:
            t_out[i] = t0 + tau
            v_out[i] = v


@_jit
def mvc_scratch(
    m: int, lo: FloatArray, hi: FloatArray
) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray, FloatArray, FloatArray, FloatArray]:
    """Scratch rows ``a, b, c, d`` and the bounds ``lo, hi`` as ``(1, m)`` arrays, and the
    ``(7, m)`` work array, for :func:`columns_mvc`."""
    lo2 = np.empty((1, m))
    hi2 = np.empty((1, m))
    for j in range(m):
        lo2[0, j] = lo[j]
        hi2[0, j] = hi[j]
    return (
        np.empty((1, m)), np.empty((1, m)), np.empty((1, m)), np.empty((1, m)), lo2, hi2,
        np.empty((7, m)),
    )  # fmt: skip


@_jit
def columns_mvc(
    co: FloatArray,
    m: int,
    a: FloatArray,
    b: FloatArray,
    c: FloatArray,
    d: FloatArray,
    lo2: FloatArray,
    hi2: FloatArray,
    work: FloatArray,
    hj: int = -1,
    hk: int = -1,
) -> tuple[float, int, int]:
    """:func:`mvc_point` of the rows in the columns ``co`` (of :func:`every_column`), with
    the scratch of :func:`mvc_scratch` (and its hint ``(hj, hk)``)."""
    for j in range(m):
        a[0, j] = co[j]
        b[0, j] = co[m + j]
        c[0, j] = co[2 * m + j]
        d[0, j] = co[3 * m + j]
    return mvc_point(a, b, c, d, lo2, hi2, 0, work, hj, hk)


@_jit
def velocity_cap(
    co: FloatArray, m: int, r: int, elo: FloatArray, ehi: FloatArray
) -> tuple[float, int]:
    """The largest ``ṡ`` the first-order rows allow in the columns ``co`` and the first row
    that sets it (``inf`` and 0 if none does), as ``Coefficients.velocity_cap``."""
    best = inf
    row = 0
    for j in range(r):
        e = co[4 * m + j]
        if e > 0.0:
            cap = ehi[j] / e
        elif e < 0.0:
            cap = elo[j] / e
        else:
            cap = inf
        if math.isnan(cap):
            cap = inf
        if cap < best:
            best = cap
            row = j
    return best, row


@_jit
def profile_points(
    edges: FloatArray,
    coef: FloatArray,
    ndeg: IntArray,
    m: int,
    r: int,
    lo: FloatArray,
    hi: FloatArray,
    elo: FloatArray,
    ehi: FloatArray,
    s: FloatArray,
    acc: FloatArray,
    pair: IntArray,
    vel: FloatArray,
    vrow: IntArray,
    cols: FloatArray,
) -> None:
    """The MVC at each ``s`` from the interpolants: its acceleration part and the pair of rows
    that sets it (:func:`mvc_pairs`), and the velocity-limit curve with its row (as
    ``rows.max_velocity``; -1 where unbounded); every column there (:func:`all_columns`) in
    the rows of ``cols``, for :func:`tangent_known` and :func:`velocity_known`."""
    a, b, c, d, lo2, hi2, work = mvc_scratch(m, lo, hi)
    c1, c2 = np.empty(coef.shape[2]), np.empty(coef.shape[2])
    hj = hk = -1  # (the previous point's pair: mvc_point's pruning)
    for p in range(s.size):
        co = cols[p]
        all_columns_with(edges, coef, ndeg, s[p], co, c1, c2)
        if m > 0:
            best, bj, bk = columns_mvc(co, m, a, b, c, d, lo2, hi2, work, hj, hk)
            hj, hk = bj, bk
            acc[p] = best
            pair[p, 0] = bj
            pair[p, 1] = bk
        else:
            acc[p] = inf
            pair[p, 0] = -1
            pair[p, 1] = -1
        best, row = velocity_cap(co, m, r, elo, ehi)
        vel[p] = best
        vrow[p] = row if math.isfinite(best) else -1


@_jit
def rest_flags(
    edges: FloatArray,
    coef: FloatArray,
    ndeg: IntArray,
    m: int,
    lo: FloatArray,
    hi: FloatArray,
    s: FloatArray,
    out: IntArray,
) -> None:
    """1 where no path acceleration is admissible at rest (ṡ = 0) at ``s`` — the rows'
    intervals of ``s̈ = (B − c)/a`` disjoint, or a row with ``a = 0`` whose ``c`` is outside
    its bounds, as ``rows.acceleration_bounds`` at ṡ = 0 — and where a coefficient is not
    finite (the MVC decides there); else 0.  Only the columns ``a`` and ``c`` are evaluated:
    a few times cheaper than :func:`profile_points`, for a dense search of the MVC's zeros
    (it vanishes where rest is not admissible)."""
    cols = np.empty(2 * m, dtype=np.int64)
    for j in range(m):
        cols[j] = j
        cols[m + j] = 2 * m + j
    vals = np.empty(2 * m)
    for p in range(s.size):
        columns(edges, coef, ndeg, s[p], cols, vals)
        upper = inf
        lower = -inf
        bad = False
        for j in range(m):
            a = vals[j]
            c = vals[m + j]
            if not (math.isfinite(a) and math.isfinite(c)):
                bad = True
                break
            if a > 0.0:
                up = (hi[j] - c) / a
                dn = (lo[j] - c) / a
            elif a < 0.0:
                up = (lo[j] - c) / a
                dn = (hi[j] - c) / a
            else:
                if c > hi[j] or c < lo[j]:
                    bad = True
                    break
                continue
            upper = min(upper, up)
            lower = max(lower, dn)
        out[p] = 1 if bad or lower > upper else 0


@_jit
def profile_rows(
    edges: FloatArray,
    coef: FloatArray,
    ndeg: IntArray,
    m: int,
    lo: FloatArray,
    hi: FloatArray,
    rows: IntArray,
    s: FloatArray,
    acc: FloatArray,
    pair: IntArray,
) -> None:
    """The acceleration MVC of the rows ``rows`` alone at each ``s`` and the pair of them that
    sets it (global row indices): :func:`profile_points` restricted to a few rows, for
    locating the change between two known pairs (the others are not evaluated)."""
    q = rows.size
    cols = np.empty(4 * q, dtype=np.int64)
    for i in range(q):
        for f in range(4):
            cols[f * q + i] = f * m + rows[i]
    co = np.empty(4 * q)
    a = np.empty((1, q))
    b = np.empty((1, q))
    c = np.empty((1, q))
    d = np.empty((1, q))
    lo2 = np.empty((1, q))
    hi2 = np.empty((1, q))
    work = np.empty((7, q))
    for i in range(q):
        lo2[0, i] = lo[rows[i]]
        hi2[0, i] = hi[rows[i]]
    for p in range(s.size):
        columns(edges, coef, ndeg, s[p], cols, co)
        for i in range(q):
            a[0, i] = co[i]
            b[0, i] = co[q + i]
            c[0, i] = co[2 * q + i]
            d[0, i] = co[3 * q + i]
        best, bj, bk = mvc_point(a, b, c, d, lo2, hi2, 0, work)
        acc[p] = best
        pair[p, 0] = rows[bj] if bj >= 0 else -1
        pair[p, 1] = rows[bk] if bk >= 0 else -1


@_jit
def pair_mvc(
    edges: FloatArray,
    coef: FloatArray,
    ndeg: IntArray,
    m: int,
    lo: FloatArray,
    hi: FloatArray,
    j: int,
    k: int,
    s: float,
) -> float:
    """The MVC of one pair of rows alone at ``s`` — row ``j``'s lower candidate against row
    ``k``'s upper one, or the static row ``j`` where ``j == k`` (as in :func:`mvc_point`):
    the smooth branch of the MVC that this pair sets.  ``inf`` where the pair does not bound."""
    cols = np.empty(8, dtype=np.int64)
    for f in range(4):
        cols[f] = f * m + j
        cols[4 + f] = f * m + k
    co = np.empty(8)
    columns(edges, coef, ndeg, s, cols, co)
    aj, bj, cj, dj = co[0], co[1], co[2], co[3]
    ak, bk, ck, dk = co[4], co[5], co[6], co[7]
    if j == k and aj == 0.0:
        f_hi = inf
        f_lo = inf
        if math.isfinite(hi[j]):
            f_hi = first_failure(-bj, -dj, hi[j] - cj)
        if math.isfinite(lo[j]):
            f_lo = first_failure(bj, dj, cj - lo[j])
        return min(f_hi, f_lo)
    if aj == 0.0 or ak == 0.0:
        return inf
    blj = lo[j] if aj > 0.0 else hi[j]
    buk = hi[k] if ak > 0.0 else lo[k]
    if not (math.isfinite(blj) and math.isfinite(buk)):
        return inf
    ij = 1.0 / aj
    ik = 1.0 / ak
    return first_failure(-bk * ik + bj * ij, -dk * ik + dj * ij, (buk - ck) * ik - (blj - cj) * ij)


@_jit
def admissible_bounds(
    co: FloatArray, m: int, lo: FloatArray, hi: FloatArray, v: float, out: FloatArray
) -> None:
    """``out = (lower, upper)``: the admissible ``s̈`` at ``ṡ = v`` from every row with
    ``a ≠ 0`` of the columns ``co`` (as ``rows.acceleration_bounds``; ±inf if none)."""
    upper = inf
    lower = -inf
    for i in range(m):
        ai = co[i]
        if ai == 0.0:
            continue
        rest = co[m + i] * v * v + co[3 * m + i] * v + co[2 * m + i]
        from_hi = (hi[i] - rest) / ai
        from_lo = (lo[i] - rest) / ai
        if ai > 0.0:
            up, low = from_hi, from_lo
        else:
            up, low = from_lo, from_hi
        if up < upper:  # noqa: PLR1730 (NaN: no bound, unlike min)
            upper = up
        if low > lower:  # noqa: PLR1730
            lower = low
    out[0] = lower
    out[1] = upper


@_jit
def bounds_one(rows: FloatArray, m: int, v: float, out_f: FloatArray, out_i: IntArray) -> None:
    """``rows.acceleration_bounds`` at one state, compiled: ``rows`` holds a, b, c, d, lo, hi
    (``m`` each); ``out_f = (upper, lower, static_violation)``, ``out_i = (upper_row,
    upper_side, lower_row, lower_side, static_row)`` — the same arithmetic, and the same
    first index on ties (and at NaN, for the static row) as numpy's argmin and argmax."""
    best_u = inf
    best_l = -inf
    iu = 0
    il = 0
    worst = -inf
    srow = 0
    seen_nan = False
    for k in range(2 * m):
        i = k % m
        a = rows[i]
        rest = rows[m + i] * v * v + rows[3 * m + i] * v + rows[2 * m + i]
        bound = rows[5 * m + i] if k < m else rows[4 * m + i]
        cand = (bound - rest) / a
        # (k < m: the upper bound's candidate; an upper limit on s̈ where a > 0)
        if k < m:
            up = cand if a > 0.0 else inf
            low = cand if a < 0.0 else -inf
        else:
            up = cand if a < 0.0 else inf
            low = cand if a > 0.0 else -inf
        if math.isnan(up):
            up = inf
        if math.isnan(low):
            low = -inf
        if k == 0 or up < best_u:
            best_u = up
            iu = k
        if k == 0 or low > best_l:
            best_l = low
            il = k
        if k < m and not seen_nan:
            if a == 0.0:
                x = rest - rows[5 * m + i]
                y = rows[4 * m + i] - rest
                viol = nan if (math.isnan(x) or math.isnan(y)) else max(x, y)
            else:
                viol = -inf
            if math.isnan(viol):
                seen_nan = True
                worst = viol
                srow = i
            elif i == 0 or viol > worst:
                worst = viol
                srow = i
    out_f[0] = best_u
    out_f[1] = best_l
    out_f[2] = worst if (math.isnan(worst) or worst > 0.0) else 0.0  # (+0.0, as np.maximum)
    out_i[0] = iu % m
    out_i[1] = 1 if iu < m else -1
    out_i[2] = il % m
    out_i[3] = 1 if il < m else -1
    out_i[4] = srow


@_jit
def start_active(
    edges: FloatArray,
    coef: FloatArray,
    ndeg: IntArray,
    m: int,
    r: int,
    lo: FloatArray,
    hi: FloatArray,
    elo: FloatArray,
    ehi: FloatArray,
    breakpoints: FloatArray,
    s: float,
    sd: float,
    upper: int,
    direction: int,
    out: IntArray,
    bounds: FloatArray,
) -> int:
    """``curves.initial_active`` compiled where its answer is the row bounding ``s̈`` at
    ``(s, ṡ)`` (from above if ``upper``): 1 with ``out = (row, side)``; 2 where the interval
    of ``s̈`` is empty (beyond its round-off), with ``out`` = (the row of its upper bound, the
    row of its lower one) and ``bounds`` = (upper, lower); else 0 and the Python function
    decides (no second-order row, a static violation, ``ṡ`` on the velocity-limit curve, an
    unbounded acceleration, or ``s`` beyond the interpolants).  The same arithmetic: the
    rows of :func:`every_column` (those ``ChebyshevLimits.evaluate`` returns once the kernel
    exists), :func:`bounds_one`, the noise of ``curves._bounds_noise`` (``rows.row_noise``
    of the two bounding rows) and :func:`velocity_cap`."""
    if m == 0:
        return 0
    for i in range(breakpoints.size):
        if breakpoints[i] == s:
            s = np.nextafter(s, direction * inf)
            break
    if not (edges[0] <= s <= edges[edges.size - 1]):
        return 0
    co = np.empty(coef.shape[2])
    every_column(edges, coef, ndeg, s, co)
    rows = np.empty(6 * m)
    for j in range(4 * m):
        rows[j] = co[j]
    for j in range(m):
        rows[4 * m + j] = lo[j]
        rows[5 * m + j] = hi[j]
    out_f = np.empty(3)
    out_i = np.empty(5, dtype=np.int64)
    bounds_one(rows, m, sd, out_f, out_i)
    if out_f[2] > 0.0:
        return 0
    up, low = out_f[0], out_f[1]
    # curves._bounds_noise: Python's max(|up|, |low|), then the rows' noise over |a|
    big = abs(low) if abs(low) > abs(up) else abs(up)
    floor = _NOISE * big * 16.0
    noise = floor
    if math.isfinite(up) and math.isfinite(low):
        total = 0.0
        for k in (out_i[0], out_i[2]):
            a = co[k]
            b = co[m + k]
            c = co[2 * m + k]
            d = co[3 * m + k]
            bh = abs(hi[k]) if math.isfinite(hi[k]) else 0.0
            bl = abs(lo[k]) if math.isfinite(lo[k]) else 0.0
            bound = bl if bl > bh else bh
            term = _NOISE * (abs(a * up) + abs(b * sd * sd) + abs(d * sd) + abs(c) + bound)
            total += term / abs(a)
        if total > floor:
            noise = total
    if up < low - noise:
        out[0] = out_i[0]
        out[1] = out_i[2]
        bounds[0] = up
        bounds[1] = low
        return 2
    cap = velocity_cap(co, m, r, elo, ehi)[0]
    if sd > 0.0 and sd >= cap * (1.0 - 16.0 * _NOISE):
        return 0
    if upper:
        if not math.isfinite(up):
            return 0
        out[0] = out_i[0]
        out[1] = out_i[1]
    else:
        if not math.isfinite(low):
            return 0
        out[0] = out_i[2]
        out[1] = out_i[3]
    return 1


@_jit
def _tangent_at(
    edges: FloatArray,
    coef: FloatArray,
    ndeg: IntArray,
    m: int,
    lo: FloatArray,
    hi: FloatArray,
    s: float,
    h: float,
    v: float,
    bj: int,
    bk: int,
    co: FloatArray,
    bounds: FloatArray,
) -> float:
    """The tangent function at ``s`` where the MVC is ``v``, set by the pair ``bj, bk``, and
    ``co`` holds every column there (:func:`all_columns`)."""
    admissible_bounds(co, m, lo, hi, v, bounds)
    alpha = 0.5 * (min(max(bounds[1], -1e300), 1e300) + min(max(bounds[0], -1e300), 1e300))
    plus = pair_mvc(edges, coef, ndeg, m, lo, hi, bj, bk, s + h)
    minus = pair_mvc(edges, coef, ndeg, m, lo, hi, bj, bk, s - h)
    return float(alpha - v * ((plus - minus) / (2.0 * h)))


@_jit
def tangent_values(
    edges: FloatArray,
    coef: FloatArray,
    ndeg: IntArray,
    m: int,
    lo: FloatArray,
    hi: FloatArray,
    s: FloatArray,
    h: float,
    out: FloatArray,
) -> None:
    """The tangent function ``α − MVC·MVC′`` on the acceleration MVC at each ``s``: ``α`` the
    admissible s̈ there (the middle of the bounds, which meet on the MVC), ``MVC′`` the central
    difference (step ``h``) of the branch set by the pair binding at ``s``
    (:func:`pair_mvc`); NaN where the MVC is not finite (as
    ``switch_points._tangent_function``)."""
    co = np.empty(coef.shape[2])
    a, b, c, d, lo2, hi2, work = mvc_scratch(m, lo, hi)
    bounds = np.empty(2)
    c1, c2 = np.empty(coef.shape[2]), np.empty(coef.shape[2])
    hj = hk = -1  # (the previous point's pair: mvc_point's pruning)
    for p in range(s.size):
        all_columns_with(edges, coef, ndeg, s[p], co, c1, c2)
        v, bj, bk = columns_mvc(co, m, a, b, c, d, lo2, hi2, work, hj, hk)
        hj, hk = bj, bk
        if bj < 0 or not math.isfinite(v):
            out[p] = nan
            continue
        out[p] = _tangent_at(edges, coef, ndeg, m, lo, hi, s[p], h, v, bj, bk, co, bounds)


@_jit
def tangent_known(
    edges: FloatArray,
    coef: FloatArray,
    ndeg: IntArray,
    m: int,
    lo: FloatArray,
    hi: FloatArray,
    s: FloatArray,
    h: float,
    acc: FloatArray,
    pair: IntArray,
    cols: FloatArray,
    out: FloatArray,
) -> None:
    """:func:`tangent_values` where the MVC, its pair and every column at each ``s`` are
    known (``acc``, ``pair``, ``cols`` of :func:`profile_points`, whose arithmetic is the
    same): the same values without computing them again."""
    bounds = np.empty(2)
    for p in range(s.size):
        v, bj, bk = acc[p], pair[p, 0], pair[p, 1]
        if bj < 0 or not math.isfinite(v):
            out[p] = nan
            continue
        out[p] = _tangent_at(edges, coef, ndeg, m, lo, hi, s[p], h, v, bj, bk, cols[p], bounds)


@_jit
def velocity_values(
    edges: FloatArray,
    coef: FloatArray,
    ndeg: IntArray,
    m: int,
    r: int,
    lo: FloatArray,
    hi: FloatArray,
    elo: FloatArray,
    ehi: FloatArray,
    s: FloatArray,
    out: FloatArray,
) -> None:
    """On the velocity-limit curve at each ``s``: the s̈ needed to follow it minus the
    smallest admissible s̈ there (as ``switch_points._velocity_function``; NaN if ``r = 0``)."""
    ncol = coef.shape[2]
    co = np.empty(ncol)
    bounds = np.empty(2)
    c1, c2 = np.empty(ncol), np.empty(ncol)
    for p in range(s.size):
        if r == 0:
            out[p] = nan
            continue
        all_columns_with(edges, coef, ndeg, s[p], co, c1, c2)
        out[p] = _velocity_at(co, m, r, lo, hi, elo, ehi, bounds)


@_jit
def _velocity_at(
    co: FloatArray,
    m: int,
    r: int,
    lo: FloatArray,
    hi: FloatArray,
    elo: FloatArray,
    ehi: FloatArray,
    bounds: FloatArray,
) -> float:
    """:func:`velocity_values` at one point whose columns are ``co`` (``r > 0``)."""
    best, row = velocity_cap(co, m, r, elo, ehi)
    v = best if math.isfinite(best) else 0.0
    need = -co[4 * m + r + row] * v * v / co[4 * m + row]
    admissible_bounds(co, m, lo, hi, v, bounds)
    return float(need - bounds[0])


@_jit
def velocity_known(
    m: int,
    r: int,
    lo: FloatArray,
    hi: FloatArray,
    elo: FloatArray,
    ehi: FloatArray,
    cols: FloatArray,
    out: FloatArray,
) -> None:
    """:func:`velocity_values` where every column at each point is known (``cols`` of
    :func:`profile_points`, whose arithmetic is the same): the same values."""
    bounds = np.empty(2)
    for p in range(cols.shape[0]):
        out[p] = nan if r == 0 else _velocity_at(cols[p], m, r, lo, hi, elo, ehi, bounds)


@_jit
def profile_key(
    edges: FloatArray,
    coef: FloatArray,
    ndeg: IntArray,
    m: int,
    r: int,
    lo: FloatArray,
    hi: FloatArray,
    elo: FloatArray,
    ehi: FloatArray,
    rows: IntArray,
    mode: int,
    s: float,
) -> int:
    """One key of the boundary at ``s``, for locating where it changes: ``mode`` 0 the pair
    setting the MVC of the rows ``rows`` alone (:func:`profile_rows`), 1 the pair setting the
    MVC, 2 the binding velocity row, 3 whether the acceleration part binds (numbered as
    ``switch_points.find_switch_points``' keys)."""
    x = np.empty(1)
    x[0] = s
    acc = np.empty(1)
    pair = np.empty((1, 2), dtype=np.int64)
    if mode == 0:
        profile_rows(edges, coef, ndeg, m, lo, hi, rows, x, acc, pair)
        return int(pair[0, 0] * (m + 1) + pair[0, 1])
    vel = np.empty(1)
    vrow = np.empty(1, dtype=np.int64)
    cols = np.empty((1, coef.shape[2]))
    profile_points(edges, coef, ndeg, m, r, lo, hi, elo, ehi, x, acc, pair, vel, vrow, cols)
    if mode == 1:
        return int(pair[0, 0] * (m + 1) + pair[0, 1])
    if mode == 2:
        return int(vrow[0])
    return 1 if acc[0] < vel[0] else 0


@_jit
def bisect_key(
    edges: FloatArray,
    coef: FloatArray,
    ndeg: IntArray,
    m: int,
    r: int,
    lo: FloatArray,
    hi: FloatArray,
    elo: FloatArray,
    ehi: FloatArray,
    rows: IntArray,
    mode: int,
    a: float,
    b: float,
) -> float:
    """Where :func:`profile_key` first changes between ``a`` and ``b`` (whose keys differ),
    to round-off: the first pass evaluates the key at the 31 interior points of
    ``numpy.linspace(a, b, 33)`` in order and keeps the interval where it first differs
    from ``a``'s (where the key flickers, as beside a cusp, the first change is the one
    kept, as in ``switch_points._bisect``); inside that interval plain bisection, one
    evaluation a bit (the 31-point passes of the numpy path cost ~3 a bit one by one).  Where
    the key flickers inside that first interval, bisection may stop at a later change than
    the numpy path's passes; a clean change is located to the same round-off."""
    key_a = profile_key(edges, coef, ndeg, m, r, lo, hi, elo, ehi, rows, mode, a)
    step = (b - a) / 32.0
    prev = a
    found = False
    for i in range(1, 32):
        x = i * step + a
        if not (a < x < b) or x == prev:  # (numpy.unique of the points inside)
            continue
        if profile_key(edges, coef, ndeg, m, r, lo, hi, elo, ehi, rows, mode, x) != key_a:
            b = x
            a = prev
            found = True
            break
        prev = x
    if not found:
        a = prev
    for _ in range(200):
        mid = 0.5 * (a + b)
        if not (a < mid < b):
            break
        if profile_key(edges, coef, ndeg, m, r, lo, hi, elo, ehi, rows, mode, mid) != key_a:
            b = mid
        else:
            a = mid
    return 0.5 * (a + b)


@_jit
def kink_locate(
    edges: FloatArray,
    coef: FloatArray,
    ndeg: IntArray,
    m: int,
    r: int,
    lo: FloatArray,
    hi: FloatArray,
    elo: FloatArray,
    ehi: FloatArray,
    rows: IntArray,
    a: float,
    b: float,
    length: float,
    out: FloatArray,
) -> int:
    """A kink of the MVC between ``a`` and ``b``, as ``switch_points.find_switch_points``
    locates it, in one call: bisected on the MVC of the rows ``rows`` (those of the pairs on
    either side) alone (:func:`bisect_key`, mode 0) into ``out[0]``, then checked a few ulps
    either side — the pair of those rows changes there, and every row's MVC has the same
    pair (:func:`profile_points` at both points, as ``boundary_profile``).  Returns 0 where
    the check holds, 1 where it fails (then bisect on every row), 2 where the MVC is NaN at
    a point of the check (``boundary_profile`` then takes the direct path: the caller does)."""
    x = bisect_key(edges, coef, ndeg, m, r, lo, hi, elo, ehi, rows, 0, a, b)
    out[0] = x
    delta = 64.0 * eps * max(abs(x), length)
    ends = np.empty(2)
    ends[0] = max(x - delta, a)
    ends[1] = min(x + delta, b)
    acc = np.empty(2)
    pair = np.empty((2, 2), dtype=np.int64)
    profile_rows(edges, coef, ndeg, m, lo, hi, rows, ends, acc, pair)
    few0 = pair[0, 0] * (m + 1) + pair[0, 1]
    few1 = pair[1, 0] * (m + 1) + pair[1, 1]
    if few0 == few1:
        return 1
    vel = np.empty(2)
    vrow = np.empty(2, dtype=np.int64)
    cols = np.empty((2, coef.shape[2]))
    profile_points(edges, coef, ndeg, m, r, lo, hi, elo, ehi, ends, acc, pair, vel, vrow, cols)
    for i in range(2):
        if math.isnan(acc[i]):
            return 2
    if pair[0, 0] * (m + 1) + pair[0, 1] != few0 or pair[1, 0] * (m + 1) + pair[1, 1] != few1:
        return 1
    return 0


@_jit
def envelope_velocity(
    s: FloatArray,
    origins: FloatArray,
    increasing: IntArray,
    key_off: IntArray,
    keys: FloatArray,
    step_off: IntArray,
    nodes: FloatArray,
    t0s: FloatArray,
    hs: FloatArray,
    spans: FloatArray,
    slacks: FloatArray,
    out: FloatArray,
) -> None:
    """The lowest ``ṡ`` of several curves at each ``s`` (NaN where none reaches), as
    ``CurveSet.velocity_at`` over ``Curve.locate``: curve ``c`` has step boundaries
    ``keys[key_off[c]:key_off[c+1]]`` (σ, ascending), steps ``step_off[c] …`` (anchors,
    starts, sizes), its ``s`` range ``spans[c]`` and its end tolerance ``slacks[c]``."""
    res = np.empty(2)
    for p in range(s.size):
        best = nan
        for c in range(origins.size):
            lo = spans[c, 0]
            hi = spans[c, 1]
            if not (s[p] >= lo - 64.0 * eps * abs(lo) and s[p] <= hi + 64.0 * eps * abs(hi)):
                continue
            k0 = key_off[c]
            k1 = key_off[c + 1] - 1
            sigma = s[p] - origins[c]
            idx = step_of(keys, k0, k1, increasing[c], slacks[c], sigma)
            if idx < 0:
                continue
            k = step_off[c] + idx
            invert_one(nodes[k], t0s[k], hs[k], clamped(keys, k0, k1, slacks[c], sigma), res)
            v = res[1]
            if math.isnan(best) or (not math.isnan(v) and v < best):
                best = v
        out[p] = best


@_jit
def _meet_value(
    node: FloatArray,
    t0: float,
    h: float,
    theta: float,
    origin: float,
    origins: FloatArray,
    increasing: IntArray,
    key_off: IntArray,
    keys: FloatArray,
    step_off: IntArray,
    nodes: FloatArray,
    t0s: FloatArray,
    hs: FloatArray,
    spans: FloatArray,
    slacks: FloatArray,
    tb: FloatArray,
    yb: FloatArray,
    sb: FloatArray,
    vb: FloatArray,
) -> float:
    """The crossing function at ``θ`` of the step: the other curves' lowest ``ṡ`` minus
    this one's (``inf`` where none reaches; as ``curves._MeetEvents.values`` on the step's
    continuous extension, NaN read as ``inf``)."""
    tb[0] = t0 + theta * h
    dense_points(node, t0, h, tb, yb)
    sb[0] = origin + yb[0, 0]
    envelope_velocity(
        sb, origins, increasing, key_off, keys, step_off, nodes, t0s, hs, spans, slacks, vb
    )
    if math.isnan(vb[0]):
        return inf
    value = vb[0] - yb[1, 0]
    return inf if math.isnan(value) else value


@_jit
def meet_event(
    node: FloatArray,
    t0: float,
    h: float,
    origin: float,
    origins: FloatArray,
    increasing: IntArray,
    key_off: IntArray,
    keys: FloatArray,
    step_off: IntArray,
    nodes: FloatArray,
    t0s: FloatArray,
    hs: FloatArray,
    spans: FloatArray,
    slacks: FloatArray,
) -> float:
    """Where the step (anchors ``node``, ``[t0, t0 + h]``, ``s = origin + σ``) first meets
    the other curves, as θ in [0, 1], or NaN: ``curves._first_event`` on the crossing
    function compiled — no other curve at or below this one at an anchor after the start
    (checked on the anchors' states, then on the extension at the anchors' times) is no
    crossing; else the first such bracket, refined by Brent's method (xtol = rtol = 4 ε)
    from where the function is defined, or dropped if its end value was noise.  (Should Brent
    not converge in 100 iterations, its last iterate is returned, as by :func:`refine_event`;
    the Python path raised ``RuntimeError``.)"""
    n = node.shape[1]
    sb = np.empty(1)
    vb = np.empty(1)
    below = False
    for j in range(1, n):
        sb[0] = origin + node[0, j]
        envelope_velocity(
            sb, origins, increasing, key_off, keys, step_off, nodes, t0s, hs, spans, slacks, vb
        )
        if not math.isnan(vb[0]) and vb[0] - node[1, j] <= 0.0:
            below = True
            break
    if not below:
        return nan
    ts = np.empty(n)
    for j in range(n):
        ts[j] = t0 + cheb[j] * h
    ys = np.empty((2, n))
    dense_points(node, t0, h, ts, ys)
    sv = np.empty(n)
    for j in range(n):
        sv[j] = origin + ys[0, j]
    other = np.empty(n)
    envelope_velocity(
        sv, origins, increasing, key_off, keys, step_off, nodes, t0s, hs, spans, slacks, other
    )
    tb = np.empty(1)
    yb = np.empty((2, 1))

    def f(theta: float) -> float:
        return _meet_value(
            node, t0, h, theta, origin, origins, increasing, key_off, keys, step_off, nodes,
            t0s, hs, spans, slacks, tb, yb, sb, vb,
        )  # fmt: skip

    for j in range(1, n):
        g = inf if math.isnan(other[j]) else other[j] - ys[1, j]
        if not g <= 0.0:
            continue
        a_th = float((ts[j - 1] - t0) / h)
        b_th = float((ts[j] - t0) / h)
        fa = f(a_th)
        fb = f(b_th)
        if math.isinf(fa) and fb <= 0.0:
            blo, bhi = a_th, b_th
            for _ in range(80):
                mid = 0.5 * (blo + bhi)
                if math.isinf(f(mid)):
                    blo = mid
                else:
                    bhi = mid
            a_th = bhi
            fa = f(a_th)
        if not fa > 0.0:
            return a_th
        if not fb <= 0.0:  # the anchor's value was noise: no crossing in this bracket
            continue
        if fb == 0.0:
            return b_th
        w = np.empty(BRENT_WORK)
        _brent_work(w, a_th, b_th, fa, fb, 4.0 * eps, 4.0 * eps)
        for _ in range(100):
            if _brent_advance(w):
                break
            w[4] = f(w[1])
        return float(w[1])
    return nan


# -- the analytic arc through a singular point (toptrack.solver.singular_arc) -------------

ARC_TERMS = 18
"""Taylor terms of ``ṡ²(s)`` on the arc through a singular point."""
ARC_POINTS = 33
"""Chebyshev–Lobatto points across the arc: its check of every row and its time integral."""


def _lobatto_transform(npt: int) -> FloatArray:
    """The matrix from values at the ``npt`` Chebyshev–Lobatto points ``−cos(πi/(npt − 1))``
    to the coefficients of their Chebyshev interpolant (a discrete cosine transform)."""
    nn = npt - 1
    k, i = np.meshgrid(np.arange(npt), np.arange(npt), indexing="ij")
    w = np.where((i == 0) | (i == nn), 0.5, 1.0) * np.where((k == 0) | (k == nn), 0.5, 1.0)
    out: FloatArray = w * (2.0 / nn) * np.cos(k * np.pi * (nn - i) / nn)
    return out


_ARC_TRANSFORM = _lobatto_transform(ARC_POINTS)
_ARC_TRANSFORM_T = np.ascontiguousarray(_ARC_TRANSFORM.T)
"""(Its transpose: :func:`arc_check` sums every coefficient at once, point by point.)"""
_ARC_GAPS = np.diff(-np.cos(np.pi * np.arange(ARC_POINTS) / (ARC_POINTS - 1)))
"""The gaps between the Chebyshev–Lobatto points of ``[−1, 1]``."""
_ARC_COS = np.array(
    [
        [math.cos(math.pi * j * (ARC_POINTS - 1 - i) / (ARC_POINTS - 1)) for i in range(ARC_POINTS)]
        for j in range(ARC_POINTS)
    ]
)
"""``cos(π j (n − i) / n)`` for :func:`arc_time` (``n = ARC_POINTS − 1``), as it computed them
point by point (``math.cos``: the same function as the compiled code's)."""


@_jit
def taylor_column(
    coef: FloatArray, n: int, k: int, x0: float, col: int, scale: float, out: FloatArray
) -> None:
    """``out[r] = f⁽ʳ⁾(s₀)/r!`` for ``r < out.size``: the Taylor coefficients at ``x₀`` of
    stretch ``k``'s Chebyshev series (``n`` terms) of column ``col``, ``scale = dx/ds``
    (the series differentiated term by term, ``c′_{j−1} = c′_{j+1} + 2j c_j``, and summed
    by Clenshaw's recurrence)."""
    c = np.empty(n)
    d = np.empty(n)
    for j in range(n):
        c[j] = coef[k, j, col]
    m = n
    factor = 1.0  # scaleʳ / r!
    x2 = 2.0 * x0
    for r in range(out.size):
        if m <= 0:
            out[r] = 0.0
            continue
        b1 = 0.0
        b2 = 0.0
        for j in range(m - 1, 0, -1):
            tmp = x2 * b1 - b2 + c[j]
            b2 = b1
            b1 = tmp
        out[r] = (x0 * b1 - b2 + c[0]) * factor
        nd = m - 1
        if nd == 0:
            m = 0
            continue
        d[nd - 1] = 2.0 * nd * c[nd]
        if nd >= 2:
            d[nd - 2] = 2.0 * (nd - 1) * c[nd - 1]
        for j in range(nd - 3, -1, -1):
            d[j] = d[j + 2] + 2.0 * (j + 1) * c[j + 1]
        d[0] *= 0.5
        for j in range(nd):
            c[j] = d[j]
        m = nd
        factor *= scale / (r + 1)


@_jit
def singular_series(
    a: FloatArray, b: FloatArray, c: FloatArray, bound: float, x: FloatArray
) -> bool:
    """The Taylor coefficients ``x[n]`` of ``ṡ²(s₀ + u)`` on the analytic solution of
    ``a s̈ + b ṡ² + c = bound`` through a zero of ``a`` (``s̈ = x′/2``; ``a``, ``b``, ``c``
    the row's Taylor coefficients at ``s₀``, ``a[0]`` taken as 0): the coefficient of ``uⁿ``
    gives ``x_n (n a₁/2 + b₀) = −[Σ_{i≥2} a_i (n−i+1) x_{n−i+1}/2 + Σ_{i≥1} b_i x_{n−i} + c_n]``,
    ``x₀ = (bound − c₀)/b₀``.  False where ``x₀ ≤ 0`` or a factor ``n a₁/2 + b₀`` (nearly)
    vanishes (a resonance: no analytic solution of this form), or a coefficient is not
    finite."""
    x[0] = (bound - c[0]) / b[0]
    if not x[0] > 0.0:
        return False
    for n in range(1, x.size):
        den = 0.5 * n * a[1] + b[0]
        if not abs(den) > 1e-8 * (abs(0.5 * n * a[1]) + abs(b[0])):
            return False
        acc = c[n]
        for i in range(2, n + 1):
            acc += 0.5 * a[i] * (n - i + 1) * x[n - i + 1]
        for i in range(1, n + 1):
            acc += b[i] * x[n - i]
        x[n] = -acc / den
        if not math.isfinite(x[n]):
            return False
    return True


@_jit
def horner(x: FloatArray, u: float) -> tuple[float, float]:
    """``(X(u), X′(u))`` of the power series ``x``."""
    v = 0.0
    dv = 0.0
    for n in range(x.size - 1, -1, -1):
        dv = dv * u + v
        v = v * u + x[n]
    return v, dv


@_jit
def arc_check(
    edges: FloatArray,
    coef: FloatArray,
    ndeg: IntArray,
    m: int,
    r: int,
    lo: FloatArray,
    hi: FloatArray,
    elo: FloatArray,
    ehi: FloatArray,
    row: int,
    bound: float,
    side: int,
    s0: float,
    x: FloatArray,
    dl: float,
    dr: float,
    tol: float,
    g: FloatArray,
) -> int:
    """Whether the series arc ``ṡ² = X(s − s₀)`` on ``[s₀ − dl, s₀ + dr]`` is the extremal
    curve there, at :data:`ARC_POINTS` Chebyshev–Lobatto points: ``X > 0``; ``row`` (at
    ``bound``, its upper one for ``side`` +1) bounding s̈ from above after ``s₀`` and from
    below before it; ``row`` at
    ``bound`` to ``100·tol`` of its terms' size (the series solves the row's equation); every
    other limit inside its bounds by 1e-6 of their size at the points and, by a bound on its
    slack's curvature from the slack's Chebyshev interpolant, between them too (none becomes
    active on the arc).
    ``g`` gets ``1/ṡ`` at the points (for the arc's time).  Returns 0, or 1 where the row's
    residual is too large (the series has not converged), 2 where ``X ≤ 0`` (or a value is
    not finite), 3 where the row bounds s̈ from the other side, 4 where another limit is
    too close to its bounds."""
    npt = g.size
    co = np.empty(coef.shape[2])
    w = dl + dr
    # each bound's slack apart (beyond the margin; the row itself and no bound: inf): both
    # are smooth where their minimum is not
    slack = np.full((2 * (m + r), npt), inf)
    for i in range(npt):
        y = -math.cos(math.pi * i / (npt - 1))
        u = 0.5 * ((dr - dl) + w * y)
        if i == 0:
            u = -dl
        elif i == npt - 1:
            u = dr
        xv, xp = horner(x, u)
        if not xv > 0.0:
            return 2
        sd = math.sqrt(xv)
        sdd = 0.5 * xp
        g[i] = 1.0 / sd
        every_column(edges, coef, ndeg, s0 + u, co)
        for j in range(m):
            aj = co[j] * sdd
            bj = co[m + j] * xv
            dj = co[3 * m + j] * sd
            cj = co[2 * m + j]
            val = aj + bj + dj + cj
            if not math.isfinite(val):
                return 2
            if j == row:
                # the row bounds s̈ from above after s₀, from below before it (its inertia
                # changes sign there, as side·a₁ > 0): the arc is the forward curve at the
                # largest s̈ after the point and the backward one at the smallest before it
                if abs(u) > 1e-3 * w and not co[j] * side * u > 0.0:
                    return 3
                size = abs(aj) + abs(bj) + abs(dj) + abs(cj) + abs(bound)
                if not abs(val - bound) <= 100.0 * tol * size + 64.0 * eps * size:
                    return 1
                continue
            bnd = 0.0
            if math.isfinite(hi[j]):
                bnd = abs(hi[j])
            if math.isfinite(lo[j]) and abs(lo[j]) > bnd:
                bnd = abs(lo[j])
            margin = 1e-6 * (bnd + abs(aj) + abs(bj) + abs(dj) + abs(cj))
            slack[2 * j, i] = hi[j] - val - margin
            slack[2 * j + 1, i] = val - lo[j] - margin
        for j in range(r):
            ev = co[4 * m + j] * sd
            bnd = 0.0
            if math.isfinite(ehi[j]):
                bnd = abs(ehi[j])
            if math.isfinite(elo[j]) and abs(elo[j]) > bnd:
                bnd = abs(elo[j])
            margin = 1e-6 * (bnd + abs(ev))
            slack[2 * (m + j), i] = ehi[j] - ev - margin
            slack[2 * (m + j) + 1, i] = ev - elo[j] - margin
    # every other limit clear of its bounds at the points, and between them: on each gap
    # [y_i, y_i+1] of the points a function with |f″| ≤ M is at least min(f_i, f_i+1) − M h²/8
    # (its distance to the chord); M is bounded from the slack's Chebyshev interpolant
    # through the points, Σ |c_k| T_k″(1) with T_k″(1) = k²(k² − 1)/3, and its two last
    # coefficients stand for the interpolant's own error (the slacks are smooth on the arc:
    # the rows' interpolants on one stretch, and the series)
    nn = npt - 1
    ck = np.empty(npt)
    basis_t = _ARC_TRANSFORM_T  # (npt is ARC_POINTS: g is the arc's, series_arc)
    gaps = _ARC_GAPS
    for j in range(2 * (m + r)):
        if slack[j, 0] == inf:
            continue
        for i in range(npt):
            if not slack[j, i] > 0.0:
                return 4
        # (each coefficient summed over the points in order, all of them at once: the same
        # sums as one coefficient at a time, without its chain of dependent additions)
        for k in range(npt):
            ck[k] = 0.0
        for i in range(npt):
            v = slack[j, i]
            for k in range(npt):
                ck[k] += basis_t[i, k] * v
        curv = 0.0
        for k in range(2, npt):
            curv += abs(ck[k]) * k * k * (k * k - 1.0) / 3.0
        tail = abs(ck[nn]) + abs(ck[nn - 1])
        for i in range(nn):
            h = gaps[i]
            low = min(slack[j, i], slack[j, i + 1])
            if not low > curv * h * h / 8.0 + tail:
                return 4
    return 0


@_jit
def arc_time(g: FloatArray, w: float, out: FloatArray) -> float:
    """The Chebyshev coefficients (``out``, ``g.size + 1`` of them) of the time
    ``τ(y) = ∫₋₁ʸ g (w/2) dy′`` from ``g = 1/ṡ`` at the Chebyshev–Lobatto points of the
    arc (``w`` its width in ``s``), and the relative size of ``g``'s last two coefficients
    (how well its interpolant has converged)."""
    n = g.size - 1
    cg = np.zeros(n + 3)
    cosines = _ARC_COS
    assert g.size == cosines.shape[0]  # (the arc's points: series_arc)
    for j in range(n + 1):
        acc = 0.0
        for i in range(n + 1):
            term = g[i] * cosines[j, i]  # cos(π j (n − i) / n): points ascending, x_i = −cos
            if i % n == 0:  # (the two ends)
                term *= 0.5
            acc += term
        cg[j] = 2.0 * acc / n
    cg[0] *= 0.5
    cg[n] *= 0.5
    half = 0.5 * w
    for j in range(1, n + 2):
        if j == 1:
            out[1] = half * (cg[0] - 0.5 * cg[2])
        else:
            out[j] = half * (cg[j - 1] - cg[j + 1]) / (2.0 * j)
    c0 = 0.0
    sign = -1.0
    for j in range(1, n + 2):
        c0 -= out[j] * sign
        sign = -sign
    out[0] = c0
    return float((abs(cg[n]) + abs(cg[n - 1])) / (abs(cg[0]) + 1e-300))


@_jit
def cheb_value(c: FloatArray, y: float) -> float:
    """``Σ c_j T_j(y)`` (Clenshaw)."""
    b1 = 0.0
    b2 = 0.0
    y2 = 2.0 * y
    for j in range(c.size - 1, 0, -1):
        tmp = y2 * b1 - b2 + c[j]
        b2 = b1
        b1 = tmp
    return float(y * b1 - b2 + c[0])


@_jit
def arc_nodes(
    x: FloatArray, dl: float, dr: float, tau: FloatArray, t_end: float, node: FloatArray
) -> None:
    """The anchors ``(σ, ṡ)`` (``σ`` from ``s₀ − dl``) of the arc's step ``[0, t_end]`` at
    the Chebyshev–Lobatto times: ``τ(u) = θ t_end`` solved for ``u`` by Newton's method
    (``dτ/du = 1/ṡ``), from the straight-line guess."""
    w = dl + dr
    npt = cheb.size
    t_total = cheb_value(tau, 1.0)
    for p in range(npt):
        target = cheb[p] * t_end
        if p == 0:
            u = -dl
        else:
            u = -dl + w * min(target / t_total, 1.0)
            for _ in range(50):
                y = (2.0 * u - (dr - dl)) / w
                f = cheb_value(tau, y) - target
                xv, _ = horner(x, u)
                step = f * math.sqrt(max(xv, 0.0))
                u_new = u - step
                u_new = min(max(u_new, -dl), dr)
                done = abs(u_new - u) <= 4.0 * eps * w
                u = u_new
                if done:
                    break
        xv, _ = horner(x, u)
        node[0, p] = u + dl
        node[1, p] = math.sqrt(max(xv, 0.0))
    node[0, 0] = 0.0


@_jit
def series_arc(
    edges: FloatArray,
    coef: FloatArray,
    ndeg: IntArray,
    m: int,
    r: int,
    lo: FloatArray,
    hi: FloatArray,
    elo: FloatArray,
    ehi: FloatArray,
    row: int,
    bound: float,
    side: int,
    s0: float,
    left: float,
    right: float,
    tol: float,
    x: FloatArray,
    tau: FloatArray,
    node: FloatArray,
    out: FloatArray,
) -> int:
    """The analytic arc through the singular point ``s₀`` of ``row`` (at ``bound``), at most
    ``left`` before and ``right`` after it (within the stretch of ``s₀``): its series
    (``x``, :func:`singular_series` of :func:`taylor_column`), its widths (the largest the
    truncation allows, ``|x_n| dⁿ ≤ tol·x₀`` for the last two terms, quartered until
    :func:`arc_check` and the time's interpolant accept them, at most three times), the
    time's Chebyshev coefficients (``tau``) and the anchors of its one step.  ``out`` =
    (dl, dr, duration, local time at ``s₀``).  Returns 0, or why there is none: 1 a viscous
    term or no series, 2 no room, ``10 +`` the last :func:`arc_check` status (10: the time's
    interpolant) where no width passed."""
    k = stretch(edges, s0)
    lo_k, hi_k = edges[k], edges[k + 1]
    scale = 2.0 / (hi_k - lo_k)
    x0 = (2.0 * s0 - (lo_k + hi_k)) / (hi_k - lo_k)
    n = ndeg[k]
    nt = x.size
    ta = np.empty(nt)
    tb = np.empty(nt)
    tc = np.empty(nt)
    for j in range(n):
        if coef[k, j, 3 * m + row] != 0.0:
            return 1
    taylor_column(coef, n, k, x0, row, scale, ta)
    taylor_column(coef, n, k, x0, m + row, scale, tb)
    taylor_column(coef, n, k, x0, 2 * m + row, scale, tc)
    if not singular_series(ta, tb, tc, bound, x):
        return 1
    d = math.inf
    for i in (nt - 2, nt - 1):
        if x[i] != 0.0:
            d = min(d, (tol * x[0] / abs(x[i])) ** (1.0 / i))
    margin = 1e-9 * (hi_k - lo_k)
    dl = min(d, left, s0 - lo_k - margin)
    dr = min(d, right, hi_k - margin - s0)
    g = np.empty(tau.size - 1)
    for _ in range(4):
        if not (dl > 0.0 and dr > 0.0):
            return 2
        status = arc_check(
            edges, coef, ndeg, m, r, lo, hi, elo, ehi, row, bound, side, s0, x, dl, dr, tol, g
        )
        if status == 0 and arc_time(g, dl + dr, tau) <= tol:
            out[0] = dl
            out[1] = dr
            out[2] = cheb_value(tau, 1.0)
            out[3] = cheb_value(tau, (dl - dr) / (dl + dr))
            arc_nodes(x, dl, dr, tau, out[2], node)
            return 0
        dl *= 0.25
        dr *= 0.25
    return 10 + status


_NO_MEET = (
    np.zeros(0),
    np.zeros(0, dtype=np.int64),
    np.zeros(1, dtype=np.int64),
    np.zeros(0),
    np.zeros(1, dtype=np.int64),
    np.zeros((0, 2, _DENSE + 1)),
    np.zeros(0),
    np.zeros(0),
    np.zeros((0, 2)),
    np.zeros(0),
)
"""Empty curve arrays for :func:`run_steps` without crossings to scan (typed as the real
ones, so that both calls share one compiled version)."""


@dataclass
class Kernel:
    """The row coefficients of a :class:`~toptrack.limits.approximation.ChebyshevLimits` as
    flat arrays for the compiled kernels: stretch ``edges``, Chebyshev coefficients
    ``coef[stretch, j, column]`` (``ndeg`` of them per stretch; columns a, b, c, d of the
    ``m`` second-order rows, then e, e′ of the ``r`` first-order rows) and the bounds."""

    edges: FloatArray
    coef: FloatArray
    ndeg: IntArray
    m: int
    r: int
    lo: FloatArray
    hi: FloatArray
    elo: FloatArray
    ehi: FloatArray

    @classmethod
    def create(cls, limits: Any) -> Kernel | None:
        """The kernel for ``limits``, or ``None`` where it does not apply (not a Chebyshev
        representation, a stretch evaluated directly, or numba unavailable)."""
        stretches = getattr(limits, "stretches", None)
        if not stretches or any(st.coef is None for st in stretches):
            return None
        if not jit_enabled():
            return None
        m, r = int(limits.m), int(limits.r)
        ncol = 4 * m + 2 * r
        nmax = max(st.coef.shape[0] for st in stretches)
        coef = np.zeros((len(stretches), nmax, ncol))
        for k, st in enumerate(stretches):
            coef[k, : st.coef.shape[0]] = st.coef[:, :ncol]  # (then q′ columns)
        edges = np.array([st.lo for st in stretches] + [stretches[-1].hi], dtype=float)
        ndeg = np.array([st.coef.shape[0] for st in stretches], dtype=np.int64)
        return cls(
            edges,
            coef,
            ndeg,
            m,
            r,
            np.ascontiguousarray(limits.lo, dtype=float),
            np.ascontiguousarray(limits.hi, dtype=float),
            np.ascontiguousarray(limits.elo, dtype=float),
            np.ascontiguousarray(limits.ehi, dtype=float),
        )

    _memo: dict[Any, Any] = field(default_factory=dict, repr=False, compare=False)
    """Small arrays the Python side passes again and again (made once: read, never written)."""

    def active_columns(self, row: int, order: int) -> IntArray:
        """Columns the right-hand side needs: a, b, c, d of a second-order row, or e, e′."""
        key = ("active", row, order)
        got: IntArray | None = self._memo.get(key)
        if got is None:
            m, r = self.m, self.r
            if order == 2:
                got = np.array([row, m + row, 2 * m + row, 3 * m + row], dtype=np.int64)
            else:
                got = np.array([4 * m + row, 4 * m + r + row], dtype=np.int64)
            self._memo[key] = got
        return got

    def rest_safe(self) -> NDArray[np.bool_]:
        """Per stretch, whether rest (ṡ = 0, s̈ = 0) is admissible everywhere on it, proved
        from the Chebyshev coefficients alone: every second-order row's ``c`` (its value at
        rest) stays strictly inside its bounds, as ``|Σ c_j T_j(x) − c_0| ≤ Σ_{j≥1} |c_j|``
        on ``|x| ≤ 1``, with room for the evaluation's round-off — ``1e-10·(|c_0| + Σ|c_j|)``
        (Clenshaw's error measured ≤ 1.6e-11 of that sum up to 1,024 terms) plus
        ``δ·Σ j² |c_j|`` for a point's position ``x`` rounding past ±1 by up to
        ``δ = 8ε·max(|lo|, |hi|)/(hi − lo)`` at the stretch's ends (``|T_j′| ≤ j²``).  Where it
        holds, :func:`rest_flags` is 0 at every point of the stretch: ``s̈ = 0`` is inside
        every row's interval ``(B − c)/a`` (or ``c`` is inside the bounds where ``a = 0``),
        with every coefficient finite — so the dense search of the MVC's zeros need not
        evaluate the rows there."""
        key = ("rest_safe",)
        got: NDArray[np.bool_] | None = self._memo.get(key)
        if got is None:
            m = self.m
            # (every stretch at once: the rows past a stretch's ndeg are zeros)
            finite = np.isfinite(self.coef[:, :, : 3 * m]).all(axis=(1, 2))
            c = self.coef[:, :, 2 * m : 3 * m]
            magnitude = np.abs(c)
            centre = c[:, 0]
            spread = magnitude[:, 1:].sum(axis=1)
            lo_e, hi_e = self.edges[:-1], self.edges[1:]
            overshoot = 8 * _EPS * np.maximum(np.abs(lo_e), np.abs(hi_e)) / (hi_e - lo_e)
            squares = np.arange(c.shape[1], dtype=float) ** 2
            room = 1e-10 * (np.abs(centre) + spread)
            room += overshoot[:, None] * np.einsum("j,kjm->km", squares, magnitude)
            inside = (centre - spread - room > self.lo) & (centre + spread + room < self.hi)
            got = finite & inside.all(axis=1)
            self._memo[key] = got
        return got

    def column(self, k: int) -> IntArray:
        """The column ``k`` alone, as the compiled functions of some columns take it."""
        key = ("column", k)
        got: IntArray | None = self._memo.get(key)
        if got is None:
            got = self._memo[key] = np.array([k], dtype=np.int64)
        return got

    def knots(self, breakpoints: FloatArray) -> FloatArray:
        """``breakpoints`` (the array of the limits this kernel interpolates) contiguous."""
        got = self._memo.get(("knots", id(breakpoints)))
        if got is None or got[0] is not breakpoints:  # (the array itself kept: ids recur)
            got = (breakpoints, np.ascontiguousarray(breakpoints, dtype=float))
            self._memo[("knots", id(breakpoints))] = got
        out: FloatArray = got[1]
        return out


class KernelStep(Step):
    """An accepted step of :class:`KernelPiece`, with a continuous extension anchored at the
    Chebyshev–Lobatto points as :class:`toptrack.integrate.rk.VernerStep`'s and interpolated
    barycentrically; the anchors come from the kernel (:func:`extension_nodes` at tight
    tolerances, else :func:`hermite_nodes`, or re-steps near events; a truncated step's
    Hermite anchors, :meth:`KernelPiece.nodes`)."""

    def __init__(
        self,
        piece: KernelPiece,
        t0: float,
        h: float,
        y0: FloatArray,
        y1: FloatArray,
        node: FloatArray | None,
    ):
        self.piece = piece
        self.t0 = t0
        self.t1 = t0 + h
        self.y0 = y0
        self.y1 = y1
        self._nodes = node
        self.event: tuple[float, FloatArray] | None = None
        """θ of the step's event and the state there where :func:`exact_root` located it
        on a direct re-step (the anchors are then the cheaper ones): :meth:`truncate` cuts
        the step there to that state."""
        self.meet: tuple[float, FloatArray] | None = None
        """The same for its crossing of the other curves (θ NaN: none)."""
        self.exact = False
        """Whether the anchors are the exact re-steps (:func:`rk_nodes`)."""

    def margin(self) -> float:
        """:func:`cheap_margin` of the piece's tolerance: how near another curve, relative to
        ``ṡ``, on the cheaper anchors the exact re-steps decide a crossing."""
        return float(cheap_margin(self.piece.rtol))

    def exact_anchors(self) -> FloatArray:
        """The exact re-steps to every anchor (:func:`rk_nodes`), kept as the anchors."""
        if not self.exact:
            out = np.empty((2, _DENSE + 1))
            y0, y1 = self.y0, self.y1
            compiled: Any = rk_nodes
            compiled(
                *self.piece._rhs_args(), float(y0[0]), float(y0[1]), self.h, float(y1[0]),
                float(y1[1]), out,
            )  # fmt: skip
            self.piece._count((_DENSE - 1) * (_TAB_B.size - 1) + 1)
            self._nodes = out
            self.exact = True
        assert self._nodes is not None
        return self._nodes

    def _node_values(self) -> FloatArray:
        if self._nodes is None:
            self._nodes = self.piece.nodes(self.y0, self.h, self.y1)
        return self._nodes

    def __call__(self, t: ArrayLike) -> FloatArray:
        tt = np.asarray(t, dtype=float)
        flat = np.ascontiguousarray(tt.ravel())
        out = np.empty((2, flat.size))
        dense_points(self._node_values(), self.t0, self.h, flat, out)
        piece = self.piece
        if piece.order == 1:  # (on the velocity limit between the anchors too)
            k = piece.k
            project_points(
                k.edges, k.coef, k.ndeg, piece.acols, piece.bound, piece.origin, piece.wlo,
                piece.whi, out, 0,
            )  # fmt: skip
        return out[:, 0] if tt.ndim == 0 else out.reshape(2, *tt.shape)

    def path_acceleration(self, sigma: FloatArray, sd: FloatArray) -> FloatArray:
        """``s̈`` of the step's piece at states ``(σ, ṡ)`` (its active row at its bound, as
        ``PhaseRhs.acceleration``), compiled."""
        s_arr = np.ascontiguousarray(sigma, dtype=float).ravel()
        out = np.empty(s_arr.size)
        accel_points(
            *self.piece._rhs_args(), s_arr, np.ascontiguousarray(sd, dtype=float).ravel(), out
        )
        return out

    def truncate(self, t: float) -> KernelStep:
        """The step ending at ``t`` at its continuous extension's state there (where an
        event located on the extension makes its function vanish: a fresh re-step would
        differ by the extension's error, ~1e-8 of the state at rtol 1e-6, and start the next
        piece off the limit that became active), its anchors :meth:`KernelPiece.nodes`."""
        if t == self.t1:
            return self
        y_t = None
        for located in (self.event, self.meet):
            if located is not None and t == self.t0 + located[0] * self.h:
                y_t = located[1].copy()
        if y_t is None:
            y_t = self(t)
        return KernelStep(self.piece, self.t0, t - self.t0, self.y0, y_t, None)


class KernelPiece:
    """One piece of an extremal curve (one active row) integrated by the compiled kernels:
    the same stepping, continuous extension and event scan as the numpy path of
    :func:`toptrack.solver.curves.integrate_curve`, for the events ``kinds`` (rows,
    velocity rows, stall, path end, breakpoint; crossings of other curves are scanned by
    the caller on the returned step)."""

    def __init__(
        self,
        kernel: Kernel,
        row: int,
        side: int,
        order: int,
        origin: float,
        window: tuple[float, float] | None,
        kinds: IntArray,
        rows: IntArray,
        sides: IntArray,
        values: FloatArray,
        direction: int,
        s_limit: float,
        rtol: float,
        atol: FloatArray,
        counter: Any = None,
    ):
        self.k = kernel
        self.counter = counter
        """An object whose ``n_evals`` counts right-hand-side evaluations too (the piece's
        ``PhaseRhs``), including those of steps truncated or interpolated later."""
        self.row, self.order = row, order
        self.acols = kernel.active_columns(row, order)
        if order == 2:
            self.bound = float(kernel.hi[row] if side > 0 else kernel.lo[row])
        else:  # (the followed velocity row's: e ṡ = bound, on_velocity_limit)
            self.bound = float(kernel.ehi[row] if side > 0 else kernel.elo[row])
        self.origin = origin
        self.wlo, self.whi = window if window is not None else (-math.inf, math.inf)
        self.kinds, self.rows, self.sides, self.values = kinds, rows, sides, values
        self.direction = direction
        self.s_limit = s_limit
        self.rtol = float(rtol)
        tol = np.asarray(atol, dtype=float)
        self.atol = np.array([tol, tol]) if tol.ndim == 0 else tol.astype(float).reshape(2)
        self.n_evals = 0

    def _count(self, n: int) -> None:
        self.n_evals += n
        if self.counter is not None:
            self.counter.n_evals += n

    def _rhs_args(
        self,
    ) -> tuple[FloatArray, FloatArray, IntArray, IntArray, int, float, float, float, float]:
        k = self.k
        return (
            k.edges,
            k.coef,
            k.ndeg,
            self.acols,
            self.order,
            self.bound,
            self.origin,
            self.wlo,
            self.whi,
        )

    def first_step(self, t: float, y: FloatArray) -> float:
        """The starting step size (NaN if the right-hand side is not finite at ``y``)."""
        self._count(2)
        return float(
            rk_start(
                *self._rhs_args(),
                t,
                float(y[0]),
                float(y[1]),
                self.direction,
                self.rtol,
                float(self.atol[0]),
                float(self.atol[1]),
            )
        )

    def restep(self, y0: FloatArray, h: float) -> FloatArray:
        """The state one direct Runge–Kutta step of size ``h`` after ``y0`` (onto the
        followed velocity limit on an order-1 piece): the tests' reference for the
        extension (the solver cuts steps on the extension itself, :meth:`KernelStep.truncate`)."""
        out = np.empty(4)
        rk_restep(*self._rhs_args(), float(y0[0]), float(y0[1]), h, out)
        self._count(_TAB_B.size)
        return out[:2].copy()

    def nodes(self, y0: FloatArray, h: float, y1: FloatArray) -> FloatArray:
        """The anchors of a step cut at an event (:meth:`KernelStep.truncate`): the Hermite
        extension (:func:`hermite_nodes`; before its event the right-hand side is smooth)."""
        out = np.empty((2, _DENSE + 1))
        buf = np.empty(4)
        kk = np.empty((_TAB_B.size, 2))
        args = self._rhs_args()
        f0 = accel(*args, float(y0[0]), float(y0[1]), buf)
        kk[0, 0], kk[0, 1] = float(y0[1]), f0  # (the re-steps' first stage)
        hermite_nodes(
            *args, float(y0[0]), float(y0[1]), h, float(y1[0]), float(y1[1]), f0, out, buf, kk
        )
        self._count(_HERMITE_EVALS + 1)
        return out

    def run(
        self, t: float, y: FloatArray, h: float, meet: tuple[Any, ...] | None, count: int
    ) -> tuple[list[tuple[KernelStep, float, float, int, bool]], bool]:
        """Up to ``count`` consecutive accepted steps in one compiled call
        (:func:`run_steps`): ``[(step, next |h|, θ of its earliest event or NaN, its index
        or -1, whether another curve of ``meet`` — a ``CurveSet``'s packed arrays — may
        cross it)]``, stopping after the first step with an event or a possible crossing;
        and whether the step size collapsed after them."""
        k = self.k
        nodes = np.empty((count, 2, _DENSE + 1))
        results = np.empty((count + 1, 17))
        packed = meet if meet is not None else _NO_MEET
        compiled: Any = run_steps
        done = compiled(
            k.edges, k.coef, k.ndeg, self.acols, k.m, k.r, k.lo, k.hi, k.elo, k.ehi,
            self.row, self.order, self.bound, self.origin, self.wlo, self.whi, self.kinds,
            self.rows, self.sides, self.values, self.direction, self.s_limit, t,
            float(y[0]), float(y[1]), h, self.rtol, float(self.atol[0]),
            float(self.atol[1]), math.inf, 0 if meet is None else 1, *packed, nodes, results,
        )  # fmt: skip
        collapsed = done < 0
        n = -done - 1 if collapsed else done
        out = []
        y0 = np.asarray(y, dtype=float).copy()
        rows = results[: n + 1 if collapsed else n].tolist()  # (Python floats: the same values)
        evals = 0
        for i in range(n):
            t1, s1, v1, h_next, theta, index, n_ev, _, meets, _, exact, es, ev = rows[i][:13]
            meet_theta, meet_exact, ms, mv = rows[i][13:]
            evals += int(n_ev)
            y1 = np.array([s1, v1])
            step = KernelStep(self, t, t1 - t, y0, y1, nodes[i])
            step.exact = bool(rows[i][7])
            if exact:  # (its event's state: a direct re-step, exact_root)
                step.event = (theta, np.array([es, ev]))
            if meets and meet_exact:  # (the same for the crossing of the other curves)
                step.meet = (meet_theta, np.array([ms, mv]))
            out.append(
                (
                    step,
                    h_next,
                    theta,
                    int(index),
                    bool(meets),
                )
            )
            t, y0 = t1, y1
        if collapsed:
            evals += int(rows[n][6])
        self._count(evals)
        return out, collapsed
