"""Order conditions of the Verner 9(8) pair, checked on every rooted tree.

Independent check of the transcribed coefficients: Butcher's theory says a Runge–Kutta method
has order p iff  b · Φ(t) = 1/γ(t)  for every rooted tree t with |t| ≤ p, where Φ(t) is the
elementary weight and γ(t) the density (Hairer, Nørsett, Wanner, *Solving ODE I*, §II.2).
The trees are generated here from scratch: 1, 1, 2, 4, 9, 20, 48, 115, 286 trees of orders
1…9 (OEIS A000081), 486 in all.
"""

from __future__ import annotations

from functools import cache

import numpy as np

from toptrack.integrate.tableaus import VERNER98

Tree = tuple["Tree", ...]


@cache
def trees(order: int) -> tuple[Tree, ...]:
    """All rooted trees with ``order`` nodes, as canonical sorted tuples of subtrees."""
    if order == 1:
        return ((),)
    out: set[Tree] = set()

    def forests(remaining: int, max_key: tuple[int, int]) -> list[tuple[Tree, ...]]:
        # multisets of trees with total `remaining` nodes, non-increasing in (order, index)
        if remaining == 0:
            return [()]
        result = []
        for k in range(min(remaining, max_key[0]), 0, -1):
            for idx, t in enumerate(trees(k)):
                if (k, idx) > max_key:
                    continue
                for rest in forests(remaining - k, (k, idx)):
                    result.append((t, *rest))
        return result

    for forest in forests(order - 1, (order - 1, 10**9)):
        out.add(tuple(sorted(forest, key=repr)))
    return tuple(sorted(out, key=repr))


def size(t: Tree) -> int:
    return 1 + sum(size(u) for u in t)


def density(t: Tree) -> int:
    g = size(t)
    for u in t:
        g *= density(u)
    return g


def stage_weights(t: Tree, a: np.ndarray) -> np.ndarray:
    phi = np.ones(a.shape[0])
    for u in t:
        phi = phi * (a @ stage_weights(u, a))
    return phi


def test_tree_counts_match_oeis_a000081() -> None:
    assert [len(trees(k)) for k in range(1, 10)] == [1, 1, 2, 4, 9, 20, 48, 115, 286]


def test_row_sums_equal_nodes() -> None:
    np.testing.assert_allclose(VERNER98.a.sum(axis=1), VERNER98.c, atol=1e-15)


def test_propagated_weights_have_order_nine_and_not_ten() -> None:
    a, b = VERNER98.a, VERNER98.b
    worst = 0.0
    for k in range(1, 10):
        for t in trees(k):
            residual = b @ stage_weights(t, a) - 1.0 / density(t)
            worst = max(worst, abs(residual) * density(t))
    assert worst < 1e-13
    # order 10 must fail somewhere (otherwise the test could not tell orders apart)
    tens = [abs(b @ stage_weights(t, a) - 1.0 / density(t)) * density(t) for t in trees(10)]
    assert max(tens) > 1e-6


def test_embedded_weights_have_order_eight() -> None:
    a, b_hat = VERNER98.a, VERNER98.b_hat
    for k in range(1, 9):
        for t in trees(k):
            assert abs(b_hat @ stage_weights(t, a) - 1.0 / density(t)) * density(t) < 1e-12
    nines = [abs(b_hat @ stage_weights(t, a) - 1.0 / density(t)) * density(t) for t in trees(9)]
    assert max(nines) > 1e-8


def test_continuous_extension_has_order_nine_at_every_anchor() -> None:
    """``VERNER98_DENSE``: the pair's 16 stages and Verner's 10 extra ones (each row summing
    to its node), and the weights at the 15 interior anchors θ_p: every order condition
    ``b(θ) · Φ(t) = θ^|t| / γ(t)`` up to order 9 holds on these float64 values (to 1e-13 of
    1/γ), and not at order 10 (so the test can tell); the weights at θ = ½ are those of
    an independent listing of the extension's midpoint weights (the tycho integrators'
    ``Bmid`` of Vern9, taken from OrdinaryDiffEq.jl: 2·b_1(½) = −1.91946461894023646e-02,
    ours −1.9194646189426516e-02)."""
    from toptrack.integrate.rk import DENSE_NODES
    from toptrack.integrate.tableaus import VERNER98_DENSE as dense

    s = VERNER98.a.shape[0] + dense.a.shape[0]
    a = np.zeros((s, s))
    a[:16, :16] = VERNER98.a
    a[16:] = dense.a
    np.testing.assert_allclose(dense.a.sum(axis=1), dense.c, atol=1e-14)
    assert np.all(np.triu(a) == 0.0)  # (explicit)
    worst = 0.0
    for p, theta in enumerate(DENSE_NODES[1:-1]):
        w = dense.weights[p]
        for k in range(1, 10):
            for t in trees(k):
                residual = w @ stage_weights(t, a) - theta**k / density(t)
                worst = max(worst, abs(residual) * density(t))
    assert worst < 1e-13
    w, theta = dense.weights[7], DENSE_NODES[8]  # (θ = ½)
    tens = [abs(w @ stage_weights(t, a) - theta**10 / density(t)) * density(t) for t in trees(10)]
    assert max(tens) > 1e-6
    # (that listing evaluates the monomial form in float64: terms up to ~7e3 cancel to O(1),
    # its own rounding ~1e-14)
    assert abs(2 * dense.weights[7, 0] - (-1.91946461894023646e-02)) < 1e-13
