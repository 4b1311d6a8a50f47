"""A mechanical system from plain numeric callables.

Either give ``mass_matrix`` (with optional ``velocity_term`` and ``gravity``), or a single
``inverse_dynamics(q, v, a) -> Q`` from which the others are derived:
``g = ID(q, 0, 0)``, ``M e_i = ID(q, 0, e_i) − g``, ``h(q, v) = ID(q, v, 0) − g``.
Callables take one configuration (1-D arrays) unless ``vectorized=True``.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from ..errors import DynamicsError
from .base import FloatArray, System

__all__ = ["CallableSystem"]

Fn = Callable[..., Any]


class CallableSystem(System):
    """System defined by numeric functions (see the module docstring)."""

    def __init__(
        self,
        coordinates: Sequence[str] | int,
        *,
        mass_matrix: Fn | None = None,
        velocity_term: Fn | None = None,
        gravity: Fn | None = None,
        inverse_dynamics: Fn | None = None,
        vectorized: bool = False,
    ):
        names = (
            [f"q{i + 1}" for i in range(coordinates)]
            if isinstance(coordinates, int)
            else list(coordinates)
        )
        if not names:
            raise DynamicsError("coordinates", "must name at least one coordinate", coordinates)
        super().__init__(names)
        if inverse_dynamics is None and mass_matrix is None:
            raise DynamicsError("mass_matrix", "give mass_matrix or inverse_dynamics", None)
        if inverse_dynamics is not None and mass_matrix is not None:
            raise DynamicsError(
                "inverse_dynamics", "give either inverse_dynamics or mass_matrix, not both", None
            )
        for label, fn in (
            ("mass_matrix", mass_matrix),
            ("velocity_term", velocity_term),
            ("gravity", gravity),
            ("inverse_dynamics", inverse_dynamics),
        ):
            if fn is not None and not callable(fn):
                raise DynamicsError(label, "must be callable", fn)
        self._m, self._h, self._g, self._id = mass_matrix, velocity_term, gravity, inverse_dynamics
        self.vectorized = vectorized

    def _map(self, fn: Fn, out_shape: tuple[int, ...], *args: ArrayLike) -> FloatArray:
        arrays = [np.asarray(a, dtype=float) for a in args]
        lead = np.broadcast_shapes(*(a.shape[:-1] for a in arrays))
        if self.vectorized:
            return np.broadcast_to(np.asarray(fn(*arrays), dtype=float), lead + out_shape).copy()
        flat = [np.broadcast_to(a, (*lead, a.shape[-1])).reshape(-1, a.shape[-1]) for a in arrays]
        out = np.empty((flat[0].shape[0], *out_shape))
        for k in range(out.shape[0]):
            out[k] = np.asarray(fn(*(f[k] for f in flat)), dtype=float).reshape(out_shape)
        return out.reshape(lead + out_shape)

    def gravity(self, q: ArrayLike) -> FloatArray:
        n = self.n
        if self._id is not None:
            zero = np.zeros(n)
            return self._map(lambda x: self._id(x, zero, zero), (n,), q)  # type: ignore[misc]
        if self._g is None:
            qq = np.asarray(q, dtype=float)
            return np.zeros(qq.shape)
        return self._map(self._g, (n,), q)

    def mass_matrix(self, q: ArrayLike) -> FloatArray:
        n = self.n
        if self._id is not None:
            fid = self._id
            eye, zero = np.eye(n), np.zeros(n)

            def columns(x: FloatArray) -> FloatArray:
                g = np.asarray(fid(x, zero, zero), dtype=float)
                return np.column_stack(
                    [np.asarray(fid(x, zero, eye[i]), dtype=float) - g for i in range(n)]
                )

            return self._map(columns, (n, n), q)
        assert self._m is not None
        return self._map(self._m, (n, n), q)

    def velocity_term(self, q: ArrayLike, v: ArrayLike) -> FloatArray:
        n = self.n
        if self._id is not None:
            fid = self._id
            zero = np.zeros(n)
            return self._map(
                lambda x, w: (
                    np.asarray(fid(x, w, zero), dtype=float)
                    - np.asarray(fid(x, zero, zero), dtype=float)
                ),
                (n,),
                q,
                v,
            )
        if self._h is None:
            return np.zeros(np.broadcast_shapes(np.shape(q), np.shape(v)))
        return self._map(self._h, (n,), q, v)
