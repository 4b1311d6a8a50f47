"""A mechanical system given in the seed paper's tensor form.

From coordinate names, named parameters, the covariant metric ``a_ij(q)`` (the mass matrix) and
the potential ``Π(q)`` as sympy expressions, :class:`TensorSystem` derives exactly (sympy):

* the contravariant metric ``a^ij`` (the inverse mass matrix),
* the Christoffel symbols of the first kind ``Γ_{s,jk} = ½(∂a_ks/∂q^j + ∂a_sj/∂q^k − ∂a_jk/∂q^s)``
  and of the second kind ``Γ^i_jk = a^is Γ_{s,jk}`` (eq. 2 of the seed paper),
* the potential gradient ``∂Π/∂q``,

and compiles ``M(q)``, ``h(q, v) = Γ_{i,jk} v^j v^k`` and ``∂Π/∂q`` into numpy functions.
No sympy is used at solve time.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from functools import cached_property
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike

from ..errors import DynamicsError, ExpressionError
from .base import FloatArray, System

if TYPE_CHECKING:
    import sympy as sp

__all__ = ["TensorSystem"]

# derived from the definition and dropped when pickled (rebuilt from it on first use): a
# pickled TensorSystem keeps its compiled functions and loads without sympy
_SYMBOLIC = (
    "_symbolic",
    "christoffel_first_kind",
    "inverse_metric",
    "christoffel_second_kind",
    "potential_gradient",
    "_velocity_symbols",
)
_COMPILED = ("_mass_fn", "_velocity_fn", "_gravity_fn", "_christoffel1_fn")


def _compile(name: str, args: Any, outputs: Any, shape: tuple[int, ...]) -> Any:
    from ..expressions import compile_function

    return compile_function(name, args, outputs, shape)


@dataclass(frozen=True)
class _Symbolic:
    """The parsed definition: symbols and expressions (parameters substituted in ``metric``
    and ``potential``)."""

    symbols: tuple[sp.Symbol, ...]
    parameter_symbols: dict[str, sp.Symbol]
    namespace: dict[str, sp.Symbol]
    metric_expr: sp.Matrix
    potential_expr: sp.Expr
    metric: sp.Matrix
    potential: sp.Expr


class TensorSystem(System):
    """Mechanical system from a symbolic metric ``a_ij(q)`` and potential ``Π(q)``.

    Parameters
    ----------
    coordinates:
        Names of the generalized coordinates ``q^1 … q^n``.
    mass_matrix:
        ``n × n`` nested sequence of expressions (strings in sympy syntax, numbers or sympy
        expressions) of the coordinates and parameters: the covariant metric ``a_ij``.
    potential:
        Potential energy ``Π(q)`` (J); default 0.
    parameters:
        Names and numeric values (or expressions of earlier parameters) used in the
        expressions, e.g. ``{"m": 1.0, "l": 1.0}``.

    A TensorSystem pickles without its sympy expressions (they are parsed again from the
    definition when first needed), so loading a pickled one does not import sympy.
    """

    def __init__(
        self,
        coordinates: Sequence[str],
        mass_matrix: Sequence[Sequence[Any]],
        potential: Any = 0,
        parameters: Mapping[str, Any] | None = None,
    ):
        from ..expressions import check_name, evaluate_number

        if isinstance(coordinates, str) or not isinstance(coordinates, Sequence):
            raise ExpressionError("coordinates", "must be a list of names", coordinates)
        if len(coordinates) == 0:
            raise ExpressionError("coordinates", "must name at least one coordinate", coordinates)
        names = [check_name(c, f"coordinates[{i}]") for i, c in enumerate(coordinates)]
        if len(set(names)) != len(names):
            raise ExpressionError("coordinates", "has duplicate names", list(coordinates))
        super().__init__(names)
        self.parameters: dict[str, float] = {}
        for key, raw in (parameters or {}).items():
            name = check_name(key, f"parameters.{key}")
            if name in names:
                raise ExpressionError(f"parameters.{key}", "has the name of a coordinate", key)
            self.parameters[name] = evaluate_number(raw, f"parameters.{key}", self.parameters)
        n = len(names)
        if (
            isinstance(mass_matrix, str)
            or not isinstance(mass_matrix, Sequence)
            or len(mass_matrix) != n
            or any(
                isinstance(r, str) or not isinstance(r, Sequence) or len(r) != n
                for r in mass_matrix
            )
        ):
            raise DynamicsError(
                "mass_matrix", f"must be a {n}×{n} matrix (list of rows)", mass_matrix
            )
        self._definition = ([list(row) for row in mass_matrix], potential)
        _ = self._symbolic  # parse now: errors name their field at construction
        self._check_symmetric()

    # -- the parsed definition -------------------------------------------------------------
    @cached_property
    def _symbolic(self) -> _Symbolic:
        import sympy as sp

        from ..expressions import parse_expression

        mass_matrix, potential = self._definition
        symbols = tuple(sp.Symbol(c, real=True) for c in self.coordinates)
        parameter_symbols = {k: sp.Symbol(k, real=True) for k in self.parameters}
        namespace = {**dict(zip(self.coordinates, symbols, strict=True)), **parameter_symbols}
        rows = [
            [parse_expression(e, f"mass_matrix[{i}][{j}]", namespace) for j, e in enumerate(row)]
            for i, row in enumerate(mass_matrix)
        ]
        metric_expr = sp.Matrix(rows)
        potential_expr = parse_expression(potential, "potential", namespace)
        subs = {parameter_symbols[k]: sp.Float(v, 17) for k, v in self.parameters.items()}
        return _Symbolic(
            symbols,
            parameter_symbols,
            namespace,
            metric_expr,
            potential_expr,
            metric_expr.xreplace(subs),
            potential_expr.xreplace(subs),
        )

    @property
    def symbols(self) -> tuple[sp.Symbol, ...]:
        """The coordinates' sympy symbols (real)."""
        return self._symbolic.symbols

    @property
    def parameter_symbols(self) -> dict[str, sp.Symbol]:
        """The parameters' sympy symbols, by name."""
        return self._symbolic.parameter_symbols

    @property
    def namespace(self) -> dict[str, sp.Symbol]:
        """Every name the expressions may use (coordinates, parameters) → its symbol."""
        return self._symbolic.namespace

    @property
    def metric_expr(self) -> sp.Matrix:
        """The metric ``a_ij`` as given (parameters as symbols)."""
        return self._symbolic.metric_expr

    @property
    def potential_expr(self) -> sp.Expr:
        """The potential ``Π`` as given (parameters as symbols)."""
        return self._symbolic.potential_expr

    @property
    def _metric(self) -> sp.Matrix:
        return self._symbolic.metric

    @property
    def _potential(self) -> sp.Expr:
        return self._symbolic.potential

    def __getstate__(self) -> dict[str, Any]:
        for name in _COMPILED:  # compiled now, so that the loaded copy needs no sympy
            getattr(self, name)
        return {k: v for k, v in self.__dict__.items() if k not in _SYMBOLIC}

    # -- symbolic derivations -------------------------------------------------------------
    @cached_property
    def christoffel_first_kind(self) -> sp.Array:
        """``Γ_{s,jk}`` as a sympy array indexed ``[s, j, k]`` (parameters substituted)."""
        import sympy as sp

        q, a, n = self.symbols, self._metric, self.n
        out = [
            [
                [
                    sp.Rational(1, 2)
                    * (sp.diff(a[k, s], q[j]) + sp.diff(a[s, j], q[k]) - sp.diff(a[j, k], q[s]))
                    for k in range(n)
                ]
                for j in range(n)
            ]
            for s in range(n)
        ]
        return sp.Array(out)

    @cached_property
    def inverse_metric(self) -> sp.Matrix:
        """``a^ij``: the inverse mass matrix, symbolic (practical for small n only)."""
        import sympy as sp

        det = self._metric.det()
        if sp.simplify(det) == 0:
            raise DynamicsError(
                "mass_matrix", "is singular (its determinant is 0)", str(self.metric_expr)
            )
        return self._metric.adjugate() / det

    @cached_property
    def christoffel_second_kind(self) -> sp.Array:
        """``Γ^i_jk = a^is Γ_{s,jk}`` (eq. 2 of the seed paper), indexed ``[i, j, k]``.

        Symbolic and unsimplified; numerically toptrack uses :meth:`christoffel`, which solves
        with the mass matrix instead of inverting it symbolically.
        """
        import sympy as sp

        g1, inv, n = self.christoffel_first_kind, self.inverse_metric, self.n
        out = [
            [[sum(inv[i, s] * g1[s, j, k] for s in range(n)) for k in range(n)] for j in range(n)]
            for i in range(n)
        ]
        return sp.Array(out)

    @cached_property
    def potential_gradient(self) -> sp.Matrix:
        """``∂Π/∂q`` (parameters substituted)."""
        import sympy as sp

        return sp.Matrix([sp.diff(self._potential, s) for s in self.symbols])

    # -- compiled numerics ----------------------------------------------------------------
    @cached_property
    def _velocity_symbols(self) -> tuple[sp.Symbol, ...]:
        import sympy as sp

        return tuple(sp.Symbol(f"v{i}", real=True) for i in range(self.n))

    @cached_property
    def _mass_fn(self) -> Any:
        return _compile("mass_matrix", [self.symbols], list(self._metric), (self.n, self.n))

    @cached_property
    def _velocity_fn(self) -> Any:
        import sympy as sp

        g1, v, n = self.christoffel_first_kind, self._velocity_symbols, self.n
        exprs = [
            sp.expand(sum(g1[s, j, k] * v[j] * v[k] for j in range(n) for k in range(n)))
            for s in range(n)
        ]
        return _compile("velocity_term", [self.symbols, v], exprs, (n,))

    @cached_property
    def _gravity_fn(self) -> Any:
        return _compile("gravity", [self.symbols], list(self.potential_gradient), (self.n,))

    @cached_property
    def _christoffel1_fn(self) -> Any:
        n = self.n
        return _compile(
            "christoffel_first_kind",
            [self.symbols],
            list(self.christoffel_first_kind.reshape(n * n * n)),
            (n, n, n),
        )

    def mass_matrix(self, q: ArrayLike) -> FloatArray:
        return np.asarray(self._mass_fn(q), dtype=float)

    def velocity_term(self, q: ArrayLike, v: ArrayLike) -> FloatArray:
        return np.asarray(self._velocity_fn(q, v), dtype=float)

    def gravity(self, q: ArrayLike) -> FloatArray:
        return np.asarray(self._gravity_fn(q), dtype=float)

    def christoffel(self, q: ArrayLike) -> FloatArray:
        """Numeric ``Γ^i_jk(q) = a^is Γ_{s,jk}``, shape ``(..., n, n, n)`` indexed ``[i, j, k]``."""
        qq = np.asarray(q, dtype=float)
        first = np.asarray(self._christoffel1_fn(qq), dtype=float)
        n = self.n
        flat = first.reshape(*first.shape[:-3], n, n * n)
        out = np.linalg.solve(self.mass_matrix(qq), flat)
        return np.asarray(out.reshape(first.shape), dtype=float)

    def forward_dynamics(self, q: ArrayLike, v: ArrayLike, force: ArrayLike) -> FloatArray:
        """Eq. (1) of the seed paper, contravariant form:
        ``q̈^i = −Γ^i_jk q̇^j q̇^k + a^ij (Q_j − ∂Π/∂q^j)``."""
        qq = np.asarray(q, dtype=float)
        vv = np.asarray(v, dtype=float)
        n = self.n
        first = np.asarray(self._christoffel1_fn(qq), dtype=float)  # Γ_{s,jk}
        rhs = np.asarray(force, dtype=float) - self.gravity(qq)
        lead = np.broadcast_shapes(first.shape[:-3], rhs.shape[:-1])
        stacked = np.concatenate(
            [
                np.broadcast_to(rhs, (*lead, n))[..., None],
                np.broadcast_to(first, (*lead, n, n, n)).reshape(*lead, n, n * n),
            ],
            axis=-1,
        )
        solved = np.linalg.solve(self.mass_matrix(qq), stacked)  # a^is (·)_s, one factorization
        gamma = solved[..., 1:].reshape(*lead, n, n, n)  # Γ^i_jk
        out = solved[..., 0] - np.einsum("...ijk,...j,...k->...i", gamma, vv, vv)
        return np.asarray(out, dtype=float)

    def _check_symmetric(self) -> None:
        n = self.n
        rng = np.random.default_rng(12345)
        pts = rng.uniform(-np.pi, np.pi, size=(5, n))
        m = self.mass_matrix(pts)
        if not np.all(np.isfinite(m)):
            return  # reported where it matters (along the path) by check_metric
        for i in range(n):
            for j in range(i + 1, n):
                diff = np.abs(m[:, i, j] - m[:, j, i])
                size = np.abs(m[:, i, j]) + np.abs(m[:, j, i])
                if np.any(diff > 1e-12 * np.maximum(size, 1e-300)):
                    raise DynamicsError(
                        f"mass_matrix[{i}][{j}]",
                        f"differs from mass_matrix[{j}][{i}] (the metric must be symmetric)",
                        str(self.metric_expr[i, j]),
                    )
