"""Every example problem file runs through the CLI: it prints the duration, writes CSV samples
and a plot, and its result is verified (exit code 0 only for a verified optimal motion)."""

from __future__ import annotations

import csv
import glob
import json
import os
import subprocess
import sys

import pytest

from conftest import EXAMPLES

FILES = sorted(glob.glob(os.path.join(EXAMPLES, "*.yaml")))


@pytest.mark.slow
@pytest.mark.parametrize("path", FILES, ids=[os.path.basename(f) for f in FILES])
def test_example_solves_and_writes_csv_and_plot(path: str, tmp_path) -> None:  # type: ignore[no-untyped-def]
    pytest.importorskip("matplotlib")
    out_csv, out_png = tmp_path / "out.csv", tmp_path / "out.png"
    cmd = [sys.executable, "-m", "toptrack", "solve", path, "--json"]
    cmd += ["--csv", str(out_csv), "--rate", "500", "--plot", str(out_png)]
    run = subprocess.run(cmd, check=False, capture_output=True, text=True, timeout=600)
    assert run.returncode == 0, run.stderr + run.stdout[-2000:]
    result = json.loads(run.stdout)
    assert result["status"] == "optimal" and result["verified"]
    duration = result["duration"]
    with open(out_csv) as fh:
        rows = list(csv.reader(fh))
    times = [float(r[0]) for r in rows[1:]]
    assert times[0] == 0.0 and times[-1] >= duration > times[-2]
    assert out_png.stat().st_size > 10_000


def test_text_summary_prints_the_duration() -> None:
    path = os.path.join(EXAMPLES, "paper_case_a.yaml")
    cmd = [sys.executable, "-m", "toptrack", "solve", path, "--no-simulate"]
    text = subprocess.run(cmd, check=False, capture_output=True, text=True, timeout=600)
    assert text.returncode == 0
    assert "status: optimal" in text.stdout
    assert "minimum time t1 = 1.04162602" in text.stdout  # the YAML's rounded end points
