"""The mechanical system interface: M(q) q̈ + h(q, q̇) + g(q) = Q.

Symbols and units (SI; angles in radians):

* ``q`` generalized coordinates (n), ``v = q̇``, ``a = q̈``;
* ``M(q)`` the mass matrix — the covariant metric ``a_ij`` of the seed paper;
* ``h(q, v) = Γ_{i,jk}(q) v^j v^k`` the velocity-product (Coriolis and centrifugal) term,
  quadratic in ``v`` (``Γ_{i,jk}`` are the Christoffel symbols of the first kind);
* ``g(q) = ∂Π/∂q`` the gradient of the potential energy;
* ``Q`` the generalized forces (N or N m).

Every method is vectorized over leading axes: ``q`` of shape ``(..., n)``.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..errors import DynamicsError

__all__ = ["System"]

FloatArray = NDArray[np.float64]


class System(ABC):
    """A holonomic, scleronomic mechanical system with ``n`` generalized coordinates."""

    def __init__(self, coordinates: Sequence[str]):
        self.coordinates: tuple[str, ...] = tuple(coordinates)

    @property
    def n(self) -> int:
        """Number of generalized coordinates."""
        return len(self.coordinates)

    @property
    def position_limits(self) -> tuple[FloatArray, FloatArray] | None:
        """Joint position limits ``(lower, upper)`` (rad or m; ±inf where none), or ``None``."""
        return None

    @abstractmethod
    def mass_matrix(self, q: ArrayLike) -> FloatArray:
        """``M(q)``, shape ``(..., n, n)`` (kg, kg m, kg m² by coordinate units)."""

    @abstractmethod
    def velocity_term(self, q: ArrayLike, v: ArrayLike) -> FloatArray:
        """``h(q, v) = Γ_{i,jk} v^j v^k``, shape ``(..., n)`` (N or N m)."""

    @abstractmethod
    def gravity(self, q: ArrayLike) -> FloatArray:
        """``g(q) = ∂Π/∂q``, shape ``(..., n)`` (N or N m)."""

    def inverse_dynamics(self, q: ArrayLike, v: ArrayLike, a: ArrayLike) -> FloatArray:
        """Generalized forces ``Q = M(q) a + h(q, v) + g(q)``."""
        qq = np.asarray(q, dtype=float)
        m = self.mass_matrix(qq)
        return np.asarray(
            np.einsum("...ij,...j->...i", m, np.asarray(a, dtype=float))
            + self.velocity_term(qq, v)
            + self.gravity(qq),
            dtype=float,
        )

    def forward_dynamics(self, q: ArrayLike, v: ArrayLike, force: ArrayLike) -> FloatArray:
        """Accelerations ``q̈ = M(q)⁻¹ (Q − h(q, v) − g(q))`` — eq. (11) of the seed paper."""
        qq = np.asarray(q, dtype=float)
        rhs = np.asarray(force, dtype=float) - self.velocity_term(qq, v) - self.gravity(qq)
        m = self.mass_matrix(qq)
        return np.asarray(np.linalg.solve(m, rhs[..., None])[..., 0], dtype=float)

    def path_coefficients(
        self, q: ArrayLike, dq: ArrayLike, ddq: ArrayLike
    ) -> tuple[FloatArray, FloatArray, FloatArray]:
        """Project the dynamics on a path: ``Q = a s̈ + b ṡ² + c``.

        With ``q̇ = q′ṡ`` and ``q̈ = q′s̈ + q″ṡ²``: ``a = M q′``, ``b = M q″ + h(q, q′)``,
        ``c = g(q)``; each of shape ``(..., n)``.
        """
        qq = np.asarray(q, dtype=float)
        dqq = np.asarray(dq, dtype=float)
        m = self.mass_matrix(qq)
        a = np.einsum("...ij,...j->...i", m, dqq)
        b = np.einsum("...ij,...j->...i", m, np.asarray(ddq, dtype=float))
        b = b + self.velocity_term(qq, dqq)
        return a, b, self.gravity(qq)

    _metric_field = "system.mass_matrix"
    """The field a bad mass matrix is reported against (the input it comes from)."""

    def check_metric(self, q: ArrayLike, field: str | None = None) -> None:
        """Raise :class:`DynamicsError` unless ``M(q)`` is symmetric positive definite at ``q``.

        ``q`` may hold many configurations (``(N, n)``); the first bad one is reported, against
        ``field`` (default: the input the system's mass matrix comes from).
        """
        qq = np.atleast_2d(np.asarray(q, dtype=float))
        self.metric_spectrum(qq, self.mass_matrix(qq), field)

    def metric_spectrum(self, q: ArrayLike, m: ArrayLike, field: str | None = None) -> FloatArray:
        """The eigenvalues (ascending, ``(N, n)``) of the mass matrices ``m = M(q)``
        (``(N, n, n)``, at the configurations ``q``, ``(N, n)``), after the checks of
        :meth:`check_metric`: :class:`DynamicsError` unless each is finite, symmetric and
        positive definite (``λ_min > SINGULAR_METRIC λ_max``).  The check along a path uses
        this (with the matrices it already has), so a subclass changes the check here, not
        in :meth:`check_metric`."""
        field = field or self._metric_field
        qq = np.atleast_2d(np.asarray(q, dtype=float))
        m = np.asarray(m, dtype=float)
        if m.shape != (qq.shape[0], self.n, self.n):
            raise DynamicsError(
                field, f"must give {self.n}×{self.n} matrices", f"an array of shape {m.shape}"
            )
        if not np.all(np.isfinite(m)):
            k = int(np.nonzero(~np.all(np.isfinite(m), axis=(1, 2)))[0][0])
            raise DynamicsError(field, f"is not finite at q = {_fmt(qq[k])}", m[k].tolist())
        asym = np.abs(m - np.swapaxes(m, -1, -2))
        size = np.abs(m).max(axis=(1, 2))
        bad = np.nonzero(asym.max(axis=(1, 2)) > 1e-10 * np.maximum(size, 1e-300))[0]
        if bad.size:
            k = int(bad[0])
            raise DynamicsError(field, f"is not symmetric at q = {_fmt(qq[k])}", m[k].tolist())
        eig = np.linalg.eigvalsh(m)
        bad = np.nonzero(eig[:, 0] <= SINGULAR_METRIC * np.maximum(eig[:, -1], 1e-300))[0]
        if bad.size:
            k = int(bad[0])
            raise DynamicsError(
                field,
                f"is singular or not positive definite at q = {_fmt(qq[k])} "
                f"(eigenvalues {_fmt(eig[k])})",
                m[k].tolist(),
            )
        return np.asarray(eig, dtype=float)


SINGULAR_METRIC = 1e-12
"""A mass matrix with ``λ_min ≤ SINGULAR_METRIC · λ_max`` counts as singular."""


def _fmt(x: ArrayLike) -> str:
    return "[" + ", ".join(f"{float(v):.6g}" for v in np.ravel(np.asarray(x))) + "]"
