"""ruff (lint + format) and mypy must pass: part of the test suite so CI enforces them."""

from __future__ import annotations

import shutil
import subprocess
import sys

import pytest

from conftest import ROOT


def _tool(name: str) -> list[str]:
    exe = shutil.which(name, path=f"{sys.prefix}/bin") or shutil.which(name)
    if exe is None:
        pytest.fail(f"{name} is not installed (pip install -e '.[test]')")
    return [exe]


@pytest.mark.slow
@pytest.mark.parametrize(
    ("tool", "args"),
    [
        ("ruff", ["check", "src", "tests", "benchmarks"]),
        ("ruff", ["format", "--check", "src", "tests", "benchmarks"]),
        ("mypy", []),
    ],
    ids=["ruff-check", "ruff-format", "mypy"],
)
def test_tool_passes(tool: str, args: list[str]) -> None:
    res = subprocess.run(
        [*_tool(tool), *args], cwd=ROOT, check=False, capture_output=True, text=True
    )
    assert res.returncode == 0, res.stdout + res.stderr
