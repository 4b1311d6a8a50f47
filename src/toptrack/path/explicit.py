"""Paths given explicitly: a callable with derivatives, and a joint-space cubic spline.

Both parametrize the path by ``s`` on ``[s_start, s_end]`` (units of ``s`` are the caller's;
for splines through waypoints the knots are uniform on ``[0, 1]`` unless given).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from ..errors import PathError
from .base import FloatArray, Path

__all__ = ["CallablePath", "LinearPath", "SplinePath"]


def _names(coordinates: Sequence[str] | int) -> tuple[str, ...]:
    if isinstance(coordinates, int):
        return tuple(f"q{i + 1}" for i in range(coordinates))
    return tuple(coordinates)


class CallablePath(Path):
    """``q(s)``, ``q′(s)``, ``q″(s)`` given as functions of an array of ``s`` (``(N,)`` →
    ``(N, n)``).

    ``breakpoints`` lists interior parameters where ``q″`` may jump; the solver never lets an
    integration step straddle one.
    """

    def __init__(
        self,
        q: Callable[[FloatArray], Any],
        dq: Callable[[FloatArray], Any],
        ddq: Callable[[FloatArray], Any],
        s_start: float,
        s_end: float,
        coordinates: Sequence[str] | int,
        *,
        breakpoints: Sequence[float] = (),
    ):
        if not (np.isfinite(s_start) and np.isfinite(s_end) and s_end > s_start):
            raise PathError("s_end", "must be finite and greater than s_start", (s_start, s_end))
        self.coordinates = _names(coordinates)
        self._fns = (q, dq, ddq)
        self.s_start, self.s_end = float(s_start), float(s_end)
        bp = np.asarray(sorted(float(b) for b in breakpoints), dtype=float)
        if np.any((bp <= self.s_start) | (bp >= self.s_end)):
            raise PathError("breakpoints", "must lie strictly inside (s_start, s_end)", bp.tolist())
        self._breakpoints = bp
        q0 = self.evaluate(np.array([self.s_start]))[0]
        if q0.shape != (1, self.n):
            raise PathError("q", f"must return an array of shape (N, {self.n})", q0.shape)
        delta = 1e-9 * (self.s_end - self.s_start)
        for i, b in enumerate(bp):
            left, right = self.evaluate(np.array([b - delta, b + delta]))[1]
            if np.linalg.norm(right - left) > 1e-6 * max(
                np.linalg.norm(left), np.linalg.norm(right)
            ):
                raise PathError(
                    f"breakpoints[{i}]",
                    f"is a corner of the path: q′ jumps from {np.round(left, 6).tolist()} to "
                    f"{np.round(right, 6).tolist()}, so the motion would have to stop there; "
                    "toptrack does not stop at corners yet — split the path at the corner",
                    float(b),
                    progress=float(b),
                )

    def evaluate(self, s: ArrayLike) -> tuple[FloatArray, FloatArray, FloatArray]:
        ss = np.atleast_1d(np.asarray(s, dtype=float))
        out = []
        for fn in self._fns:
            value = np.asarray(fn(ss), dtype=float).reshape(len(ss), -1)
            out.append(value)
        return out[0], out[1], out[2]

    @property
    def breakpoints(self) -> FloatArray:
        return self._breakpoints.copy()


INTERPOLATIONS = ("cubic", "pchip", "linear")


def _waypoints(
    waypoints: ArrayLike, knots: ArrayLike | None, coordinates: Sequence[str] | None, field: str
) -> tuple[FloatArray, FloatArray, tuple[str, ...]]:
    """Validated ``(K, n)`` waypoints, ``K`` knots and coordinate names."""
    try:
        wp = np.asarray(waypoints, dtype=float)
    except (TypeError, ValueError):
        raise PathError(
            field, "must be a list of configurations (lists of numbers)", waypoints
        ) from None
    if wp.ndim != 2 or wp.shape[0] < 2:
        raise PathError(field, "needs at least 2 configurations of equal length", waypoints)
    if not np.all(np.isfinite(wp)):
        raise PathError(field, "must be finite", waypoints)
    n = wp.shape[1]
    names = _names(n) if coordinates is None else tuple(coordinates)
    if len(names) != n:
        raise PathError(
            field,
            f"configurations have {n} values but there are {len(names)} coordinates",
            waypoints,
        )
    if knots is None:
        kn = np.linspace(0.0, 1.0, wp.shape[0])
    else:
        kfield = field.rsplit(".", 1)[0] + ".knots" if "." in field else "knots"
        try:
            kn = np.asarray(knots, dtype=float)
        except (TypeError, ValueError):
            raise PathError(kfield, "must be a list of numbers", knots) from None
        if kn.shape != (wp.shape[0],):
            raise PathError(kfield, f"needs one value per waypoint ({wp.shape[0]})", knots)
        if not (np.all(np.isfinite(kn)) and np.all(np.diff(kn) > 0)):
            raise PathError(kfield, "must be finite and strictly increasing", knots)
    if np.all(wp == wp[0]):
        raise PathError(field, "all waypoints are equal: there is no motion", waypoints)
    return wp, kn, names


class LinearPath(Path):
    """Straight segments between joint-space waypoints; the motion stops at every interior
    waypoint (a corner, where ``q′`` jumps: passing it at speed would need an infinite
    acceleration), so each segment is a rest-to-rest motion solved exactly on its own.

    Parameters as for :class:`SplinePath`; consecutive waypoints must differ.
    """

    def __init__(
        self,
        waypoints: ArrayLike,
        knots: ArrayLike | None = None,
        coordinates: Sequence[str] | None = None,
        *,
        field: str = "waypoints",
    ):
        wp, kn, names = _waypoints(waypoints, knots, coordinates, field)
        same = np.nonzero(np.all(np.diff(wp, axis=0) == 0, axis=1))[0]
        if same.size:
            k = int(same[0])
            raise PathError(
                f"{field}[{k + 1}]",
                f"repeats waypoint {k}: a straight segment needs two different configurations",
                wp[k + 1].tolist(),
            )
        self.coordinates = names
        self.waypoints = wp
        self.knots = kn
        self.s_start, self.s_end = float(kn[0]), float(kn[-1])
        self._slopes = np.diff(wp, axis=0) / np.diff(kn)[:, None]

    def evaluate(self, s: ArrayLike) -> tuple[FloatArray, FloatArray, FloatArray]:
        ss = np.atleast_1d(np.asarray(s, dtype=float))
        k = np.clip(np.searchsorted(self.knots, ss, side="right") - 1, 0, len(self.knots) - 2)
        slope = self._slopes[k]
        q = self.waypoints[k] + (ss - self.knots[k])[:, None] * slope
        return q, slope.copy(), np.zeros_like(q)

    @property
    def stops(self) -> FloatArray:
        return self.knots[1:-1].copy()

    def pieces(self) -> list[Path]:
        out: list[Path] = []
        for k in range(len(self.knots) - 1):
            w0, slope, s0 = self.waypoints[k], self._slopes[k], float(self.knots[k])

            def q(
                s: FloatArray, w0: FloatArray = w0, slope: FloatArray = slope, s0: float = s0
            ) -> FloatArray:
                return w0 + (s - s0)[:, None] * slope

            def dq(s: FloatArray, slope: FloatArray = slope) -> FloatArray:
                return np.broadcast_to(slope, (len(s), len(slope))).copy()

            def ddq(s: FloatArray, n: int = self.n) -> FloatArray:
                return np.zeros((len(s), n))

            piece = CallablePath(q, dq, ddq, s0, float(self.knots[k + 1]), self.coordinates)
            out.append(piece)
        return out


class SplinePath(Path):
    """A spline through joint-space waypoints.

    Parameters
    ----------
    waypoints:
        ``(K, n)`` configurations, K ≥ 2.
    knots:
        ``K`` strictly increasing parameters; default uniform on ``[0, 1]``.
    interpolation:
        ``"cubic"`` (default): scipy ``CubicSpline`` with not-a-knot ends (C², ``q‴`` jumps at
        the knots); ``"pchip"``: scipy ``PchipInterpolator``, shape preserving — monotone
        between waypoints, never overshoots — but only C¹ (``q″`` jumps at the knots, which
        the solver treats as breakpoints).
    """

    def __init__(
        self,
        waypoints: ArrayLike,
        knots: ArrayLike | None = None,
        coordinates: Sequence[str] | None = None,
        *,
        interpolation: str = "cubic",
        field: str = "waypoints",
    ):
        from scipy.interpolate import CubicSpline, PchipInterpolator

        if interpolation not in ("cubic", "pchip"):
            ifield = field.rsplit(".", 1)[0] + ".interpolation" if "." in field else "interpolation"
            raise PathError(ifield, "must be cubic or pchip (linear: LinearPath)", interpolation)
        self.interpolation = interpolation

        wp, kn, names = _waypoints(waypoints, knots, coordinates, field)
        self.coordinates = names
        self.waypoints = wp
        self.knots = kn
        self.s_start, self.s_end = float(kn[0]), float(kn[-1])
        if interpolation == "pchip":
            self._spline: Any = PchipInterpolator(kn, wp)
        else:
            bc = "not-a-knot" if wp.shape[0] > 2 else "natural"
            self._spline = CubicSpline(kn, wp, bc_type=bc)
        self._d1 = self._spline.derivative(1)
        self._d2 = self._spline.derivative(2)

    def evaluate(self, s: ArrayLike) -> tuple[FloatArray, FloatArray, FloatArray]:
        ss = np.atleast_1d(np.asarray(s, dtype=float))
        return (
            np.asarray(self._spline(ss), dtype=float),
            np.asarray(self._d1(ss), dtype=float),
            np.asarray(self._d2(ss), dtype=float),
        )

    @property
    def breakpoints(self) -> FloatArray:
        """Interior knots: ``q‴`` (cubic) or ``q″`` (pchip) jumps there."""
        return self.knots[1:-1].copy()
