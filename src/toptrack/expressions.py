"""String expressions (sympy syntax) and their compilation to vectorized numpy functions.

Expressions are parsed *without* ``eval``: the text is parsed by Python's :mod:`ast` and only
numbers, names the caller allows (coordinates, parameters), the constants ``pi`` and ``E``,
arithmetic (``+ - * / **``; ``^`` is read as ``**``) and a fixed list of elementary
functions are accepted.  Anything else is an :class:`~toptrack.errors.ExpressionError` naming
the field.

:func:`compile_function` turns sympy expressions into a plain Python function over numpy
arrays (common subexpressions eliminated, batched over leading axes), so no sympy is involved
at solve time.
"""

from __future__ import annotations

import ast
import keyword
import math
from collections.abc import Callable, Mapping, Sequence
from typing import Any

import numpy as np
import sympy as sp

from .errors import ExpressionError, InputError
from .generated import GeneratedFunction

__all__ = [
    "FUNCTIONS",
    "check_name",
    "compile_function",
    "evaluate_number",
    "parse_expression",
]

FUNCTIONS: dict[str, Any] = {
    "sin": sp.sin,
    "cos": sp.cos,
    "tan": sp.tan,
    "cot": sp.cot,
    "sec": sp.sec,
    "csc": sp.csc,
    "asin": sp.asin,
    "acos": sp.acos,
    "atan": sp.atan,
    "atan2": sp.atan2,
    "sinh": sp.sinh,
    "cosh": sp.cosh,
    "tanh": sp.tanh,
    "asinh": sp.asinh,
    "acosh": sp.acosh,
    "atanh": sp.atanh,
    "exp": sp.exp,
    "log": sp.log,
    "sqrt": sp.sqrt,
    "abs": sp.Abs,
    "Abs": sp.Abs,
    "sign": sp.sign,
    "Min": sp.Min,
    "Max": sp.Max,
}
CONSTANTS: dict[str, Any] = {"pi": sp.pi, "E": sp.E}


def check_name(name: Any, field: str) -> str:
    """Validate a user-chosen symbol name (coordinate or parameter)."""
    if not isinstance(name, str) or not name.isidentifier():
        raise ExpressionError(field, "must be an identifier (letters, digits, _)", name)
    if keyword.iskeyword(name) or name.startswith("_"):
        raise ExpressionError(field, "is a reserved name", name)
    if name in FUNCTIONS or name in CONSTANTS:
        raise ExpressionError(field, "clashes with a built-in function or constant", name)
    return name


_BINOPS: dict[type, Callable[[Any, Any], Any]] = {
    ast.Add: lambda a, b: a + b,
    ast.Sub: lambda a, b: a - b,
    ast.Mult: lambda a, b: a * b,
    ast.Div: lambda a, b: a / b,
    ast.Pow: lambda a, b: a**b,
}


def _power(base: Any, exponent: Any) -> Any:
    """``base ** exponent``; numeric powers that would be astronomically large (sympy keeps
    integers exact: ``10**10**10`` would never finish) are evaluated in floating point."""
    if isinstance(base, sp.Number) and isinstance(exponent, sp.Number):
        b, e = float(base), float(exponent)
        exact = (
            isinstance(base, sp.Integer)
            and isinstance(exponent, sp.Integer)
            and (b == 0 or abs(e) * math.log10(max(abs(b), 2.0)) < 300)
        )
        if not exact:
            try:
                return sp.Float(math.pow(b, e), 17)
            except (OverflowError, ValueError):
                return sp.zoo  # reported below as not finite
    return base**exponent


