"""Chebyshev interpolants of the projected row coefficients (issue 6: speed).

The rows' coefficients ``a, b, c, d`` (and ``e, e′`` of the velocity rows) are smooth functions
of the path parameter ``s`` on each stretch between breakpoints (knots, Coulomb reversals,
cusps).  The solver evaluates them tens of thousands of times, each evaluation a call into the
dynamics (Pinocchio, sympy-compiled tensors) per point.  :class:`ChebyshevLimits` samples them
once per stretch at Chebyshev points of the first kind (which never touch the stretch's ends,
so each stretch sees its own one-sided values where ``q″`` jumps), doubles the degree until
the trailing Chebyshev coefficients are at round-off (``tol`` of each column's size), and then
evaluates the interpolant: the basis T_j(x) = cos(j arccos x) at the points, then one
matrix product for all rows.

Nothing is approximated silently: a stretch whose coefficients do not converge by
``max_degree`` (after up to ``max_splits`` bisections), or are not finite, is evaluated
directly, as are points outside ``[s_start, s_end]``.  The verification of a result never uses
these interpolants (it recomputes every limit from the motion, :mod:`toptrack.verify`).
"""

from __future__ import annotations

import itertools
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..solver.jit import jit_enabled, kernel_module
from .base import Coefficients, ProjectedLimits

__all__ = ["ChebyshevLimits"]

FloatArray = NDArray[np.float64]
_FIELDS2 = ("a", "b", "c", "d")
_FIELDS1 = ("e", "ed")
_COMPILED_POINTS = 32
"""Up to this many points, the rows are evaluated by the solver's compiled kernel once it
exists (:func:`toptrack.solver.kernel.points_every_column`); beyond, numpy's matrix
product is as fast."""


def _cheb_points(n: int) -> FloatArray:
    """The ``n`` Chebyshev points of the first kind on (−1, 1), descending."""
    return np.asarray(np.cos(np.pi * (np.arange(n) + 0.5) / n), dtype=float)


def _cheb_coefficients(values: FloatArray) -> FloatArray:
    """Chebyshev coefficients of the interpolant through ``values`` (``(n, k)``) at
    :func:`_cheb_points`: ``c_j = (2/n) Σ_k v_k cos(πj(k + ½)/n)``, ``c_0`` halved — a type-II
    DCT, computed by one complex FFT of length ``n`` (Makhoul's reordering; numpy's FFT, as
    scipy.fft costs ~0.2 s to import)."""
    n = values.shape[0]
    v = np.concatenate([values[::2], values[1::2][::-1]], axis=0)
    twiddle = _TWIDDLES.get(n)
    if twiddle is None:  # (a few sizes: 32, 64, … points a stretch)
        twiddle = _TWIDDLES[n] = np.exp(-0.5j * np.pi * np.arange(n) / n)
    shaped = twiddle.reshape((n,) + (1,) * (values.ndim - 1))
    coef: FloatArray = (2.0 / n) * np.real(shaped * np.fft.fft(v, axis=0))
    coef[0] /= 2.0
    return coef


_TWIDDLES: dict[int, NDArray[np.complex128]] = {}
"""The FFT's twiddle factors of :func:`_cheb_coefficients` by size (read, never written)."""


def _chebyshev_sum(coef: FloatArray, x: FloatArray) -> FloatArray:
    """``Σ_j c_j T_j(x)`` for coefficient columns ``coef`` (``(n, k)``) at ``x`` (``(N,)``,
    in [−1, 1]): the basis ``T_j(x)``, then one matrix product for all columns.  The basis
    is ``cos(j arccos x)`` in one vectorized call for a few points, the three-term recurrence
    ``T_j = 2x T_j−1 − T_j−2`` on all of them at once for many (:data:`_RECURRENCE` or more:
    4–6× cheaper there, as accurate — ~1e-15 of the series' size either way against an
    extended-precision sum — and a Python loop over the degree that costs more on a few)."""
    xx = np.clip(x, -1.0, 1.0)
    n = coef.shape[0]
    if xx.size < _RECURRENCE:
        theta = np.arccos(xx)
        basis = np.cos(np.multiply.outer(theta, np.arange(n, dtype=float)))
        out: FloatArray = basis @ coef
        return out
    t = np.empty((n, xx.size))
    t[0] = 1.0
    if n > 1:
        t[1] = xx
    x2 = 2.0 * xx
    for j in range(2, n):
        np.multiply(x2, t[j - 1], out=t[j])
        t[j] -= t[j - 2]
    out = t.T @ coef
    return out


_RECURRENCE = 64
"""Points from which :func:`_chebyshev_sum` takes the basis by its recurrence."""


