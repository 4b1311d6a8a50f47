"""Figures: the phase plane (seed paper Fig. 3) and the generalized forces (Fig. 5a/5b); with
DC drives also each drive's voltage, back-EMF and current.

matplotlib is an optional dependency (``pip install 'toptrack[plot]'``); it is imported only
here, and only the object-oriented API is used (no global pyplot state).
"""

from __future__ import annotations

import os
from typing import IO, Any

import numpy as np

from .errors import InputError
from .io.output import write_atomic
from .solution import Solution

__all__ = ["plot_solution"]


def _curve_points(curve: Any, path: Any) -> tuple[np.ndarray, np.ndarray]:
    xs, ys = [], []
    for step in curve.steps():
        t = np.linspace(step.t0, step.t1, 24)
        y = step(t).reshape(2, -1)
        xs.append(path.progress(curve.origin + y[0]))
        ys.append(y[1])
    if not xs:
        return np.zeros(0), np.zeros(0)
    return np.concatenate(xs), np.concatenate(ys)


def _drive_panels(solution: Solution, samples: Any, bounds: dict[str, Any], axes: Any) -> None:
    """Per joint: the drive voltage U (with ±U_max), the back-EMF k_e N q̇, and on a second
    axis the armature current i (with ±I_max)."""
    coords = solution.problem.system.coordinates
    for j, ax in enumerate(axes):
        ax.plot(samples.t, samples.voltage[:, j], color="C0", label=f"U{j + 1} [V]")
        ax.plot(samples.t, samples.back_emf[:, j], color="C2", ls="--", label="back-EMF [V]")
        lo, hi = bounds.get(f"U{j + 1}", (-np.inf, np.inf))
        for b in (lo, hi):
            if np.isfinite(b):
                ax.axhline(b, color="C3", ls="--", lw=0.8)
        ax.set_ylabel(f"drive {j + 1} ({coords[j]}) [V]")
        ax.grid(alpha=0.3)
        twin = ax.twinx()
        twin.plot(samples.t, samples.current[:, j], color="C1", label=f"I{j + 1} [A]")
        lo, hi = bounds.get(f"I{j + 1}", (-np.inf, np.inf))
        top = float(np.max(np.abs(samples.current[:, j]), initial=0.0))
        for b in (lo, hi):
            if np.isfinite(b):
                twin.axhline(b, color="C1", ls=":", lw=0.8)
                top = max(top, abs(float(b)))
        if top > 0:
            twin.set_ylim(-1.1 * top, 1.1 * top)
        twin.set_ylabel("current [A]")
        lines = ax.get_lines()[:2] + twin.get_lines()[:1]
        ax.legend(lines, [ln.get_label() for ln in lines], fontsize=8, loc="upper right")
        for e in solution.events:
            ax.axvline(e.t, color="0.6", ls=":", lw=0.8)


def plot_solution(solution: Solution, filename: str, *, title: str | None = None) -> None:
    """Draw the phase plane and each ``Q_j(t)`` with ``±C_j``; write ``filename`` (PNG, PDF,
    SVG by extension)."""
    try:
        from matplotlib.backends.backend_agg import FigureCanvasAgg
        from matplotlib.figure import Figure
    except ImportError:
        raise InputError(
            "--plot", "needs matplotlib: pip install 'toptrack[plot]'", filename
        ) from None
    problem = solution.problem
    path = problem.path
    n = problem.system.n
    drives = problem.drives
    rows = 1 + n + (n if drives is not None else 0)
    fig = Figure(figsize=(9.0, 3.0 + 2.2 * (rows - 1)), layout="constrained")
    FigureCanvasAgg(fig)
    axes = fig.subplots(rows, 1)
    ax = axes[0]
    name = path.progress_name
    drawn: set[int] = set()
    for curve in solution.curves:
        style = "C0" if curve.direction > 0 else "C1"
        label = (
            "forward curves (maximum s̈)" if curve.direction > 0 else "backward curves (minimum s̈)"
        )
        x, y = _curve_points(curve, path)
        ax.plot(
            x, y, color=style, lw=1.0, ls="--", label=None if curve.direction in drawn else label
        )
        drawn.add(curve.direction)
    if solution.curves:
        s_grid = np.linspace(path.s_start, path.s_end, 800)
        from .solver.switch_points import boundary_profile

        prof = boundary_profile(problem.projected_limits(), s_grid)
        top = np.where(np.isfinite(prof.value), prof.value, np.nan)
        ax.plot(path.progress(s_grid), top, color="0.5", lw=1.0, label="maximum velocity curve")
    if solution.trajectory is not None:
        t = np.linspace(0.0, solution.trajectory.duration, 600)
        s, sd, _ = solution.trajectory.time_law.evaluate(t)
        ax.plot(path.progress(s), sd, color="k", lw=2.0, alpha=0.6, label="optimal")
        for e in solution.events:
            st, sdt, _ = solution.trajectory.time_law.evaluate(np.array([e.t]))
            marker = "o" if e.kind == "switch" else "s"
            ax.plot(
                path.progress(st),
                sdt,
                marker,
                color="C3" if e.kind == "switch" else "C2",
                label=f"{e.kind} t = {e.t:.4f} s",
            )
    ax.set_xlabel(f"progress σ = {name}")
    ax.set_ylabel("progress velocity (|dσ/dt|)")
    ax.set_title(
        title
        or (problem.name or "toptrack")
        + f" — status {solution.status}"
        + (f", t1 = {solution.duration:.6f} s" if solution.duration else "")
    )
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    if solution.trajectory is not None:
        samples = solution.trajectory.evaluate(np.linspace(0.0, solution.trajectory.duration, 1500))
        limits = problem.projected_limits()
        bounds = {
            nm: (lo, hi) for nm, lo, hi in zip(limits.names, limits.lo, limits.hi, strict=True)
        }
        for j in range(n):
            axj = axes[1 + j]
            axj.plot(samples.t, samples.force[:, j], color="C0")
            lo, hi = bounds.get(f"Q{j + 1}", (-np.inf, np.inf))
            for b in (lo, hi):
                if np.isfinite(b):
                    axj.axhline(b, color="C3", ls="--", lw=0.8)
            for e in solution.events:
                axj.axvline(e.t, color="0.6", ls=":", lw=0.8)
            axj.set_ylabel(f"Q{j + 1} ({problem.system.coordinates[j]})")
            axj.grid(alpha=0.3)
        if drives is not None:
            _drive_panels(solution, samples, bounds, axes[1 + n :])
        axes[-1].set_xlabel("t [s]")
    ext = os.path.splitext(filename)[1].lower().lstrip(".") or "png"
    if ext not in ("png", "pdf", "svg"):
        raise InputError("--plot", "must end in .png, .pdf or .svg", filename)

    def write(fh: IO[Any]) -> None:
        fig.savefig(fh, format=ext, dpi=130)

    write_atomic(filename, write, binary=True)
