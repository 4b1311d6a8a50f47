"""The ``toptrack`` command line.

Exit codes: 0 — solved (status ``optimal``); 1 — no optimal motion (``infeasible``,
``failed``: the summary says where and why); 2 — bad input (one line on stderr);
3 — internal error (one line on stderr; set ``TOPTRACK_DEBUG=1`` for the traceback).
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
from collections.abc import Sequence
from typing import NoReturn

from . import __version__
from .errors import InputError

__all__ = ["main"]


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> NoReturn:
        print(f"toptrack: error: {message} (see toptrack --help)", file=sys.stderr)
        raise SystemExit(2)


def _parser() -> argparse.ArgumentParser:
    parser = _Parser(
        prog="toptrack", description="Time-optimal motion along a prescribed trajectory."
    )
    parser.add_argument("--version", action="version", version=f"toptrack {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)
    solve = sub.add_parser("solve", help="solve a problem file (YAML)")
    solve.add_argument("file", metavar="FILE", help="problem file")
    solve.add_argument("--json", action="store_true", help="print one JSON object")
    solve.add_argument("--csv", metavar="OUT", help="write t, q, q_dot, q_ddot, Q samples")
    solve.add_argument(
        "--rate",
        type=float,
        metavar="HZ",
        default=None,
        help="sampling rate of --csv in Hz (default 1000)",
    )
    solve.add_argument("--plot", metavar="OUT", help="draw the phase plane and Q_j(t) (.png)")
    solve.add_argument(
        "--rtol", type=float, default=None, help="integrator tolerance (default 1e-10)"
    )
    solve.add_argument(
        "--method",
        choices=("verner98", "dop853"),
        default=None,
        help="Runge–Kutta pair (default verner98)",
    )
    jit_help = (
        "compiled inner loop: auto (default: the numpy path for problems of up to 40 "
        "integration steps, where loading the compiled kernel, ~0.5 s, would cost more than "
        "it saves), on, off"
    )
    solve.add_argument("--jit", choices=("auto", "on", "off"), default="auto", help=jit_help)
    solve.add_argument(
        "--no-simulate",
        action="store_true",
        help="skip the forward simulation of the equations of motion",
    )
    solve.add_argument(
        "--no-cache",
        action="store_true",
        help="parse FILE afresh, without the on-disk cache of problems given by equations "
        "($TOPTRACK_CACHE_DIR, else ~/.cache/toptrack; see README)",
    )
    paper = sub.add_parser("paper", help="reproduce the seed paper's example (Section 5)")
    paper.add_argument(
        "--outdir",
        default="toptrack-paper",
        help="directory for the figures (default ./toptrack-paper)",
    )
    paper.add_argument("--json", action="store_true", help="print one JSON object")
    paper.add_argument("--no-plots", action="store_true", help="do not draw the figures")
    paper.add_argument("--jit", choices=("auto", "on", "off"), default="auto", help=jit_help)
    return parser


def _solve(args: argparse.Namespace) -> int:
    from .io.output import check_writable, write_csv
    from .io.problem_file import load
    from .optimize import solve

    if args.rate is not None and args.csv is None:
        raise InputError("--rate", "is only used with --csv", args.rate)
    rate = 1000.0 if args.rate is None else args.rate
    if not (rate > 0 and math.isfinite(rate)):
        raise InputError("--rate", "must be a positive number of samples per second", rate)
    if args.csv is not None:
        check_writable(args.csv, "--csv")
    if args.plot is not None:
        check_writable(args.plot, "--plot")
        if os.path.splitext(args.plot)[1].lower() not in (".png", ".pdf", ".svg"):
            raise InputError("--plot", "must end in .png, .pdf or .svg", args.plot)
    problem = load(args.file, cache=not args.no_cache)
    options: dict[str, object] = {}
    for key in ("rtol", "method"):
        value = getattr(args, key)
        if value is None:
            value = problem.metadata.get(key)
        if value is not None:
            options[key] = value
    solution = solve(
        problem,
        simulate=not args.no_simulate,
        jit=args.jit,
        **options,  # type: ignore[arg-type]
    )
    if solution.status == "optimal":
        if args.csv is not None:
            try:
                samples = solution.sample(rate)
            except InputError as exc:
                raise exc.with_prefix("--") from None
            write_csv(args.csv, samples)
        if args.plot is not None:
            from .plot import plot_solution

            plot_solution(solution, args.plot)
    if args.json:
        print(json.dumps(solution.to_dict(), indent=2, allow_nan=False))
    else:
        print(f"problem: {problem.name or args.file}")
        print(solution.summary())
        if solution.status == "optimal":
            if args.csv is not None:
                print(f"wrote {args.csv} ({rate:g} Hz)")
            if args.plot is not None:
                print(f"wrote {args.plot}")
    unwritten = [flag for flag, value in (("--csv", args.csv), ("--plot", args.plot)) if value]
    if solution.status != "optimal" and unwritten:
        print(f"toptrack: no optimal motion: {', '.join(unwritten)} not written", file=sys.stderr)
    return 0 if solution.status == "optimal" else 1


def _paper(args: argparse.Namespace) -> int:
    from .paper import run_paper

    outdir = None if args.no_plots else args.outdir
    if outdir is not None:
        parent = os.path.dirname(os.path.abspath(outdir))
        if not os.path.isdir(parent):
            raise InputError("--outdir", "its parent directory does not exist", outdir)
        if os.path.exists(outdir) and not os.path.isdir(outdir):
            raise InputError("--outdir", "exists and is not a directory", outdir)
    text, report = run_paper(outdir, jit=args.jit)
    if args.json:
        print(json.dumps(report, indent=2, allow_nan=False))
    else:
        print("toptrack reproduces the seed paper's example (Section 5)\n")
        print(text)
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``toptrack`` console script."""
    args = _parser().parse_args(argv)
    try:
        if args.command == "solve":
            return _solve(args)
        return _paper(args)
    except InputError as exc:
        print(f"toptrack: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("toptrack: interrupted", file=sys.stderr)
        return 130
    except Exception as exc:  # never a traceback for users
        if os.environ.get("TOPTRACK_DEBUG"):
            raise
        text = " ".join(str(exc).split())
        print(f"toptrack: internal error: {type(exc).__name__}: {text}", file=sys.stderr)
        return 3


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
