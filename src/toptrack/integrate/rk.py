"""Adaptive explicit Runge–Kutta integration with an exact continuous extension.

Two steppers share one small interface (:class:`Stepper` → :class:`Step`):

* :class:`VernerStepper` — toptrack's own implementation of Verner's 9(8) pair (the seed paper
  uses a Verner–Runge–Kutta scheme).  Its continuous extension is *exact to the order of the
  method*: the state at an intermediate time ``t0 + θh`` is one Runge–Kutta step of size ``θh``
  from the step's start (a "re-step"), which has a local error no larger than the step's own.
  To make dense evaluation cheap the re-steps are taken once, vectorized, at the
  Chebyshev–Lobatto points of the step and interpolated by the barycentric formula.
* :class:`DOP853Stepper` — scipy's DOP853 (Hairer's 8(5,3) pair) with scipy's own 7th-order
  dense output, selectable as an independent cross-check of the whole pipeline.

Right-hand sides are *vectorized*: ``fun(t, Y)`` takes states as columns of ``Y`` (shape
``(d, N)``) and returns derivatives of the same shape.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from collections.abc import Callable
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .tableaus import VERNER98, Tableau

__all__ = [
    "ANCHOR_NEAR",
    "DENSE_NODES",
    "DENSE_WEIGHTS",
    "DOP853Stepper",
    "IntegrationFailure",
    "Rhs",
    "Step",
    "Stepper",
    "VernerStepper",
    "barycentric",
    "barycentric_weights",
    "make_stepper",
    "rk_step",
]

Rhs = Callable[[Any, NDArray[np.float64]], NDArray[np.float64]]
"""``fun(t, Y)``: ``t`` is a float, or an array of one time per column of ``Y``."""

FloatArray = NDArray[np.float64]

_DENSE_DEGREE = 16
_CHEB = 0.5 * (1.0 - np.cos(np.pi * np.arange(_DENSE_DEGREE + 1) / _DENSE_DEGREE))
_CHEB_W = np.array([(-1.0) ** j for j in range(_DENSE_DEGREE + 1)])
_CHEB_W[0] *= 0.5
_CHEB_W[-1] *= 0.5
DENSE_NODES = _CHEB
"""The 17 Chebyshev–Lobatto points of ``[0, 1]`` that :func:`barycentric` interpolates at."""
DENSE_WEIGHTS = _CHEB_W
"""Their barycentric weights."""
ANCHOR_NEAR = 1e-150
"""A time this close to an anchor (in units of the step) takes the anchor's value: the
interpolant's to round-off, where the barycentric weights (the inverse distances) would
overflow."""


class IntegrationFailure(RuntimeError):
    """The step size collapsed or the right-hand side stopped being finite."""

    def __init__(self, message: str, t: float, y: FloatArray):
        super().__init__(message)
        self.t = t
        self.y = y


def rk_step(
    fun: Rhs, tableau: Tableau, t: float, y: FloatArray, h: FloatArray | float
) -> tuple[FloatArray, FloatArray]:
    """One Runge–Kutta step, vectorized over columns.

    ``y`` has shape ``(d, N)``; ``h`` is a scalar or an array of ``N`` step sizes (one per
    column).  Returns ``(y_new, error_estimate)``, both ``(d, N)``.

    A ``fun`` with a method ``stage_times`` is told the times of all the stages first
    (``t + c·h``, the very floats it is then called at), for a scalar ``h``: a right-hand side
    with an explicit time dependence can evaluate it for the whole step at once.
    """
    c = tableau.c
    hh = np.asarray(h, dtype=float)
    announce = getattr(fun, "stage_times", None)
    k = np.empty((tableau.stages, *y.shape))
    flat = k.reshape(tableau.stages, -1)
    # a stage may be non-finite (a singular right-hand side): the step is then rejected
    with np.errstate(invalid="ignore", over="ignore"):
        if announce is not None and hh.ndim == 0:
            announce(t + c * hh)
        k[0] = fun(t, y)
        for i, (nz, row) in enumerate(tableau.stage_rows, start=1):
            incr = (row @ flat[nz]).reshape(y.shape)
            k[i] = fun(t + c[i] * hh, y + hh * incr)
        y_new = y + hh * (tableau.b @ flat).reshape(y.shape)
        err = hh * (tableau.e @ flat).reshape(y.shape)
    return y_new, err


def barycentric(values: FloatArray, t0: float, h: float, t: ArrayLike) -> FloatArray:
    """The polynomial through ``values`` (``(d, 17)``) at the Chebyshev–Lobatto points of the
    step ``[t0, t0 + h]``, at times ``t`` (barycentric formula; exact at the anchors)."""
    tt = np.asarray(t, dtype=float)
    scalar = tt.ndim == 0
    if scalar:  # (one time: the same formula without the vectorization, called per stage)
        diff1 = (float(tt) - t0) / h - _CHEB
        if not diff1.all() or (np.abs(diff1) < ANCHOR_NEAR).any():  # (on or at an anchor)
            return np.array(values[:, int(np.argmin(np.abs(diff1)))], dtype=float)
        w = _CHEB_W / diff1
        den = w.sum()
        if den == 0.0:  # (far outside the step the denominator can vanish)
            with np.errstate(divide="ignore", invalid="ignore"):
                return np.asarray((values @ w) / den, dtype=float)
        return np.asarray((values @ w) / den, dtype=float)
    weights, den, rows, cols = barycentric_weights(np.atleast_1d((tt - t0) / h))
    if den.all():
        out = (values @ weights.T) / den
    else:  # (far outside the step the denominator can vanish)
        with np.errstate(divide="ignore", invalid="ignore"):
            out = (values @ weights.T) / den
    out[:, rows] = values[:, cols]
    return np.asarray(out[:, 0] if scalar else out, dtype=float)


def barycentric_weights(
    theta: FloatArray,
) -> tuple[FloatArray, FloatArray, NDArray[np.intp], NDArray[np.intp]]:
    """The barycentric weights of the 17 anchors at the positions ``theta`` (1-D, in units
    of the step: ``(N, 17)``) and their sums (``(N,)``); and the times on an anchor or within
    :data:`ANCHOR_NEAR` of one (``rows``) with that anchor (``cols``): their weights and sums
    are placeholders (1), their value is the anchor's."""
    diff = theta[:, None] - _CHEB[None, :]
    rows = np.flatnonzero((np.abs(diff) < ANCHOR_NEAR).any(axis=1))
    cols = np.argmin(np.abs(diff[rows]), axis=1)
    diff[rows] = 1.0
    weights = _CHEB_W[None, :] / diff
    den = weights.sum(axis=1)
    den[rows] = 1.0
    return weights, den, rows, cols


