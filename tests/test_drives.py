"""DC motor drives (issue 5, the seed paper's §6): voltage and current limits with back-EMF
and friction.

Expected values, each computed independently of toptrack's solver:

* with k_e = B = F = J = 0 a voltage bound U_max is the torque bound C = U_max N k_t / R, so
  the time equals the torque-limited problem's (the seed paper's case a, itself checked
  against an independent reference in test_paper_example.py);
* one joint driving an inertia along a line under a voltage bound: the optimal control is
  bang-bang in U (Pontryagin: a linear second-order system with real eigenvalues switches at
  most once), and each phase is a linear ODE, J_eff v̇ = A U − D v − F, solved in closed form
  (exponentials); the switch time comes from a scalar root (Brent);
* the same with a current bound as well: the largest admissible motor torque at speed v is
  N k_t min(I_max, (U_max − k_e N v)/R) (and the mirror image when braking); a time-domain
  integration with scipy's DOP853 forward from rest at the largest torque and backward from
  rest at the end at the largest braking torque, joined where their velocities agree at the
  same position.
"""

from __future__ import annotations

import csv
import json
import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

import toptrack
from conftest import EXAMPLES
from toptrack.errors import InputError
from toptrack.io.problem_file import loads
from toptrack.limits import CurrentLimit, VoltageLimit
from toptrack.path.explicit import SplinePath
from toptrack.system.drive import DriveModel
from toptrack.system.tensor import TensorSystem

PAPER = Path(EXAMPLES, "paper_case_a.yaml").read_text(encoding="utf-8")
PAPER_HEAD = PAPER[: PAPER.index("limits:")]

# one joint (inertia m, kg m²) moved L rad through the drive
M_LOAD, LENGTH = 0.5, 2.0
N, KT, KE, R, J, B, F = 10.0, 0.05, 0.05, 2.0, 1e-4, 1e-5, 0.02
U_MAX, I_MAX = 12.0, 5.5  # R·I_max = 11 V: the voltage binds from 2 rad/s on


def one_joint(limits: str) -> toptrack.Problem:
    drives = DriveModel.create(
        1,
        gear_ratio=[N],
        torque_constant=[KT],
        back_emf_constant=[KE],
        resistance=[R],
        rotor_inertia=[J],
        viscous_friction=[B],
        coulomb_friction=[F],
    )
    lims = [VoltageLimit(drives, [U_MAX])]
    if limits == "voltage+current":
        lims.append(CurrentLimit(drives, [I_MAX]))
    system = TensorSystem(["q"], [[str(M_LOAD)]])
    path = SplinePath(np.array([[0.0], [LENGTH]]), coordinates=["q"])
    return toptrack.Problem(system, path, lims)


def test_without_back_emf_friction_and_rotor_inertia_a_voltage_bound_is_a_torque_bound() -> None:
    torque = toptrack.solve(loads(PAPER))
    kt, ratio = 0.06, 50.0
    resistance = [6.0, 9.0]
    u_max = [3.0 * resistance[0] / (ratio * kt), 2.0 * resistance[1] / (ratio * kt)]  # C R/(N k_t)
    text = (
        PAPER_HEAD
        + f"drives: {{gear_ratio: {ratio}, torque_constant: {kt}, resistance: {resistance}}}\n"
        + f"limits: {{voltage: {u_max}}}\n"
    )
    voltage = toptrack.solve(loads(text))
    assert torque.status == voltage.status == "optimal"
    assert voltage.duration == pytest.approx(torque.duration, rel=1e-12)
    assert [e.t for e in voltage.events] == pytest.approx([e.t for e in torque.events], rel=1e-9)
    assert "U1" in voltage.events[0].detail
    samples = voltage.sample(200)
    assert samples.voltage is not None and samples.current is not None
    # U = R i and i = τ/(N k_t) exactly when nothing else acts
    assert np.allclose(samples.voltage, samples.current * resistance, rtol=1e-12, atol=1e-12)
    assert np.allclose(samples.current, samples.force / (ratio * kt), rtol=1e-12, atol=1e-12)


