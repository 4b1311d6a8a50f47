"""The independent checks can fail: they detect a wrong motion."""

from __future__ import annotations

import numpy as np
import pytest

import toptrack
from toptrack.limits import ForceLimit
from toptrack.system.tensor import TensorSystem
from toptrack.verify import dense_check, simulate


def test_dense_check_reports_a_violated_limit(paper_solutions) -> None:  # type: ignore[no-untyped-def]
    sol = paper_solutions["a"]
    p = sol.problem
    tighter = [ForceLimit([2.97, 2.0])]  # the motion uses |Q1| = 3 throughout
    viol, rel, _, _, worst, _ = dense_check(p.system, p.path, tighter, sol.trajectory)
    assert viol["force"] == pytest.approx(0.03, rel=1e-9)
    assert rel["force"] == pytest.approx(0.03 / 2.97, rel=1e-9)
    assert worst["force"]["row"] == "Q1"


def test_dense_check_sees_between_the_samples(paper_solutions) -> None:  # type: ignore[no-untyped-def]
    # Q2 peaks strictly inside the motion of case (a); a bound just below that peak is
    # violated only there, not at the ends
    sol = paper_solutions["a"]
    p = sol.problem
    motion = sol.evaluate(np.linspace(0, sol.duration, 20001))
    peak = float(np.max(np.abs(motion.force[:, 1])))
    viol, *_ = dense_check(p.system, p.path, [ForceLimit([3.0, peak * (1 - 1e-4)])], sol.trajectory)
    assert viol["force"] == pytest.approx(peak * 1e-4, rel=0.02)


def test_simulation_detects_a_model_mismatch(arm, paper_solutions) -> None:  # type: ignore[no-untyped-def]
    sol = paper_solutions["a"]
    heavier = TensorSystem(
        ["q1", "q2"],
        [
            ["1.01*(3 + 2*cos(q2))", "1.01*(1 + cos(q2))"],
            ["1.01*(1 + cos(q2))", "1.01"],
        ],
    )
    report = simulate(heavier, sol.problem.path, sol.trajectory)
    assert report.final_position_error > 1e-4
    assert report.max_path_residual > 1e-5
    exact = simulate(arm, sol.problem.path, sol.trajectory)
    assert exact.final_position_error < 1e-9


def test_verify_is_recorded_in_the_json_report(paper_solutions) -> None:  # type: ignore[no-untyped-def]
    report = paper_solutions["b"].to_dict()
    for key in (
        "status",
        "duration",
        "events",
        "max_force_violation",
        "max_path_residual",
        "simulation",
    ):
        assert key in report
    assert report["status"] == "optimal"
    assert report["max_force_violation"] < 1e-12
    assert {e["kind"] for e in report["events"]} == {"switch", "saturation"}
    _ = toptrack  # the API is what produced the report
