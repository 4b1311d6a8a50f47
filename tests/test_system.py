"""Mechanical systems: derived Christoffel symbols, velocity terms, numeric callables.

Expected values: finite differences of the metric (an independent numerical derivative) and the
textbook velocity terms of the planar two-link arm, h1 = −ml² sin q2 (2 q̇1 q̇2 + q̇2²),
h2 = ml² sin q2 q̇1² (e.g. Spong, Hutchinson & Vidyasagar, *Robot Modeling and Control*, §7.4,
with the seed paper's eq. 25 inertias).
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

from toptrack.errors import DynamicsError
from toptrack.system.callables import CallableSystem
from toptrack.system.tensor import TensorSystem


def christoffel_by_finite_differences(system: TensorSystem, q: np.ndarray) -> np.ndarray:
    """Γ^i_jk = ½ a^is (∂_j a_ks + ∂_k a_sj − ∂_s a_jk) with central differences of M."""
    n = system.n
    h = 1e-6
    dm = np.empty((n, n, n))  # dm[s] = ∂M/∂q_s
    for s in range(n):
        e = np.zeros(n)
        e[s] = h
        dm[s] = (system.mass_matrix(q + e) - system.mass_matrix(q - e)) / (2 * h)
    inv = np.linalg.inv(system.mass_matrix(q))
    first = np.empty((n, n, n))  # [s, j, k]
    for s in range(n):
        for j in range(n):
            for k in range(n):
                first[s, j, k] = 0.5 * (dm[j][k, s] + dm[k][s, j] - dm[s][j, k])
    return np.einsum("is,sjk->ijk", inv, first)


def test_christoffel_second_kind_matches_finite_differences(arm: TensorSystem) -> None:
    rng = np.random.default_rng(1)
    for q in rng.uniform(-3, 3, size=(5, 2)):
        np.testing.assert_allclose(
            arm.christoffel(q), christoffel_by_finite_differences(arm, q), atol=1e-8
        )


def test_christoffel_three_dof_with_potential() -> None:
    # a less symmetric metric (all entries depend on q), checked the same way
    system = TensorSystem(
        ["a", "b", "c"],
        [
            ["2 + cos(b)*sin(c)", "0.3*cos(a)", "0.1*b"],
            ["0.3*cos(a)", "1.5 + sin(c)**2", "0.2*cos(b + c)"],
            ["0.1*b", "0.2*cos(b + c)", "1 + 0.5*cos(a)**2"],
        ],
        potential="g*(cos(a) + 2*sin(b)*c)",
        parameters={"g": 9.81},
    )
    rng = np.random.default_rng(2)
    for q in rng.uniform(-1, 1, size=(4, 3)):
        np.testing.assert_allclose(
            system.christoffel(q), christoffel_by_finite_differences(system, q), atol=1e-8
        )
        a, b, c = q
        np.testing.assert_allclose(
            system.gravity(q),
            9.81 * np.array([-np.sin(a), 2 * np.cos(b) * c, 2 * np.sin(b)]),
            rtol=1e-14,
        )


def test_velocity_term_matches_textbook_two_link(arm: TensorSystem) -> None:
    rng = np.random.default_rng(3)
    q = rng.uniform(-3, 3, size=(10, 2))
    v = rng.uniform(-2, 2, size=(10, 2))
    s2 = np.sin(q[:, 1])
    expected = np.column_stack([-s2 * (2 * v[:, 0] * v[:, 1] + v[:, 1] ** 2), s2 * v[:, 0] ** 2])
    np.testing.assert_allclose(arm.velocity_term(q, v), expected, rtol=1e-13, atol=1e-15)


def test_contravariant_form_equals_covariant_form(arm: TensorSystem) -> None:
    # eq. (1): q̈^i = −Γ^i_jk q̇^j q̇^k + a^ij (Q_j − ∂Π/∂q^j)
    q, v, force = np.array([0.3, 1.1]), np.array([0.7, -0.4]), np.array([1.2, -0.5])
    gamma = arm.christoffel(q)
    inv = np.linalg.inv(arm.mass_matrix(q))
    expected = -np.einsum("ijk,j,k->i", gamma, v, v) + inv @ force
    np.testing.assert_allclose(arm.forward_dynamics(q, v, force), expected, rtol=1e-13)


def test_callable_system_from_inverse_dynamics_reproduces_tensor_system(arm: TensorSystem) -> None:
    def inverse_dynamics(q: np.ndarray, v: np.ndarray, a: np.ndarray) -> np.ndarray:
        c2, s2 = np.cos(q[1]), np.sin(q[1])
        m = np.array([[3 + 2 * c2, 1 + c2], [1 + c2, 1.0]])
        h = np.array([-s2 * (2 * v[0] * v[1] + v[1] ** 2), s2 * v[0] ** 2])
        return m @ a + h

    numeric = CallableSystem(["q1", "q2"], inverse_dynamics=inverse_dynamics)
    q = np.array([[0.2, 1.3], [1.0, -0.4]])
    v = np.array([[0.5, 0.1], [-1.0, 2.0]])
    np.testing.assert_allclose(numeric.mass_matrix(q), arm.mass_matrix(q), rtol=1e-14)
    np.testing.assert_allclose(
        numeric.velocity_term(q, v), arm.velocity_term(q, v), rtol=1e-13, atol=1e-15
    )
    np.testing.assert_allclose(numeric.gravity(q), 0.0)


def test_path_coefficients_reproduce_inverse_dynamics(arm: TensorSystem) -> None:
    q, dq, ddq = np.array([0.4, 1.0]), np.array([1.0, -0.6]), np.array([0.2, 0.9])
    sd, sdd = 0.8, -1.7
    a, b, c = arm.path_coefficients(q, dq, ddq)
    direct = arm.inverse_dynamics(q, dq * sd, dq * sdd + ddq * sd**2)
    np.testing.assert_allclose(a * sdd + b * sd**2 + c, direct, rtol=1e-14)


def test_singular_metric_is_reported_with_configuration() -> None:
    system = TensorSystem(["x", "y"], [["1", "1"], ["1", "1"]])
    with pytest.raises(DynamicsError, match=r"system.mass_matrix: is singular .* q = \[0\.1"):
        system.check_metric(np.array([0.1, 0.2]))


def test_non_symmetric_metric_is_rejected() -> None:
    with pytest.raises(DynamicsError, match=r"mass_matrix\[0\]\[1\]"):
        TensorSystem(["x", "y"], [["1", "cos(x)"], ["0", "1"]])


def test_mass_matrix_shape_is_checked() -> None:
    with pytest.raises(DynamicsError, match="mass_matrix: must be a 2×2 matrix"):
        TensorSystem(["x", "y"], [["1", "0"]])


def test_symbolic_second_kind_christoffel_and_inverse_metric(arm: TensorSystem) -> None:
    import sympy as sp

    q1, q2 = arm.symbols
    gamma = sp.lambdify((q1, q2), arm.christoffel_second_kind, "numpy")
    inverse = sp.lambdify((q1, q2), arm.inverse_metric, "numpy")
    for q in np.random.default_rng(4).uniform(-3, 3, size=(4, 2)):
        np.testing.assert_allclose(
            np.array(gamma(*q), dtype=float), christoffel_by_finite_differences(arm, q), atol=1e-8
        )
        np.testing.assert_allclose(
            np.array(inverse(*q), dtype=float) @ arm.mass_matrix(q), np.eye(2), atol=1e-13
        )


@pytest.mark.parametrize("variant", ["inverse_dynamics", "matrices"])
def test_solving_with_numeric_callables_gives_the_reference_time(variant: str) -> None:
    import toptrack
    from conftest import DEG, LINE, TIP_X
    from reference.two_link_line import phase_plane_min_time
    from toptrack.limits import ForceLimit
    from toptrack.path.implicit import EndPoint, ImplicitPath, SymbolicEquations

    def mass(q: np.ndarray) -> np.ndarray:
        c2 = np.cos(q[1])
        return np.array([[3 + 2 * c2, 1 + c2], [1 + c2, 1.0]])

    def velocity(q: np.ndarray, v: np.ndarray) -> np.ndarray:
        s2 = np.sin(q[1])
        return np.array([-s2 * (2 * v[0] * v[1] + v[1] ** 2), s2 * v[0] ** 2])

    if variant == "matrices":
        system = CallableSystem(["q1", "q2"], mass_matrix=mass, velocity_term=velocity)
    else:
        system = CallableSystem(
            ["q1", "q2"], inverse_dynamics=lambda q, v, a: mass(q) @ a + velocity(q, v)
        )
    eq = SymbolicEquations(["q1", "q2"], [LINE], TIP_X, {"l": 1.0})
    path = ImplicitPath(
        eq,
        EndPoint(progress=0.75, guess=[15 * DEG, 85 * DEG]),
        EndPoint(progress=0.5, guess=[35 * DEG, 75 * DEG]),
    )
    sol = toptrack.solve(toptrack.Problem(system, path, [ForceLimit([3.0, 0.65])]), simulate=False)
    assert sol.duration == pytest.approx(phase_plane_min_time(3.0, 0.65)[0], rel=1e-9)
    assert sol.checks.relative_violations["force"] < 1e-12


def _line_problem(mass_matrix: list[list[str]]) -> tuple[TensorSystem, Any]:
    """A straight joint-space path q = (s, 0.3 s), s ∈ [0, 1], for a metric given by
    expressions (no potential); returns the system and the path."""
    from toptrack.path.explicit import CallablePath

    system = TensorSystem(["x", "y"], mass_matrix)
    path = CallablePath(
        lambda s: np.column_stack([s, 0.3 * s]),
        lambda s: np.tile([1.0, 0.3], (len(s), 1)),
        lambda s: np.zeros((len(s), 2)),
        0.0,
        1.0,
        system.coordinates,
    )
    return system, path


def test_a_singular_metric_between_samples_is_found() -> None:
    """M = diag((x − c)², 1) is singular only at x = c, half-way between two of the 257
    samples (k/256), where every sample sees λ_min ≥ (0.5/256)² ≈ 3.8e-6, far above the
    singular threshold: only the refinement between samples can find it, at q = (c, 0.3 c)."""
    from toptrack import Problem
    from toptrack.limits import ForceLimit, Limit

    c = 100.5 / 256
    system, path = _line_problem([[f"(x - {c!r})**2", "0"], ["0", "1"]])
    lam = np.linalg.eigvalsh(system.mass_matrix(path.evaluate(np.linspace(0, 1, 257))[0]))
    assert lam[:, 0].min() > 3e-6  # no sample sees it
    limits: list[Limit] = [ForceLimit([1.0, 1.0])]
    with pytest.raises(DynamicsError, match=r"is singular .* q = \[0\.39257") as info:
        Problem(system, path, limits)
    assert info.value.field == "system.mass_matrix"


def test_a_well_conditioned_metric_is_not_refined() -> None:
    """M = [[2 + cos 6x, 0.1], [0.1, 1]] on the line has an interior local minimum of
    λ_min/λ_max (at x = π/6), which the check refines unless the bound between samples
    rules a singular point out: here λ_min ≥ 0.99 while the bound on its dip between samples
    (twice h² max‖M″‖ / 8 with ‖M″‖ ≤ 36, h = 1/256) is ~1.4e-4 — so the mass matrix is
    evaluated at the 257 samples and nowhere else (a refinement evaluates it at ~20 single
    points)."""
    from toptrack import Problem
    from toptrack.limits import ForceLimit, Limit

    system, path = _line_problem([["2 + cos(6*x)", "0.1"], ["0.1", "1"]])
    lam = np.linalg.eigvalsh(system.mass_matrix(path.evaluate(np.linspace(0, 1, 257))[0]))
    ratio = lam[:, 0] / lam[:, -1]
    assert np.any((ratio[1:-1] <= ratio[:-2]) & (ratio[1:-1] <= ratio[2:]))  # one to refine
    calls: list[int] = []
    plain = system.mass_matrix

    def counted(q: Any) -> Any:
        calls.append(int(np.prod(np.shape(q)[:-1])))
        return plain(q)

    system.mass_matrix = counted  # type: ignore[method-assign]
    limits: list[Limit] = [ForceLimit([1.0, 1.0])]
    Problem(system, path, limits)
    assert calls == [257]


def test_a_singular_metric_in_the_first_interval_is_found() -> None:
    """M = diag((x − c)², 1) with c = 0.3 h (h = 1/256, the sampling): the sampled ratio
    λ_min/λ_max rises from the path's start, so no sampled local minimum brackets c; the
    first interval, which the bound between samples does not clear, is refined."""
    from toptrack import Problem
    from toptrack.limits import ForceLimit, Limit

    c = 0.3 / 256
    system, path = _line_problem([[f"(x - {c!r})**2", "0"], ["0", "1"]])
    limits: list[Limit] = [ForceLimit([1.0, 1.0])]
    with pytest.raises(DynamicsError, match=r"is singular .* q = \[0\.00117187"):
        Problem(system, path, limits)


def test_a_urdf_system_reports_its_model_file() -> None:
    """A bad mass matrix of a URDF system is reported against ``system.urdf``, with the
    model's file as the offending value (the check along the path, which takes the matrices
    it evaluated, translates as ``check_metric`` does)."""
    from toptrack import Problem
    from toptrack.limits import ForceLimit, Limit
    from toptrack.path.explicit import SplinePath
    from toptrack.system.urdf import UrdfSystem

    system = UrdfSystem.from_robot("ur5")
    path = SplinePath(np.array([np.zeros(6), np.full(6, 0.3)]), coordinates=system.coordinates)
    system.mass_matrix = lambda q: np.zeros((*np.shape(q)[:-1], 6, 6))  # type: ignore[method-assign]
    limits: list[Limit] = [ForceLimit(system.effort_limits)]
    for call in (lambda: Problem(system, path, limits), lambda: system.check_metric(np.zeros(6))):
        with pytest.raises(DynamicsError) as info:
            call()
        assert info.value.field == "system.urdf"
        assert info.value.value == str(system.urdf)
        assert "singular or not positive definite" in info.value.reason


@pytest.mark.parametrize("urdf", [False, True])
def test_building_a_problem_evaluates_the_path_once(urdf: bool) -> None:
    """The checks of a new Problem (mass matrix at 257 points, position limits at 1,025,
    the end tangents) share one evaluation of the path — at 1,025 points where the system has
    position limits (the UR5's URDF), at 257 where it has none — which for an implicit or
    Cartesian path is a Newton projection a point (the UR5 line's Problem() took ~156 ms
    with three evaluations, ~82 ms with one)."""
    from toptrack import Problem
    from toptrack.limits import ForceLimit, Limit
    from toptrack.path.explicit import SplinePath
    from toptrack.system.urdf import UrdfSystem

    if urdf:
        system: Any = UrdfSystem.from_robot("ur5")
        wp = np.array([np.zeros(6), np.full(6, 0.2), np.full(6, 0.5)])
        path: Any = SplinePath(wp, coordinates=system.coordinates)
        limits: list[Limit] = [ForceLimit(system.effort_limits)]
    else:
        system, path = _line_problem([["2 + cos(x)", "0"], ["0", "1"]])
        limits = [ForceLimit([1.0, 1.0])]
    calls: list[int] = []
    plain = path.evaluate

    def counted(s: Any) -> Any:
        calls.append(int(np.size(s)))
        return plain(s)

    path.evaluate = counted
    Problem(system, path, limits)
    assert calls == [1025 if urdf else 257]
