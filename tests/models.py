"""Small analytic test models (not references: inputs for the cross-checks)."""

from __future__ import annotations

from typing import Any

import numpy as np

from toptrack.system.callables import CallableSystem

ROBOTS = {
    "ur5": (np.array([0.0, -1.2, 1.5, -1.9, -1.57, 0.0]), np.array([8, 8, 8, 12, 12, 12.0])),
    "panda": (
        np.array([0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785]),
        np.array([15, 7.5, 10, 12.5, 15, 20, 20.0]),
    ),
}
"""Shipped robots for the seeded random splines: (home configuration, joint acceleration
limits [rad/s²]) by name."""


def robot_waypoints(system: Any, home: np.ndarray, seed: int) -> np.ndarray:
    """Five waypoints from ``home``: a seeded random walk of ±0.4 rad a joint per waypoint,
    kept 0.2 rad inside the system's position limits."""
    rng = np.random.default_rng(seed)
    lo, hi = system.position_limits
    wp = home + np.vstack(
        [np.zeros(len(home)), np.cumsum(rng.uniform(-0.4, 0.4, (4, len(home))), 0)]
    )
    return np.clip(wp, lo + 0.2, hi - 0.2)


def robot_spline(robot: str, seed: int) -> tuple[Any, Any, list[Any]]:
    """A shipped robot (:data:`ROBOTS`) on the cubic spline through its seeded
    :func:`robot_waypoints`, with its URDF torque and velocity limits and the joint
    acceleration limits of :data:`ROBOTS`: ``(system, path, limits)`` for ``Problem``."""
    from toptrack.limits import AccelerationLimit, ForceLimit, VelocityLimit
    from toptrack.path.explicit import SplinePath
    from toptrack.system.urdf import UrdfSystem

    system = UrdfSystem.from_robot(robot)
    home, acc = ROBOTS[robot]
    path = SplinePath(robot_waypoints(system, home, seed), coordinates=system.coordinates)
    limits = [
        ForceLimit(system.effort_limits),
        VelocityLimit(system.velocity_limits),
        AccelerationLimit(acc),
    ]
    return system, path, limits


def random_arm(n: int, seed: int) -> tuple[CallableSystem, dict[str, np.ndarray]]:
    """A random n-DOF system with a configuration-dependent mass matrix and gravity.

    ``M(q) = M0 + Σ_k sin(q_k) S_k`` (``M0`` diagonally dominant, ``S_k`` small symmetric, so
    ``M`` stays positive definite), ``Π(q) = G Σ_i w_i sin(q_i)``.  The velocity terms are the
    Christoffel contraction of the closed-form ``∂M/∂q_k = cos(q_k) S_k``:
    ``h_i = Σ_k cos(q_k) v_k (S_k v)_i − ½ cos(q_i) vᵀ S_i v``.
    """
    rng = np.random.default_rng(seed)
    base = rng.normal(size=(n, n)) * 0.3
    m0 = base @ base.T + np.diag(rng.uniform(1.0, 3.0, n))
    s = rng.normal(size=(n, n, n)) * 0.15
    s = 0.5 * (s + np.swapaxes(s, 1, 2))
    w = rng.uniform(-1.0, 1.0, n) * 5.0

    def mass(q: np.ndarray) -> np.ndarray:
        return m0 + np.einsum("...k,kij->...ij", np.sin(q), s)

    def velocity(q: np.ndarray, v: np.ndarray) -> np.ndarray:
        cv = np.cos(q) * v
        term1 = np.einsum("...k,kij,...j->...i", cv, s, v)
        term2 = 0.5 * np.cos(q) * np.einsum("...j,ijk,...k->...i", v, s, v)
        return np.asarray(term1 - term2)

    def gravity(q: np.ndarray) -> np.ndarray:
        return np.asarray(w * np.cos(q))

    system = CallableSystem(
        n, mass_matrix=mass, velocity_term=velocity, gravity=gravity, vectorized=True
    )
    limits = {
        "torque": rng.uniform(8.0, 20.0, n) + np.abs(w),
        "velocity": rng.uniform(0.8, 2.0, n),
        "acceleration": rng.uniform(1.0, 4.0, n),
    }
    return system, limits


def random_waypoints(n: int, seed: int, count: int = 5) -> np.ndarray:
    rng = np.random.default_rng(1000 + seed)
    return np.cumsum(rng.uniform(-1.0, 1.0, size=(count, n)), axis=0)