class Step(ABC):
    """One accepted step from ``t0`` to ``t1`` (``t1 < t0`` when integrating backward)."""

    t0: float
    t1: float
    y0: FloatArray
    y1: FloatArray

    @abstractmethod
    def __call__(self, t: ArrayLike) -> FloatArray:
        """States at times ``t`` within the step: shape ``(d,)`` for a scalar, else ``(d, N)``."""

    @abstractmethod
    def truncate(self, t: float) -> Step:
        """The same step, ending at ``t`` (between ``t0`` and ``t1``)."""

    @property
    def h(self) -> float:
        return self.t1 - self.t0

    def theta_nodes(self) -> FloatArray:
        """Times at which this step's dense output is anchored (for event scans)."""
        return self.t0 + _CHEB * self.h


class VernerStep(Step):
    """A step of :class:`VernerStepper` with its exact (re-step) continuous extension."""

    def __init__(
        self,
        fun: Rhs,
        tableau: Tableau,
        t0: float,
        y0: FloatArray,
        h: float,
        y1: FloatArray | None = None,
    ):
        self.fun = fun
        self.tableau = tableau
        self.t0 = t0
        self.t1 = t0 + h
        self.y0 = y0
        if y1 is None:
            y1 = rk_step(fun, tableau, t0, y0[:, None], h)[0][:, 0]
        self.y1 = y1
        self._nodes: FloatArray | None = None

    def _node_values(self) -> FloatArray:
        if self._nodes is None:
            hs = _CHEB[1:-1] * self.h
            ys = np.repeat(self.y0[:, None], hs.size, axis=1)
            inner = rk_step(self.fun, self.tableau, self.t0, ys, hs)[0]
            self._nodes = np.column_stack([self.y0, inner, self.y1])
        return self._nodes

    def exact(self, t: float) -> FloatArray:
        """The state at ``t`` by a direct re-step (no interpolation)."""
        if t == self.t1:
            return self.y1.copy()
        return rk_step(self.fun, self.tableau, self.t0, self.y0[:, None], t - self.t0)[0][:, 0]

    def __call__(self, t: ArrayLike) -> FloatArray:
        return barycentric(self._node_values(), self.t0, self.h, t)

    def truncate(self, t: float) -> VernerStep:
        """The step ending at ``t`` at its continuous extension's state there (where an
        event located on the extension makes its function vanish), its own extension
        re-stepped from ``y0``."""
        if t == self.t1:
            return self
        return VernerStep(self.fun, self.tableau, self.t0, self.y0, t - self.t0, self(t))