def parse_expression(
    value: Any, field: str, symbols: Mapping[str, sp.Symbol] | None = None
) -> sp.Expr:
    """Parse a number or a string expression into a sympy expression.

    ``symbols`` maps the names the expression may use (coordinates, parameters) to sympy
    symbols.  Raises :class:`ExpressionError` naming ``field`` on anything else.
    """
    names = dict(symbols or {})
    if isinstance(value, bool) or value is None:
        raise ExpressionError(field, "expected a number or an expression string", value)
    if isinstance(value, int | float):
        if isinstance(value, float) and math.isnan(value):
            raise ExpressionError(field, "is not a number", value)
        return sp.Integer(value) if isinstance(value, int) else sp.Float(value, 17)
    if isinstance(value, sp.Basic):
        unknown = sorted(str(s) for s in value.free_symbols if str(s) not in names)
        if unknown:
            raise ExpressionError(field, f"uses unknown name(s) {', '.join(unknown)}", value)
        return sp.sympify(value)
    if not isinstance(value, str):
        raise ExpressionError(field, "expected a number or an expression string", value)
    text = value.strip()
    if not text:
        raise ExpressionError(field, "is an empty expression", value)
    try:
        tree = ast.parse(text.replace("^", "**"), mode="eval")
    except SyntaxError:
        raise ExpressionError(field, "is not a valid expression", value) from None

    def build(node: ast.AST) -> Any:
        if isinstance(node, ast.Constant):
            if isinstance(node.value, bool) or not isinstance(node.value, int | float):
                raise ExpressionError(field, f"has an invalid constant {node.value!r}", value)
            if isinstance(node.value, int):
                return sp.Integer(node.value)
            return sp.Float(node.value, 17)
        if isinstance(node, ast.Name):
            if node.id in names:
                return names[node.id]
            if node.id in CONSTANTS:
                return CONSTANTS[node.id]
            if node.id in FUNCTIONS:
                raise ExpressionError(field, f"function {node.id} must be called", value)
            allowed = ", ".join(sorted(names)) or "none"
            raise ExpressionError(
                field, f"uses unknown name {node.id!r} (names allowed here: {allowed})", value
            )
        if isinstance(node, ast.BinOp) and type(node.op) in _BINOPS:
            left, right = build(node.left), build(node.right)
            if isinstance(node.op, ast.Pow):
                return _power(left, right)
            return _BINOPS[type(node.op)](left, right)
        if isinstance(node, ast.UnaryOp) and isinstance(node.op, ast.USub | ast.UAdd):
            operand = build(node.operand)
            return -operand if isinstance(node.op, ast.USub) else operand
        if isinstance(node, ast.Call):
            if not isinstance(node.func, ast.Name) or node.func.id not in FUNCTIONS:
                name = ast.unparse(node.func)
                raise ExpressionError(
                    field,
                    f"calls {name!r}, which is not an allowed function (allowed: "
                    f"{', '.join(sorted(FUNCTIONS))})",
                    value,
                )
            if node.keywords:
                raise ExpressionError(field, "keyword arguments are not allowed", value)
            args = [build(a) for a in node.args]
            try:
                return FUNCTIONS[node.func.id](*args)
            except (TypeError, ValueError) as exc:
                raise ExpressionError(field, f"bad call of {node.func.id}: {exc}", value) from None
        raise ExpressionError(field, f"uses unsupported syntax ({type(node).__name__})", value)

    try:
        result = build(tree.body)
    except ZeroDivisionError:
        raise ExpressionError(field, "divides by zero", value) from None
    expr = sp.sympify(result)
    if expr.has(sp.zoo, sp.nan) or expr.has(sp.I):
        raise ExpressionError(field, "is not a finite real expression", value)
    return expr


def evaluate_number(
    value: Any,
    field: str,
    parameters: Mapping[str, float] | None = None,
    *,
    allow_infinite: bool = False,
) -> float:
    """A number or an expression of the ``parameters`` (and ``pi``), evaluated to a float."""
    params = dict(parameters or {})
    if isinstance(value, int | float) and not isinstance(value, bool):
        number = float(value)
    elif isinstance(value, str) and value.strip().lower() in {
        ".inf",
        "inf",
        "+inf",
        "-inf",
        "-.inf",
        "infinity",
    }:
        number = -math.inf if value.strip().startswith("-") else math.inf
    else:
        symbols = {name: sp.Symbol(name) for name in params}
        expr = parse_expression(value, field, symbols)
        expr = expr.subs({symbols[k]: v for k, v in params.items()})
        try:
            number = float(sp.N(expr, 17))
        except (TypeError, ValueError):
            raise ExpressionError(field, "does not evaluate to a real number", value) from None
    if math.isnan(number):
        raise InputError(field, "is not a number", value)
    if math.isinf(number) and not allow_infinite:
        raise InputError(field, "must be finite", value)
    return number


def compile_function(
    name: str,
    args: Sequence[Sequence[sp.Symbol]],
    outputs: Sequence[sp.Expr],
    shape: tuple[int, ...],
) -> GeneratedFunction:
    """Compile sympy ``outputs`` into a vectorized numpy function.

    ``args`` lists the symbol vectors of the function's arguments: the function is called as
    ``f(x1, x2, ...)`` with arrays whose *last* axis holds those symbols' values, and returns
    an array of shape ``broadcast(leading axes) + shape`` (C order over ``outputs``).
    """
    if int(np.prod(shape, dtype=int)) != len(outputs):
        raise ValueError("compile_function: shape does not match the number of outputs")
    safe: dict[sp.Symbol, sp.Symbol] = {}
    lines = [f"def {name}({', '.join(f'_arg{k}' for k in range(len(args)))}):"]
    for k, vec in enumerate(args):
        lines.append(f"    _arg{k} = numpy.asarray(_arg{k}, dtype=float)")
        for i, sym in enumerate(vec):
            s = sp.Symbol(f"_a{k}_{i}")
            safe[sym] = s
            lines.append(f"    {s} = _arg{k}[..., {i}]")
    exprs = [sp.sympify(e).xreplace(safe) for e in outputs]
    replacements, reduced = sp.cse(exprs, symbols=sp.numbered_symbols("_c"))
    from sympy.printing.numpy import NumPyPrinter

    printer = NumPyPrinter({"fully_qualified_modules": True, "allow_unknown_functions": False})
    for sym, expr in replacements:
        lines.append(f"    {sym} = {printer.doprint(expr)}")
    lead = ", ".join(f"_arg{k}.shape[:-1]" for k in range(len(args)))
    lines.append(f"    _lead = numpy.broadcast_shapes({lead})" if args else "    _lead = ()")
    lines.append(f"    _out = numpy.empty(_lead + {tuple(shape)!r})")
    for flat, expr in enumerate(reduced):
        index = np.unravel_index(flat, shape) if shape else ()
        idx = ", ".join(str(int(i)) for i in index)
        lines.append(f"    _out[..., {idx}] = {printer.doprint(expr)}")
    lines.append("    return _out")
    return GeneratedFunction(name, "\n".join(lines))
