"""Independent fine-grid reference solution for time-optimal path parameterization (TOPP).

Problem
-------
Path parameter ``s in [s0, s1]``, unknowns ``x(s) = sdot**2 >= 0`` and ``u(s) = sddot``
(so that ``x' = 2 u``).  At every ``s`` there are ``m`` linear "rows"::

    lo_k <= a_k(s) u + b_k(s) x + c_k(s) <= hi_k        (lo_k / hi_k may be -inf / +inf)

and an optional velocity cap ``x <= cap(s)**2``.  Boundary conditions ``x(s0) = sd0**2``,
``x(s1) = sd1**2``.  Minimise ``T = int ds / sqrt(x)``.

Discretisation (first order, the scheme of TOPP-RA, Pham & Pham 2018)
--------------------------------------------------------------------
Uniform grid ``s_i = s0 + i h``, ``h = (s1 - s0) / n``; ``x_i`` at the nodes, ``u_i`` constant on
``[s_i, s_{i+1}]``, ``x_{i+1} = x_i + 2 h u_i``.  The rows are imposed at node ``i`` on
``(x_i, u_i)`` for ``i = 0..n-1``, the cap ``x_i <= cap(s_i)**2`` at every node ``i = 0..n``,
``x_i >= 0``, ``x_0`` and ``x_n`` fixed.  Time ``T_n = sum_i 2 h / (sqrt(x_i) + sqrt(x_{i+1}))``
(exact integral of ``1/sqrt(x)`` for ``x`` piecewise linear in ``s``).

Exact solution of the discrete problem
--------------------------------------
1. Backward pass over controllable sets.  ``C_n = {sd1**2}``; ``C_i`` is the set of ``x_i`` for
   which some ``u_i`` satisfies the rows at node ``i`` with ``x_i + 2 h u_i in C_{i+1}`` and
   ``0 <= x_i <= cap_i**2``.  ``C_i`` is the projection onto ``x`` of a convex polygon in
   ``(x, u)``, hence an interval ``[L_i, K_i]`` (not necessarily containing 0: both ends are
   tracked).  The projection is computed exactly by Fourier-Motzkin elimination of ``u``: every
   pair (upper bound on ``u``, lower bound on ``u``) gives one linear inequality in ``x``.
   Pairs of two row half-planes do not involve ``C_{i+1}`` and are precomputed vectorised over
   all nodes; pairs involving ``x + 2 h u <= K_{i+1}`` or ``x + 2 h u >= L_{i+1}`` are affine in
   ``K_{i+1}`` resp. ``L_{i+1}`` with per-node precomputed slopes/offsets, so the sequential part
   of the pass is a tight pure-Python min/max of ``O(m)`` affine expressions per stage.
2. Greedy forward pass ``x_{i+1} = min(K_{i+1}, x_i + 2 h u_max(i, x_i))``.  Because each
   ``x_i`` lies in ``C_i`` the chosen control is admissible.  Infeasibility (an empty ``C_i``,
   or ``sd0**2`` outside ``C_0``) raises ``ValueError`` naming the node.

When is the greedy profile the exact discrete optimum?  Eliminating ``u_i``, stage ``i``
constrains the pair ``(x_i, x_{i+1})``; a row half-plane ``p u + q x <= r`` becomes
``(p / 2h) x_{i+1} + (q - p / 2h) x_i <= r``.  If the two coefficients never have the same strict
sign, i.e. ``a_k (a_k - 2 h b_k) >= 0`` for every active row and stage, the feasible profiles form
a lattice, the greedy profile is their componentwise maximum, and since ``T`` is decreasing in
every ``x_i`` it is the exact optimum (up to rounding, ~1e-12 relative at ``n ~ 1e5``).  This was
cross-checked against an LP (HiGHS, maximise ``sum x``) to ~1e-15.  The condition fails only at
stages within about ``2 h`` of a zero-inertia point (``a_k(s) = 0`` with ``b_k != 0``, e.g.
``s = pi/2`` for the point mass on a circle).  There the greedy profile (which is exactly what
TOPP-RA returns) is feasible but can be slightly suboptimal for the discrete problem: it loses
``O(1)`` in ``x`` at O(1) nodes, so ``T_n`` is too large by an irregular ``O(h)`` amount (circle
case: 1.5e-2/n at n = 400, 1.5e-3/n at n = 2048, 2.5e-4/n at n = 32768 against a first-order
coefficient ~6e-2, so it fades along the ladder).  ``nonlattice_stages`` lists such stages and
``Extrapolation.nonlattice`` counts them per ladder level; the continuous limit is unaffected.

Order and extrapolation
-----------------------
The scheme is first order: ``T_n = T + c1 / n + o(1/n)`` for smooth data (the rows are applied
at the left end of each interval).  ``extrapolated_time`` evaluates a ladder of ``n`` (default
``2**11 .. 2**17``), checks that ratios of successive differences are close to the refinement
ratio (2), and then uses Richardson extrapolation ``(r T_n - T_{n/r}) / (r - 1)``; the error
estimate is the spread of the last two extrapolants (conservative when the next term is
``O(1/n**2)``), floored by a rounding estimate.  If the ratios do not confirm first-order
behaviour (e.g. non-smooth data, switching structure moving with ``n``), it falls back to the
finest value with an error of twice the last difference.

Assumptions: ``rows`` and ``cap`` are vectorised (accept an array of ``s`` values), the data is
finite where bounds are finite, ``lo <= hi``; the discrete problem is feasible on the ladder.
For data with discontinuities or when the optimum touches a non-smooth maximum-velocity curve the
first-order assumption may fail; the ratio check then makes the error estimate conservative.
A problem resolved exactly on the ladder (e.g. bang-bang double integrator with switches on
nodes) shows differences at rounding level: the finest value is returned with a rounding-level
error.  Double-integrator switches between nodes give a clean ``O(1/n**2)`` ladder, which is
recognised and extrapolated as second order.

This module deliberately does not import anything from the package under test.
"""