_FIRST = 32
"""Chebyshev points a stretch's fit starts from (doubled until it converges)."""


_CACHES = ("_kernel", "_sampling", "_structure", "_knots")
"""What the solver caches on a limits object (``toptrack.solver``): never copied from the
exact object to its interpolated one."""


class _Stretch:
    """One interval ``[lo, hi]`` with its interpolant (``coef``), or ``coef = None``: direct."""

    def __init__(self, lo: float, hi: float, coef: FloatArray | None):
        self.lo, self.hi, self.coef = lo, hi, coef


class ChebyshevLimits(ProjectedLimits):
    """A :class:`ProjectedLimits` whose :meth:`evaluate` uses Chebyshev interpolants of its
    coefficients on each stretch between ``cuts`` (its breakpoints plus any extra ones); every
    other attribute is the exact object's (``exact``)."""

    def __init__(
        self,
        exact: ProjectedLimits,
        cuts: ArrayLike = (),
        *,
        tol: float = 1e-14,
        max_degree: int = 256,
        max_splits: int = 5,
    ):
        # the same rows, names, bounds and breakpoints (not the solver's caches of the exact
        # object: its compiled kernel, or none, and its samplings)
        self.__dict__.update({k: v for k, v in exact.__dict__.items() if k not in _CACHES})
        self.exact = exact
        s0, s1 = float(exact.path.s_start), float(exact.path.s_end)
        inner = np.concatenate([exact.breakpoints, np.asarray(cuts, dtype=float)])
        inner = np.unique(inner[(inner > s0) & (inner < s1)])
        edges = np.concatenate([[s0], inner, [s1]])
        self.tol, self.max_degree = tol, max_degree
        # each column's error scale: its own size, but at least 1e-3 of the largest column of
        # the same field and kind of limit (same units), plus round-off of that — a column
        # that is round-off everywhere (a joint that does not move) must not block
        # convergence.  "Largest" is over the whole path for c (an error of c is one of the
        # limited quantity itself) and q′, but over the stretch for the coefficients of s̈,
        # ṡ², ṡ (a, b, d; e, e′): where the whole motion is small (a joint that creeps 1e-7
        # on one stretch), s̈ and ṡ² are large in inverse proportion, and so is the effect of
        # an absolute error of their coefficients.
        # (the sizes over the path from the first samples of every stretch, which the fits
        # start from: no separate probe of the path)
        spans = list(itertools.pairwise(float(x) for x in edges))
        first = self._sample_all(spans, _FIRST)
        finite = [np.max(np.abs(v), axis=0) for v in first if np.all(np.isfinite(v))]
        groups = [(f, k) for f in _FIELDS2 for k in exact.kinds]
        groups += [(f, k) for f in _FIELDS1 for k in exact.vkinds]
        self.n_rows = len(groups)  # columns of the rows; then q′ (for find_cusps)
        groups += [("q'", "path")] * exact.path.n
        size = np.max(finite, axis=0) if finite else np.zeros(len(groups))
        group_size = {g: 0.0 for g in groups}
        for g, v in zip(groups, size, strict=True):
            group_size[g] = max(group_size[g], float(v))
        self._big = np.array([group_size[g] for g in groups])
        index = {g: i for i, g in enumerate(dict.fromkeys(groups))}
        self._group = np.array([index[g] for g in groups])
        self._groups = len(index)
        self._local = np.array([g[0] in ("a", "b", "d", "e", "ed") for g in groups])
        self.stretches: list[_Stretch] = []
        self._fit_first(spans, first, max_splits)
        self._edges = np.array([st.lo for st in self.stretches] + [s1])
        self.direct_points = 0  # evaluations that went to the exact coefficients
        self._bounds: dict[int, tuple[FloatArray, ...]] = {}

    # -- fitting ------------------------------------------------------------------------
    @staticmethod
    def _columns(co: Coefficients) -> FloatArray:
        return np.concatenate([getattr(co, f) for f in _FIELDS2 + _FIELDS1], axis=1)

    def _sample(self, lo: float, hi: float, n: int) -> FloatArray:
        """The row columns and q′ at the ``n`` Chebyshev points of ``[lo, hi]`` (NaN where
        the exact evaluation fails)."""
        return self._sample_all([(lo, hi)], n)[0]

    def _sample_all(self, spans: list[tuple[float, float]], n: int) -> list[FloatArray]:
        """:meth:`_sample` of every span, in one evaluation of the exact rows (one batch of
        the dynamics: ~0.6 ms less on a UR5 spline's four stretches); one span at a time
        where that fails (each then NaN on its own)."""
        x = _cheb_points(n)
        s = np.concatenate([0.5 * (lo + hi) + 0.5 * (hi - lo) * x for lo, hi in spans])
        try:
            co, dq = self.exact.evaluate_with_tangent(s)
        except (ValueError, np.linalg.LinAlgError, FloatingPointError):
            if len(spans) == 1:
                return [np.full((n, 1), np.nan)]
            return [self._sample(lo, hi, n) for lo, hi in spans]
        values = np.concatenate([self._columns(co), dq], axis=1)
        return [values[i * n : (i + 1) * n] for i in range(len(spans))]

    def _scales(self, values: FloatArray) -> tuple[FloatArray, FloatArray]:
        """Each column's convergence scales for samples ``values`` (``(…, n, columns)``):
        at the stretch's scale (``strict``) and at the path's (``path_scale``)."""
        eps64 = 64 * np.finfo(float).eps
        own = np.max(np.abs(values), axis=-2)
        lead = own.shape[:-1]
        here = np.zeros((*lead, self._groups))  # the largest column of each group here
        index: Any = (..., self._group)  # (every leading index, each column's group)
        np.maximum.at(here, index, own)
        big = np.where(self._local, here[..., self._group], self._big)
        strict = self.tol * np.maximum(own, 1e-3 * big) + eps64 * big
        path_scale = self.tol * np.maximum(own, 1e-3 * self._big) + eps64 * self._big
        return strict, path_scale

    def _fit_first(
        self, spans: list[tuple[float, float]], first: list[FloatArray], splits: int
    ) -> None:
        """Fit every span from its ``_FIRST`` samples ``first`` — the transforms and the
        convergence tests of all spans at once (elementwise, so the values and decisions of
        one span at a time) — and the spans that need more points on, one at a time."""
        finite = [bool(np.all(np.isfinite(v))) for v in first]
        good = [k for k, ok in enumerate(finite) if ok]
        if len(good) < 2:
            for (lo, hi), values in zip(spans, first, strict=True):
                self._fit(lo, hi, splits, values)
            return
        values = np.stack([first[k] for k in good])  # (span, n, columns)
        coef = _cheb_coefficients(np.moveaxis(values, 0, 1))  # (n, span, columns)
        strict, path_scale = self._scales(values)
        tail = np.max(np.abs(coef[-4:]), axis=0)
        ok = np.all(tail <= strict, axis=1)
        done = dict(zip(good, range(len(good)), strict=True))
        for k, (lo, hi) in enumerate(spans):
            i = done.get(k)
            if i is None:
                self.stretches.append(_Stretch(lo, hi, None))
            elif ok[i]:
                self._converged(lo, hi, coef[:, i], strict[i], path_scale[i], tail[i])
            elif self.max_degree < 2 * _FIRST:  # (as _fit does after its first points)
                self._split(lo, hi, splits)
            else:
                self._fit(lo, hi, splits, None, 2 * _FIRST, tail[i])

    def _converged(
        self,
        lo: float,
        hi: float,
        coef: FloatArray,
        strict: FloatArray,
        path_scale: FloatArray,
        tail: FloatArray,
    ) -> None:
        """The stretch ``[lo, hi]`` with the converged series ``coef``, its trailing
        round-off coefficients dropped."""
        bound = np.where(tail <= strict, strict, path_scale)
        size = np.abs(coef) > 1e-2 * bound
        keep = int(np.max(np.nonzero(np.any(size, axis=1))[0], initial=0)) + 1
        self.stretches.append(_Stretch(lo, hi, coef[:keep].copy()))

    def _fit(
        self,
        lo: float,
        hi: float,
        splits: int,
        values: FloatArray | None = None,
        n: int = _FIRST,
        previous: FloatArray | None = None,
    ) -> None:
        """Fit ``[lo, hi]`` from ``n`` points up (``values``: those samples, if taken;
        ``previous``: the tails at half of ``n``, if that was tried)."""
        while True:
            if values is None:
                values = self._sample(lo, hi, n)
            if not np.all(np.isfinite(values)):
                self.stretches.append(_Stretch(lo, hi, None))
                return
            coef = _cheb_coefficients(values)
            strict, path_scale = self._scales(values)
            tail = np.max(np.abs(coef[-4:]), axis=0)
            # a column is converged at the stretch's scale, or at the path's where its tail
            # stopped falling as the degree doubled: that is round-off of its evaluation,
            # which the direct evaluation has as well (inverse dynamics differenced against
            # gravity puts it on the path's scale)
            ok = tail <= strict
            if previous is not None:
                ok |= (tail <= path_scale) & (4 * tail >= previous)
            if np.all(ok):
                self._converged(lo, hi, coef, strict, path_scale, tail)
                return
            if 2 * n > self.max_degree:
                break
            previous = tail
            n *= 2
            values = None
        self._split(lo, hi, splits)

    def _split(self, lo: float, hi: float, splits: int) -> None:
        """``[lo, hi]`` did not converge: its halves fitted, or it is evaluated directly."""
        if splits > 0:
            mid = 0.5 * (lo + hi)
            self._fit(lo, mid, splits - 1)
            self._fit(mid, hi, splits - 1)
        else:
            self.stretches.append(_Stretch(lo, hi, None))

    # -- evaluation ---------------------------------------------------------------------
    def _interpolate(self, s: ArrayLike, *, tangent: bool) -> FloatArray:
        """The row columns (``tangent=False``) or the q′ columns at ``s``."""
        ss = np.atleast_1d(np.asarray(s, dtype=float))
        count = ss.size
        kernel = self._compiled_for(ss) if not tangent else None
        if kernel is not None:
            points_every_column = kernel_module().points_every_column

            out = np.empty((count, self.n_rows))
            compiled: Any = points_every_column
            compiled(kernel.edges, kernel.coef, kernel.ndeg, ss, out)
            return out
        cols = slice(self.n_rows, None) if tangent else slice(0, self.n_rows)
        idx = np.searchsorted(self._edges, ss, side="right") - 1
        # the last stretch includes s_end; outside the path (or NaN): direct evaluation
        last = len(self.stretches) - 1
        idx[ss == self._edges[-1]] = last
        k0 = int(idx[0])
        st = self.stretches[k0] if 0 <= k0 <= last else None
        if st is not None and st.coef is not None and bool(np.all(idx == k0)):
            # the common case: every point on one stretch
            x = (2.0 * ss - (st.lo + st.hi)) / (st.hi - st.lo)
            return _chebyshev_sum(st.coef[:, cols], x)
        width = (self.n_rows if not tangent else self.exact.system.n) if count else 0
        out = np.empty((count, width))
        inside = (idx >= 0) & (idx <= last) & (ss <= self._edges[-1])
        direct = ~inside
        for k in np.unique(idx[inside]):
            st = self.stretches[int(k)]
            mask = inside & (idx == k)
            if st.coef is None:
                direct |= mask
                continue
            x = (2.0 * ss[mask] - (st.lo + st.hi)) / (st.hi - st.lo)
            out[mask] = _chebyshev_sum(st.coef[:, cols], x)
        if np.any(direct):
            self.direct_points += int(np.count_nonzero(direct))
            co, dq = self.exact.evaluate_with_tangent(ss[direct])
            out[direct] = dq if tangent else self._columns(co)
        return out

    def _compiled_for(self, ss: FloatArray) -> Any:
        """The solver's compiled kernel of these rows (made when it compiles), if it is in
        use and the points are few and all on the path (not NaN); else ``None``."""
        kernel = self.__dict__.get("_kernel")
        if kernel is None or kernel is False or not 0 < ss.size <= _COMPILED_POINTS:
            return None
        if not (self._edges[0] <= ss.min() and ss.max() <= self._edges[-1]):
            return None
        return kernel if jit_enabled() else None

    def tangent(self, s: ArrayLike) -> FloatArray:
        """The path's tangent ``q′`` at ``s`` (``(N, n)``) from the same interpolants (direct
        where a stretch is evaluated directly, or off the path)."""
        return self._interpolate(s, tangent=True)

    def evaluate(self, s: ArrayLike) -> Coefficients:
        """Row coefficients at ``s`` (``(N,)``), as :meth:`ProjectedLimits.evaluate`."""
        ss = np.atleast_1d(np.asarray(s, dtype=float))
        ex = self.exact
        m, r = ex.m, ex.r
        count = ss.size
        out = self._interpolate(ss, tangent=False)
        bounds = self._bounds.get(count)
        if bounds is None:
            bounds = (
                np.broadcast_to(ex.lo, (count, m)),
                np.broadcast_to(ex.hi, (count, m)),
                np.broadcast_to(ex.elo, (count, r)),
                np.broadcast_to(ex.ehi, (count, r)),
            )
            self._bounds[count] = bounds
        return Coefficients(
            out[:, :m],
            out[:, m : 2 * m],
            out[:, 2 * m : 3 * m],
            out[:, 3 * m : 4 * m],
            bounds[0],
            bounds[1],
            out[:, 4 * m : 4 * m + r],
            bounds[2],
            bounds[3],
            out[:, 4 * m + r :],
        )
