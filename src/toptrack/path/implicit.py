"""Trajectories given implicitly (eq. 6 of the seed paper): n−1 equations ``f^M(q) = 0``.

Together with a scalar *progress variable* σ(q) that is monotone along the motion they define
the path ``q(s)`` with ``s = δ·σ`` (δ = ±1 so that ``s`` increases from start to end):

    G(q) = [f(q); δ σ(q)] = [0; s].

Inverse kinematics (Newton's method) is solved only at the end points, and only when an end is
given by its progress value.  The interior is obtained the seed paper's way: the tangent of the
curve (implicit-function theorem, ``J_f q′ = 0``) is integrated from the start with the Verner
9(8) pair, each step projected back onto ``f = 0``; the traced nodes then serve as starting
guesses, and every evaluation ``q(s)`` is the nearby solution of ``G(q) = [0; s]`` found by a
few Newton corrections — so the residual ``|f(q(s))|`` stays at round-off everywhere.
Derivatives follow exactly from differentiating ``G(q(s)) = [0; s]``:

    J_G q′ = e_n,        J_G q″ = −G″(q)[q′, q′].

A tangent that loses rank (singular constraint Jacobian) or a progress variable that stops
being monotone is reported as a :class:`~toptrack.errors.PathError` with its location.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from functools import cached_property
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..errors import KinematicsError, PathError
from ..integrate.rk import IntegrationFailure, VernerStepper
from ..integrate.scalar import brentq
from .base import FloatArray, Path

__all__ = ["EndPoint", "ImplicitEquations", "ImplicitPath", "SymbolicEquations"]

_EPS = float(np.finfo(float).eps)
_RANK = 1e-8
"""Rank-loss threshold of ``κ = σ_min(J_f) / σ_max(J_f at the start)``."""


class ImplicitEquations(ABC):
    """The equations ``f^M(q) = 0`` (M = 1…n−1) and the progress variable σ(q).

    Implementations provide values, Jacobians and second-derivative contractions of the
    stacked map ``G(q) = [f(q); σ(q)]`` (vectorized over leading axes of ``q``).
    """

    coordinates: tuple[str, ...]
    constraint_names: tuple[str, ...]
    progress_name: str
    progress_period: float | None = None
    """Period of σ when it is an angle computed on a branch (e.g. 2π for an arc): tracing
    steps that cross the branch cut are unwrapped; ``None`` if σ has no period."""

    @property
    def n(self) -> int:
        return len(self.coordinates)

    @abstractmethod
    def values(self, q: ArrayLike) -> FloatArray:
        """``[f^1 … f^{n−1}, σ]`` at ``q``: shape ``(..., n)``."""

    @abstractmethod
    def jacobian(self, q: ArrayLike) -> FloatArray:
        """``∂G/∂q``: shape ``(..., n, n)`` (rows: f^1 … f^{n−1}, σ)."""

    @abstractmethod
    def second(self, q: ArrayLike, v: ArrayLike) -> FloatArray:
        """``∂²G_r/∂q_i∂q_k v^i v^k`` for each row r: shape ``(..., n)``."""


class SymbolicEquations(ImplicitEquations):
    """Implicit path equations from sympy expressions (strings in sympy syntax accepted).

    Parameters
    ----------
    coordinates:
        Coordinate names (must match the system's).
    constraints:
        The n−1 expressions ``f^M(q)`` whose zero set is the trajectory.
    progress:
        Expression of the monotone progress variable σ(q); default: the first coordinate.
    parameters:
        Numeric values of names used in the expressions.
    """

    def __init__(
        self,
        coordinates: Sequence[str],
        constraints: Sequence[Any],
        progress: Any = None,
        parameters: Mapping[str, float] | None = None,
    ):
        import sympy as sp

        from ..expressions import check_name, compile_function

        names = [check_name(c, f"coordinates[{i}]") for i, c in enumerate(coordinates)]
        self.coordinates = tuple(names)
        n = len(names)
        if isinstance(constraints, str) or not isinstance(constraints, Sequence):
            raise PathError("constraints", "must be a list of expressions", constraints)
        if len(constraints) != n - 1:
            raise PathError(
                "constraints",
                f"needs exactly n−1 = {n - 1} equation(s) for {n} coordinates, got "
                f"{len(constraints)}",
                list(constraints),
            )
        self._definition = (list(constraints), progress, dict(parameters or {}))
        fs, sigma, q = self._parsed
        for i, f in enumerate(fs):
            if not f.free_symbols & set(q):
                raise PathError(
                    f"constraints[{i}]", "does not depend on the coordinates", constraints[i]
                )
        if not sigma.free_symbols & set(q):
            raise PathError("progress", "does not depend on the coordinates", progress)
        self.constraint_names = tuple(f"f{i + 1}" for i in range(n - 1))
        self.progress_name = names[0] if progress is None else str(progress).strip()
        rows = [*fs, sigma]
        v = [sp.Symbol(f"v{i}", real=True) for i in range(n)]
        jac = [sp.diff(r, x) for r in rows for x in q]
        second = [
            sp.expand(sum(sp.diff(r, q[i], q[k]) * v[i] * v[k] for i in range(n) for k in range(n)))
            for r in rows
        ]
        self._values = compile_function("path_values", [q], rows, (n,))
        self._jacobian = compile_function("path_jacobian", [q], jac, (n, n))
        self._second = compile_function("path_second", [q, v], second, (n,))

    @cached_property
    def _parsed(self) -> tuple[list[Any], Any, list[Any]]:
        """The constraint expressions, the progress expression and the coordinate symbols
        (parameters substituted)."""
        import sympy as sp

        from ..expressions import parse_expression

        constraints, progress, params = self._definition
        q = [sp.Symbol(c, real=True) for c in self.coordinates]
        namespace = {
            **dict(zip(self.coordinates, q, strict=True)),
            **{k: sp.Symbol(k, real=True) for k in params},
        }
        subs = {namespace[k]: sp.Float(v, 17) for k, v in params.items()}
        fs = [
            parse_expression(e, f"constraints[{i}]", namespace).xreplace(subs)
            for i, e in enumerate(constraints)
        ]
        sigma = (
            q[0]
            if progress is None
            else parse_expression(progress, "progress", namespace).xreplace(subs)
        )
        return fs, sigma, q

    @property
    def constraint_exprs(self) -> tuple[Any, ...]:
        """The constraints ``f^M(q)`` as sympy expressions (parameters substituted)."""
        return tuple(self._parsed[0])

    @property
    def progress_expr(self) -> Any:
        """The progress variable ``σ(q)`` as a sympy expression (parameters substituted)."""
        return self._parsed[1]

    def __getstate__(self) -> dict[str, Any]:
        # without the sympy expressions (parsed again when first needed): a pickled copy
        # loads without sympy
        return {k: v for k, v in self.__dict__.items() if k != "_parsed"}

    def values(self, q: ArrayLike) -> FloatArray:
        return np.asarray(self._values(q), dtype=float)

    def jacobian(self, q: ArrayLike) -> FloatArray:
        return np.asarray(self._jacobian(q), dtype=float)

    def second(self, q: ArrayLike, v: ArrayLike) -> FloatArray:
        return np.asarray(self._second(q, v), dtype=float)


@dataclass(frozen=True)
class EndPoint:
    """An end of the motion: either a configuration ``q``, or a ``progress`` value with a
    ``guess`` for the inverse kinematics (Newton's method from the guess)."""

    q: Sequence[float] | None = None
    progress: float | None = None
    guess: Sequence[float] | None = None

    @staticmethod
    def coerce(value: EndPoint | ArrayLike, field: str) -> EndPoint:
        if isinstance(value, EndPoint):
            return value
        try:
            arr = np.asarray(value, dtype=float)
        except (TypeError, ValueError):
            raise PathError(field, "must be an EndPoint or a configuration", value) from None
        return EndPoint(q=arr.tolist())


def _tangent(jf: FloatArray) -> FloatArray:
    """Generalized cross product of the rows of ``jf`` (``(N, n−1, n)`` → ``(N, n)``).

    ``t_i = (−1)^i det(jf without column i)`` is orthogonal to every row, continuous in ``q``
    and non-zero exactly when ``jf`` has full rank.
    """
    count, m, n = jf.shape
    if m == 0:
        return np.ones((count, n))
    t = np.empty((count, n))
    for i in range(n):
        cols = [j for j in range(n) if j != i]
        t[:, i] = (-1.0) ** i * np.linalg.det(jf[:, :, cols])
    return t


class ImplicitPath(Path):
    """The path ``f(q) = 0`` between two end points, parametrized by the progress variable.

    Parameters
    ----------
    equations:
        The constraint equations and progress variable.
    start, end:
        :class:`EndPoint` (or plain configurations).  A configuration must lie on the path to
        within ``endpoint_tolerance`` × (distance between the end points); it is then projected
        onto the path at its own progress value.
    endpoint_tolerance:
        Relative tolerance for end configurations given with rounded digits (default 1e-5).
    """

    def __init__(
        self,
        equations: ImplicitEquations,
        start: EndPoint | ArrayLike,
        end: EndPoint | ArrayLike,
        *,
        endpoint_tolerance: float = 1e-5,
    ):
        self.equations = equations
        self.coordinates = equations.coordinates
        self.progress_name = equations.progress_name
        if not (isinstance(endpoint_tolerance, int | float) and 0 < endpoint_tolerance < 1):
            raise PathError("endpoint_tolerance", "must be in (0, 1)", endpoint_tolerance)
        starts = EndPoint.coerce(start, "start")
        ends = EndPoint.coerce(end, "end")
        raw0 = self._raw(starts, "start")
        raw1 = self._raw(ends, "end")
        self._scale = float(np.max(np.abs(np.concatenate([raw0, raw1, raw1 - raw0]))))
        # ends given by their progress value first (inverse kinematics), then the size of the
        # motion, then ends given as configurations (projected within a tolerance of it)
        ik0 = self._resolve(starts, raw0, "start", 0.0)[0] if starts.q is None else raw0
        ik1 = self._resolve(ends, raw1, "end", 0.0)[0] if ends.q is None else raw1
        size = float(np.linalg.norm(ik1 - ik0))
        if size == 0.0:
            raise PathError("end", "coincides with the start", ik1.tolist())
        self._scale = max(size, float(np.max(np.abs(np.concatenate([ik0, ik1])))))
        tol = endpoint_tolerance * size
        q0, self.start_offset = (
            (ik0, 0.0) if starts.q is None else self._resolve(starts, raw0, "start", tol)
        )
        q1, self.end_offset = (
            (ik1, 0.0) if ends.q is None else self._resolve(ends, raw1, "end", tol)
        )
        # an end given by its progress value keeps that value exactly
        sig0 = (
            float(starts.progress)
            if starts.progress is not None
            else float(equations.values(q0)[-1])
        )
        sig1 = (
            float(ends.progress) if ends.progress is not None else float(equations.values(q1)[-1])
        )
        if sig0 == sig1:
            raise PathError(
                "end",
                f"has the same progress value {self.progress_name} = {sig0:.10g} as the "
                "start (the progress variable must change monotonically)",
                q1.tolist(),
            )
        self.direction = 1.0 if sig1 > sig0 else -1.0
        self.s_start = self.direction * sig0
        self.s_end = self.direction * sig1
        self._trace(q0, q1, tol)

    # -- end points ---------------------------------------------------------------------
    def _raw(self, point: EndPoint, field: str) -> FloatArray:
        n = self.n
        if (point.q is None) == (point.progress is None):
            raise PathError(field, "give either q or progress (with a guess)", point)
        values = point.q if point.q is not None else point.guess
        key = "q" if point.q is not None else "guess"
        if values is None:
            raise PathError(
                f"{field}.guess", "is required when the end is given by its progress value", None
            )
        try:
            arr = np.asarray(values, dtype=float)
        except (TypeError, ValueError):
            raise PathError(f"{field}.{key}", "must be a list of numbers", values) from None
        if arr.shape != (n,):
            raise PathError(f"{field}.{key}", f"must have {n} values (one per coordinate)", values)
        if not np.all(np.isfinite(arr)):
            raise PathError(f"{field}.{key}", "must be finite", values)
        return arr

    def _newton(self, q: FloatArray, target: FloatArray) -> tuple[FloatArray, bool]:
        """Solve ``G(q) = target`` from ``q`` (damped Newton)."""
        eq = self.equations
        x = q.copy()
        r = eq.values(x) - target
        for _ in range(60):
            jac = eq.jacobian(x)
            try:
                dx = np.linalg.solve(jac, -r)
            except np.linalg.LinAlgError:
                return x, False
            if not np.all(np.isfinite(dx)):
                return x, False
            step = 1.0
            norm = float(np.linalg.norm(r))
            while True:
                trial = x + step * dx
                rt = eq.values(trial) - target
                if np.all(np.isfinite(rt)) and (
                    float(np.linalg.norm(rt)) < norm or step < 1e-3 or norm == 0.0
                ):
                    break
                step *= 0.5
            x, r = trial, rt
            scale = max(self._scale, float(np.max(np.abs(x))))
            if float(np.linalg.norm(step * dx)) <= 8 * _EPS * scale and step == 1.0:
                return x, True
        scale = max(self._scale, float(np.max(np.abs(x))))
        return x, bool(float(np.linalg.norm(dx)) <= 1e3 * _EPS * scale)

    def _resolve(
        self, point: EndPoint, raw: FloatArray, field: str, tol: float
    ) -> tuple[FloatArray, float]:
        eq = self.equations
        if point.q is not None:
            target = eq.values(raw).copy()
            target[:-1] = 0.0
            q, ok = self._newton(raw, target)
            dist = float(np.linalg.norm(q - raw))
            if not ok or dist > tol:
                sv = np.linalg.svd(eq.jacobian(raw), compute_uv=False)
                if not sv[-1] > 1e-8 * sv[0]:
                    raise PathError(
                        f"{field}.q",
                        "the constraint Jacobian is singular here (the path's tangent is not "
                        "defined)",
                        raw.tolist(),
                        q=raw,
                    )
                worst = float(np.max(np.abs(eq.values(raw)[:-1]))) if self.n > 1 else 0.0
                where = (
                    "no nearby path point"
                    if not ok
                    else f"the nearest path point at the same progress value is {dist:.3g} away"
                )
                raise PathError(
                    f"{field}.q",
                    f"is not on the path: max |f| = {worst:.3g}, {where} (tolerance {tol:.3g})",
                    raw.tolist(),
                    q=raw,
                )
            return q, dist
        assert point.progress is not None
        target = np.zeros(self.n)
        target[-1] = float(point.progress)
        q_ik, ok = self._newton(raw, target)
        if not ok or not np.all(np.isfinite(q_ik)):
            resid = eq.values(q_ik) - target
            raise KinematicsError(
                field,
                f"inverse kinematics for {self.progress_name} = {point.progress:.10g} did not "
                f"converge from guess {_fmt(raw)} (residual {float(np.max(np.abs(resid))):.3g})",
                point.progress,
                progress=float(point.progress),
                q=raw,
            )
        return q_ik, 0.0

    # -- tracing ------------------------------------------------------------------------
    def _unit_tangent(self, q: FloatArray) -> tuple[FloatArray, FloatArray]:
        """Unit tangents (oriented along the motion) and rank measures κ.

        ``κ = σ_min(J_f(q)) / σ_max(J_f(q⁰))``: dimensionless, 0 where the constraint Jacobian
        loses rank (and the tangent is no longer defined).
        """
        jac = self.equations.jacobian(q)
        jf = jac[:, :-1, :]
        t = _tangent(jf)
        norm = np.linalg.norm(t, axis=1)
        if self.n > 1:
            smin = np.linalg.svd(jf, compute_uv=False)[:, -1]
            kappa = smin / self._jf_scale
        else:
            kappa = np.ones(len(q))
        with np.errstate(divide="ignore", invalid="ignore"):
            unit = self._orient * t / norm[:, None]
        return np.asarray(unit, dtype=float), np.asarray(kappa, dtype=float)

    def _monotonicity(self, q: FloatArray, unit: FloatArray) -> FloatArray:
        grad = self.equations.jacobian(q)[:, -1, :]
        gnorm = np.linalg.norm(grad, axis=1)
        with np.errstate(divide="ignore", invalid="ignore"):
            return np.asarray(self.direction * np.sum(grad * unit, axis=1) / gnorm)

    def _project_on_constraints(self, q: FloatArray) -> FloatArray:
        """Minimum-norm Gauss–Newton corrections onto ``f = 0`` (progress left free)."""
        if self.n == 1:
            return q
        x = q.copy()
        for _ in range(8):
            f = self.equations.values(x)[:-1]
            jf = self.equations.jacobian(x)[:-1, :]
            dx = -jf.T @ np.linalg.solve(jf @ jf.T, f)
            x = x + dx
            if float(np.linalg.norm(dx)) <= 8 * _EPS * self._scale:
                break
        return x

    def _trace(self, q0: FloatArray, q1: FloatArray, tol: float) -> None:
        eq = self.equations
        self._orient = 1.0
        jf0 = eq.jacobian(q0)[:-1, :]
        self._jf_scale = float(np.linalg.norm(jf0, 2)) if self.n > 1 else 1.0
        unit0, kappa0 = self._unit_tangent(q0[None, :])
        grad0 = eq.jacobian(q0)[-1]
        if not kappa0[0] >= _RANK:
            raise PathError(
                "start",
                "the constraint Jacobian is singular at the start "
                "(the tangent of the path is not defined)",
                q0.tolist(),
                q=q0,
                progress=float(eq.values(q0)[-1]),
            )
        self._orient = 1.0 if self.direction * float(grad0 @ unit0[0]) > 0 else -1.0
        cos0 = self._monotonicity(q0[None, :], self._unit_tangent(q0[None, :])[0])[0]
        if not cos0 > 0:
            raise PathError(
                "progress",
                f"{self.progress_name} is stationary along the path at the start",
                self.progress_name,
                q=q0,
            )
        sig1 = self.direction * self.s_end
        # the scale of the tracing: the path's length, estimated from the tangent at the start
        # (the chord |q1 − q0| alone is far too small for a path that nearly closes)
        dq0 = self._derivatives(q0[None, :])[0][0]
        size = max(
            float(np.linalg.norm(q1 - q0)),
            float(np.linalg.norm(dq0)) * abs(self.s_end - self.s_start),
        )

        def rhs(t: Any, y: FloatArray) -> FloatArray:
            return self._unit_tangent(y.T)[0].T

        stepper = VernerStepper(rhs, 0.0, q0, 1.0, 1e-10, 1e-10 * size, max_step=size / 16.0)
        period = eq.progress_period
        nodes = [q0]
        while True:
            try:
                step = stepper.step()
            except IntegrationFailure as exc:
                raise PathError(
                    "constraints",
                    f"tracing the path failed near q = {_fmt(exc.y)}",
                    None,
                    show_value=False,
                    q=exc.y,
                ) from None
            ts = step.theta_nodes()
            ys = step(ts).T
            unit, kappa = self._unit_tangent(ys)
            cosang = self._monotonicity(ys, unit)
            ref = float(eq.values(nodes[-1][None, :])[0, -1]) if period else 0.0
            remaining = self.direction * (sig1 - self._unwrap(eq.values(ys)[:, -1], ref))
            events = [
                ("end", remaining),
                ("monotone", cosang),
                ("rank", kappa - _RANK),
            ]
            first: tuple[float, str] | None = None
            for name, g in events:
                bad = np.nonzero(~(g > 0))[0]
                bad = bad[bad > 0]
                if bad.size == 0:
                    continue
                k = int(bad[0])
                te = _bisect_root(
                    step,
                    ts[k - 1],
                    ts[k],
                    lambda y, nm=name, ref=ref: self._event(nm, y, sig1, ref),
                )
                if first is None or te < first[0]:
                    first = (te, name)
            if first is not None:
                te, name = first
                qe = self._project_on_constraints(step(te))
                if name == "end":
                    nodes.append(qe)
                    break
                sig = float(eq.values(qe)[-1])
                if name == "monotone":
                    raise PathError(
                        "progress",
                        f"{self.progress_name} stops being monotone along the path at "
                        f"{self.progress_name} = {sig:.10g}, q = {_fmt(qe)}",
                        self.progress_name,
                        progress=sig,
                        q=qe,
                    )
                raise PathError(
                    "constraints",
                    f"the path's tangent loses rank (singular constraint Jacobian) at "
                    f"{self.progress_name} = {sig:.10g}, q = {_fmt(qe)}",
                    None,
                    show_value=False,
                    progress=sig,
                    q=qe,
                )
            q_new = self._project_on_constraints(step.y1)
            stepper.y = q_new
            nodes.append(q_new)
            if stepper.t > 1000.0 * size:
                raise PathError(
                    "end",
                    f"{self.progress_name} = {sig1:.10g} is not reached along the path "
                    "from the start",
                    q1.tolist(),
                )
        q_traced = nodes[-1]
        gap = float(np.linalg.norm(q_traced - q1))
        if gap > max(tol, 1e-8 * size):
            raise PathError(
                "end",
                f"is not reached along the path from the start: following the path to "
                f"{self.progress_name} = {sig1:.10g} arrives at q = {_fmt(q_traced)}, "
                f"{gap:.3g} away (another branch of the solution set?)",
                q1.tolist(),
                q=q1,
            )
        nodes[-1] = q1
        qs = np.array(nodes)
        sig_nodes = eq.values(qs)[:, -1]
        if period:  # unwrap node by node (each step moves σ by much less than a period)
            for i in range(1, len(sig_nodes)):
                sig_nodes[i] = self._unwrap(sig_nodes[i : i + 1], float(sig_nodes[i - 1]))[0]
        s_nodes = self.direction * sig_nodes
        order = np.diff(s_nodes)
        if np.any(order <= 0):
            k = int(np.nonzero(order <= 0)[0][0])
            raise PathError(
                "progress",
                f"{self.progress_name} is not monotone near q = {_fmt(qs[k])}",
                self.progress_name,
                q=qs[k],
            )
        s_nodes[0], s_nodes[-1] = self.s_start, self.s_end
        dq, ddq = self._derivatives(qs)
        self._nodes_s = s_nodes
        self._nodes_q = qs
        self._nodes_dq = dq
        self._nodes_ddq = ddq

    def _unwrap(self, sigma: FloatArray, ref: float) -> FloatArray:
        """σ values moved by whole periods to the branch nearest ``ref``."""
        period = self.equations.progress_period
        if not period:
            return sigma
        return np.asarray(sigma + period * np.round((ref - sigma) / period), dtype=float)

    def _event(self, name: str, y: FloatArray, sig1: float, ref: float = 0.0) -> float:
        yy = y[None, :]
        if name == "end":
            sig = self._unwrap(self.equations.values(yy)[:, -1], ref)[0]
            return float(self.direction * (sig1 - sig))
        unit, kappa = self._unit_tangent(yy)
        if name == "monotone":
            return float(self._monotonicity(yy, unit)[0])
        return float(kappa[0] - _RANK)

    def _derivatives(self, q: FloatArray) -> tuple[FloatArray, FloatArray]:
        eq = self.equations
        jac = eq.jacobian(q).copy()
        jac[:, -1, :] *= self.direction
        e = np.zeros((len(q), self.n, 1))
        e[:, -1, 0] = 1.0
        dq = np.linalg.solve(jac, e)[..., 0]
        sec = eq.second(q, dq)
        sec[:, -1] *= self.direction
        ddq = np.linalg.solve(jac, -sec[..., None])[..., 0]
        return np.asarray(dq, dtype=float), np.asarray(ddq, dtype=float)

    # -- evaluation ---------------------------------------------------------------------
    def evaluate(self, s: ArrayLike) -> tuple[FloatArray, FloatArray, FloatArray]:
        ss = np.atleast_1d(np.asarray(s, dtype=float))
        nodes = self._nodes_s
        k = np.clip(np.searchsorted(nodes, ss, side="right") - 1, 0, len(nodes) - 2)
        guess = _hermite5(ss, nodes, self._nodes_q, self._nodes_dq, self._nodes_ddq, k)
        # beyond the ends (Runge–Kutta stages may go there): a Taylor step from the end node
        for outside, end in ((ss < nodes[0], 0), (ss > nodes[-1], -1)):
            if np.any(outside):
                ds = (ss[outside] - nodes[end])[:, None]
                guess[outside] = (
                    self._nodes_q[end]
                    + ds * self._nodes_dq[end]
                    + 0.5 * ds * ds * self._nodes_ddq[end]
                )
        q = self._project_at(ss, guess)
        dq, ddq = self._derivatives(q)
        return q, dq, ddq

    def _project_at(self, s: FloatArray, q: FloatArray) -> FloatArray:
        """Newton corrections onto ``G(q) = [0; s]`` (vectorized)."""
        eq = self.equations
        target = np.zeros((len(s), self.n))
        target[:, -1] = self.direction * s
        x = q.copy()
        tol = 4 * _EPS * self._scale
        active = np.arange(len(s))
        for _ in range(8):
            xa = x[active]
            r = eq.values(xa) - target[active]
            dx = np.linalg.solve(eq.jacobian(xa), -r[..., None])[..., 0]
            x[active] = xa + dx
            size = np.linalg.norm(dx, axis=1)
            active = active[~(size <= tol)]
            if active.size == 0:
                return x
        r = np.abs(eq.values(x) - target).max(axis=1)
        scale = np.abs(eq.jacobian(x)).max(axis=(1, 2)) * self._scale
        failed = ~(np.all(np.isfinite(x), axis=1) & (r <= 1e3 * _EPS * scale))
        if not np.any(failed):
            return x
        # beyond the end points (where Runge–Kutta stages may overshoot) a failure is a NaN,
        # which makes the integrator shrink its step; inside, it is an error
        outside = (s < self.s_start) | (s > self.s_end)
        if np.all(outside[failed]):
            x[failed] = np.nan
            return x
        bad = int(np.nonzero(failed & ~outside)[0][0])
        raise PathError(
            "path",
            f"cannot evaluate the path at {self.progress_name} = "
            f"{self.direction * s[bad]:.10g} (Newton projection diverged)",
            None,
            show_value=False,
            progress=float(self.direction * s[bad]),
        )

    def residual(self, q: ArrayLike) -> FloatArray:
        qq = np.atleast_2d(np.asarray(q, dtype=float))
        return np.asarray(self.equations.values(qq)[:, :-1])

    @property
    def nodes(self) -> tuple[FloatArray, FloatArray]:
        """The traced nodes ``(s_k, q_k)`` (diagnostics)."""
        return self._nodes_s.copy(), self._nodes_q.copy()


def _hermite5(
    s: FloatArray,
    nodes: FloatArray,
    q: FloatArray,
    dq: FloatArray,
    ddq: FloatArray,
    k: NDArray[np.intp],
) -> FloatArray:
    """Quintic Hermite interpolation of ``q`` through the nodes (value, slope, curvature)."""
    s0, s1 = nodes[k], nodes[k + 1]
    h = (s1 - s0)[:, None]
    t = ((s - s0) / (s1 - s0))[:, None]
    t2, t3 = t * t, t * t * t
    t4, t5 = t3 * t, t3 * t2
    h0 = 1 - 10 * t3 + 15 * t4 - 6 * t5
    h1 = t - 6 * t3 + 8 * t4 - 3 * t5
    h2 = 0.5 * t2 - 1.5 * t3 + 1.5 * t4 - 0.5 * t5
    h3 = 0.5 * t3 - t4 + 0.5 * t5
    h4 = -4 * t3 + 7 * t4 - 3 * t5
    h5 = 10 * t3 - 15 * t4 + 6 * t5
    out: FloatArray = (
        h0 * q[k]
        + h1 * h * dq[k]
        + h2 * h * h * ddq[k]
        + h3 * h * h * ddq[k + 1]
        + h4 * h * dq[k + 1]
        + h5 * q[k + 1]
    )
    return out


def _bisect_root(step: Any, ta: float, tb: float, g: Any) -> float:
    """First root of ``g(step(t))`` in ``[ta, tb]`` where ``g(ta) > 0 ≥ g(tb)`` (Brent)."""

    def gg(t: float) -> float:
        value = float(g(step(t)))
        return value if math.isfinite(value) else -1.0

    if not gg(ta) > 0:
        return float(ta)
    if gg(tb) >= 0:
        return float(tb)
    return float(brentq(gg, ta, tb, xtol=4 * _EPS * max(abs(ta), abs(tb)), rtol=4 * _EPS))


def _fmt(x: ArrayLike) -> str:
    return "[" + ", ".join(f"{float(v):.6g}" for v in np.ravel(np.asarray(x))) + "]"