from __future__ import annotations

import itertools
import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray

FloatArray = NDArray[np.float64]
RowsFn = Callable[[FloatArray], tuple[ArrayLike, ArrayLike, ArrayLike]]
CapFn = Callable[[FloatArray], ArrayLike]

_INF = math.inf


Column = tuple[list[float], list[float]]  # (slopes, offsets) over the nodes 0..n-1


@dataclass
class _Stages:
    """Per-node data of the discrete problem.

    Columns hold one affine bound per node (neutral values, slope 0 / offset +-inf, where the
    bound does not apply), so the sequential passes only index flat lists of floats.
    """

    h: float
    n: int
    xmin: list[float]  # (n + 1) bounds on x_i not involving C_{i+1} (x >= 0, cap, row pairs)
    xmax: list[float]
    xmin0: list[float]  # (n) the same, tightened by the L-columns evaluated at L_{i+1} = 0
    xmax0: list[float]
    klim: list[float]  # (n) need K_{i+1} >= klim[i] (+inf: node infeasible)
    llim: list[float]  # (n) need L_{i+1} <= llim[i]
    ku: list[Column]  # x_i <= s K_{i+1} + o
    kl: list[Column]  # x_i >= s K_{i+1} + o
    lu: list[Column]  # x_i <= s L_{i+1} + o
    ll: list[Column]  # x_i >= s L_{i+1} + o
    um: list[Column]  # u_i <= g - d x_i  (g = offsets, d = slopes)
    nonlattice: NDArray[np.intp]  # stages whose constraint polygon is not a sublattice


def _halfplanes(
    rows: RowsFn, lo: ArrayLike, hi: ArrayLike, s: FloatArray
) -> tuple[FloatArray, FloatArray, FloatArray, NDArray[np.bool_]]:
    """Row constraints at the nodes ``s`` as half-planes ``p u + q x <= r`` (shape (N, 2m))."""
    a_, b_, c_ = rows(s)
    a = np.asarray(a_, dtype=float)
    b = np.asarray(b_, dtype=float)
    c = np.asarray(c_, dtype=float)
    if a.ndim == 1:
        a, b, c = a[:, None], b[:, None], c[:, None]
    lo_a = np.asarray(lo, dtype=float).reshape(-1)
    hi_a = np.asarray(hi, dtype=float).reshape(-1)
    m = a.shape[1]
    if a.shape != (s.size, m) or b.shape != a.shape or c.shape != a.shape:
        raise ValueError(f"rows(s) must return three arrays of shape ({s.size}, m)")
    if lo_a.shape != (m,) or hi_a.shape != (m,):
        raise ValueError(f"lo and hi must have shape ({m},)")
    if np.any(lo_a > hi_a):
        raise ValueError("lo > hi for some row")
    if not (np.all(np.isfinite(a)) and np.all(np.isfinite(b)) and np.all(np.isfinite(c))):
        raise ValueError("rows(s) returned non-finite values")
    fin_hi = np.broadcast_to(np.isfinite(hi_a), a.shape)
    fin_lo = np.broadcast_to(np.isfinite(lo_a), a.shape)
    with np.errstate(invalid="ignore"):
        r_hi = np.where(fin_hi, np.where(fin_hi, hi_a, 0.0) - c, 0.0)
        r_lo = np.where(fin_lo, c - np.where(fin_lo, lo_a, 0.0), 0.0)
    p = np.concatenate([a, -a], axis=1)
    q = np.concatenate([b, -b], axis=1)
    r = np.concatenate([r_hi, r_lo], axis=1)
    active = np.concatenate([fin_hi, fin_lo], axis=1)
    return p, q, r, active


def _safe_div(num: FloatArray, den: FloatArray, mask: NDArray[np.bool_]) -> FloatArray:
    out = np.zeros_like(num)
    np.divide(num, den, out=out, where=mask)
    return out


