"""URDF robots through Pinocchio (issue 4).

Expected values:
* the planar two-link URDF in ``tests/data`` (point masses of 1 kg at the ends of 1 m links)
  has the closed-form dynamics of the seed paper's arm, ``M = [[3 + 2 cos q2, 1 + cos q2],
  [1 + cos q2, 1]]`` (textbook two-link formulas with ``lc = l``, ``I = 0``), and, with the
  paper's path and its torque bounds 3 and 2 N m (the URDF's effort limits), the paper's
  case (a) minimum time from the independent reference ``tests/reference/two_link_line.py``
  (closed-form IK path, textbook dynamics, scipy DOP853);
* gravity: ``g = m g_y (2 cos q1 + cos(q1 + q2)), m g_y cos(q1 + q2)`` for gravity along −y;
* shipped robots: joint counts and limits as printed in their URDF files.
"""

from __future__ import annotations

import math
from pathlib import Path as FilePath

import numpy as np
import pytest

import toptrack
from toptrack.errors import PathError, SchemaError
from toptrack.io.problem_file import loads
from toptrack.limits import ForceLimit, VelocityLimit
from toptrack.path.explicit import SplinePath

pin = pytest.importorskip("pinocchio")

from toptrack.system.robots import ROBOTS  # noqa: E402
from toptrack.system.urdf import UrdfSystem  # noqa: E402

DATA = FilePath(__file__).parent / "data"
PLANAR = DATA / "planar_2r.urdf"


def closed_form(q: np.ndarray, v: np.ndarray, gy: float) -> tuple[np.ndarray, ...]:
    c2, s2 = math.cos(q[1]), math.sin(q[1])
    m = np.array([[3 + 2 * c2, 1 + c2], [1 + c2, 1.0]])
    h = np.array([-s2 * (2 * v[0] * v[1] + v[1] ** 2), s2 * v[0] ** 2])
    c12 = math.cos(q[0] + q[1])
    g = gy * np.array([2 * math.cos(q[0]) + c12, c12])
    return m, h, g


def test_planar_urdf_matches_the_closed_form_two_link_dynamics() -> None:
    system = UrdfSystem(PLANAR, gravity=(0.0, -9.81, 0.0))
    assert system.coordinates == ("q1", "q2")
    rng = np.random.default_rng(3)
    for _ in range(5):
        q, v, a = rng.uniform(-3, 3, (3, 2))
        m, h, g = closed_form(q, v, 9.81)
        assert np.allclose(system.mass_matrix(q), m, atol=1e-13)
        assert np.allclose(system.velocity_term(q, v), h, atol=1e-12)
        assert np.allclose(system.gravity(q), g, atol=1e-12)
        tau = m @ a + h + g
        assert np.allclose(system.inverse_dynamics(q, v, a), tau, atol=1e-12)
        assert np.allclose(system.forward_dynamics(q, v, tau), a, atol=1e-11)
        qq, dq, ddq = rng.uniform(-2, 2, (3, 4, 2))
        ca, cb, cc = system.path_coefficients(qq, dq, ddq)
        for k in range(4):
            mk, hk, gk = closed_form(qq[k], dq[k], 9.81)
            assert np.allclose(ca[k], mk @ dq[k], atol=1e-12)
            assert np.allclose(cb[k], mk @ ddq[k] + hk, atol=1e-12)
            assert np.allclose(cc[k], gk, atol=1e-12)


PAPER_A_FROM_URDF = f"""
system:
  urdf: {PLANAR}
path:
  constraints: ["cos(q1) + cos(q1 + q2) + sin(q1) + sin(q1 + q2) - 2"]
  progress: "q1"
  start: {{q: ["15.8279*pi/180", "86.4167*pi/180"]}}
  end: {{q: ["33.8038*pi/180", "75.5225*pi/180"]}}
limits:
  torque: urdf
"""


