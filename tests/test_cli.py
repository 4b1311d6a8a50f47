"""The command line: solve (summary, --json, --csv, --plot) and paper."""

from __future__ import annotations

import csv
import json
import os
import subprocess
import sys

import numpy as np
import pytest

from conftest import EXAMPLES
from toptrack.cli import main

CASE_B = os.path.join(EXAMPLES, "paper_case_b.yaml")
# cannot start: holding the pendulum at q = 1 needs sin 1 = 0.84 > 0.8
PENDULUM = """
system: {coordinates: [q], mass_matrix: [["1"]], potential: "1 - cos(q)"}
path: {constraints: [], start: {q: [1.0]}, end: {q: [1.2]}}
limits: {torque: [0.8]}
"""


@pytest.fixture(scope="module")
def reference() -> dict[str, float]:
    """Independent minimum times (tests/reference/two_link_line.py) for the exact ends of (23)."""
    from reference.two_link_line import phase_plane_min_time

    return {"a": phase_plane_min_time(3.0, 2.0)[0], "b": phase_plane_min_time(3.0, 0.65)[0]}


def test_json_output_has_the_documented_fields(capsys, reference) -> None:  # type: ignore[no-untyped-def]
    assert main(["solve", CASE_B, "--json", "--no-simulate"]) == 0
    report = json.loads(capsys.readouterr().out)
    assert report["status"] == "optimal"
    # the file's ends are the paper's rounded angles: 2e-6 from the exact ends
    assert report["duration"] == pytest.approx(reference["b"], rel=2e-6)
    kinds = [e["kind"] for e in report["events"]]
    assert kinds == ["saturation", "switch"]
    for e in report["events"]:
        assert set(e) == {"t", "s", "kind", "detail"}
    assert 0 <= report["max_force_violation"] < 1e-12
    assert report["max_path_residual"] < 1e-10
    assert "simulation" not in report


def test_csv_and_plot_are_written(tmp_path, capsys, reference) -> None:  # type: ignore[no-untyped-def]
    out_csv, out_png = tmp_path / "traj.csv", tmp_path / "fig.png"
    assert (
        main(["solve", CASE_B, "--csv", str(out_csv), "--rate", "250", "--plot", str(out_png)]) == 0
    )
    text = capsys.readouterr().out
    assert "minimum time t1 = " in text and "simulation of the equations" in text
    with open(out_csv) as fh:
        rows = list(csv.reader(fh))
    assert rows[0] == ["t", "q1", "q2", "q1_dot", "q2_dot", "q1_ddot", "q2_ddot", "Q_q1", "Q_q2"]
    table = np.array(rows[1:], dtype=float)
    np.testing.assert_allclose(np.diff(table[:, 0]), 1 / 250, rtol=1e-9)
    duration = float(text.split("minimum time t1 = ")[1].split()[0])
    assert duration == pytest.approx(reference["b"], rel=2e-6)
    assert table[-1, 0] >= duration > table[-2, 0]
    assert np.all(np.abs(table[:, 7]) <= 3.0 * (1 + 1e-12))
    assert np.all(np.abs(table[:, 8]) <= 0.65 * (1 + 1e-12))
    assert out_png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert oct(os.stat(out_png).st_mode & 0o777) != oct(0o600)  # not mkstemp's private mode


def test_infeasible_problem_exits_1_with_the_reason(tmp_path, capsys) -> None:  # type: ignore[no-untyped-def]
    problem = tmp_path / "pendulum.yaml"
    problem.write_text(PENDULUM)
    assert main(["solve", str(problem), "--json"]) == 1
    report = json.loads(capsys.readouterr().out)
    assert report["status"] == "infeasible"
    assert report["location"] == {"s": 1.0, "limit": "Q1"}
    assert "hold the system at rest" in report["message"]


