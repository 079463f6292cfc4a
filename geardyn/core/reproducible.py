"""Rounding at the source: numbers from platform-dependent numerics become reproducible.

Everything committed under ``generated/`` must be byte-identical on any machine with the
pinned SymPy and CasADi.  IEEE-754 ``+ - * /`` and ``sqrt`` are correctly rounded, so
arithmetic on the parsed input numbers gives the same bits everywhere.  Transcendental
functions (libm ``cos``, ``tan``, ``atan2``, ``pow``, ...), LAPACK (eigenvalues, solves), FFTs
and iterative solvers are not: their last bits depend on the libm, the BLAS and the CPU
(an eigenvalue of the two-stage model was ``895.5636208049053`` on one machine and
``895.5636208048793`` on another, 2.9e-14 apart).  Such a value is rounded where it is
computed, before it enters SymPy, a parameter vector, the manifest or a report:

* model constants (:data:`MODEL_DIGITS` = 9 significant digits): cos(pressure angle) in the base radii, contact
  ratios, the smoothed rectangular window's constants and cycle mean, Rayleigh coefficients,
  and the Fourier coefficients of the tabulated and geometry mesh-stiffness laws
  (:func:`fourier_coefficients`);
* audit values of the source cross-check (:data:`REPORT_DIGITS` = 6 significant digits; the
  source prints 3 to 4): natural frequencies, and every float written to ``crosscheck.json``
  and ``crosscheck.md`` (:func:`round_floats`).

Everything downstream of a rounded value is IEEE arithmetic on exact decimals, hence the
same everywhere.  Rounding is not robust for a value that lies within its platform noise of
a rounding boundary (half a unit of the last kept digit); the chance of that is about
2 x noise / step per value (noise <= 1e-13 relative, step >= 1e-9 relative for 9 digits:
<= 2e-4).  ``tests/test_reproducible.py`` perturbs every LAPACK, FFT and libm result by a
few ulps and checks that the regenerated artefacts keep their bytes, and checks that every
rounded value of the committed built-in models lies clear of its rounding boundary.
"""
from __future__ import annotations

import ast
import hashlib
import json
import math

MODEL_DIGITS = 9
REPORT_DIGITS = 6


def round_sig(x: float, digits: int) -> float:
    """x rounded to `digits` significant decimal digits (correctly rounded; -0.0 becomes 0.0).

    Non-finite values are returned unchanged (the callers' validation reports them).
    """
    x = float(x)
    if x == 0.0 or not math.isfinite(x):
        return x + 0.0
    return float(f"{x:.{digits - 1}e}") + 0.0


def round_decimals(x: float, decimals: int) -> float:
    """x rounded to `decimals` decimal places (negative: to tens, hundreds, ...); -0.0 becomes 0.0."""
    x = float(x)
    if not math.isfinite(x):
        return x
    return round(x, decimals) + 0.0


def decimal_exponent(x: float) -> int:
    """The exponent e of x = d.ddd x 10^e, read from its decimal representation (no libm log10)."""
    return int(f"{abs(float(x)):e}".split("e")[1])


def round_model_constant(x: float) -> float:
    """A model constant computed by libm, LAPACK or an iteration, to :data:`MODEL_DIGITS` digits."""
    return round_sig(x, MODEL_DIGITS)


def fourier_coefficients(c0: complex, cn: list[complex]) -> tuple[float, list[tuple[float, float]]]:
    """Mean and (amplitude, phase) pairs of a real signal's complex Fourier coefficients, reproducibly.

    c0, cn are rfft(v)/N (cn = orders 1, 2, ...).  Rounded in Cartesian form, where FFT noise
    is uniform: the mean and the real and imaginary parts of every cn are rounded to one
    absolute grid, the last of :data:`MODEL_DIGITS` significant digits of the mean.  A harmonic
    whose coefficient rounds to zero has amplitude 0 and phase 0 (its phase would be noise).
    Amplitude 2|cn| and phase arg(cn) are then computed from the rounded, exact values and
    rounded to :data:`MODEL_DIGITS` significant digits (that only absorbs libm's last bit).
    """
    mean = round_sig(c0.real, MODEL_DIGITS)
    if mean == 0.0 or not math.isfinite(mean):
        raise ValueError("fourier_coefficients needs a signal with a non-zero finite mean")
    decimals = MODEL_DIGITS - 1 - decimal_exponent(mean)
    out = []
    for c in cn:
        re, im = round_decimals(c.real, decimals), round_decimals(c.imag, decimals)
        if re == 0.0 and im == 0.0:
            out.append((0.0, 0.0))
            continue
        out.append((round_sig(2.0 * math.hypot(re, im), MODEL_DIGITS), round_sig(math.atan2(im, re), MODEL_DIGITS)))
    return mean, out


def round_floats(obj, digits: int = REPORT_DIGITS):
    """A copy of a JSON-like structure with every float rounded to `digits` significant digits.

    bool and int are kept; dict keys are kept; tuples become lists (as JSON writes them).
    """
    if isinstance(obj, bool) or isinstance(obj, int) and not isinstance(obj, float):
        return obj
    if isinstance(obj, float):
        return round_sig(obj, digits)
    if isinstance(obj, dict):
        return {k: round_floats(v, digits) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [round_floats(v, digits) for v in obj]
    if hasattr(obj, "dtype") and getattr(obj, "shape", None) == ():  # a NumPy scalar
        return round_floats(obj.item(), digits)
    return obj


# ---------------------------------------------------------------------------
# source code as what it does, not how it is written (stdlib only: usable by any Python)
def _canonical_tree(node):
    """A JSON-able form of a syntax tree that is the same on every Python >= 3.11.

    Dropped: docstrings, and fields that are None or empty (so fields that newer Pythons add
    with an empty default, such as ``type_params``, do not count).  Adjacent string parts of an
    f-string are merged.  Positions are never included, so layout does not count.
    """
    if isinstance(node, ast.Constant):
        return ["Constant", type(node.value).__name__, repr(node.value)]
    if isinstance(node, ast.AST):
        out = {}
        for name in node._fields:
            v = getattr(node, name, None)
            if (name == "body" and isinstance(node, (ast.Module, ast.ClassDef, ast.FunctionDef, ast.AsyncFunctionDef))
                    and v and isinstance(v[0], ast.Expr) and isinstance(v[0].value, ast.Constant)
                    and isinstance(v[0].value.value, str)):
                v = v[1:]  # the docstring
            if name == "values" and isinstance(node, ast.JoinedStr):
                merged = []
                for part in v:
                    if isinstance(part, ast.Constant) and merged and isinstance(merged[-1], ast.Constant):
                        merged[-1] = ast.Constant(merged[-1].value + part.value)
                    elif not (isinstance(part, ast.Constant) and part.value == ""):
                        merged.append(part)
                v = merged
            if v is None or (isinstance(v, list) and not v):
                continue
            out[name] = _canonical_tree(v)
        return [type(node).__name__, out]
    if isinstance(node, list):
        return [_canonical_tree(x) for x in node]
    return repr(node)  # identifiers, operator names


def source_hash(text: str) -> str:
    """SHA-256 of Python source as its normalised syntax tree (see :func:`_canonical_tree`)."""
    tree = _canonical_tree(ast.parse(text))
    return hashlib.sha256(json.dumps(tree, separators=(",", ":"), ensure_ascii=True).encode()).hexdigest()


def canonical_hash(data: dict) -> str:
    """SHA-256 of the parsed model (comments and layout do not matter)."""
    blob = json.dumps(data, sort_keys=True, separators=(",", ":"), ensure_ascii=True)
    return hashlib.sha256(blob.encode()).hexdigest()
