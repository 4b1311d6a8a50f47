"""Independent reference computation: minimum-time motion of a planar 2-link arm along a line.

Problem
-------
Planar two-link arm moving in a horizontal plane (no gravity), link lengths ``l = 1 m``,
``m = 1 kg``, with mass matrix (given in the problem statement)

    M(q) = m l^2 [[3 + 2 cos q2, 1 + cos q2],
                  [1 + cos q2,   1         ]].

The velocity terms are the Coriolis/centrifugal terms of the Lagrangian ``T = 1/2 q'^T M q'``,
``h_i = sum_jk Gamma_ijk q_j' q_k'`` with Christoffel symbols of the first kind
``Gamma_ijk = 1/2 (dM_ij/dq_k + dM_ik/dq_j - dM_jk/dq_i)``. Only ``M`` depends on ``q2``
(``dM11/dq2 = -2 s2``, ``dM12/dq2 = -s2``), which gives the textbook result

    h1 = -m l^2 sin q2 (2 q1' q2' + q2'^2),    h2 = m l^2 sin q2 q1'^2.

``christoffel_check()`` re-derives this with sympy and compares symbolically.

Path: the tip ``(x, y) = l (cos q1 + cos(q1+q2), sin q1 + sin(q1+q2))`` moves on ``x + y = 2 l``
from ``x = 0.75`` (rest) to ``x = 0.5`` (rest), elbow branch ``q2 > 0``.

Inverse kinematics (law of cosines, equal link lengths ``l1 = l2 = l``):

    cos q2 = (x^2 + y^2 - 2 l^2) / (2 l^2),  q2 = arccos(.) in (0, pi),
    q1 = atan2(y, x) - atan2(l sin q2, l + l cos q2)        (= atan2(y, x) - q2 / 2).

The path is parametrized by the tip abscissa ``x`` (``y = 2 l - x``); ``dq/dx`` and
``d2q/dx2`` are exact symbolic derivatives (sympy ``diff`` of the closed form, then
``lambdify``). The optimization uses ``p = 0.75 - x`` in ``[0, 0.25]``, so
``dq/dp = -dq/dx`` and ``d2q/dp2 = d2q/dx2``.

Path-projected dynamics (Bobrow/Dubowsky/Gibson 1985, Shin/McKay 1985): with ``q = q(p)``,
``q_dot = q' p_dot``, ``q_ddot = q' p_ddot + q'' p_dot^2``, and ``h`` quadratic in velocity,

    Q = a(p) p_ddot + b(p) p_dot^2,   a = M q',   b = M q'' + h(q, q').

Discretization (the standard first-order scheme of TOPP-RA, Pham & Pham 2018)
-----------------------------------------------------------------------------
Uniform grid ``p_0 .. p_N`` with step ``h = 0.25 / N``; ``x_i = p_dot^2`` at node ``i``,
``u_i = p_ddot`` constant on ``[p_i, p_{i+1}]`` so ``x_{i+1} = x_i + 2 h u_i`` (exact for
constant ``p_ddot`` since ``d(p_dot^2)/dp = 2 p_ddot``). Constraints
``-C_j <= a_j(p_i) u_i + b_j(p_i) x_i <= C_j`` at nodes ``i = 0..N-1``, ``x_0 = x_N = 0``,
``x_i >= 0``. Travel time ``T = sum 2 h / (sqrt(x_i) + sqrt(x_{i+1}))`` (exact for constant
``p_ddot`` on a cell).

Exact solution of the discrete problem:

* Backward pass: ``K_N = 0``; ``K_i`` = largest ``x_i`` for which some ``u_i`` satisfies the
  torque constraints and ``0 <= x_i + 2 h u_i <= K_{i+1}``. The feasible set in ``(x, u)`` is
  a convex polygon containing ``(0, 0)``, so its projection on ``x`` is ``[0, K_i]``. Writing
  each constraint as a lower/upper bound on ``u`` that is affine in ``x`` (with
  ``r_j = b_j / a_j``, ``s_j = C_j / |a_j|``: ``-s_j - r_j x <= u <= s_j - r_j x``), feasibility
  is "every lower bound <= every upper bound", i.e. a handful of 1-D linear inequalities in
  ``x``; ``K_i`` is the min of their right-hand sides. Those not involving ``K_{i+1}`` (the
  classical maximum-velocity curve ``(s1 + s2) / |r1 - r2|`` and the ``x_{i+1} >= 0`` ones) are
  vectorized; the two involving ``K_{i+1}`` give the cheap scalar recursion
  ``K_i = min(S_i, (K_{i+1} + 2 h s_j) / (1 - 2 h r_j))`` over ``j`` with ``1 - 2 h r_j > 0``.
* Forward pass: ``x_0 = 0``, ``x_{i+1} = min(K_{i+1}, x_i + 2 h u_max(i, x_i))`` with
  ``u_max = min_j (s_j - r_j x_i)``. Greedy is optimal: it produces the pointwise largest
  admissible ``x`` sequence (Pham & Pham 2018, Thm. on TOPP-RA optimality), and ``T`` is
  decreasing in every ``x_i``.

Convergence: the constraints are imposed only at the left node of each cell, so the discrete
optimum differs from the continuous one by ``T(N) = T* + c1 / N + o(1 / N)`` (first order). The
observed ratios of successive differences are printed (``~2`` for doubling ``N`` confirms
first order). ``extrapolated_min_time`` applies Richardson extrapolation to a doubling ladder
(``R1 = 2 T(2N) - T(N)``, then ``R2 = (4 R1(2N) - R1(N)) / 3``) and returns the last ``R1`` with
the error estimate ``max(|R1_last - R1_prev|, |R1_last - R2_last|, |R2_last - R2_prev|)``.
Observed remainder after one Richardson step: ~1/N^2 in case (a), but ~1/N^1.5 in case (b)
(``R1`` increments shrink by ~2.88 per doubling), so ``R2`` is not a genuine second-order
extrapolant there; the estimate above still bounds the remaining error (see printed Aitken).

Cross-check (``phase_plane_min_time``): classical continuous phase-plane method (Bobrow et al.
1985): integrate ``d(p_dot^2)/dp = 2 u_max`` forward from rest and ``2 u_min`` backward from rest
with DOP853 at rtol 1e-12, intersect the curves, verify they stay below the maximum-velocity
curve, and time both arcs in the time domain. Valid for a single-switch bang-bang optimum.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import sympy as sp
from numpy.typing import NDArray

FloatArray = NDArray[np.float64]

L_LINK: float = 1.0  # link length l [m]
MASS: float = 1.0  # m [kg]
X_START: float = 0.75  # tip abscissa at t0 [m]
X_END: float = 0.5  # tip abscissa at t1 [m]
P_END: float = X_START - X_END  # path parameter range p in [0, P_END]


# --------------------------------------------------------------------------------------------
# Kinematics
# --------------------------------------------------------------------------------------------
def _symbolic_ik() -> tuple[sp.Symbol, list[sp.Expr]]:
    """Closed-form IK along the line y = 2 l - x, q2 > 0 branch, as sympy expressions in x."""
    xs = sp.Symbol("x", real=True)
    ll = sp.Float(L_LINK)
    ys = 2 * ll - xs
    q2 = sp.acos((xs**2 + ys**2 - 2 * ll**2) / (2 * ll**2))
    q1 = sp.atan2(ys, xs) - sp.atan2(ll * sp.sin(q2), ll + ll * sp.cos(q2))
    return xs, [q1, q2]


def _build_path_functions() -> tuple[Callable[..., object], ...]:
    xs, q = _symbolic_ik()
    dq = [sp.diff(qi, xs) for qi in q]
    ddq = [sp.diff(dqi, xs) for dqi in dq]
    return (
        sp.lambdify(xs, q, "numpy"),
        sp.lambdify(xs, dq, "numpy"),
        sp.lambdify(xs, ddq, "numpy"),
    )


_Q_FUN, _DQ_FUN, _DDQ_FUN = _build_path_functions()


def _eval(fun: Callable[..., object], x: FloatArray | float) -> FloatArray:
    xa = np.asarray(x, dtype=np.float64)
    return np.array([np.broadcast_to(np.asarray(v, dtype=np.float64), xa.shape) for v in fun(xa)])  # type: ignore[attr-defined]


def ik_tip(x: float, y: float, length: float = L_LINK) -> tuple[float, float]:
    """Closed-form inverse kinematics of the tip position, elbow branch q2 > 0."""
    c2 = (x * x + y * y - 2.0 * length**2) / (2.0 * length**2)
    if abs(c2) > 1.0:
        raise ValueError("tip position out of reach")
    q2 = math.acos(c2)
    q1 = math.atan2(y, x) - math.atan2(length * math.sin(q2), length + length * math.cos(q2))
    return q1, q2


def fk_tip(
    q1: FloatArray | float, q2: FloatArray | float, length: float = L_LINK
) -> tuple[FloatArray, FloatArray]:
    """Forward kinematics of the tip."""
    x = length * (np.cos(q1) + np.cos(np.add(q1, q2)))
    y = length * (np.sin(q1) + np.sin(np.add(q1, q2)))
    return np.asarray(x, dtype=np.float64), np.asarray(y, dtype=np.float64)


def q_of_x(x: FloatArray | float) -> FloatArray:
    """Joint angles (shape (2, ...)) on the path as a function of the tip abscissa x."""
    return _eval(_Q_FUN, x)


def dq_dx(x: FloatArray | float) -> FloatArray:
    """Exact first derivative dq/dx (shape (2, ...))."""
    return _eval(_DQ_FUN, x)


def d2q_dx2(x: FloatArray | float) -> FloatArray:
    """Exact second derivative d2q/dx2 (shape (2, ...))."""
    return _eval(_DDQ_FUN, x)


# --------------------------------------------------------------------------------------------
# Dynamics
# --------------------------------------------------------------------------------------------
def mass_matrix(q2: FloatArray) -> FloatArray:
    """M(q) with shape (2, 2, ...)."""
    c2 = np.cos(q2)
    k = MASS * L_LINK**2
    return k * np.array([[3.0 + 2.0 * c2, 1.0 + c2], [1.0 + c2, np.ones_like(c2)]])


def velocity_terms(q2: FloatArray, v1: FloatArray, v2: FloatArray) -> FloatArray:
    """h(q, v) (shape (2, ...)): Coriolis/centrifugal terms, quadratic in v."""
    s2 = np.sin(q2)
    k = MASS * L_LINK**2
    return np.array([-k * s2 * (2.0 * v1 * v2 + v2 * v2), k * s2 * v1 * v1])


def christoffel_check() -> bool:
    """Re-derive h from M via Christoffel symbols (sympy) and compare with velocity_terms."""
    q1, q2, v1, v2, m, ll = sp.symbols("q1 q2 v1 v2 m l", real=True)
    qs = [q1, q2]
    vs = [v1, v2]
    c2 = sp.cos(q2)
    mm = m * ll**2 * sp.Matrix([[3 + 2 * c2, 1 + c2], [1 + c2, 1]])
    h_derived = []
    for i in range(2):
        hi = sp.Integer(0)
        for j in range(2):
            for k in range(2):
                gam = (
                    sp.diff(mm[i, j], qs[k]) + sp.diff(mm[i, k], qs[j]) - sp.diff(mm[j, k], qs[i])
                ) / 2
                hi += gam * vs[j] * vs[k]
        h_derived.append(sp.expand(hi))
    h_text = [-m * ll**2 * sp.sin(q2) * (2 * v1 * v2 + v2**2), m * ll**2 * sp.sin(q2) * v1**2]
    return all(sp.simplify(hd - ht) == 0 for hd, ht in zip(h_derived, h_text, strict=True))


def path_coefficients(p: FloatArray) -> tuple[FloatArray, FloatArray]:
    """a(p), b(p) (each shape (2, n)) of Q = a p_ddot + b p_dot^2, with p = 0.75 - x."""
    x = X_START - np.asarray(p, dtype=np.float64)
    q = q_of_x(x)
    qp = -dq_dx(x)  # dq/dp
    qpp = d2q_dx2(x)  # d2q/dp2
    mm = mass_matrix(q[1])
    a = np.einsum("ijn,jn->in", mm, qp)
    b = np.einsum("ijn,jn->in", mm, qpp) + velocity_terms(q[1], qp[0], qp[1])
    return a, b


# --------------------------------------------------------------------------------------------
# Exact optimum of the first-order discretization
# --------------------------------------------------------------------------------------------
@dataclass
class GridSolution:
    """Exact optimum of the discretized problem on a uniform grid of N cells."""

    p: FloatArray  # nodes, shape (N+1,)
    x: FloatArray  # p_dot^2 at nodes, shape (N+1,)
    u: FloatArray  # p_ddot on each cell, shape (N,)
    k: FloatArray  # controllable-set upper bounds K_i, shape (N+1,)
    t: FloatArray  # time at nodes, shape (N+1,)
    torque: FloatArray  # Q at nodes 0..N-1 (a u + b x), shape (2, N)

    @property
    def total_time(self) -> float:
        return float(self.t[-1])


def solve_grid(c1: float, c2: float, n: int) -> GridSolution:
    """Backward controllable-set pass + greedy forward pass (exact discrete optimum)."""
    h = P_END / n
    p = np.linspace(0.0, P_END, n + 1)
    a, b = path_coefficients(p[:-1])
    cmax = np.array([[c1], [c2]])
    tiny = 1e-300
    zero_a = np.abs(a) < 1e-12
    a_safe = np.where(zero_a, 1.0, a)
    r = np.where(zero_a, 0.0, b / a_safe)  # u bounds: -s - r x <= u <= s - r x
    s = np.where(zero_a, np.inf, cmax / np.abs(a_safe))

    # static (K-independent) bound S_i on x_i
    with np.errstate(divide="ignore", invalid="ignore"):
        dr = np.abs(r[0] - r[1])
        mvc = np.where(dr > tiny, (s[0] + s[1]) / np.maximum(dr, tiny), np.inf)
        static = mvc
        for j in range(2):
            # x_{i+1} >= 0 lower bound vs torque upper bound: (2h r_j - 1) x <= 2h s_j
            coef = 2.0 * h * r[j] - 1.0
            bound = np.where(coef > 0.0, 2.0 * h * s[j] / np.where(coef > 0.0, coef, 1.0), np.inf)
            static = np.minimum(static, bound)
            # joint with a_j == 0: |b_j| x <= C_j
            bz = np.where(
                zero_a[j] & (np.abs(b[j]) > tiny),
                cmax[j, 0] / np.maximum(np.abs(b[j]), tiny),
                np.inf,
            )
            static = np.minimum(static, bz)
        # K-dependent: torque lower bound vs x_{i+1} <= K_{i+1}: (1 - 2h r_j) x <= K + 2h s_j
        dcoef = 1.0 - 2.0 * h * r
        dvalid = dcoef > 0.0
        dinv = np.where(dvalid, 1.0 / np.where(dvalid, dcoef, 1.0), 0.0)
        doff = np.where(dvalid, 2.0 * h * s, 0.0)

    stat_l = static.tolist()
    v0, v1 = dvalid[0].tolist(), dvalid[1].tolist()
    i0, i1 = dinv[0].tolist(), dinv[1].tolist()
    o0, o1 = doff[0].tolist(), doff[1].tolist()
    kk = [0.0] * (n + 1)
    knext = 0.0
    for i in range(n - 1, -1, -1):
        ki = stat_l[i]
        if v0[i]:
            ki = min(ki, (knext + o0[i]) * i0[i])
        if v1[i]:
            ki = min(ki, (knext + o1[i]) * i1[i])
        kk[i] = ki
        knext = ki
    if not kk[0] >= 0.0:
        raise RuntimeError("discrete problem infeasible")

    s0, s1 = s[0].tolist(), s[1].tolist()
    r0, r1 = r[0].tolist(), r[1].tolist()
    xs = [0.0] * (n + 1)
    xi = 0.0
    two_h = 2.0 * h
    for i in range(n):
        umax = min(s0[i] - r0[i] * xi, s1[i] - r1[i] * xi)
        xn = min(kk[i + 1], xi + two_h * umax)
        xn = max(xn, 0.0)
        xs[i + 1] = xn
        xi = xn
    x = np.array(xs)
    u = np.diff(x) / two_h
    sq = np.sqrt(x)
    den = sq[:-1] + sq[1:]
    dt = np.where(den > 0.0, two_h / np.where(den > 0.0, den, 1.0), np.inf)
    t = np.concatenate(([0.0], np.cumsum(dt)))
    torque = a * u + b * x[:-1]
    return GridSolution(p=p, x=x, u=u, k=np.array(kk), t=t, torque=torque)


def fine_grid_min_time(c1: float, c2: float, n: int) -> float:
    """Exact minimum time of the first-order discretization with n uniform cells."""
    return solve_grid(c1, c2, n).total_time


def min_time_ladder(c1: float, c2: float, ns: list[int]) -> list[float]:
    return [fine_grid_min_time(c1, c2, n) for n in ns]


def richardson_table(ts: list[float], levels: int = 2) -> list[list[float]]:
    """Richardson table for a doubling ladder assuming T(N) = T + c1/N + c2/N^2 + ..."""
    table = [list(ts)]
    for lev in range(1, levels + 1):
        f = 2.0**lev
        prev = table[-1]
        table.append([(f * prev[k + 1] - prev[k]) / (f - 1.0) for k in range(len(prev) - 1)])
    return table


DEFAULT_LADDER: list[int] = [2**k for k in range(10, 18)]


def extrapolated_min_time(c1: float, c2: float, ns: list[int] | None = None) -> tuple[float, float]:
    """Richardson-extrapolated continuum minimum time and an error estimate.

    Uses one and two Richardson levels on a doubling ladder. The returned value is the last
    first-level extrapolant ``R1`` (robust: only assumes an O(1/N) leading error with an
    O(1/N^2)-or-smaller remainder); the error estimate is the max of |R1_last - R1_prev|,
    |R1_last - R2_last| and |R2_last - R2_prev|.
    """
    ns = DEFAULT_LADDER if ns is None else ns
    tab = richardson_table(min_time_ladder(c1, c2, ns), levels=2)
    r1, r2 = tab[1], tab[2]
    err = max(abs(r1[-1] - r1[-2]), abs(r1[-1] - r2[-1]), abs(r2[-1] - r2[-2]))
    return r1[-1], err


def switch_structure(
    c1: float, c2: float, n: int, tol: float = 1e-7, min_run: int | None = None
) -> list[tuple[float, str]]:
    """Times at which the set of saturated torque bounds changes on the fine-grid optimum.

    Each cell i is labelled by the bounds active at node i (``Q1=+C1``, ``Q2=-C2``, ...,
    relative tolerance ``tol``). Runs shorter than ``min_run`` cells (default N/2000, at least
    3), i.e. the one or two cells in which the discrete solution crosses from one bound to the
    next, are merged and reported as ``transition``.
    """
    sol = solve_grid(c1, c2, n)
    cm = np.array([[c1], [c2]])
    rel = sol.torque / cm
    labels: list[str] = []
    for i in range(n):
        parts = []
        for j in range(2):
            if rel[j, i] >= 1.0 - tol:
                parts.append(f"Q{j + 1}=+C{j + 1}")
            elif rel[j, i] <= -1.0 + tol:
                parts.append(f"Q{j + 1}=-C{j + 1}")
        labels.append(", ".join(parts) if parts else "no bound active")
    # run-length encode
    runs: list[list[int | str]] = []
    for i, lab in enumerate(labels):
        if runs and runs[-1][0] == lab:
            runs[-1][2] = i + 1
        else:
            runs.append([lab, i, i + 1])
    mr = max(3, n // 2000) if min_run is None else min_run
    merged: list[list[int | str]] = []
    for run_lab, i0, i1 in runs:
        lab = "transition" if int(i1) - int(i0) < mr else run_lab
        if merged and merged[-1][0] == lab:
            merged[-1][2] = i1
        else:
            merged.append([lab, i0, i1])
    out: list[tuple[float, str]] = []
    for lab, i0, i1 in merged:
        t0 = float(sol.t[int(i0)])
        t1 = float(sol.t[int(i1)])
        x0 = X_START - float(sol.p[int(i0)])
        out.append((t0, f"{lab}  (t in [{t0:.5f}, {t1:.5f}], from tip x = {x0:.5f})"))
    return out


# --------------------------------------------------------------------------------------------
# Cross-check: continuous phase-plane integration (Bobrow / Shin-McKay), bang-bang, one switch
# --------------------------------------------------------------------------------------------
def _accel_bounds(c1: float, c2: float, p: float, x: float) -> tuple[float, float]:
    """(u_min, u_max) of p_ddot at (p, x = p_dot^2) from |a_j u + b_j x| <= C_j."""
    a, b = path_coefficients(np.array([p]))
    lo, hi = -np.inf, np.inf
    for j, cj in enumerate((c1, c2)):
        aj, bj = float(a[j, 0]), float(b[j, 0])
        r, sj = bj / aj, cj / abs(aj)
        lo, hi = max(lo, -sj - r * x), min(hi, sj - r * x)
    return lo, hi


def phase_plane_min_time(c1: float, c2: float, rtol: float = 1e-12) -> tuple[float, float]:
    """Continuous minimum time by integrating max-acceleration forward from (0, 0) and
    max-deceleration backward from (P_END, 0), intersecting the two curves (dense output +
    brentq), and timing each arc in the time domain (regular at the rest points).

    Only valid if the two curves meet below the maximum-velocity curve (checked: u_min <= u_max
    along both arcs); then the single-switch bang-bang profile is optimal. Returns
    (t1, p_switch)."""
    from scipy.integrate import solve_ivp
    from scipy.optimize import brentq

    opts = {"method": "DOP853", "rtol": rtol, "atol": 1e-14, "dense_output": True}
    fwd = solve_ivp(
        lambda p, y: [2.0 * _accel_bounds(c1, c2, p, y[0])[1]], (0.0, P_END), [0.0], **opts
    )
    bwd = solve_ivp(
        lambda p, y: [2.0 * _accel_bounds(c1, c2, p, y[0])[0]], (P_END, 0.0), [0.0], **opts
    )
    ps = brentq(lambda p: float(fwd.sol(p)[0] - bwd.sol(p)[0]), 1e-6, P_END - 1e-6, xtol=1e-15)
    for p in np.linspace(0.0, P_END, 501):
        xx = float(fwd.sol(p)[0] if p <= ps else bwd.sol(p)[0])
        lo, hi = _accel_bounds(c1, c2, float(p), xx)
        if lo > hi + 1e-9:
            raise RuntimeError("phase-plane curves cross the MVC: single switch not optimal")

    def hit(_t: float, y: list[float]) -> float:
        return y[0] - ps

    hit.terminal = True  # type: ignore[attr-defined]
    tf = solve_ivp(
        lambda _t, y: [y[1], _accel_bounds(c1, c2, y[0], y[1] ** 2)[1]],
        (0.0, 10.0),
        [0.0, 0.0],
        method="DOP853",
        rtol=rtol,
        atol=1e-14,
        events=hit,
    )
    # reversed time tau = t1 - t: dp/dtau = -v, dv/dtau = -u_min
    tb = solve_ivp(
        lambda _t, y: [-y[1], -_accel_bounds(c1, c2, y[0], y[1] ** 2)[0]],
        (0.0, 10.0),
        [P_END, 0.0],
        method="DOP853",
        rtol=rtol,
        atol=1e-14,
        events=hit,
    )
    return float(tf.t_events[0][0] + tb.t_events[0][0]), ps


# --------------------------------------------------------------------------------------------
# Self-checks and report
# --------------------------------------------------------------------------------------------
def _self_checks() -> None:
    assert christoffel_check(), "velocity terms disagree with Christoffel symbols"
    xg = np.linspace(X_END, X_START, 101)
    q = q_of_x(xg)
    fx, fy = fk_tip(q[0], q[1])
    assert np.max(np.abs(fx - xg)) < 1e-12
    assert np.max(np.abs(fy - (2.0 * L_LINK - xg))) < 1e-12
    assert np.all(q[1] > 0.0)
    # Jacobian check: J dq/dx = (1, -1)
    dq = dq_dx(xg)
    s1, s12 = np.sin(q[0]), np.sin(q[0] + q[1])
    c1, c12 = np.cos(q[0]), np.cos(q[0] + q[1])
    vx = L_LINK * (-(s1 + s12) * dq[0] - s12 * dq[1])
    vy = L_LINK * ((c1 + c12) * dq[0] + c12 * dq[1])
    assert np.max(np.abs(vx - 1.0)) < 1e-12 and np.max(np.abs(vy + 1.0)) < 1e-12
    # finite differences used only as a consistency test of the symbolic derivatives
    eps = 1e-5
    fd1 = (q_of_x(xg + eps) - q_of_x(xg - eps)) / (2 * eps)
    fd2 = (dq_dx(xg + eps) - dq_dx(xg - eps)) / (2 * eps)
    assert np.max(np.abs(fd1 - dq)) < 1e-7
    assert np.max(np.abs(fd2 - d2q_dx2(xg))) < 1e-6


def _report_case(name: str, c1: float, c2: float) -> None:
    print(f"\n=== case ({name}): C1 = {c1}, C2 = {c2} ===")
    ns = DEFAULT_LADDER
    ts = min_time_ladder(c1, c2, ns)
    tab = richardson_table(ts, levels=2)
    print(f"{'N':>8} {'T(N)':>16} {'T(N)-T(N/2)':>14} {'ratio':>7} {'R1':>16} {'R2':>16}")
    for k, n in enumerate(ns):
        d = ts[k] - ts[k - 1] if k >= 1 else float("nan")
        ratio = (ts[k - 1] - ts[k - 2]) / d if k >= 2 else float("nan")
        r1 = tab[1][k - 1] if k >= 1 else float("nan")
        r2 = tab[2][k - 2] if k >= 2 else float("nan")
        print(f"{n:>8d} {ts[k]:>16.10f} {d:>14.3e} {ratio:>7.3f} {r1:>16.10f} {r2:>16.10f}")
    t_ext, err = extrapolated_min_time(c1, c2, ns)
    print(f"extrapolated t1 = {t_ext:.9f} s  (error estimate {err:.1e} s)")
    r1 = tab[1]
    d1, d0 = r1[-1] - r1[-2], r1[-2] - r1[-3]
    print(
        f"  R1 increments ratio {d0 / d1:.3f} (2 -> O(1/N^2), 2.83 -> O(1/N^1.5)); "
        f"Aitken on R1: {r1[-1] - d1 * d1 / (d1 - d0):.10f}"
    )
    t_pp, p_sw = phase_plane_min_time(c1, c2)
    print(
        f"cross-check, continuous phase-plane integration: t1 = {t_pp:.10f} s, "
        f"switch at tip x = {X_START - p_sw:.6f}"
    )
    print(f"switch structure (N = {ns[-1]}):")
    for _t, desc in switch_structure(c1, c2, ns[-1]):
        print(f"  {desc}")


def main() -> None:
    _self_checks()
    print("self-checks passed (Christoffel h, FK(IK), Jacobian, derivative consistency)")
    for xt in (X_START, X_END):
        q1, q2 = ik_tip(xt, 2.0 * L_LINK - xt)
        print(
            f"IK at tip x = {xt:.2f}, y = {2.0 * L_LINK - xt:.2f}: "
            f"q = ({math.degrees(q1):.4f} deg, {math.degrees(q2):.4f} deg)"
        )
    _report_case("a", 3.0, 2.0)
    _report_case("b", 3.0, 0.65)


if __name__ == "__main__":
    main()


def forward_event_times(c1: float, c2: float, rtol: float = 1e-12) -> tuple[list[float], float]:
    """Times on the forward (maximum-acceleration) curve where the binding joint changes, and
    the time of the switch to the backward curve.

    Time-domain DOP853 integration from rest with p_ddot = u_max; one scipy event on the
    difference of the two joints' upper bounds of p_ddot (its sign says which joint binds),
    one on reaching the switch point found by ``phase_plane_min_time``.
    """
    from scipy.integrate import solve_ivp

    _, ps = phase_plane_min_time(c1, c2, rtol)

    def upper(p: float, x: float) -> tuple[float, float]:
        a, b = path_coefficients(np.array([p]))
        his = []
        for j, cj in enumerate((c1, c2)):
            aj, bj = float(a[j, 0]), float(b[j, 0])
            his.append(cj / abs(aj) - bj / aj * x)
        return his[0], his[1]

    def rhs(_t: float, y: list[float]) -> list[float]:
        return [y[1], min(upper(y[0], y[1] ** 2))]

    def change(_t: float, y: list[float]) -> float:
        h1, h2 = upper(y[0], y[1] ** 2)
        return h1 - h2

    def hit(_t: float, y: list[float]) -> float:
        return y[0] - ps

    hit.terminal = True  # type: ignore[attr-defined]
    sol = solve_ivp(
        rhs, (0.0, 10.0), [0.0, 0.0], method="DOP853", rtol=rtol, atol=1e-14, events=[change, hit]
    )
    return [float(t) for t in sol.t_events[0]], float(sol.t_events[1][0])