def _prepare(
    rows: RowsFn,
    lo: ArrayLike,
    hi: ArrayLike,
    s0: float,
    s1: float,
    n: int,
    cap: CapFn | None,
) -> _Stages:
    if n < 1:
        raise ValueError("n must be >= 1")
    if not s1 > s0:
        raise ValueError("need s1 > s0")
    h = (s1 - s0) / n
    s = np.linspace(s0, s1, n + 1)
    # Half-plane arrays of shape (2m, n), one contiguous row per constraint column.
    p_, q_, r_, act_ = _halfplanes(rows, lo, hi, s[:n])
    p, q, r = (np.ascontiguousarray(v.T) for v in (p_, q_, r_))
    active = np.ascontiguousarray(act_.T)
    ncol = p.shape[0]

    xmin = np.zeros(n + 1)
    if cap is None:
        xmax = np.full(n + 1, _INF)
    else:
        cp = np.asarray(cap(s), dtype=float).reshape(-1)
        if cp.shape != (n + 1,):
            raise ValueError("cap(s) must return shape (N,)")
        if np.any(np.isnan(cp)) or np.any(cp < 0):
            raise ValueError("cap(s) must be >= 0 (or +inf)")
        xmax = cp * cp
    bad = np.zeros(n, dtype=bool)
    xmin_r, xmax_r = xmin[:n], xmax[:n]  # views: row-derived bounds apply at nodes 0..n-1

    # Certificate for the greedy forward pass: in the (x_i, x_{i+1}) plane the half-plane
    # p u + q x <= r reads (p / 2h) x_{i+1} + (q - p / 2h) x_i <= r; the feasible set of
    # profiles is a lattice (closed under componentwise max) iff both coefficients never
    # have the same strict sign, i.e. p (p - 2 h q) >= 0.
    nonlattice = np.flatnonzero(np.any(active & (p * (p - 2.0 * h * q) < 0), axis=0))
    up = active & (p > 0)  # upper bounds on u: u <= (r - q x) / p
    dn = active & (p < 0)  # lower bounds on u: u >= (r - q x) / p
    zr = active & (p == 0)  # pure x constraints: q x <= r

    def apply_x(coef: FloatArray, rhs: FloatArray, mask: NDArray[np.bool_]) -> None:
        """Impose coef * x <= rhs where mask (K-free)."""
        pos = mask & (coef > 0)
        neg = mask & (coef < 0)
        zer = mask & (coef == 0)
        np.minimum(xmax_r, np.where(pos, _safe_div(rhs, coef, pos), _INF), out=xmax_r)
        np.maximum(xmin_r, np.where(neg, _safe_div(rhs, coef, neg), -_INF), out=xmin_r)
        bad[zer & (rhs < 0)] = True

    for j in range(ncol):
        apply_x(q[j], r[j], zr[j])
    # Fourier-Motzkin pairs (upper j, lower l): (-p_l q_j + p_j q_l) x <= -p_l r_j + p_j r_l.
    for j in range(ncol):
        if not up[j].any():
            continue
        for k in range(ncol):
            if k % (ncol // 2) == j % (ncol // 2):
                continue  # the two sides of one row: always 0 x <= a (hi - lo) >= 0
            mask = up[j] & dn[k]
            if not mask.any():
                continue
            coef = -p[k] * q[j] + p[j] * q[k]
            rhs = -p[k] * r[j] + p[j] * r[k]
            apply_x(coef, rhs, mask)

    # Pairs with the stage-dependent half-planes x + 2 h u <= K and x + 2 h u >= L.
    kmin = np.full(n, -_INF)
    lmax = np.full(n, _INF)
    cols: dict[str, list[tuple[FloatArray, FloatArray]]] = {"ku": [], "kl": [], "lu": [], "ll": []}

    def add_cols(
        kind: str, coef: FloatArray, num: FloatArray, off: FloatArray, mask: NDArray[np.bool_]
    ) -> None:
        """Constraint coef * x <= num * K + off (kind "k") or num * L + off (kind "l")."""
        pos = mask & (coef > 0)
        neg = mask & (coef < 0)
        if pos.any():
            slope = _safe_div(num, coef, pos)
            cols[kind + "u"].append((slope, np.where(pos, _safe_div(off, coef, pos), _INF)))
        if neg.any():
            slope = _safe_div(num, coef, neg)
            cols[kind + "l"].append((slope, np.where(neg, _safe_div(off, coef, neg), -_INF)))

    two_h = 2.0 * h
    for k in range(ncol):
        # x + 2 h u <= K with a row lower bound on u (p_k < 0):
        #   (-p_k + 2 h q_k) x <= -p_k K + 2 h r_k
        mask = dn[k]
        if mask.any():
            coef = -p[k] + two_h * q[k]
            add_cols("k", coef, -p[k], two_h * r[k], mask)
            zer = mask & (coef == 0)
            np.maximum(kmin, np.where(zer, _safe_div(two_h * r[k], p[k], zer), -_INF), out=kmin)
        # x + 2 h u >= L with a row upper bound on u (p_k > 0):
        #   (2 h q_k - p_k) x <= -p_k L + 2 h r_k
        mask = up[k]
        if mask.any():
            coef = two_h * q[k] - p[k]
            add_cols("l", coef, -p[k], two_h * r[k], mask)
            zer = mask & (coef == 0)
            np.minimum(lmax, np.where(zer, _safe_div(two_h * r[k], p[k], zer), _INF), out=lmax)
    # (x + 2 h u <= K) with (x + 2 h u >= L) gives L <= K, which holds by construction.

    xmin0 = xmin[:n].copy()
    xmax0 = xmax[:n].copy()
    for _, off in cols["lu"]:
        np.minimum(xmax0, off, out=xmax0)
    for _, off in cols["ll"]:
        np.maximum(xmin0, off, out=xmin0)
    klim = np.where(bad, _INF, kmin - _REL_TOL * (1.0 + np.abs(kmin)))
    llim = lmax + _REL_TOL * (1.0 + np.abs(lmax))

    um: list[tuple[FloatArray, FloatArray]] = []
    for j in range(ncol):
        mask = up[j]
        if mask.any():
            um.append(
                (
                    _safe_div(q[j], p[j], mask),
                    np.where(mask, _safe_div(r[j], p[j], mask), _INF),
                )
            )

    def to_lists(c: list[tuple[FloatArray, FloatArray]]) -> list[Column]:
        return [(s_.tolist(), o_.tolist()) for s_, o_ in c]

    return _Stages(
        h=h,
        n=n,
        xmin=xmin.tolist(),
        xmax=xmax.tolist(),
        xmin0=xmin0.tolist(),
        xmax0=xmax0.tolist(),
        klim=klim.tolist(),
        llim=llim.tolist(),
        ku=to_lists(cols["ku"]),
        kl=to_lists(cols["kl"]),
        lu=to_lists(cols["lu"]),
        ll=to_lists(cols["ll"]),
        um=to_lists(um),
        nonlattice=nonlattice,
    )


_REL_TOL = 1e-10  # slack for rounding in the emptiness / boundary checks


def _tol(x: float) -> float:
    return _REL_TOL * (1.0 + abs(x))


def _backward(st: _Stages, x_end: float) -> tuple[list[float], list[float]]:
    """Controllable intervals [L_i, K_i], i = 0..n (exact up to rounding)."""
    n = st.n
    if x_end < st.xmin[n] - _tol(x_end) or x_end > st.xmax[n] + _tol(x_end):
        raise ValueError(f"infeasible: end state violates the cap at node {n}")
    ks = [0.0] * (n + 1)
    ls = [0.0] * (n + 1)
    ks[n] = ls[n] = big_k = small_l = x_end
    xmin, xmax, xmin0, xmax0 = st.xmin, st.xmax, st.xmin0, st.xmax0
    klim, llim, ku, kl, lu, ll = st.klim, st.llim, st.ku, st.kl, st.lu, st.ll
    # Plain `if v < xh: xh = v` is noticeably faster than calling min() in this hot loop.
    for i in range(n - 1, -1, -1):
        if big_k < klim[i] or small_l > llim[i]:
            raise ValueError(f"infeasible: empty controllable set at node {i}")
        if small_l == 0.0:
            xh = xmax0[i]
            xl = xmin0[i]
        else:
            xh = xmax[i]
            xl = xmin[i]
            for sc, oc in lu:
                v = sc[i] * small_l + oc[i]
                if v < xh:  # noqa: PLR1730
                    xh = v
            for sc, oc in ll:
                v = sc[i] * small_l + oc[i]
                if v > xl:  # noqa: PLR1730
                    xl = v
        for sc, oc in ku:
            v = sc[i] * big_k + oc[i]
            if v < xh:  # noqa: PLR1730
                xh = v
        for sc, oc in kl:
            v = sc[i] * big_k + oc[i]
            if v > xl:  # noqa: PLR1730
                xl = v
        if xl > xh:
            if xl - xh > _tol(xh):
                raise ValueError(f"infeasible: empty controllable set at node {i}")
            xl = xh
        if xh == _INF:
            raise ValueError(f"unbounded: no upper bound on x at node {i}")
        big_k = xh
        small_l = xl
        ks[i] = xh
        ls[i] = xl
    return ls, ks


def _forward(st: _Stages, ls: list[float], ks: list[float], x_start: float) -> FloatArray:
    """Greedy forward pass x_{i+1} = min(K_{i+1}, x_i + 2 h u_max(i, x_i))."""
    n = st.n
    if x_start > ks[0] + _tol(ks[0]) or x_start < ls[0] - _tol(ls[0]):
        raise ValueError(
            f"infeasible: start state {x_start!r} outside controllable set "
            f"[{ls[0]!r}, {ks[0]!r}] at node 0"
        )
    x = min(max(x_start, ls[0]), ks[0])
    xs = [0.0] * (n + 1)
    xs[0] = x
    two_h = 2.0 * st.h
    um = st.um
    for i in range(n):
        u = _INF
        for dc, gc in um:
            v = gc[i] - dc[i] * x
            if v < u:  # noqa: PLR1730
                u = v
        xn = x + two_h * u
        kn = ks[i + 1]
        if xn > kn:
            xn = kn
        elif xn < ls[i + 1]:  # only by rounding: x_i in C_i guarantees reachability
            xn = ls[i + 1]
        x = xn
        xs[i + 1] = x
    return np.asarray(xs)


def _solve(
    rows: RowsFn,
    lo: ArrayLike,
    hi: ArrayLike,
    s0: float,
    s1: float,
    n: int,
    cap: CapFn | None,
    sd0: float,
    sd1: float,
) -> tuple[FloatArray, _Stages]:
    st = _prepare(rows, lo, hi, float(s0), float(s1), int(n), cap)
    ls, ks = _backward(st, float(sd1) ** 2)
    return _forward(st, ls, ks, float(sd0) ** 2), st


def fine_grid_profile(
    rows: RowsFn,
    lo: ArrayLike,
    hi: ArrayLike,
    s0: float,
    s1: float,
    n: int,
    cap: CapFn | None = None,
    sd0: float = 0.0,
    sd1: float = 0.0,
) -> tuple[FloatArray, FloatArray]:
    """Grid ``s`` (n + 1 nodes) and the discrete profile ``x = sdot**2`` (see module doc)."""
    x, _ = _solve(rows, lo, hi, s0, s1, n, cap, sd0, sd1)
    return np.linspace(s0, s1, int(n) + 1), x


def nonlattice_stages(
    rows: RowsFn, lo: ArrayLike, hi: ArrayLike, s0: float, s1: float, n: int
) -> NDArray[np.intp]:
    """Stages ``i`` where some row has ``a (a - 2 h b) < 0`` (empty: greedy is certified exact).

    This happens only within about ``2 h |b/a'|`` of a zero-inertia point (``a_k(s) = 0``).
    """
    return _prepare(rows, lo, hi, float(s0), float(s1), int(n), None).nonlattice


def _profile_time(x: FloatArray, h: float) -> float:
    sq = np.sqrt(np.maximum(x, 0.0))
    den = sq[:-1] + sq[1:]
    if np.any(den == 0.0):
        return _INF
    return float(np.sum(2.0 * h / den))


def fine_grid_time(
    rows: RowsFn,
    lo: ArrayLike,
    hi: ArrayLike,
    s0: float,
    s1: float,
    n: int,
    cap: CapFn | None = None,
    sd0: float = 0.0,
    sd1: float = 0.0,
) -> float:
    """Exact optimal time of the first-order (TOPP-RA) discretisation on ``n`` intervals.

    ``rows(s)`` maps an array ``s`` of shape (N,) to ``(a, b, c)`` of shape (N, m); the rows are
    ``lo <= a u + b x + c <= hi`` with ``lo``, ``hi`` of shape (m,).  ``cap(s)`` (shape (N,)) is
    an optional cap on ``sdot``.  Raises ``ValueError`` (naming the node) if infeasible.
    """
    x, st = _solve(rows, lo, hi, s0, s1, n, cap, sd0, sd1)
    return _profile_time(x, st.h)


@dataclass
class Extrapolation:
    """Ladder and Richardson extrapolation details (for printing / diagnostics)."""

    ns: list[int]
    times: list[float]
    ratios: list[float]  # (T_{k-1} - T_{k-2}) / (T_k - T_{k-1}), k >= 2
    extrapolants: list[float]  # Richardson values (order `order`, or 1) for k >= 1
    value: float
    error: float
    order: int | None  # error order used (1 expected; 2 detected; 0 = rounding; None = unclear)
    nonlattice: list[int] = field(default_factory=list)  # per level: uncertified stages


def richardson(ns: Sequence[int], times: Sequence[float]) -> Extrapolation:
    """Richardson-extrapolate a ladder ``times[k] = T(ns[k])`` assuming ``T + c / n + ...``.

    The last two ratios of successive differences must be within a factor 1.25 of ``r`` (the
    refinement ratio, 2 by default) to accept the first-order model; a clean ``r**2`` (seen when
    the scheme's first-order term vanishes, e.g. bang-bang double integrator with switches
    between nodes) is accepted as second order.  Error estimate: spread of the last two
    extrapolants, floored by a rounding estimate.  Otherwise the finest value is returned with
    twice the last difference as a conservative error.
    """
    if len(ns) != len(times) or len(ns) < 4:
        raise ValueError("need at least four ladder points")
    ns_l = [int(v) for v in ns]
    ts = [float(v) for v in times]
    if any(b <= a for a, b in itertools.pairwise(ns_l)):
        raise ValueError("ns must be increasing")
    rho = [ns_l[k] / ns_l[k - 1] for k in range(1, len(ns_l))]
    diffs = [ts[k] - ts[k - 1] for k in range(1, len(ts))]
    ratios = [
        diffs[k - 1] / diffs[k] if diffs[k] != 0.0 else math.nan for k in range(1, len(diffs))
    ]

    def rich(p: int) -> list[float]:
        return [
            (rho[k - 1] ** p * ts[k] - ts[k - 1]) / (rho[k - 1] ** p - 1.0)
            for k in range(1, len(ts))
        ]

    t_fin = ts[-1]
    # Rounding floor: the forward recursion accumulates O(sqrt(n) .. n) eps relative error in x.
    floor = max(
        8.0 * float(np.finfo(float).eps) * math.sqrt(ns_l[-1]) * max(1.0, abs(t_fin)),
        1e-13 * max(1.0, abs(t_fin)),
    )
    last2 = max(abs(diffs[-1]), abs(diffs[-2]))
    if last2 <= 10.0 * floor:
        # Converged to rounding (e.g. a problem the scheme resolves exactly on this ladder).
        return Extrapolation(ns_l, ts, ratios, rich(1), t_fin, max(floor, 2.0 * last2), 0)
    for p in (1, 2):
        if all(
            math.isfinite(ratios[k]) and 0.8 <= ratios[k] / rho[k] ** p <= 1.25 for k in (-1, -2)
        ):
            ex = rich(p)
            err = max(abs(ex[-1] - ex[-2]), floor)
            return Extrapolation(ns_l, ts, ratios, ex, ex[-1], err, p)
    err = max(2.0 * abs(diffs[-1]), 2.0 * abs(diffs[-2]) / rho[-1], floor)
    return Extrapolation(ns_l, ts, ratios, rich(1), t_fin, err, None)


DEFAULT_NS: tuple[int, ...] = tuple(2**k for k in range(11, 18))


def extrapolation_ladder(
    rows: RowsFn,
    lo: ArrayLike,
    hi: ArrayLike,
    s0: float,
    s1: float,
    cap: CapFn | None = None,
    sd0: float = 0.0,
    sd1: float = 0.0,
    ns: Sequence[int] | None = None,
) -> Extrapolation:
    """Run the ladder ``ns`` (default 2**11 .. 2**17) and return the extrapolation details."""
    ns_l = list(DEFAULT_NS if ns is None else ns)
    times: list[float] = []
    nonlattice: list[int] = []
    for k in ns_l:
        x, st = _solve(rows, lo, hi, s0, s1, k, cap, sd0, sd1)
        times.append(_profile_time(x, st.h))
        nonlattice.append(int(st.nonlattice.size))
    ex = richardson(ns_l, times)
    ex.nonlattice = nonlattice
    return ex


def extrapolated_time(
    rows: RowsFn,
    lo: ArrayLike,
    hi: ArrayLike,
    s0: float,
    s1: float,
    cap: CapFn | None = None,
    sd0: float = 0.0,
    sd1: float = 0.0,
    ns: Sequence[int] | None = None,
) -> tuple[float, float]:
    """Richardson-extrapolated continuous optimum ``(value, error estimate)``."""
    ex = extrapolation_ladder(rows, lo, hi, s0, s1, cap=cap, sd0=sd0, sd1=sd1, ns=ns)
    return ex.value, ex.error


# ---------------------------------------------------------------------------------------------
# Self-test
# ---------------------------------------------------------------------------------------------


def _double_integrator(s: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
    one = np.ones((s.size, 1))
    zero = np.zeros((s.size, 1))
    return one, zero, zero


def _circle(s: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
    a = np.stack([-np.sin(s), np.cos(s)], axis=1)
    b = np.stack([-np.cos(s), -np.sin(s)], axis=1)
    return a, b, np.zeros_like(a)


def _random_rows(s: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
    k = np.arange(1, 7)[None, :]
    ss = s[:, None]
    a = 1.0 + 0.5 * np.sin(k * ss + 0.3 * k)
    b = 0.4 * np.cos(0.7 * k * ss) - 0.1
    c = 0.05 * np.sin(ss + k)
    return a, b, c


def _report(name: str, ex: Extrapolation, exact: float | None, elapsed: float) -> bool:
    print(f"--- {name}  ({elapsed:.2f} s)")
    print(
        f"{'n':>8} {'T_n':>20} {'T_n - T_prev':>11} {'ratio':>6} {'Richardson':>20} {'non-lat':>7}"
    )
    for k, (nk, tk) in enumerate(zip(ex.ns, ex.times, strict=True)):
        d = f"{tk - ex.times[k - 1]:11.3e}" if k else " " * 11
        rt = f"{ex.ratios[k - 2]:6.3f}" if k >= 2 else " " * 6
        ri = f"{ex.extrapolants[k - 1]:20.15f}" if k else " " * 20
        nl = f"{ex.nonlattice[k]:7d}" if ex.nonlattice else ""
        print(f"{nk:>8} {tk:20.15f} {d} {rt} {ri} {nl}")
    print(f"extrapolated = {ex.value:.15f} +- {ex.error:.2e}  (order used: {ex.order})")
    if exact is None:
        return True
    dev = abs(ex.value - exact)
    ok = dev <= max(ex.error, 1e-14)
    print(f"exact        = {exact:.15f}  |deviation| = {dev:.2e}  within estimate: {ok}")
    return ok


def _lp_crosscheck(
    rows: RowsFn,
    lo: ArrayLike,
    hi: ArrayLike,
    s0: float,
    s1: float,
    n: int,
    cap: CapFn | None = None,
    sd0: float = 0.0,
    sd1: float = 0.0,
) -> tuple[float, float]:
    """(max |x_greedy - x_lp|, T(x_greedy) - T(x_lp)); x_lp maximises sum(x) (HiGHS)."""
    from scipy.optimize import linprog
    from scipy.sparse import coo_matrix, eye, hstack, vstack

    _, x_dp = fine_grid_profile(rows, lo, hi, s0, s1, n, cap=cap, sd0=sd0, sd1=sd1)
    h = (s1 - s0) / n
    s = np.linspace(s0, s1, n + 1)
    a_, b_, c_ = rows(s[:n])
    a, b, c = (np.asarray(v, dtype=float) for v in (a_, b_, c_))
    m = a.shape[1]
    lo_a, hi_a = np.asarray(lo, dtype=float), np.asarray(hi, dtype=float)
    # variables z = (x_0..x_n, u_0..u_{n-1})
    idx = np.arange(n)
    dyn = hstack(
        [
            coo_matrix(
                (np.r_[-np.ones(n), np.ones(n)], (np.r_[idx, idx], np.r_[idx, idx + 1])),
                shape=(n, n + 1),
            ),
            -2.0 * h * eye(n),
        ]
    )
    blocks, lhs, rhs = [], [], []
    for k in range(m):
        bx = coo_matrix((b[:, k], (idx, idx)), shape=(n, n + 1))
        au = coo_matrix((a[:, k], (idx, idx)), shape=(n, n))
        blocks.append(hstack([bx, au]))
        lhs.append(lo_a[k] - c[:, k])
        rhs.append(hi_a[k] - c[:, k])
    g = vstack(blocks).tocsr()
    glo, ghi = np.concatenate(lhs), np.concatenate(rhs)
    fin_hi, fin_lo = np.isfinite(ghi), np.isfinite(glo)
    a_ub = vstack([g[fin_hi], -g[fin_lo]]).tocsr()
    b_ub = np.r_[ghi[fin_hi], -glo[fin_lo]]
    xcap = np.full(n + 1, np.inf) if cap is None else np.asarray(cap(s), dtype=float) ** 2
    bounds = [(0.0, float(v)) for v in xcap] + [(None, None)] * n
    bounds[0] = (sd0**2, sd0**2)
    bounds[n] = (sd1**2, sd1**2)
    cost = np.r_[-np.ones(n + 1), np.zeros(n)]
    res = linprog(
        cost,
        A_ub=a_ub,
        b_ub=b_ub,
        A_eq=dyn.tocsr(),
        b_eq=np.zeros(n),
        bounds=bounds,
        method="highs",
        options={"primal_feasibility_tolerance": 1e-10, "dual_feasibility_tolerance": 1e-10},
    )
    if res.status != 0:
        raise RuntimeError(f"LP cross-check failed: {res.message}")
    x_lp = np.maximum(res.x[: n + 1], 0.0)
    return float(np.max(np.abs(x_lp - x_dp))), _profile_time(x_dp, h) - _profile_time(x_lp, h)


def _main() -> None:
    t_all = time.perf_counter()
    lo1, hi1 = np.array([-1.0]), np.array([1.0])
    v_p = math.sqrt(1.25)
    cases: list[tuple[str, Callable[[], Extrapolation], float | None]] = [
        (
            "a. double integrator, rest to rest",
            lambda: extrapolation_ladder(_double_integrator, lo1, hi1, 0.0, 1.0),
            2.0,
        ),
        (
            "b. double integrator, cap 0.5",
            lambda: extrapolation_ladder(
                _double_integrator, lo1, hi1, 0.0, 1.0, cap=lambda s: np.full(s.shape, 0.5)
            ),
            2.5,
        ),
        (
            "c. point mass on unit circle, |qdd_x|, |qdd_y| <= 1, s in [0.1, 3.0]",
            lambda: extrapolation_ladder(_circle, -np.ones(2), np.ones(2), 0.1, 3.0),
            None,
        ),
        (
            "d. double integrator, sd0 = sd1 = 0.5",
            lambda: extrapolation_ladder(_double_integrator, lo1, hi1, 0.0, 1.0, sd0=0.5, sd1=0.5),
            2.0 * (v_p - 0.5),
        ),
    ]
    # The same exact cases on the ladder n = 2**k + 1: now the switching points fall between
    # nodes, so the discrete optimum is no longer exact and the extrapolation is exercised.
    odd_ns = [2**k + 1 for k in range(11, 18)]
    cases += [
        (
            "a'. double integrator, rest to rest, n = 2**k + 1",
            lambda: extrapolation_ladder(_double_integrator, lo1, hi1, 0.0, 1.0, ns=odd_ns),
            2.0,
        ),
        (
            "b'. double integrator, cap 0.5, n = 2**k + 1",
            lambda: extrapolation_ladder(
                _double_integrator,
                lo1,
                hi1,
                0.0,
                1.0,
                cap=lambda s: np.full(s.shape, 0.5),
                ns=odd_ns,
            ),
            2.5,
        ),
        (
            "d'. double integrator, sd0 = sd1 = 0.5, n = 2**k + 1",
            lambda: extrapolation_ladder(
                _double_integrator, lo1, hi1, 0.0, 1.0, sd0=0.5, sd1=0.5, ns=odd_ns
            ),
            2.0 * (v_p - 0.5),
        ),
    ]
    all_ok = True
    for name, run, exact in cases:
        t0 = time.perf_counter()
        ex = run()
        all_ok &= _report(name, ex, exact, time.perf_counter() - t0)

    # Speed check: n = 200 000, m = 6 rows.
    t0 = time.perf_counter()
    t_big = fine_grid_time(_random_rows, -np.ones(6), np.ones(6), 0.0, 2.0, 200_000)
    print(f"--- speed: n = 200000, m = 6: T = {t_big:.12f} in {time.perf_counter() - t0:.2f} s")

    # Exactness of the discrete solution: when every stage polygon is a sublattice the greedy
    # profile is the pointwise maximum of all feasible discrete profiles, hence the unique
    # maximiser of sum(x); compare with HiGHS.
    def floor_rows(s: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
        a, b, c = _random_rows(s)
        inside = (s > 0.8) & (s < 1.2)
        a7 = np.zeros((s.size, 1))
        c7 = np.where(inside, -0.6, 0.0)[:, None]  # x >= 0.6 on (0.8, 1.2): L_i > 0 there
        return np.hstack([a, a7]), np.hstack([b, a7 + 1.0]), np.hstack([c, c7])

    lo7, hi7 = np.r_[-np.ones(6), 0.0], np.r_[np.ones(6), np.inf]
    lp_cases: list[
        tuple[str, tuple[RowsFn, FloatArray, FloatArray, float, float], CapFn | None, float, float]
    ] = [
        (
            "6 rows, sd0 = 0.3, sd1 = 0.8",
            (_random_rows, -np.ones(6), np.ones(6), 0.0, 2.0),
            None,
            0.3,
            0.8,
        ),
        (
            "6 rows, cap, sd0 = 0.3, sd1 = 0.8",
            (_random_rows, -np.ones(6), np.ones(6), 0.0, 2.0),
            lambda s: 0.9 + 0.2 * np.cos(3 * s),
            0.3,
            0.8,
        ),
        (
            "6 rows + velocity floor, rest to rest",
            (floor_rows, lo7, hi7, 0.0, 2.0),
            None,
            0.0,
            0.0,
        ),
    ]
    for name, args, cap_fn, sd0, sd1 in lp_cases:
        nl = nonlattice_stages(*args, n=400)
        dev, gap = _lp_crosscheck(*args, n=400, cap=cap_fn, sd0=sd0, sd1=sd1)
        ok = dev < 1e-7 and nl.size == 0
        all_ok &= ok
        print(
            f"--- LP cross-check ({name}, n = 400): certified {nl.size == 0}, "
            f"max |x_greedy - x_lp| = {dev:.2e}, T_greedy - T_lp = {gap:.1e}  ok: {ok}"
        )
    # The circle has a zero-inertia point at s = pi/2 (a_y = cos s = 0): stages just after it
    # are not sublattices and the greedy profile is not the exact discrete optimum there.
    for n_lp in (400, 2048):
        circ = (_circle, -np.ones(2), np.ones(2), 0.1, 3.0)
        nl = nonlattice_stages(*circ, n=n_lp)
        dev, gap = _lp_crosscheck(*circ, n=n_lp)
        print(
            f"--- circle, n = {n_lp}: non-lattice stages {nl.tolist()} (s = "
            f"{[round(0.1 + 2.9 * i / n_lp, 5) for i in nl.tolist()]}); greedy vs max-sum LP: "
            f"max |dx| = {dev:.2e}, T_greedy - T_lp = {gap:.2e} = {gap * n_lp:.1e} / n"
        )

    # Infeasibility is reported with the node.
    try:
        fine_grid_time(_double_integrator, lo1, hi1, 0.0, 1.0, 1000, sd0=2.0)
    except ValueError as exc:
        print(f"--- infeasible start correctly rejected: {exc}")
    else:
        all_ok = False
        print("--- ERROR: infeasible start not detected")

    def blocked(s: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
        a = np.stack([np.ones_like(s), np.zeros_like(s)], axis=1)
        c = np.stack([np.zeros_like(s), np.where(s > 0.5, 2.0, 0.0)], axis=1)
        return a, np.zeros_like(a), c

    try:
        fine_grid_time(blocked, -np.ones(2), np.ones(2), 0.0, 1.0, 1000)
    except ValueError as exc:
        print(f"--- infeasible interior node correctly rejected: {exc}")
    else:
        all_ok = False
        print("--- ERROR: infeasible interior node not detected")

    print(f"total run time {time.perf_counter() - t_all:.2f} s; all exact cases OK: {all_ok}")
    if not all_ok:
        raise SystemExit(1)


if __name__ == "__main__":
    _main()
