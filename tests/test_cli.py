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


def test_json_output_has_the_documented_fields(capsys) -> None:  # type: ignore[no-untyped-def]
    assert main(["solve", CASE_B, "--json", "--no-simulate"]) == 0
    report = json.loads(capsys.readouterr().out)
    assert report["status"] == "optimal"
    assert report["duration"] == pytest.approx(1.0603582, abs=1e-6)
    kinds = [e["kind"] for e in report["events"]]
    assert kinds == ["saturation", "switch"]
    for e in report["events"]:
        assert set(e) == {"t", "s", "kind", "detail"}
    assert 0 <= report["max_force_violation"] < 1e-12
    assert report["max_path_residual"] < 1e-10
    assert "simulation" not in report


def test_csv_and_plot_are_written(tmp_path, capsys) -> None:  # type: ignore[no-untyped-def]
    out_csv, out_png = tmp_path / "traj.csv", tmp_path / "fig.png"
    assert (
        main(["solve", CASE_B, "--csv", str(out_csv), "--rate", "250", "--plot", str(out_png)]) == 0
    )
    text = capsys.readouterr().out
    assert "minimum time t1 = 1.06035" in text and "simulation of the equations" in text
    with open(out_csv) as fh:
        rows = list(csv.reader(fh))
    assert rows[0] == ["t", "q1", "q2", "q1_dot", "q2_dot", "q1_ddot", "q2_ddot", "Q_q1", "Q_q2"]
    table = np.array(rows[1:], dtype=float)
    np.testing.assert_allclose(np.diff(table[:, 0]), 1 / 250, rtol=1e-9)
    assert table[-1, 0] >= 1.0603582 > table[-2, 0]
    assert np.all(np.abs(table[:, 7]) <= 3.0 * (1 + 1e-12))
    assert np.all(np.abs(table[:, 8]) <= 0.65 * (1 + 1e-12))
    assert out_png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert oct(os.stat(out_png).st_mode & 0o777) != oct(0o600)  # not mkstemp's private mode


def test_infeasible_problem_exits_1_with_the_reason(tmp_path, capsys) -> None:  # type: ignore[no-untyped-def]
    problem = tmp_path / "pendulum.yaml"
    problem.write_text("""
system: {coordinates: [q], mass_matrix: [["1"]], potential: "1 - cos(q)"}
path: {constraints: [], start: {q: [1.0]}, end: {q: [1.2]}}
limits: {torque: [0.8]}
""")
    assert main(["solve", str(problem), "--json"]) == 1
    report = json.loads(capsys.readouterr().out)
    assert report["status"] == "infeasible"
    assert report["location"] == {"s": 1.0, "limit": "Q1"}
    assert "hold the system at rest" in report["message"]


def test_paper_command_prints_the_comparison_and_writes_figures(tmp_path, capsys) -> None:  # type: ignore[no-untyped-def]
    outdir = tmp_path / "figs"
    assert main(["paper", "--outdir", str(outdir)]) == 0
    text = capsys.readouterr().out
    assert "(a) minimum time t1 [s]                1.042               1.041626" in text
    assert "(b) minimum time t1 [s]                1.069               1.060358" in text
    assert "contradicts" in text
    assert sorted(os.listdir(outdir)) == ["paper_case_a.png", "paper_case_b.png"]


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
