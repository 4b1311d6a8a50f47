"""Scalar root finding and minimization: Brent's methods, without importing scipy.optimize.

``scipy.optimize`` takes ~0.5 s to import (it loads scipy.sparse, linalg and the linear
programming solvers); toptrack needs only two scalar routines from it, so it carries them:

* :func:`brentq` — Brent's root bracketing method (inverse quadratic interpolation, secant and
  bisection), the algorithm of scipy's ``brentq`` (its C source, ``brentq.c``), with the same
  arguments and stopping rule: ``|x − x*| ≤ xtol + rtol·|x|`` (half of it, per iteration).
* :func:`minimize_bounded` — Brent's golden-section/parabolic minimization on an interval,
  the algorithm of scipy's ``minimize_scalar(method="bounded")`` (``fminbound``).

The iteration of :func:`brentq` is one function, :func:`brent_advance`, on a work array, so the
compiled kernel (``toptrack.solver.kernel``) runs the same code under numba.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

__all__ = [
    "BRENT_WORK",
    "brent_advance",
    "brent_work",
    "brentq",
    "brentq_or_bisect",
    "minimize_bounded",
]

_EPS = 2.220446049250313e-16

BRENT_WORK = 10
"""Length of Brent's work array: ``xpre, xcur, xblk, fpre, fcur, fblk, spre, scur, xtol,
rtol``."""


def brent_work(
    w: Any, xa: float, xb: float, fa: float, fb: float, xtol: float, rtol: float
) -> None:
    """Fill the work array ``w`` for a bracket ``[xa, xb]`` with values ``fa, fb`` of opposite
    signs (or one of them 0)."""
    w[0], w[1], w[2] = xa, xb, 0.0
    w[3], w[4], w[5] = fa, fb, 0.0
    w[6], w[7] = 0.0, 0.0
    w[8], w[9] = xtol, rtol


def brent_advance(w: Any) -> bool:
    """One iteration of Brent's method on the work array ``w`` (a list of floats, or a numpy
    array of :data:`BRENT_WORK` under numba), whose ``w[4]`` is the value
    at the current point ``w[1]``.  Returns ``True`` when converged (the root is ``w[1]``);
    else ``w[1]`` is the next point, and the caller stores its value in ``w[4]``."""
    xpre, xcur, xblk = w[0], w[1], w[2]
    fpre, fcur, fblk = w[3], w[4], w[5]
    spre, scur = w[6], w[7]
    xtol, rtol = w[8], w[9]
    if fpre != 0.0 and fcur != 0.0 and ((fpre < 0.0) != (fcur < 0.0)):
        xblk = xpre
        fblk = fpre
        spre = xcur - xpre
        scur = spre
    if abs(fblk) < abs(fcur):
        xpre = xcur
        xcur = xblk
        xblk = xpre
        fpre = fcur
        fcur = fblk
        fblk = fpre
    delta = 0.5 * (xtol + rtol * abs(xcur))
    sbis = 0.5 * (xblk - xcur)
    done = fcur == 0.0 or abs(sbis) < delta
    if not done:
        if abs(spre) > delta and abs(fcur) < abs(fpre):
            if xpre == xblk:  # secant
                stry = -fcur * (xcur - xpre) / (fcur - fpre)
            else:  # inverse quadratic interpolation
                dpre = (fpre - fcur) / (xpre - xcur)
                dblk = (fblk - fcur) / (xblk - xcur)
                stry = -fcur * (fblk * dblk - fpre * dpre) / (dblk * dpre * (fblk - fpre))
            if 2.0 * abs(stry) < min(abs(spre), 3.0 * abs(sbis) - delta):
                spre = scur
                scur = stry
            else:
                spre = sbis
                scur = sbis
        else:
            spre = sbis
            scur = sbis
        xpre = xcur
        fpre = fcur
        if abs(scur) > delta:
            xcur += scur
        else:
            xcur += delta if sbis > 0.0 else -delta
    w[0], w[1], w[2] = xpre, xcur, xblk
    w[3], w[4], w[5] = fpre, fcur, fblk
    w[6], w[7] = spre, scur
    return bool(done)


def brentq(
    f: Callable[[float], float],
    a: float,
    b: float,
    xtol: float = 2e-12,
    rtol: float = 4 * _EPS,
    maxiter: int = 100,
) -> float:
    """A root of ``f`` in ``[a, b]``, where ``f(a)`` and ``f(b)`` differ in sign (or one is 0),
    to ``xtol + rtol·|x|``.

    Raises ``ValueError`` if they do not or if ``f`` returns NaN, ``RuntimeError`` if
    ``maxiter`` iterations do not converge (scipy's defaults and behaviour)."""
    if not (xtol > 0):
        raise ValueError(f"xtol must be positive, got {xtol!r}")
    if not (rtol >= 4 * _EPS):
        raise ValueError(f"rtol must be at least 4 ε, got {rtol!r}")
    fa, fb = float(f(a)), float(f(b))
    if math.isnan(fa) or math.isnan(fb):
        raise ValueError(f"f(a) = {fa!r}, f(b) = {fb!r}: Brent's method cannot start on NaN")
    if fa == 0.0:
        return float(a)
    if fb == 0.0:
        return float(b)
    if (fa < 0.0) == (fb < 0.0):  # (not fa·fb > 0, which underflows)
        raise ValueError(f"f(a) = {fa!r} and f(b) = {fb!r} must have different signs")
    w = [0.0] * BRENT_WORK
    brent_work(w, float(a), float(b), fa, fb, float(xtol), float(rtol))
    for _ in range(maxiter):
        if brent_advance(w):
            return float(w[1])
        value = float(f(w[1]))
        if math.isnan(value):
            raise ValueError(f"f({w[1]!r}) is NaN: Brent's method cannot continue")
        w[4] = value
    raise RuntimeError(f"Brent's method did not converge in {maxiter} iterations")


def brentq_or_bisect(
    f: Callable[[float], float], a: float, b: float, xtol: float, rtol: float = 4 * _EPS
) -> float:
    """:func:`brentq`, and where its 100 iterations do not converge, bisection of ``[a, b]``
    to the same tolerance (``ValueError`` as :func:`brentq`'s).  Brent's interpolation steps
    crawl towards a root of even order with a sign change (``(s − c)·|s − c|``: the inertia
    of a row through a cusp of ``q‴``), and its guarantee is only of ~(log₂ (b − a)/xtol)²
    iterations; bisection needs log₂ of it."""
    try:
        return brentq(f, a, b, xtol=xtol, rtol=rtol)
    except RuntimeError:
        pass
    fa = float(f(a))
    for _ in range(2000):
        mid = 0.5 * (a + b)
        if b - a <= xtol + rtol * abs(mid) or mid in (a, b):
            return mid
        fm = float(f(mid))
        if math.isnan(fm):
            raise ValueError(f"f({mid!r}) is NaN: bisection cannot continue")
        if fm == 0.0:
            return mid
        if (fm < 0.0) == (fa < 0.0):
            a, fa = mid, fm
        else:
            b = mid
    return 0.5 * (a + b)


def minimize_bounded(
    f: Callable[[float], float], a: float, b: float, xatol: float = 1e-5, maxiter: int = 500
) -> tuple[float, float]:
    """A local minimizer ``x`` of ``f`` on ``[a, b]`` and ``f(x)``, by Brent's method (golden
    sections and parabolic steps) to ``xatol``, with at most ``maxiter`` evaluations of ``f``,
    all inside ``(a, b)`` (at ``a`` itself when ``a == b``)."""
    if a > b:
        raise ValueError(f"the bounds must satisfy a <= b, got {a!r}, {b!r}")
    sqrt_eps = math.sqrt(2.2e-16)  # (scipy's constant)
    golden = 0.5 * (3.0 - math.sqrt(5.0))
    fulc = a + golden * (b - a)
    nfc = xf = fulc
    rat = e = 0.0
    x = xf
    fx = float(f(x))
    ffulc = fnfc = fx
    xm = 0.5 * (a + b)
    tol1 = sqrt_eps * abs(xf) + xatol / 3.0
    tol2 = 2.0 * tol1
    for _ in range(maxiter - 1):  # (maxiter evaluations of f in all, as scipy's maxfun)
        if abs(xf - xm) <= (tol2 - 0.5 * (b - a)):
            break
        golden_step = True
        if abs(e) > tol1:  # try a parabola
            golden_step = False
            r = (xf - nfc) * (fx - ffulc)
            q = (xf - fulc) * (fx - fnfc)
            p = (xf - fulc) * q - (xf - nfc) * r
            q = 2.0 * (q - r)
            if q > 0.0:
                p = -p
            q = abs(q)
            r = e
            e = rat
            if (abs(p) < abs(0.5 * q * r)) and (p > q * (a - xf)) and (p < q * (b - xf)):
                rat = p / q
                x = xf + rat
                if ((x - a) < tol2) or ((b - x) < tol2):
                    rat = tol1 if xm - xf >= 0 else -tol1
            else:
                golden_step = True
        if golden_step:
            e = (a - xf) if xf >= xm else (b - xf)
            rat = golden * e
        x = xf + (math.copysign(1.0, rat) if rat != 0.0 else 1.0) * max(abs(rat), tol1)
        fu = float(f(x))
        if fu <= fx:
            if x >= xf:
                a = xf
            else:
                b = xf
            fulc, ffulc = nfc, fnfc
            nfc, fnfc = xf, fx
            xf, fx = x, fu
        else:
            if x < xf:
                a = x
            else:
                b = x
            if (fu <= fnfc) or (nfc == xf):
                fulc, ffulc = nfc, fnfc
                nfc, fnfc = x, fu
            elif fu <= ffulc or fulc in (xf, nfc):
                fulc, ffulc = x, fu
        xm = 0.5 * (a + b)
        tol1 = sqrt_eps * abs(xf) + xatol / 3.0
        tol2 = 2.0 * tol1
    return xf, fx