def test_the_seed_papers_case_a_through_a_urdf_model(paper_problems) -> None:  # type: ignore[no-untyped-def]
    from reference.two_link_line import phase_plane_min_time

    system = UrdfSystem(PLANAR)
    # gravity along −z is normal to the arm's plane: no gravity torque, as in the paper
    assert np.allclose(system.gravity(np.array([0.3, 1.2])), 0.0, atol=1e-15)
    problem = toptrack.Problem(system, paper_problems["a"].path, [ForceLimit(system.effort_limits)])
    sol = toptrack.solve(problem)
    assert sol.status == "optimal", sol.message
    assert sol.duration == pytest.approx(phase_plane_min_time(3.0, 2.0)[0], rel=1e-9)
    assert sol.checks.passed
    assert sol.checks.simulation.max_deviation < 1e-9  # ABA forward simulation


def test_urdf_in_yaml_gives_the_symbolic_models_answer() -> None:
    """The same YAML path with the paper's symbolic mass matrix (examples/paper_case_a.yaml)
    and with the URDF (``torque: urdf`` = 3, 2 N m): the same minimum time."""
    from toptrack.io.problem_file import load

    symbolic = toptrack.solve(load(FilePath(__file__).parents[1] / "examples/paper_case_a.yaml"))
    sol = toptrack.solve(loads(PAPER_A_FROM_URDF))
    assert sol.status == "optimal", sol.message
    assert sol.duration == pytest.approx(symbolic.duration, rel=1e-11)


@pytest.mark.parametrize("name", sorted(ROBOTS))
def test_every_shipped_robot_loads_offline(name: str) -> None:
    system = UrdfSystem.from_robot(name)
    entry = ROBOTS[name]
    assert system.n == system.model.nv >= 2
    assert set(system.locked_joints) == set(entry.locked)
    q = pin.neutral(system.model)[: system.n] if system.model.nq == system.n else None
    if q is not None:
        system.check_metric(q + 0.1)
    if entry.tool_frame:
        assert system.model.existFrame(entry.tool_frame)


def test_shipped_limits_are_the_urdf_values() -> None:
    ur5 = UrdfSystem.from_robot("ur5")  # ur5_robot.urdf: effort 150/150/150/28/28/28
    assert ur5.effort_limits.tolist() == [150, 150, 150, 28, 28, 28]
    assert ur5.velocity_limits.tolist() == [3.15, 3.15, 3.15, 3.2, 3.2, 3.2]
    panda = UrdfSystem.from_robot("panda")  # fingers locked: 7 joints
    assert panda.n == 7
    assert panda.effort_limits.tolist() == [87, 87, 87, 87, 12, 12, 12]
    lo, hi = panda.position_limits  # type: ignore[misc]
    assert lo[3] == pytest.approx(-3.0718) and hi[3] == pytest.approx(-0.0698)


def test_locked_joints_with_values_and_gravity_direction() -> None:
    system = UrdfSystem(PLANAR, locked_joints={"q2": 0.5}, gravity=(0.0, -9.81, 0.0))
    assert system.coordinates == ("q1",)
    # one link of two point masses, the second at angle q1 + 0.5
    q1 = 0.2
    expected_m = 1.0 + (1 + math.cos(0.5)) ** 2 + math.sin(0.5) ** 2
    assert system.mass_matrix(np.array([q1]))[0, 0] == pytest.approx(expected_m, rel=1e-13)
    g = 9.81 * (2 * math.cos(q1) + math.cos(q1 + 0.5))
    assert system.gravity(np.array([q1]))[0] == pytest.approx(g, rel=1e-13)


YAML_ROBOT = """
system: {{robot: {robot}{extra}}}
path:
  waypoints: {waypoints}
limits:
  {limits}
"""


def robot_yaml(robot: str, waypoints: str, limits: str, extra: str = "") -> str:
    return YAML_ROBOT.format(robot=robot, waypoints=waypoints, limits=limits, extra=extra)


