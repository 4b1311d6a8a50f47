"""The seed paper's numerical example (Section 5), built in code, with its published figures.

A planar two-link arm (m = l = 1, horizontal plane, Π = 0) moves its tip along the line
``x + y = 2l`` (eq. 21) from rest at ``x = 0.75 m`` to rest at ``x = 0.5 m`` (eq. 23), with
torque limits (24): (a) C = (3, 2) N m, (b) C = (3, 0.65) N m.  Here the end points are given
exactly as in (23) — by the tip's x, the progress variable — and found by inverse kinematics;
the paper's rounded joint angles (27) are compared with that.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass
from typing import Any

from .problem import Problem
from .solution import Solution

__all__ = ["PAPER", "PaperCase", "paper_problem", "run_paper"]

DEG = math.pi / 180.0

PAPER: dict[str, Any] = {
    "q_start_deg": (15.8279, 86.4167),
    "q_end_deg": (33.8038, 75.5225),
    "a": {"limits": (3.0, 2.0), "t1": 1.042, "break": 0.521},
    "b": {"limits": (3.0, 0.65), "t1": 1.069, "q2_upper_until": 0.396, "q1_upper_until": 0.543},
}
"""The figures the paper states (eqs. 24, 27 and the text of Section 5)."""

MASS_MATRIX = [
    ["m*l**2*(3 + 2*cos(q2))", "m*l**2*(1 + cos(q2))"],
    ["m*l**2*(1 + cos(q2))", "m*l**2"],
]
LINE = "l*(cos(q1) + cos(q1 + q2) + sin(q1) + sin(q1 + q2)) - 2*l"
TIP_X = "l*(cos(q1) + cos(q1 + q2))"


def paper_problem(case: str) -> Problem:
    """The paper's case ``"a"`` or ``"b"`` (end points by inverse kinematics from eq. 23)."""
    from .limits.force import ForceLimit
    from .path.implicit import EndPoint, ImplicitPath, SymbolicEquations
    from .system.tensor import TensorSystem

    if case not in ("a", "b"):
        raise ValueError(f"case: must be 'a' or 'b' (got {case!r})")
    params = {"m": 1.0, "l": 1.0}
    system = TensorSystem(["q1", "q2"], MASS_MATRIX, 0, params)
    equations = SymbolicEquations(system.coordinates, [LINE], TIP_X, params)
    g0 = [v * DEG for v in PAPER["q_start_deg"]]
    g1 = [v * DEG for v in PAPER["q_end_deg"]]
    path = ImplicitPath(
        equations, EndPoint(progress=0.75, guess=g0), EndPoint(progress=0.5, guess=g1)
    )
    limits = [ForceLimit(PAPER[case]["limits"])]
    return Problem(
        system,
        path,
        limits,
        name=f"paper_case_{case}",
        description=f"seed paper, Section 5, case ({case})",
    )


@dataclass
class PaperCase:
    case: str
    solution: Solution
    saturation: list[tuple[float, float, str]]
    """``(t_from, t_to, active limit)`` stretches of the optimal motion."""


def _stretches(solution: Solution) -> list[tuple[float, float, str]]:
    tl = solution.result.time_law
    assert tl is not None
    limits = solution.problem.projected_limits()
    out: list[tuple[float, float, str]] = []
    for seg in tl.segments:
        label = seg.active.label(limits)
        if out and out[-1][2] == label:
            out[-1] = (out[-1][0], seg.t_end, label)
        else:
            out.append((seg.t_start, seg.t_end, label))
    return out


