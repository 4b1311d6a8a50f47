"""Shared fixtures: the seed paper's arm and problems (built once per session)."""

from __future__ import annotations

import math
import os
import sys

import pytest

HERE = os.path.dirname(__file__)
ROOT = os.path.dirname(HERE)
EXAMPLES = os.path.join(ROOT, "examples")
sys.path.insert(0, HERE)  # for tests/reference

DEG = math.pi / 180.0

ARM_MASS = [
    ["m*l**2*(3 + 2*cos(q2))", "m*l**2*(1 + cos(q2))"],
    ["m*l**2*(1 + cos(q2))", "m*l**2"],
]
LINE = "l*(cos(q1) + cos(q1 + q2) + sin(q1) + sin(q1 + q2)) - 2*l"
TIP_X = "l*(cos(q1) + cos(q1 + q2))"


@pytest.fixture(scope="session")
def arm():  # type: ignore[no-untyped-def]
    from toptrack.system.tensor import TensorSystem

    return TensorSystem(["q1", "q2"], ARM_MASS, 0, {"m": 1.0, "l": 1.0})


@pytest.fixture(scope="session")
def paper_problems():  # type: ignore[no-untyped-def]
    from toptrack.paper import paper_problem

    return {"a": paper_problem("a"), "b": paper_problem("b")}


@pytest.fixture(scope="session")
def paper_solutions(paper_problems):  # type: ignore[no-untyped-def]
    import toptrack

    return {case: toptrack.solve(p) for case, p in paper_problems.items()}


@pytest.fixture(scope="session", autouse=True)
def _problem_cache(tmp_path_factory):  # type: ignore[no-untyped-def]
    """``toptrack solve`` caches loaded problems on disk (toptrack.io.cache): the tests (and
    the processes they start) use a fresh directory of their own, never the user's."""
    folder = tmp_path_factory.mktemp("toptrack-cache")
    old = os.environ.get("TOPTRACK_CACHE_DIR")
    os.environ["TOPTRACK_CACHE_DIR"] = str(folder)
    yield folder
    if old is None:
        del os.environ["TOPTRACK_CACHE_DIR"]
    else:
        os.environ["TOPTRACK_CACHE_DIR"] = old