@pytest.mark.parametrize(
    ("text", "field", "words"),
    [
        (robot_yaml("ur6", "[[0,0],[1,1]]", "torque: urdf"), "system.robot", "unknown robot"),
        (
            robot_yaml("ur5", "[[0,0],[1,1]]", "torque: urdf", ", locked_joints: [elbow]"),
            "system.locked_joints",
            "unknown joint 'elbow'",
        ),
        (
            robot_yaml("double_pendulum", "[[0,0],[1,1]]", "torque: urdf"),
            "limits.torque",
            "joint 'joint1' no effort limit",
        ),
        (
            robot_yaml("double_pendulum", "[[0,0],[1,1]]", "acceleration: urdf"),
            "limits.acceleration",
            "only for force/torque and velocity",
        ),
        (
            robot_yaml("ur5", "[[0,0],[1,1]]", "torque: urdf", ", mass_matrix: [[1]]"),
            "system.mass_matrix",
            "not used with urdf",
        ),
        (
            "system: {urdf: /nonexistent.urdf}\npath: {waypoints: [[0],[1]]}\n"
            "limits: {torque: [1]}",
            "system.urdf",
            "no such URDF file",
        ),
        (
            "system: {coordinates: [x], mass_matrix: [[1]], gravity: [0, 0, 1]}\n"
            "path: {waypoints: [[0],[1]]}\nlimits: {torque: [1]}",
            "system.gravity",
            "only used with urdf",
        ),
        (
            "system: {coordinates: [x], mass_matrix: [[1]]}\n"
            "path: {waypoints: [[0],[1]]}\nlimits: {torque: urdf}",
            "limits.torque",
            "URDF model",
        ),
    ],
)
def test_robot_input_errors_name_the_field(text: str, field: str, words: str) -> None:
    with pytest.raises(SchemaError) as info:
        loads(text)
    assert info.value.field == field
    assert words in str(info.value)


def test_a_path_leaving_a_joint_limit_is_an_error_naming_joint_and_s() -> None:
    # ur5_limited: elbow_joint within ±π; a straight line from 2.8 to 3.4 rad leaves it where
    # q = π, at s = (π − 2.8) / 0.6 (closed form for the linear path)
    text = robot_yaml(
        "ur5_limited",
        "[[0, -1, 2.8, 0, 0, 0], [0, -1, 3.4, 0, 0, 0]]",
        "torque: urdf",
        "",
    ).replace("waypoints:", "interpolation: linear\n  waypoints:")
    with pytest.raises(PathError) as info:
        loads(text)
    msg = str(info.value)
    assert "'elbow_joint'" in msg and "upper position limit" in msg
    assert info.value.progress == pytest.approx((math.pi - 2.8) / 0.6, abs=1e-9)


def test_an_excursion_between_samples_is_found() -> None:
    """A bump of width 1e-4 between two of the 1025 samples: q_elbow = 3 + 0.2 exp(−(x/w)²)
    peaks at 3.2 > π (the ur5_limited elbow bound) while every sample stays near 3.0."""
    from toptrack.path.explicit import CallablePath

    system = UrdfSystem.from_robot("ur5_limited")
    mid, w = 0.50048828125 + 0.0004, 1e-4  # between samples k/1024

    def q(s: np.ndarray) -> np.ndarray:
        out = np.tile([0.0, -1.0, 0.0, 0.0, 0.0, 0.0], (len(s), 1))
        out[:, 0] = s
        out[:, 2] = 3.0 + 0.2 * np.exp(-(((s - mid) / w) ** 2))
        return out

    def dq(s: np.ndarray) -> np.ndarray:
        out = np.zeros((len(s), 6))
        out[:, 0] = 1.0
        out[:, 2] = -0.4 * (s - mid) / w**2 * np.exp(-(((s - mid) / w) ** 2))
        return out

    def ddq(s: np.ndarray) -> np.ndarray:
        out = np.zeros((len(s), 6))
        x = (s - mid) / w
        out[:, 2] = 0.4 / w**2 * (2 * x * x - 1) * np.exp(-x * x)
        return out

    path = CallablePath(q, dq, ddq, 0.0, 1.0, system.coordinates)
    samples = path.evaluate(np.linspace(0, 1, 1025))[0][:, 2]
    assert samples.max() < math.pi  # no sample sees it
    with pytest.raises(PathError) as info:
        toptrack.Problem(system, path, [ForceLimit(system.effort_limits)])
    assert "'elbow_joint'" in str(info.value)
    assert abs(info.value.progress - mid) < 3 * w


