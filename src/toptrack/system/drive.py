"""DC motor drives (the seed paper's §6, eqs. 28–30): the drive voltages as the controls.

Each joint j is driven by a permanent-magnet DC motor through a gear of ratio ``N`` (motor
turns per joint turn); the armature inductance is neglected.  With ``τ = M(q) q̈ + h(q, q̇) +
g(q)`` the link's inverse dynamics (the torque the gear delivers to joint j), per joint:

    N k_t i = N² J q̈ + N² B q̇ + F sign(q̇) + τ                (motor torque, joint side)
    U       = R i + k_e N q̇                                    (armature circuit)

so the motor current ``i`` and the drive voltage ``U`` are linear in ``q̈`` and ``q̇``, and on a
path (``q̇ = q′ṡ``, ``q̈ = q′s̈ + q″ṡ²``) each becomes a row ``a s̈ + b ṡ² + d ṡ + c``: eq. (28)
``a*_ij q̈^j + b*_i = Q*_i`` with ``Q* = U``.  The back-EMF ``k_e N q′ ṡ`` and the viscous
friction ``N² B q′ ṡ`` are the ``d ṡ`` terms, kept exact by the phase-plane solver.

Symbols and units (one value per joint):

==================  ======  ===============================================================
``gear_ratio``      N       motor turns per joint turn (dimensionless, > 0)
``rotor_inertia``   J       rotor (and gear input) inertia, motor side (kg m²)
``torque_constant`` k_t     motor torque per armature current (N m/A, > 0)
``back_emf_constant`` k_e   armature voltage per motor speed (V s/rad)
``resistance``      R       armature resistance (Ω, > 0)
``viscous_friction`` B      viscous friction, motor side (N m s/rad)
``coulomb_friction`` F      Coulomb friction, joint side (N m)
==================  ======  ===============================================================

(For a prismatic joint read N as motor radians per metre and F in N.)  With
``k_e = B = F = J = 0`` a voltage bound ``|U| ≤ U_max`` is the torque bound
``|τ| ≤ U_max N k_t / R``.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..errors import SchemaError
from .base import System

__all__ = ["DRIVE_FIELDS", "DriveModel"]

FloatArray = NDArray[np.float64]

DRIVE_FIELDS: dict[str, bool] = {
    "gear_ratio": True,
    "torque_constant": True,
    "resistance": True,
    "rotor_inertia": False,
    "back_emf_constant": False,
    "viscous_friction": False,
    "coulomb_friction": False,
}
"""The fields of a drive model; ``True`` where the value must be > 0 (and is required),
``False`` where it may be 0 (the default)."""


@dataclass(frozen=True, eq=False)
class DriveModel:
    """DC drives of an ``n``-joint system (see the module docstring for symbols and units)."""

    gear_ratio: FloatArray
    torque_constant: FloatArray
    resistance: FloatArray
    rotor_inertia: FloatArray
    back_emf_constant: FloatArray
    viscous_friction: FloatArray
    coulomb_friction: FloatArray

    @classmethod
    def create(cls, n: int, field: str = "drives", **values: Any) -> DriveModel:
        """Validated drives for ``n`` joints: each of the ``DRIVE_FIELDS`` a list of ``n``
        numbers (or one number for every joint); optional ones default to 0."""
        unknown = sorted(set(values) - set(DRIVE_FIELDS))
        if unknown:
            raise SchemaError(
                f"{field}.{unknown[0]}",
                f"is not a drive parameter (known: {', '.join(DRIVE_FIELDS)})",
                values[unknown[0]],
            )
        arrays: dict[str, FloatArray] = {}
        for name, positive in DRIVE_FIELDS.items():
            raw = values.get(name)
            key = f"{field}.{name}"
            if raw is None:
                if positive:
                    raise SchemaError(key, f"is required ({n} values, one per joint)", None)
                arrays[name] = np.zeros(n)
                continue
            arrays[name] = _vector(raw, n, key, positive)
        return cls(**arrays)

    @classmethod
    def from_mapping(cls, n: int, data: Mapping[str, Any], field: str = "drives") -> DriveModel:
        if not isinstance(data, Mapping):
            raise SchemaError(field, "must be a mapping of drive parameters", data)
        return cls.create(n, field, **{str(k): v for k, v in data.items()})

    @property
    def n(self) -> int:
        return int(self.gear_ratio.size)

    def same_as(self, other: DriveModel) -> bool:
        """The same parameters (array-wise)."""
        return self is other or all(
            np.array_equal(getattr(self, f), getattr(other, f)) for f in DRIVE_FIELDS
        )

    @property
    def reflected_inertia(self) -> FloatArray:
        """``N² J`` (kg m²): the rotor inertia seen at the joint."""
        out: FloatArray = self.gear_ratio**2 * self.rotor_inertia
        return out

    def friction(self, qd: ArrayLike, sign_of: ArrayLike | None = None) -> FloatArray:
        """``N² B q̇ + F sign(q̇)`` (N m, joint side); the sign may come from ``sign_of``."""
        v = np.asarray(qd, dtype=float)
        sgn = np.sign(v if sign_of is None else np.asarray(sign_of, dtype=float))
        viscous: FloatArray = self.gear_ratio**2 * self.viscous_friction * v
        out: FloatArray = viscous + self.coulomb_friction * sgn
        return out

    def current(
        self, tau: ArrayLike, qd: ArrayLike, qdd: ArrayLike, sign_of: ArrayLike | None = None
    ) -> FloatArray:
        """Armature currents ``i = (N² J q̈ + N² B q̇ + F sign(q̇) + τ) / (N k_t)`` (A)."""
        motor = (
            self.reflected_inertia * np.asarray(qdd, dtype=float)
            + self.friction(qd, sign_of)
            + np.asarray(tau, dtype=float)
        )
        out: FloatArray = motor / (self.gear_ratio * self.torque_constant)
        return out

    def back_emf(self, qd: ArrayLike) -> FloatArray:
        """Back-EMF ``k_e N q̇`` (V)."""
        out: FloatArray = self.back_emf_constant * self.gear_ratio * np.asarray(qd, dtype=float)
        return out

    def voltage(
        self, tau: ArrayLike, qd: ArrayLike, qdd: ArrayLike, sign_of: ArrayLike | None = None
    ) -> FloatArray:
        """Drive voltages ``U = R i + k_e N q̇`` (V)."""
        out: FloatArray = self.resistance * self.current(tau, qd, qdd, sign_of) + self.back_emf(qd)
        return out

    def path_rows(
        self, system: System, q: FloatArray, dq: FloatArray, ddq: FloatArray
    ) -> tuple[tuple[FloatArray, ...], tuple[FloatArray, ...]]:
        """Rows ``(a, b, c, d)`` of the currents and of the voltages on a path (``(N, n)``
        each): ``i = a s̈ + b ṡ² + d ṡ + c`` and the same for ``U``, for ``ṡ > 0``."""
        a, b, c = system.path_coefficients(q, dq, ddq)
        k = self.gear_ratio * self.torque_constant
        nj = self.reflected_inertia
        ia = (a + nj * dq) / k
        ib = (b + nj * ddq) / k
        ic = (c + self.coulomb_friction * np.sign(dq)) / k
        id_ = self.gear_ratio**2 * self.viscous_friction * dq / k
        r = self.resistance
        ud = r * id_ + self.back_emf_constant * self.gear_ratio * dq
        return (ia, ib, ic, id_), (r * ia, r * ib, r * ic, ud)

    def forward(
        self,
        system: System,
        q: FloatArray,
        qd: FloatArray,
        voltage: FloatArray,
        sign_of: FloatArray | None = None,
    ) -> FloatArray:
        """Joint accelerations under drive voltages ``U``: ``(M + N² J) q̈ = N k_t (U − k_e N q̇)
        / R − N² B q̇ − F sign(q̇) − h(q, q̇) − g(q)`` (rad/s²)."""
        k = self.gear_ratio * self.torque_constant
        torque = k * (voltage - self.back_emf(qd)) / self.resistance - self.friction(qd, sign_of)
        bias = system.inverse_dynamics(q, qd, np.zeros_like(qd))
        m = system.mass_matrix(q) + np.diag(self.reflected_inertia)
        return np.asarray(np.linalg.solve(m, torque - bias), dtype=float)


def _vector(raw: Any, n: int, field: str, positive: bool) -> FloatArray:
    if isinstance(raw, bool):
        raise SchemaError(field, "must be a number or a list of numbers", raw)
    try:
        arr = np.asarray(raw, dtype=float)
    except (TypeError, ValueError):
        raise SchemaError(field, "must be a number or a list of numbers", raw) from None
    if arr.ndim == 0:
        arr = np.full(n, float(arr))
    if arr.ndim != 1 or arr.size != n:
        raise SchemaError(field, f"needs {n} values (one per joint)", raw)
    for j, value in enumerate(arr):
        ok = value > 0 if positive else value >= 0  # also rejects NaN
        if not ok or not np.isfinite(value):
            raise SchemaError(
                f"{field}[{j}]",
                "must be a finite number > 0" if positive else "must be ≥ 0",
                float(value),
            )
    return np.asarray(arr, dtype=float)