def test_one_voltage_limited_joint_against_the_closed_form_bang_bang() -> None:
    j_eff = M_LOAD + N * N * J
    a, d = N * KT / R, N * N * KT * KE / R + N * N * B
    tau = j_eff / d
    v_acc = (a * U_MAX - F) / d  # the speed approached at +U_max
    v_brake = -(a * U_MAX + F) / d  # … and at −U_max with friction braking too

    def legs(t1: float) -> tuple[float, float]:
        v1 = v_acc * (1 - math.exp(-t1 / tau))
        x1 = v_acc * (t1 - tau * (1 - math.exp(-t1 / tau)))
        t2 = tau * math.log((v1 - v_brake) / -v_brake)
        x2 = v_brake * t2 + (v1 - v_brake) * tau * (1 - math.exp(-t2 / tau))
        return x1 + x2 - LENGTH, t1 + t2

    t_switch = brentq(lambda t: legs(t)[0], 1e-9, 100.0, xtol=1e-15, rtol=1e-15)
    expected = legs(t_switch)[1]
    sol = toptrack.solve(one_joint("voltage"))
    assert sol.status == "optimal", sol.message
    assert sol.duration == pytest.approx(expected, rel=1e-10)
    [switch] = [e for e in sol.events if e.kind == "switch"]
    assert switch.t == pytest.approx(t_switch, rel=1e-9)
    assert sol.checks is not None and sol.checks.passed
    assert sol.checks.relative_violations["voltage"] <= 1e-12
    assert sol.checks.simulation is not None and sol.checks.simulation.max_deviation <= 1e-9


def _best_torque(v: float, braking: bool) -> float:
    """Largest motor-side torque N k_t i at joint speed v ≥ 0 (braking: most negative)."""
    if braking:
        return N * KT * max(-I_MAX, (-U_MAX - KE * N * v) / R)
    return N * KT * min(I_MAX, (U_MAX - KE * N * v) / R)


def _time_domain(braking: bool, x_stop: float) -> tuple[float, float]:
    """Integrate from rest (forward in time from x = 0, or backward in time from x = L) at
    the extreme torque until x = x_stop: (elapsed time, speed there)."""
    j_eff = M_LOAD + N * N * J

    def rhs(t: float, y: np.ndarray) -> list[float]:
        v = y[1]
        acc = (_best_torque(v, braking) - N * N * B * v - F) / j_eff
        return [v, acc] if not braking else [-v, -acc]  # backward in time: d/dτ = −d/dt

    def reach(t: float, y: np.ndarray) -> float:
        return y[0] - x_stop

    reach.terminal = True  # type: ignore[attr-defined]
    y0 = [LENGTH, 0.0] if braking else [0.0, 0.0]
    sol = solve_ivp(rhs, (0, 100), y0, method="DOP853", rtol=1e-13, atol=1e-14, events=reach)
    return float(sol.t_events[0][0]), float(sol.y_events[0][0][1])


def test_voltage_and_current_limits_against_a_time_domain_integration() -> None:
    x_meet = brentq(
        lambda x: _time_domain(False, x)[1] - _time_domain(True, x)[1],
        0.05 * LENGTH,
        0.95 * LENGTH,
        xtol=1e-14,
    )
    expected = _time_domain(False, x_meet)[0] + _time_domain(True, x_meet)[0]
    sol = toptrack.solve(one_joint("voltage+current"))
    assert sol.status == "optimal", sol.message
    assert sol.duration == pytest.approx(expected, rel=1e-9)
    kinds = [(e.kind, e.detail) for e in sol.events]
    assert any("I1 upper → U1 upper" in d for _, d in kinds), kinds  # the current limit first
    assert sol.checks is not None and sol.checks.passed
    out = sol.to_dict()
    assert out["max_voltage_violation"] <= 1e-12 and out["max_current_violation"] <= 1e-12