def test_a_full_reversal_of_the_ur5_base_joint_in_closed_form() -> None:
    """Only the UR5's base joint moves, 0 → q_max → 0.3 rad (the not-a-knot cubic through
    three waypoints is the parabola q1 = 3.7 s − 3.4 s², turning at s = 37/68), under URDF
    torque and velocity limits.  The base axis is vertical and the other joints are fixed,
    so M11 is constant and no gravity or velocity-product term acts on joint 1: each leg is a
    rest-to-rest trapezoid with acceleration τ1,max / M11 and cruise v1,max, and the joints
    rest at the reversal (a cusp, q′ = 0).  That closed form holds if no other joint's
    torque binds, which is checked here with Pinocchio's RNEA along the closed-form motion."""
    pin = pytest.importorskip("pinocchio")
    system = UrdfSystem.from_robot("ur5")
    q0 = np.array([0.0, -1.2, 1.0, -1.4, -1.57, 0.0])
    wp = np.vstack([q0, q0, q0])
    wp[:, 0] = [0.0, 1.0, 0.3]
    tau, vel = system.effort_limits, system.velocity_limits
    problem = toptrack.Problem(
        system,
        SplinePath(wp, coordinates=system.coordinates),
        [ForceLimit(tau), VelocityLimit(vel)],
    )
    sol = toptrack.solve(problem)
    assert sol.status == "optimal", sol.message
    assert sol.checks is not None and sol.checks.passed
    model, data = system.model, system.model.createData()
    m11 = float(pin.crba(model, data, q0)[0, 0])
    acc, v = float(tau[0]) / m11, float(vel[0])
    s_turn = 3.7 / 6.8
    q_max = 3.7 * s_turn - 3.4 * s_turn**2
    legs = [q_max, q_max - 0.3]
    assert all(d >= v * v / acc for d in legs)  # both legs reach the cruise velocity
    expected = sum(d / v + v / acc for d in legs)
    assert sol.duration == pytest.approx(expected, rel=1e-9)
    [cusp] = [e for e in sol.events if e.kind == "cusp"]
    assert cusp.s == pytest.approx(s_turn, abs=1e-12)
    assert cusp.t == pytest.approx(legs[0] / v + v / acc, rel=1e-9)
    # the closed-form motion keeps every other joint's torque inside its limit
    for leg, sign, origin in zip(legs, (1.0, -1.0), (0.0, q_max), strict=True):
        t_acc, t_end = v / acc, leg / v + v / acc
        for t in np.linspace(0, t_end, 200):
            a1 = acc if t < t_acc else (-acc if t > leg / v else 0.0)
            v1 = min(acc * t, v, acc * (t_end - t))
            x = (
                acc * t * t / 2
                if t < t_acc
                else (leg - acc * (t_end - t) ** 2 / 2 if t > leg / v else v * t - v * t_acc / 2)
            )
            q, qd, qdd = q0.copy(), np.zeros(6), np.zeros(6)
            q[0], qd[0], qdd[0] = origin + sign * x, sign * v1, sign * a1
            torque = pin.rnea(model, data, q, qd, qdd)
            assert np.all(np.abs(torque[1:]) <= tau[1:]), torque


def test_a_file_that_is_not_urdf_gives_one_error_line_on_the_cli(tmp_path: FilePath) -> None:
    """urdfdom prints its parser errors straight to file descriptor 2; the CLI must still
    print exactly one line (with the parser's reason in it) and exit 2."""
    import subprocess
    import sys

    (tmp_path / "bad.urdf").write_text("hello")
    (tmp_path / "p.yaml").write_text(
        "system: {urdf: bad.urdf}\npath: {waypoints: [[0, 0], [1, 1]]}\nlimits: {torque: [1, 1]}\n"
    )
    run = subprocess.run(
        [sys.executable, "-m", "toptrack", "solve", str(tmp_path / "p.yaml")],
        capture_output=True,
        text=True,
        check=False,
    )
    assert run.returncode == 2
    lines = run.stderr.strip().splitlines()
    assert len(lines) == 1, run.stderr
    assert "system.urdf" in lines[0] and "not a valid URDF file" in lines[0]
    assert "XML_ERROR_PARSING_TEXT" in lines[0] and run.stdout == ""


