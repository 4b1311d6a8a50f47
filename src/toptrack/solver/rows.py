"""Algebra of the projected rows at a point of the phase plane.

At ``(s, ṡ)`` each second-order row ``lo ≤ a s̈ + b ṡ² + d ṡ + c ≤ hi`` bounds ``s̈`` from one
side by its upper and from the other by its lower bound (the ``2m`` boundary candidates of the
seed paper, §4).  The admissible interval of ``s̈`` is the intersection; it is empty above the
*maximum velocity curve* (MVC).  First-order rows ``lo ≤ e ṡ ≤ hi`` cap ``ṡ`` directly (the
velocity-limit curve, VLC).

The MVC is computed in closed form: for a lower candidate of row j and an upper candidate of
row k, "lower ≤ upper" is a quadratic inequality in ``ṡ`` (``b`` gives the ṡ² and ``d`` the
ṡ term, exactly), and the MVC is the smallest positive root at which one of them fails.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..limits.base import Coefficients
from .jit import jit_enabled, kernel_module, note_compiled

__all__ = [
    "Bounds",
    "MaxVelocity",
    "acceleration_bounds",
    "max_velocity",
    "pair_max_velocity",
    "row_noise",
]

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]
_EPS = float(np.finfo(float).eps)
_NOISE = 64.0 * _EPS


@dataclass
class Bounds:
    """Admissible ``s̈`` interval at states, with the rows that bound it."""

    upper: FloatArray
    upper_row: IntArray
    upper_side: IntArray
    lower: FloatArray
    lower_row: IntArray
    lower_side: IntArray
    static_violation: FloatArray
    """Largest violation of rows with ``a = 0`` (independent of ``s̈``); 0 if none."""
    static_row: IntArray


def acceleration_bounds(co: Coefficients, sd: ArrayLike) -> Bounds:
    """The ``2m`` candidates ``s̈ = (B − b ṡ² − d ṡ − c)/a`` compared at each state."""
    v = np.asarray(sd, dtype=float)[:, None]
    if v.shape[0] == 1 and co.a.shape[0] == 1 and co.a.shape[1] > 0 and jit_enabled():
        return _bounds_one(co, float(v[0, 0]))
    rest = co.b * v * v + co.d * v + co.c
    with np.errstate(divide="ignore", invalid="ignore"):
        from_hi = (co.hi - rest) / co.a
        from_lo = (co.lo - rest) / co.a
    pos = co.a > 0
    neg = co.a < 0
    up_hi = np.where(pos, from_hi, np.inf)
    up_lo = np.where(neg, from_lo, np.inf)
    lo_hi = np.where(neg, from_hi, -np.inf)
    lo_lo = np.where(pos, from_lo, -np.inf)
    up_hi = np.where(np.isnan(up_hi), np.inf, up_hi)
    up_lo = np.where(np.isnan(up_lo), np.inf, up_lo)
    lo_hi = np.where(np.isnan(lo_hi), -np.inf, lo_hi)
    lo_lo = np.where(np.isnan(lo_lo), -np.inf, lo_lo)
    ups = np.concatenate([up_hi, up_lo], axis=1)
    los = np.concatenate([lo_hi, lo_lo], axis=1)
    m = co.a.shape[1]
    count = len(v)
    if m == 0:
        zeros = np.zeros(count, dtype=np.int64)
        return Bounds(
            np.full(count, np.inf),
            zeros,
            zeros + 1,
            np.full(count, -np.inf),
            zeros,
            zeros - 1,
            np.zeros(count),
            zeros,
        )
    iu = np.argmin(ups, axis=1)
    il = np.argmax(los, axis=1)
    idx = np.arange(count)
    zero = co.a == 0
    viol = np.where(zero, np.maximum(rest - co.hi, co.lo - rest), -np.inf)
    srow = np.argmax(viol, axis=1)
    return Bounds(
        upper=ups[idx, iu],
        upper_row=iu % m,
        upper_side=np.where(iu < m, 1, -1),
        lower=los[idx, il],
        lower_row=il % m,
        lower_side=np.where(il < m, 1, -1),
        static_violation=np.maximum(viol[idx, srow], 0.0),
        static_row=srow,
    )


def _bounds_one(co: Coefficients, v: float) -> Bounds:
    """:func:`acceleration_bounds` at one state, by the compiled
    :func:`toptrack.solver.kernel.bounds_one` (the same values, ~20× cheaper)."""
    bounds_one = kernel_module().bounds_one

    m = co.a.shape[1]
    rows = np.concatenate((co.a[0], co.b[0], co.c[0], co.d[0], co.lo[0], co.hi[0]))
    out_f = np.empty(3)
    out_i = np.empty(5, dtype=np.int64)
    compiled: Any = bounds_one
    compiled(rows, m, v, out_f, out_i)
    return Bounds(
        upper=out_f[0:1],
        upper_row=out_i[0:1],
        upper_side=out_i[1:2],
        lower=out_f[1:2],
        lower_row=out_i[2:3],
        lower_side=out_i[3:4],
        static_violation=out_f[2:3],
        static_row=out_i[4:5],
    )


def row_noise(co: Coefficients, sd: FloatArray, sdd: FloatArray) -> FloatArray:
    """Round-off scale of evaluating each row at ``(ṡ, s̈)``: ``64 ε Σ|terms|``."""
    v = sd[:, None]
    u = sdd[:, None]
    bound = np.maximum(
        np.where(np.isfinite(co.hi), np.abs(co.hi), 0.0),
        np.where(np.isfinite(co.lo), np.abs(co.lo), 0.0),
    )
    out: FloatArray = _NOISE * (
        np.abs(co.a * u) + np.abs(co.b * v * v) + np.abs(co.d * v) + np.abs(co.c) + bound
    )
    return out


@dataclass
class MaxVelocity:
    """The maximum velocity curve at ``N`` points."""

    acceleration: FloatArray
    """MVC from the second-order rows (largest ṡ with a non-empty interval of s̈ on [0, ṡ])."""
    velocity: FloatArray
    """Cap from the first-order rows (the velocity-limit curve)."""
    pair: NDArray[np.int64]
    """``(N, 2)``: the rows (lower, upper candidate) whose quadratic sets ``acceleration``
    (-1 where unbounded; equal entries for a static row with a = 0)."""
    velocity_row: NDArray[np.int64]
    """Which first-order row sets ``velocity`` (-1 where unbounded)."""

    @property
    def value(self) -> FloatArray:
        return np.asarray(np.minimum(self.acceleration, self.velocity), dtype=float)


def _first_failure(qa: FloatArray, qb: FloatArray, qc: FloatArray) -> FloatArray:
    """Smallest ``v > 0`` after which ``qa v² + qb v + qc`` (≥ 0 at v = 0) becomes negative;
    0 where it is already negative at 0; ``inf`` if never."""
    out = np.full(qc.shape, np.inf)
    out[qc < 0] = 0.0
    ok = qc >= 0
    lin = ok & (qa == 0)
    with np.errstate(divide="ignore", invalid="ignore"):
        root = -qc / qb
        out = np.where(lin & (qb < 0), root, out)
        quad = ok & (qa != 0) & np.isfinite(qc)  # an infinite bound never fails
        disc = qb * qb - 4 * qa * qc
        sq = np.sqrt(np.where(disc >= 0, disc, 0.0))
        # stable roots: r1 r2 = c/a, q = −(b + sign(b) √disc)/2
        qq = -0.5 * (qb + np.where(qb >= 0, sq, -sq))
        ra = qq / qa
        rb = np.where(qq != 0, qc / qq, 0.0)
        lo_r = np.minimum(ra, rb)
        hi_r = np.maximum(ra, rb)
    real = quad & (disc >= 0)
    # qa > 0: negative between the roots -> fails at the smaller root if it is positive
    out = np.where(real & (qa > 0) & (lo_r > 0), lo_r, out)
    out = np.where(real & (qa > 0) & (lo_r <= 0) & (hi_r > 0), 0.0, out)  # qc = 0, qb < 0
    # qa < 0: non-negative between the roots -> fails at the larger root
    out = np.where(real & (qa < 0), np.maximum(hi_r, 0.0), out)
    out = np.where(quad & (disc < 0) & (qa < 0), 0.0, out)  # cannot happen with qc >= 0
    return np.asarray(out, dtype=float)


def _compiled_mvc() -> Any:
    """The compiled closed form of the MVC (:func:`toptrack.solver.kernel.mvc_pairs`), or
    ``None`` (the numpy path: :func:`toptrack.solver.jit.jit_enabled`)."""
    if not jit_enabled():
        return None
    mvc_pairs = kernel_module().mvc_pairs

    note_compiled()
    return mvc_pairs


def pair_max_velocity(co: Coefficients, pair: NDArray[np.int64]) -> FloatArray:
    """At each point of ``co``: the MVC of the pair ``pair[i] = (j, k)`` of rows alone — row
    ``j``'s lower candidate against row ``k``'s upper one, or the static row ``j`` where
    ``j == k`` and ``a_j = 0`` (as :func:`max_velocity` numbers its pairs): the smooth branch
    of the MVC that pair sets; ``inf`` where it does not bound (or ``pair`` is -1)."""
    count = co.a.shape[0]
    idx = np.arange(count)
    j, k = np.clip(pair[:, 0], 0, None), np.clip(pair[:, 1], 0, None)
    aj, bj, cj, dj = co.a[idx, j], co.b[idx, j], co.c[idx, j], co.d[idx, j]
    ak, bk, ck, dk = co.a[idx, k], co.b[idx, k], co.c[idx, k], co.d[idx, k]
    lo_j, hi_j, lo_k, hi_k = co.lo[idx, j], co.hi[idx, j], co.lo[idx, k], co.hi[idx, k]
    blj = np.where(aj > 0, lo_j, hi_j)
    buk = np.where(ak > 0, hi_k, lo_k)
    usable = (aj != 0) & (ak != 0) & np.isfinite(blj) & np.isfinite(buk)
    with np.errstate(divide="ignore", invalid="ignore"):
        ij = np.where(aj != 0, 1.0 / aj, 0.0)
        ik = np.where(ak != 0, 1.0 / ak, 0.0)
        qc = np.where(usable, (buk - ck) * ik - (blj - cj) * ij, 0.0)
    out = np.where(usable, _first_failure(-bk * ik + bj * ij, -dk * ik + dj * ij, qc), np.inf)
    static = (j == k) & (aj == 0)
    if np.any(static):
        f_hi = _first_failure(-bj, -dj, np.where(np.isfinite(hi_j), hi_j - cj, np.inf))
        f_lo = _first_failure(bj, dj, np.where(np.isfinite(lo_j), cj - lo_j, np.inf))
        out = np.where(static, np.minimum(f_hi, f_lo), out)
    out = np.where((pair[:, 0] < 0) | (pair[:, 1] < 0), np.inf, out)
    return np.asarray(out, dtype=float)


def max_velocity(co: Coefficients) -> MaxVelocity:
    """The MVC at each point of ``co`` (closed form, vectorized over points and row pairs)."""
    count, m = co.a.shape
    acc = np.full(count, np.inf)
    pair = np.full((count, 2), -1, dtype=np.int64)
    compiled = _compiled_mvc() if m else None
    if compiled is not None:
        pair = np.empty((count, 2), dtype=np.int64)
        compiled(
            *(np.ascontiguousarray(x, dtype=float) for x in (co.a, co.b, co.c, co.d, co.lo, co.hi)),
            acc,
            pair,
        )
    elif m:
        a, b, c, d = co.a, co.b, co.c, co.d
        with np.errstate(divide="ignore", invalid="ignore"):
            # lower candidate of row j: (Bl_j − r_j)/a_j; upper of row k: (Bu_k − r_k)/a_k
            bl = np.where(a > 0, co.lo, co.hi)
            bu = np.where(a > 0, co.hi, co.lo)
            inv = np.where(a != 0, 1.0 / a, 0.0)
        usable = (a != 0) & np.isfinite(bl)
        usable_u = (a != 0) & np.isfinite(bu)
        # φ_jk(v) = upper_k − lower_j = A v² + B v + C
        qa = (-b * inv)[:, None, :] - (-b * inv)[:, :, None]
        qb = (-d * inv)[:, None, :] - (-d * inv)[:, :, None]
        with np.errstate(invalid="ignore"):
            qc = ((bu - c) * inv)[:, None, :] - ((bl - c) * inv)[:, :, None]
        valid = usable[:, :, None] & usable_u[:, None, :]
        fail = np.where(valid, _first_failure(qa, qb, np.where(valid, qc, 0.0)), np.inf)
        flat = fail.reshape(count, m * m)
        k = np.argmin(flat, axis=1)
        acc = flat[np.arange(count), k]
        pair = np.column_stack([k // m, k % m])
        # static rows (a = 0): lo ≤ b v² + d v + c ≤ hi directly
        zero = a == 0
        if np.any(zero):
            f_hi = _first_failure(
                np.where(zero, -b, 0.0),
                np.where(zero, -d, 0.0),
                np.where(zero & np.isfinite(co.hi), co.hi - c, np.inf),
            )
            f_lo = _first_failure(
                np.where(zero, b, 0.0),
                np.where(zero, d, 0.0),
                np.where(zero & np.isfinite(co.lo), c - co.lo, np.inf),
            )
            static = np.where(zero, np.minimum(f_hi, f_lo), np.inf)
            ks = np.argmin(static, axis=1)
            sv = static[np.arange(count), ks]
            better = sv < acc
            acc = np.where(better, sv, acc)
            pair = np.where(better[:, None], np.column_stack([ks, ks]), pair)
        pair = np.where(np.isfinite(acc)[:, None], pair, -1)
    vel = co.velocity_cap()
    if co.e.shape[1]:
        with np.errstate(divide="ignore", invalid="ignore"):
            caps = np.where(co.e > 0, co.ehi / co.e, np.where(co.e < 0, co.elo / co.e, np.inf))
        caps = np.where(np.isnan(caps), np.inf, caps)
        vrow = np.where(np.isfinite(vel), np.argmin(caps, axis=1), -1)
    else:
        vrow = np.full(count, -1, dtype=np.int64)
    return MaxVelocity(np.asarray(acc, dtype=float), vel, pair, vrow)