def run_paper(
    outdir: str | None = None, *, rtol: float = 1e-10, jit: str = "on"
) -> tuple[str, dict[str, Any]]:
    """Solve both cases; return a printable table and a JSON-able report.  With ``outdir``,
    write the figures there (``paper_case_a.png``, ``paper_case_b.png``).  ``jit`` as in
    :func:`toptrack.solve`."""
    from .optimize import solve

    cases = {
        c: PaperCase(
            c,
            solve(paper_problem(c), rtol=rtol, jit=jit),
            [],
        )
        for c in ("a", "b")
    }
    for pc in cases.values():
        pc.saturation = _stretches(pc.solution)
    a, b = cases["a"].solution, cases["b"].solution
    q0 = [v / DEG for v in a.problem.path.q_start]
    q1 = [v / DEG for v in a.problem.path.q_end]
    sa, sb = cases["a"].saturation, cases["b"].saturation
    ta, tb = a.result, b.result

    def until(stretches: list[tuple[float, float, str]], label: str) -> str:
        ends = [t1 for _, t1, lab in stretches if lab == label]
        return f"{ends[0]:.6f}" if ends else f"never ({label} not saturated)"

    def describe(stretches: list[tuple[float, float, str]]) -> str:
        return " then ".join(f"{lab} [{t0:.3f}, {t1:.3f}]" for t0, t1, lab in stretches)

    rows: list[tuple[str, str, str]] = [
        ("q(t0) by IK from x_M = 0.75 m [deg]", "15.8279, 86.4167", f"{q0[0]:.4f}, {q0[1]:.4f}"),
        ("q(t1) by IK from x_M = 0.50 m [deg]", "33.8038, 75.5225", f"{q1[0]:.4f}, {q1[1]:.4f}"),
        ("(a) minimum time t1 [s]", "1.042", f"{a.duration:.6f}"),
        ("(a) break of Q1 (switch) at t [s]", "0.521", f"{ta.t_forward:.6f}"),
        ("(a) saturated control", "Q1 throughout", describe(sa)),
        ("(b) Q2 on its upper bound until t [s]", "0.396", until(sb, "Q2 upper")),
        ("(b) Q1 on its upper bound until t [s]", "0.543", until(sb, "Q1 upper")),
        ("(b) saturated control", "Q2+, Q1+, then Q1-", describe(sb)),
        ("(b) minimum time t1 [s]", "1.069", f"{b.duration:.6f}"),
    ]
    width = max(len(r[0]) for r in rows)
    lines = [f"{'quantity':<{width}}  {'paper':<18}  toptrack", "-" * (width + 50)]
    lines += [f"{q:<{width}}  {p:<18}  {t}" for q, p, t in rows]
    same_final = sa[-1][2] == sb[-1][2]
    bound = PAPER["b"]["q1_upper_until"] + ta.t_backward
    lines += ["", "Consistency of the paper's t1 = 1.069 s for case (b):"]
    if same_final and tb.t_backward <= ta.t_backward and bound < PAPER["b"]["t1"]:
        lines += [
            f"  the final phase of (b) ({sb[-1][2]}, from rest backward) is the same motion as "
            f"the final phase of (a), over a shorter stretch of path: t''(b) = "
            f"{tb.t_backward:.6f} s <= t''(a) = {ta.t_backward:.6f} s.",
            f"  So even with the paper's own switch time, t1(b) < 0.543 + {ta.t_backward:.4f} = "
            f"{bound:.4f} s < 1.069 s: the paper's figure contradicts its switch time and "
            "case (a).",
        ]
    else:
        lines += ["  the comparison of the final phases of (a) and (b) does not decide it."]
    lines += [
        f"  toptrack: t1(b) = {b.duration:.6f} s (an independent fine-grid discretization "
        "in the test suite agrees)."
    ]
    report: dict[str, Any] = {
        "a": a.to_dict(),
        "b": b.to_dict(),
        "ik_start_deg": q0,
        "ik_end_deg": q1,
        "rows": [{"quantity": q, "paper": p, "toptrack": t} for q, p, t in rows],
    }
    if outdir is not None:
        from .plot import plot_solution

        os.makedirs(outdir, exist_ok=True)
        files = []
        for c, pc in cases.items():
            fn = os.path.join(outdir, f"paper_case_{c}.png")
            plot_solution(
                pc.solution, fn, title=f"seed paper case ({c}): t1 = {pc.solution.duration:.6f} s"
            )
            files.append(fn)
        lines += ["", "figures: " + ", ".join(files)]
        report["figures"] = files
    return "\n".join(lines), report