def _rnea_each(system: UrdfSystem, q: np.ndarray, v: np.ndarray, a: np.ndarray) -> np.ndarray:
    import pinocchio as pin

    data = system.model.createData()
    return np.array(
        [
            pin.rnea(system.model, data, system.pin_configuration(q[i]), v[i], a[i])
            for i in range(len(q))
        ]
    )


@pytest.mark.parametrize("name", ["ur5", "panda"])
def test_batched_inverse_dynamics_is_pinocchios_rnea_state_by_state(name: str) -> None:
    """Many states go to Pinocchio's batched RNEA (``system/pin_batch.py``): bitwise the
    torques of ``pinocchio.rnea`` called state by state (the independent value); the path
    coefficients of many points bitwise those of one point at a time (the per-point loop with
    ``computeGeneralizedGravity``); and the process's OpenMP thread count is left as it was."""
    import pinocchio as pin

    from toptrack.system import pin_batch

    system = UrdfSystem.from_robot(name)
    rng = np.random.default_rng(11)
    q, v, a = (rng.uniform(-2, 2, (3 * pin_batch.MIN_BATCH, system.n)) for _ in range(3))
    lib = pin_batch._openmp(pin)
    maps = FilePath("/proc/self/maps")
    if maps.exists() and "libgomp.so" in maps.read_text() and hasattr(pin, "rneaInParallel"):
        assert lib is not None  # (GNU OpenMP in the process: the batch must be used)
    before = pin.omp_get_max_threads()
    if lib is not None:  # unusual settings, to see they are kept
        dynamic = lib.omp_get_dynamic()
        lib.omp_set_num_threads(before + 3)
        lib.omp_set_dynamic(1 - dynamic)
    try:
        batched = system.inverse_dynamics(q, v, a)
        assert pin.omp_get_max_threads() == (before + 3 if lib is not None else before)
        if lib is not None:
            assert lib.omp_get_dynamic() == 1 - dynamic
    finally:
        if lib is not None:
            lib.omp_set_num_threads(before)
            lib.omp_set_dynamic(dynamic)
    assert np.array_equal(batched, _rnea_each(system, q, v, a))
    assert np.array_equal(
        system.inverse_dynamics(
            q.reshape(3, -1, system.n), v.reshape(3, -1, system.n), a.reshape(3, -1, system.n)
        ),
        batched.reshape(3, -1, system.n),
    )
    with pytest.raises(ValueError):  # (a wrong joint count is an error, batched or not)
        system.inverse_dynamics(q[:, :3], v[:, :3], a[:, :3])
    many = system.path_coefficients(q, v, a)
    for i in range(0, len(q), 7):
        one = system.path_coefficients(q[i : i + 1], v[i : i + 1], a[i : i + 1])
        for x, y in zip(many, one, strict=True):
            assert np.array_equal(x[i : i + 1], y)


def test_batched_inverse_dynamics_of_a_continuous_joint(tmp_path: FilePath) -> None:
    """A continuous joint (Pinocchio's cos/sin pair, nq = 2): the batched configurations and
    torques are bitwise those of ``pin_configuration`` and ``pinocchio.rnea`` per state."""
    from toptrack.system.pin_batch import MIN_BATCH

    text = PLANAR.read_text().replace(
        '<joint name="q1" type="revolute">', '<joint name="q1" type="continuous">'
    )
    urdf = tmp_path / "continuous.urdf"
    urdf.write_text(text)
    system = UrdfSystem(urdf)
    assert system.model.nq == 3 and system.n == 2
    rng = np.random.default_rng(5)
    q, v, a = (rng.uniform(-4, 4, (MIN_BATCH + 5, 2)) for _ in range(3))
    conf = system._configurations(q)
    assert np.array_equal(conf, np.array([system.pin_configuration(x) for x in q]))
    assert np.array_equal(system.inverse_dynamics(q, v, a), _rnea_each(system, q, v, a))