def test_paper_command_prints_the_comparison_and_writes_figures(  # type: ignore[no-untyped-def]
    tmp_path, capsys, reference
) -> None:
    outdir = tmp_path / "figs"
    assert main(["paper", "--outdir", str(outdir)]) == 0
    text = capsys.readouterr().out
    rows = {line.split("  ")[0]: line.split() for line in text.splitlines()}
    assert rows["(a) minimum time t1 [s]"][-2:] == ["1.042", f"{reference['a']:.6f}"]
    assert rows["(b) minimum time t1 [s]"][-2:] == ["1.069", f"{reference['b']:.6f}"]
    assert "contradicts" in text
    assert sorted(os.listdir(outdir)) == ["paper_case_a.png", "paper_case_b.png"]
    # the compiled kernel prints the same table (the times agree to ~1e-12)
    assert main(["paper", "--no-plots", "--jit", "on"]) == 0
    assert capsys.readouterr().out.rstrip() == text.split("\nfigures: ")[0].rstrip()


def test_solver_options_from_the_file_are_used(tmp_path, capsys) -> None:  # type: ignore[no-untyped-def]
    problem = tmp_path / "p.yaml"
    with open(CASE_B) as fh:
        text = fh.read() + "solver: {rtol: 1e-8, method: dop853}\n"
    problem.write_text(text)
    assert main(["solve", str(problem), "--json", "--no-simulate"]) == 0
    # (scipy's DOP853 has no compiled path)
    assert json.loads(capsys.readouterr().out)["options"] == {
        "rtol": 1e-8,
        "method": "dop853",
        "implementation": "numpy",
    }
    assert main(["solve", str(problem), "--json", "--no-simulate", "--rtol", "1e-11"]) == 0
    assert json.loads(capsys.readouterr().out)["options"]["rtol"] == 1e-11  # the flag wins


def test_nothing_is_written_for_a_problem_without_optimum(tmp_path, capsys) -> None:  # type: ignore[no-untyped-def]
    problem = tmp_path / "pendulum.yaml"
    problem.write_text(PENDULUM)
    out = tmp_path / "x.csv"
    assert main(["solve", str(problem), "--csv", str(out)]) == 1
    assert "--csv not written" in capsys.readouterr().err
    assert not out.exists()


@pytest.mark.slow
def test_console_script_runs_without_traceback(tmp_path) -> None:  # type: ignore[no-untyped-def]
    exe = os.path.join(os.path.dirname(sys.executable), "toptrack")
    cmd = [exe] if os.path.exists(exe) else [sys.executable, "-m", "toptrack.cli"]
    ok = subprocess.run(
        [*cmd, "solve", CASE_B, "--no-simulate"],
        check=False,
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert ok.returncode == 0 and "status: optimal" in ok.stdout
    bad = subprocess.run(
        [*cmd, "solve", str(tmp_path / "none.yaml")],
        check=False,
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert bad.returncode == 2
    assert bad.stderr.count("\n") == 1 and "Traceback" not in bad.stderr
    version = subprocess.run(
        [*cmd, "--version"], check=False, capture_output=True, text=True, timeout=60
    )
    assert version.stdout.startswith("toptrack ")


def test_jit_option_selects_the_implementation(capsys, reference) -> None:  # type: ignore[no-untyped-def]
    """``--jit auto`` (default) solves case (b) on the numpy path (10 steps, within the
    budget), ``--jit on`` compiled; the same minimum time to round-off; a bad value exits 2."""
    times = {}
    for mode in ("auto", "on", "off"):
        args = ["solve", CASE_B, "--json", "--no-simulate"]
        assert main([*args] if mode == "auto" else [*args, "--jit", mode]) == 0
        report = json.loads(capsys.readouterr().out)
        expected = {"auto": "numpy", "on": "compiled", "off": "numpy"}[mode]
        if mode == "on" and os.environ.get("TOPTRACK_NO_JIT", "") not in ("", "0"):
            expected = "numpy"
        assert report["options"]["implementation"] == expected
        times[mode] = report["duration"]
    assert times["auto"] == times["off"]
    assert times["on"] == pytest.approx(times["off"], rel=1e-12)
    with pytest.raises(SystemExit) as exc:
        main(["solve", CASE_B, "--jit", "fast"])
    assert exc.value.code == 2
    assert "--jit" in capsys.readouterr().err