class Stepper(ABC):
    """Adaptive stepping of ``y' = fun(t, y)`` from ``(t0, y0)`` in ``direction`` (±1).

    The local error per step is kept below ``atol + rtol·|y|`` (componentwise, RMS norm).
    """

    def __init__(
        self,
        fun: Rhs,
        t0: float,
        y0: ArrayLike,
        direction: float,
        rtol: float,
        atol: ArrayLike,
        first_step: float | None = None,
        max_step: float = math.inf,
    ):
        self.fun = fun
        self.max_step = float(max_step)
        self.t = float(t0)
        self.y = np.asarray(y0, dtype=float).copy()
        self.direction = 1.0 if direction >= 0 else -1.0
        self.rtol = float(rtol)
        self.atol = np.broadcast_to(np.asarray(atol, dtype=float), self.y.shape).copy()
        self.first_step = first_step
        self.n_steps = 0
        self.n_rejected = 0
        self._start()

    @abstractmethod
    def _start(self) -> None:
        """Prepare the first step (called at the end of ``__init__``)."""

    @abstractmethod
    def step(self) -> Step:
        """Take one accepted step and return it."""

    @property
    @abstractmethod
    def last_step_size(self) -> float:
        """Absolute size of the step the stepper would try next."""

    @abstractmethod
    def limit(self, h_max: float) -> None:
        """Make the next step no longer than ``h_max`` (> 0), e.g. to land on an end time."""

    def restart(self, y: FloatArray) -> None:
        """Continue from the state ``y`` at the current time instead (a projection of the
        last step's end back onto an invariant of the problem)."""
        self.y = np.asarray(y, dtype=float).copy()


def _initial_step(
    fun: Rhs,
    t0: float,
    y0: FloatArray,
    f0: FloatArray,
    direction: float,
    order: int,
    rtol: float,
    atol: FloatArray,
) -> float:
    """Hairer–Nørsett–Wanner's starting step heuristic (scale-free)."""
    scale = atol + np.abs(y0) * rtol
    d0 = float(np.sqrt(np.mean((y0 / scale) ** 2)))
    d1 = float(np.sqrt(np.mean((f0 / scale) ** 2)))
    h0 = 1e-6 if d0 < 1e-5 or d1 < 1e-5 else 0.01 * d0 / d1
    y1 = y0 + h0 * direction * f0
    f1 = fun(t0 + h0 * direction, y1[:, None])[:, 0]
    d2 = float(np.sqrt(np.mean(((f1 - f0) / scale) ** 2))) / h0
    if not math.isfinite(d2):
        return h0
    if d1 <= 1e-15 and d2 <= 1e-15:
        h1 = max(1e-6, h0 * 1e-3)
    else:
        h1 = (0.01 / max(d1, d2)) ** (1.0 / (order + 1))
    return min(100 * h0, h1)