def test_drive_problem_files_report_voltage_current_and_back_emf(tmp_path) -> None:  # type: ignore[no-untyped-def]
    path = os.path.join(EXAMPLES, "paper_dc_drives_current.yaml")
    out_csv = tmp_path / "out.csv"
    cmd = [sys.executable, "-m", "toptrack", "solve", path, "--json", "--csv", str(out_csv)]
    run = subprocess.run(cmd, check=False, capture_output=True, text=True, timeout=600)
    assert run.returncode == 0, run.stderr
    result = json.loads(run.stdout)
    assert result["verified"] and "max_voltage_violation" in result
    assert "max_current_violation" in result
    with open(out_csv) as fh:
        header = next(csv.reader(fh))
    assert header[-6:] == ["U_q1", "U_q2", "I_q1", "I_q2", "E_q1", "E_q2"]
    problem = toptrack.load(path)
    sol = toptrack.solve(problem)
    smp = sol.sample(500)
    d = problem.drives
    assert d is not None and smp.voltage is not None and smp.current is not None
    assert smp.back_emf is not None
    # the drive equations hold on the samples: U = R i + k_e N q̇
    assert np.allclose(smp.voltage, d.resistance * smp.current + smp.back_emf, atol=1e-12)
    assert np.allclose(smp.back_emf, d.back_emf_constant * d.gear_ratio * smp.qd, atol=1e-15)
    assert np.max(np.abs(smp.voltage[:, 0])) == pytest.approx(10.0, rel=1e-9)  # U1 binds
    assert np.max(np.abs(smp.current[:, 0])) == pytest.approx(1.6, rel=1e-9)  # … and I1


def test_a_voltage_too_low_to_hold_a_pendulum_is_infeasible_at_the_start() -> None:
    text = """
system:
  coordinates: [q]
  mass_matrix: [["1"]]
  potential: "9.81*(1 - cos(q))"
path: {waypoints: [[0.5], [1.0]]}
drives: {gear_ratio: 10, torque_constant: 0.05, resistance: 1.0}
limits: {voltage: [5.0]}
"""
    # holding needs τ = 9.81 sin(0.5) = 4.70 N m, i = τ/(N k_t) = 9.40 A, U = 9.40 V > 5 V
    sol = toptrack.solve(loads(text))
    assert sol.status == "infeasible"
    assert sol.limit is not None and "U1" in sol.limit
    assert sol.location == 0.0  # the start of the path (s = 0, where q = 0.5 rad)
    assert "cannot start" in sol.message and "U1" in sol.message


@pytest.mark.parametrize(
    ("drives", "limits", "field", "words"),
    [
        ("", "{voltage: [1, 1]}", "limits.voltage", "drives:"),
        (
            "drives: {gear_ratio: 1, torque_constant: 1, resistance: 1}\n",
            "{torque: [1, 1]}",
            "drives",
            "voltage: or current:",
        ),
        (
            "drives: {gear_ratio: 1, torque_constant: 1}\n",
            "{voltage: [1, 1]}",
            "drives.resistance",
            "missing required",
        ),
        (
            "drives: {gear_ratio: [1, 2, 3], torque_constant: 1, resistance: 1}\n",
            "{voltage: [1, 1]}",
            "drives.gear_ratio",
            "needs 2 values",
        ),
        (
            "drives: {gear_ratio: 1, torque_constant: 0, resistance: 1}\n",
            "{voltage: [1, 1]}",
            "drives.torque_constant[0]",
            "> 0",
        ),
        (
            "drives: {gear_ratio: 1, torque_constant: 1, resistance: 1, back_emf_constant: -1}\n",
            "{voltage: [1, 1]}",
            "drives.back_emf_constant[0]",
            "≥ 0",
        ),
        (
            "drives: {gear_ratio: 1, torque_constant: 1, resistance: 1}\n",
            "{voltage: [1, 1], torque: [1, 1], coulomb_friction: [1, 1]}",
            "limits.coulomb_friction",
            "drive model",
        ),
        (
            "drives: {gear_ratio: 1, torque_constant: 1, resistance: 1}\n",
            "{voltage: [1, 1], coulomb_friction: [1, 1]}",
            "limits.coulomb_friction",
            "drive model",
        ),
        (
            "drives: {gear_ratio: 1, torque_constant: 1, resistance: 1, inductance: 1}\n",
            "{voltage: [1, 1]}",
            "drives.inductance",
            "unknown field",
        ),
    ],
)
def test_bad_drive_input_names_the_field(drives: str, limits: str, field: str, words: str) -> None:
    with pytest.raises(InputError) as info:
        loads(PAPER_HEAD + drives + f"limits: {limits}\n")
    assert info.value.field == field, str(info.value)
    assert words in str(info.value)
