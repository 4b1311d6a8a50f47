"""The analytic arc through a singular (zero-inertia) point of the phase plane (issue 6).

At a singular point the inertia ``a_k`` of a row vanishes where that row alone sets the MVC;
the optimal motion crosses it on the row's own solution, ``ṡ² = X(s)`` with
``a X′/2 + b X + c = bound`` (``s̈ = X′/2``), whose slope at the point is L'Hôpital's
(:mod:`.switch_points`).  That solution is analytic there, and its Taylor series follows
from the row's by a recursion (:func:`toptrack.solver.kernel.singular_series`; the row's
Taylor coefficients are those of its Chebyshev interpolant, differentiated term by term).

The extremal curves leaving the point — backward at the smallest, forward at the largest
``s̈`` — *are* this solution for as long as the row stays the binding one, and they are stiff
next to it (``∂s̈/∂ṡ = −2bṡ/a ≈ −2(b₀/a₁)/τ`` at a time ``τ`` from the point), so that
explicit Runge–Kutta steps grow only geometrically away from it: before this module,
~40–50 % of a robot solve's steps were spent within 1e-2 of the path of a singular point.
toptrack follows the series instead, as far as

* its truncation allows (the last two of :data:`~toptrack.solver.kernel.ARC_TERMS` terms,
  ``|x_n| dⁿ ≤ tol·x₀`` with ``tol`` = 1e-3 of the integrator's ``rtol``, at most of 1e-9),
* it stays on the point's stretch of the interpolants, away from the path's ends, cusps and
  other singular points (at most half-way to them), at most 5 % of the path on either side,
* and, at 33 Chebyshev–Lobatto points across it, ``X > 0``, the row solves its equation to
  100·tol, bounds ``s̈`` from the side that makes the arc extremal, and every other limit
  is clear of its bounds by 1e-6 of their size — and between the points too, by a bound on
  the slack's curvature from its Chebyshev interpolant through them (none becomes active
  on the arc)

— the width quartered until all of this holds, at most three times — and starts the
integration at its ends.  The arc is one step (:class:`SeriesStep`) whose continuous
extension is anchored, like every integration step's, at the Chebyshev–Lobatto times:
points of the series found by Newton's method on the arc's time ``τ(s) = ∫ ds/√X``
(Chebyshev interpolant of ``1/ṡ``, integrated).  Where there is no such arc — a viscous term
``d ṡ`` in the row, a singular point on a knot, a resonance ``n a₁/2 + b₀ = 0``, another
limit close by, no compiled kernel — the bridge through the point is the short
constant-acceleration arc of :func:`toptrack.solver.curves.bridge_curve` (2·10⁻⁶ of the path).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..integrate.rk import DENSE_NODES, Step
from ..limits.base import Coefficients, ProjectedLimits
from .curves import MAX, Active, Curve, PhaseRhs, Piece, compiled_kernel
from .jit import kernel_module
from .switch_points import SwitchPoint

__all__ = ["SeriesArc", "SeriesStep", "series_arc"]

FloatArray = NDArray[np.float64]

MAX_WIDTH = 0.05
"""The largest half-width of an arc, as a fraction of the path."""
TOLERANCE = 1e-3
"""The arc's truncation tolerance, as a fraction of the integrator's ``rtol`` (at most
:data:`RTOL_CAP`)."""
RTOL_CAP = 1e-9
"""The largest ``rtol`` the arc's tolerance follows: the arc holds its row at the bound only
to its equation's residual (checked to 100·tol), so that at rtol 1e-6 the row exceeded its
bound by up to 1.75e-9 of it on 10 of the 220 sweep problems — past the dense check's
1e-9 (``verify.VIOLATION_TOLERANCE``), and solved again directly; capped, it stays within
1e-10 at any rtol (the arcs are then those of rtol 1e-9, a little shorter)."""


class SeriesArc:
    """The arc ``ṡ² = X(s − s₀)`` (power series ``x``) on ``[s₀ − dl, s₀ + dr]``: its time's
    Chebyshev coefficients ``tau`` (in ``y = (2u − (dr − dl))/(dl + dr)``), its duration
    and the local time at ``s₀`` (``t_point``), the anchors of its step, and the row at its
    bound along it (``row``)."""

    def __init__(
        self,
        s0: float,
        x: FloatArray,
        dl: float,
        dr: float,
        tau: FloatArray,
        duration: float,
        t_point: float,
        node: FloatArray,
        row: Active,
    ):
        self.s0, self.x, self.dl, self.dr = s0, x, dl, dr
        self.tau, self.duration, self.t_point, self.node = tau, duration, t_point, node
        self.row = row

    @property
    def s_start(self) -> float:
        return self.s0 - self.dl

    @property
    def s_end(self) -> float:
        return self.s0 + self.dr

    def velocity(self, s: float) -> float:
        """``ṡ`` of the series at ``s``."""
        return math.sqrt(max(float(np.polyval(self.x[::-1], s - self.s0)), 0.0))

    def curve(self, limits: ProjectedLimits, label: str) -> Curve:
        """The arc as a bridge curve (forward time, one step), as
        :func:`toptrack.solver.curves.bridge_curve` makes its constant-acceleration one."""
        tag = Active(-1, 0, 0)
        rhs = SeriesRhs(limits, self.s_start, tag)
        step = SeriesStep(self, self.duration, self.node)
        end = np.array([self.s_end, float(self.node[1, -1])])
        return Curve(
            MAX,
            1,
            self.s_start,
            [Piece(tag, rhs, [step])],
            [],
            "bridge",
            self.duration,
            end,
            label=label,
            through=(self.t_point, self.s0, self.row),
        )


class SeriesRhs(PhaseRhs):
    """The right-hand side of a series arc: never evaluated — its step gives ``s̈``
    (:meth:`SeriesStep.path_acceleration`), the series' ``X′/2`` at the step's ``σ``."""

    def __init__(self, limits: ProjectedLimits, origin: float, label: Active):
        super().__init__(limits, label, origin)

    def acceleration(self, co: Coefficients, sd: FloatArray) -> FloatArray:
        raise RuntimeError("a series arc's s̈ comes from its step (path_acceleration)")


class SeriesStep(Step):
    """The step of a :class:`SeriesArc` from local time 0 to ``t1`` (states ``(σ, ṡ)``, ``σ``
    from the arc's start), with its continuous extension anchored at the Chebyshev–Lobatto
    times as every step's (:func:`toptrack.solver.kernel.dense`)."""

    def __init__(self, arc: SeriesArc, t1: float, node: FloatArray):
        self.arc = arc
        self.t0 = 0.0
        self.t1 = float(t1)
        self._nodes = node
        self.y0 = node[:, 0].copy()
        self.y1 = node[:, -1].copy()

    def _node_values(self) -> FloatArray:
        return self._nodes

    def __call__(self, t: ArrayLike) -> FloatArray:
        dense_points = kernel_module().dense_points

        tt = np.asarray(t, dtype=float)
        flat = np.ascontiguousarray(tt.ravel())
        out = np.empty((2, flat.size))
        compiled: Any = dense_points
        compiled(self._nodes, self.t0, self.h, flat, out)
        return out[:, 0] if tt.ndim == 0 else out.reshape(2, *tt.shape)

    def path_acceleration(self, sigma: FloatArray, sd: FloatArray) -> FloatArray:
        """``s̈ = X′(u)/2`` at ``u = σ − dl`` (the series; ``ṡ`` is not needed)."""
        u = np.asarray(sigma, dtype=float).ravel() - self.arc.dl
        x = self.arc.x
        dx = np.arange(1, x.size) * x[1:]
        out: FloatArray = np.asarray(0.5 * np.polyval(dx[::-1], u), dtype=float)
        return out

    def truncate(self, t: float) -> SeriesStep:
        if t == self.t1:
            return self
        arc_nodes = kernel_module().arc_nodes

        node = np.empty_like(self._nodes)
        compiled: Any = arc_nodes
        compiled(self.arc.x, self.arc.dl, self.arc.dr, self.arc.tau, float(t), node)
        return SeriesStep(self.arc, t, node)


def series_arc(
    limits: ProjectedLimits,
    point: SwitchPoint,
    rtol: float,
    left: float,
    right: float,
) -> SeriesArc | None:
    """The analytic arc through the singular point ``point`` (of row ``point.row``, off a
    knot), at most ``left`` before and ``right`` after it (and :data:`MAX_WIDTH` of the
    path), or ``None`` where there is none (see the module docstring)."""
    if point.kind != "singular" or point.side != 0 or point.row < 0:
        return None
    kernel = compiled_kernel(limits)
    if kernel is None:
        return None
    from .kernel import ARC_POINTS, ARC_TERMS, some_columns

    compiled_arc = kernel_module().series_arc

    k = point.row
    s0 = float(point.s)
    m = kernel.m
    if not kernel.edges[0] < s0 < kernel.edges[-1]:
        return None
    # the bound the row sits at: the one its static value b ṡ² + c is at
    vals = np.empty(2)
    cols = np.array([m + k, 2 * m + k], dtype=np.int64)
    some: Any = some_columns
    some(kernel.edges, kernel.coef, kernel.ndeg, s0, cols, vals)
    static = vals[0] * point.sd * point.sd + vals[1]
    hi, lo = float(kernel.hi[k]), float(kernel.lo[k])
    side = 1 if abs(hi - static) <= abs(static - lo) else -1
    bound = hi if side > 0 else lo
    if not math.isfinite(bound):
        return None
    length = float(limits.path.s_end - limits.path.s_start)
    width = MAX_WIDTH * length
    x = np.empty(ARC_TERMS)
    tau = np.empty(ARC_POINTS + 1)
    node = np.empty((2, DENSE_NODES.size))
    out = np.empty(4)
    compiled: Any = compiled_arc
    status = compiled(
        kernel.edges, kernel.coef, kernel.ndeg, m, kernel.r, kernel.lo, kernel.hi,
        kernel.elo, kernel.ehi, k, bound, side, s0, min(left, width), min(right, width),
        TOLERANCE * min(max(rtol, 1e-12), RTOL_CAP), x, tau, node, out,
    )  # fmt: skip
    if status != 0:
        return None
    # the series' ṡ at the point must be the MVC the search found there
    if not abs(x[0] - point.sd * point.sd) <= 1e-6 * x[0]:
        return None
    dl, dr, duration, t_point = (float(v) for v in out)
    return SeriesArc(s0, x, dl, dr, tau, duration, t_point, node, Active(k, side))