class VernerStepper(Stepper):
    """Verner 9(8) with standard step-size control (safety 0.9, growth ≤ 5×)."""

    tableau = VERNER98

    def _start(self) -> None:
        fun, first_step = self.fun, self.first_step
        self._f0 = fun(self.t, self.y[:, None])[:, 0]
        if not np.all(np.isfinite(self._f0)):
            raise IntegrationFailure("right-hand side not finite at the start", self.t, self.y)
        if first_step is None:
            first_step = _initial_step(
                fun,
                self.t,
                self.y,
                self._f0,
                self.direction,
                self.tableau.order,
                self.rtol,
                self.atol,
            )
        self._h = min(abs(float(first_step)), self.max_step)

    @property
    def last_step_size(self) -> float:
        return self._h

    def limit(self, h_max: float) -> None:
        self._h = min(self._h, h_max)

    def step(self) -> VernerStep:
        order = self.tableau.order
        h = self._h
        max_growth = 5.0
        while True:
            min_h = 16.0 * np.finfo(float).eps * max(abs(self.t), abs(h))
            if not h >= min_h or h == 0.0:  # (t = 0 gives min_h = 0)
                raise IntegrationFailure("step size collapsed", self.t, self.y)
            hs = self.direction * h
            y_new, err = rk_step(self.fun, self.tableau, self.t, self.y[:, None], hs)
            y_new, err = y_new[:, 0], err[:, 0]
            if not (np.all(np.isfinite(y_new)) and np.all(np.isfinite(err))):
                self.n_rejected += 1
                h *= 0.25
                max_growth = 1.0
                continue
            scale = self.atol + self.rtol * np.maximum(np.abs(self.y), np.abs(y_new))
            e = float(np.sqrt(np.mean((err / scale) ** 2)))
            if e <= 1.0:
                factor = max_growth if e == 0.0 else min(max_growth, 0.9 * e ** (-1.0 / order))
                step = VernerStep(self.fun, self.tableau, self.t, self.y, hs, y_new)
                self.t += hs
                self.y = y_new
                self._h = min(h * factor, self.max_step)
                self.n_steps += 1
                return step
            self.n_rejected += 1
            h *= max(0.2, 0.9 * e ** (-1.0 / order))
            max_growth = 1.0


class ScipyStep(Step):
    """A step of scipy's DOP853 with scipy's dense output."""

    def __init__(
        self,
        dense: Callable[[ArrayLike], FloatArray],
        t0: float,
        t1: float,
        y0: FloatArray,
        y1: FloatArray,
    ):
        self.dense = dense
        self.t0, self.t1, self.y0, self.y1 = t0, t1, y0, y1

    def __call__(self, t: ArrayLike) -> FloatArray:
        return np.asarray(self.dense(t), dtype=float)

    def truncate(self, t: float) -> ScipyStep:
        if t == self.t1:
            return self
        return ScipyStep(self.dense, self.t0, t, self.y0, self(t))


class DOP853Stepper(Stepper):
    """scipy's DOP853 (Hairer's 8(5,3) pair) behind toptrack's stepper interface."""

    def _start(self) -> None:
        from scipy.integrate import DOP853

        fun = self.fun

        def scalar_fun(t: float, y: FloatArray) -> FloatArray:
            return fun(t, y[:, None])[:, 0]

        self._solver = DOP853(
            scalar_fun,
            self.t,
            self.y,
            t_bound=self.direction * np.inf,
            rtol=max(self.rtol, 100 * np.finfo(float).eps),
            atol=self.atol,
            first_step=self.first_step,
            max_step=self.max_step,
        )

    @property
    def last_step_size(self) -> float:
        h = self._solver.h_abs
        return float(h) if h is not None else 0.0

    def limit(self, h_max: float) -> None:
        self._solver.max_step = min(self.max_step, h_max)

    def restart(self, y: FloatArray) -> None:
        solver = self._solver
        self.y = np.asarray(y, dtype=float).copy()
        solver.y = self.y.copy()
        solver.f = solver.fun(solver.t, solver.y)  # (the first stage of the next step)

    def step(self) -> ScipyStep:
        solver = self._solver
        t0, y0 = float(solver.t), solver.y.copy()
        message = solver.step()
        if solver.status == "failed":
            raise IntegrationFailure(f"DOP853 failed: {message}", t0, y0)
        self.n_steps += 1
        self.t, self.y = float(solver.t), solver.y.copy()
        return ScipyStep(solver.dense_output(), t0, self.t, y0, self.y.copy())


def make_stepper(
    method: str,
    fun: Rhs,
    t0: float,
    y0: ArrayLike,
    direction: float,
    rtol: float,
    atol: ArrayLike,
    first_step: float | None = None,
    max_step: float = math.inf,
) -> Stepper:
    """Build the stepper named ``method`` (``"verner98"`` or ``"dop853"``)."""
    steppers: dict[str, type[Stepper]] = {"verner98": VernerStepper, "dop853": DOP853Stepper}
    if method not in steppers:
        raise ValueError(f"method: unknown integrator {method!r} (use 'verner98' or 'dop853')")
    return steppers[method](fun, t0, y0, direction, rtol, atol, first_step, max_step)


METHODS = ("verner98", "dop853")
