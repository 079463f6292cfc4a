"""Input speed check, common period and the RK4 step rule (see :mod:`runtime.dynamics` for the integrator).

Step-size rule: ``h |lambda|_max <= 2.5`` (``lambda`` the eigenvalues of the first-order
system matrix over the cycle; RK4's stability limit on the imaginary axis is 2.83) **and**
at least 128 steps per shortest mesh period.  Records hold whole common periods of all
meshes (90 stage-1 mesh periods for the source's train), so means and RMS are unbiased.
"""
from __future__ import annotations

import math

import numpy as np

from geardyn.core.errors import ModelError, Problem
from geardyn.core.units import range_problem

from .engine import CHUNK
from .generated_model import GeneratedModel
from .limits import check_budget, rk4_seconds

STABILITY_LIMIT = 2.5  # h * |lambda|_max
MIN_STEPS_PER_MESH_PERIOD = 128
DEFAULT_MESH_PERIODS = 200  # default record length (first-mesh periods), rounded up to whole common periods


# --------------------------------------------------------------------------
# input checks
# --------------------------------------------------------------------------
def check_speed(speed, where: str = "speed") -> float:
    """The input speed as a float, or a ModelError naming `where`, the value and a fix.

    Parameters
    ----------
    speed : object
        The input speed (rad/s), e.g. from a command line or a problem file.
    where : str
        The field name for the error message.

    Returns
    -------
    float
        Speed (rad/s): finite, positive and inside the plausible range (``units.range_problem``).
    """
    try:
        w = float(speed)
    except (TypeError, ValueError):
        raise ModelError([Problem(where, speed, "must be a number (input speed in rad/s)", "e.g. 120")], "dynamic analysis") from None
    if not math.isfinite(w) or w <= 0.0:
        raise ModelError([Problem(where, speed, "the input speed must be positive and finite (rad/s)",
                                  "give a speed > 0 rad/s, e.g. 120")], "dynamic analysis")
    why = range_problem("speed", w)
    if why is not None:
        raise ModelError([Problem(where, speed, f"the input speed (rad/s) is {why}", "give a speed in rad/s, e.g. 120")],
                         "dynamic analysis")
    return w


# --------------------------------------------------------------------------
# spectral radius and step size
# --------------------------------------------------------------------------
def system_matrix(gm: GeneratedModel, t: float, speed: float, p=None) -> np.ndarray:
    """First-order system matrix ``A(t) = [[0, I], [-M^-1 K(t), -M^-1 C]]`` at time `t` (s) and input speed (rad/s).

    Returns
    -------
    numpy.ndarray, shape (2n, 2n)
        In 1/s (upper right block: 1; lower blocks: 1/s^2 and 1/s).
    """
    p = gm._p(p)
    M, C, K = gm.M(p), gm.C(p), gm.K(t, speed, p)
    n = gm.n
    Mi = np.linalg.inv(M)
    A = np.zeros((2 * n, 2 * n))
    A[:n, n:] = np.eye(n)
    A[n:, :n] = -Mi @ K
    A[n:, n:] = -Mi @ C
    return A


LAM_CACHE_SIZE = 32  # parameter vectors remembered per model (a design NLP visits many)


def max_eigenvalue_modulus(gm: GeneratedModel, speed: float = 1.0, p=None, samples: int = 128) -> float:
    """max |lambda| of the first-order system matrix A(t) over the common period (sampled).

    K depends on time only through the mesh phases w_in*t, so the set of A(t) over the
    common period -- and this maximum -- does not depend on the speed.  The value is
    remembered on the model object itself (the last ``LAM_CACHE_SIZE`` parameter vectors):
    no module-level state, and it is released with the model.
    """
    p = gm._p(p)
    cache = gm.__dict__.setdefault("_lam_max", {})
    key = (p.tobytes(), samples)
    if key not in cache:
        T = common_period(gm, 1.0)
        if len(cache) >= LAM_CACHE_SIZE:
            cache.pop(next(iter(cache)))  # the oldest entry
        cache[key] = max(float(np.abs(np.linalg.eigvals(system_matrix(gm, t, 1.0, p))).max())
                         for t in np.linspace(0.0, T, samples, endpoint=False))
    return cache[key]


def common_period(gm: GeneratedModel, speed: float) -> float:
    """Common period of all meshes (s): the train's common_period_input_revolutions at `speed`."""
    return float(gm.train.common_period_input_revolutions()) * 2.0 * math.pi / speed


def common_period_mesh_cycles(gm: GeneratedModel) -> dict:
    """mesh -> whole mesh cycles in one common period (exact integer arithmetic on the tooth counts).

    90 for stage 1 and 29 for stage 2 of the source's train.
    """
    cp = gm.train.common_period_input_revolutions()
    out = {}
    for m in gm.meshes:
        b = gm.train.mesh_order(m) * cp
        if b.denominator != 1:  # cannot happen for a least common multiple; guard the invariant
            raise ModelError([Problem("meshes", m, f"mesh cycles per common period {b} are not whole", "check the tooth counts")],
                             gm.train.name)
        out[m] = int(b)
    return out


def shortest_mesh_period(gm: GeneratedModel, speed: float) -> float:
    """The shortest mesh period (s) of the train at input speed `speed` (rad/s)."""
    return min(1.0 / gm.train.mesh_frequency(m, speed) for m in gm.meshes)


def max_step(gm: GeneratedModel, speed: float, p=None, lam_max: float | None = None) -> float:
    """The largest RK4 step (s) of the step rule: ``h |lambda|max <= STABILITY_LIMIT`` and
    ``MIN_STEPS_PER_MESH_PERIOD`` steps per shortest mesh period.

    Parameters
    ----------
    gm : GeneratedModel
    speed : float
        Input speed (rad/s).
    p : array, optional
        Parameter vector (default nominal).
    lam_max : float, optional
        ``max_eigenvalue_modulus`` (rad/s) when already known.
    """
    lam = lam_max if lam_max is not None else max_eigenvalue_modulus(gm, speed, p)
    return min(STABILITY_LIMIT / lam, shortest_mesh_period(gm, speed) / MIN_STEPS_PER_MESH_PERIOD)


def check_time_step(gm, speed, dt, p=None, lam_max=None) -> list[str]:
    """Reject a step that cannot resolve the highest mode; return notes for weaker issues."""
    lam = lam_max if lam_max is not None else max_eigenvalue_modulus(gm, speed, p)
    if not (isinstance(dt, (int, float)) and math.isfinite(dt) and dt > 0):
        raise ModelError([Problem("dt", dt, "the time step must be a positive number (s)", "omit it to use the automatic step")],
                         "time integration")
    if dt * lam > STABILITY_LIMIT:
        raise ModelError([Problem("dt", dt,
                                  f"cannot resolve the highest mode (|lambda|max = {lam:.4g} rad/s, "
                                  f"{lam / (2 * math.pi):.4g} Hz): dt*|lambda| = {dt * lam:.3g} > {STABILITY_LIMIT}",
                                  f"use dt <= {STABILITY_LIMIT / lam:.3g} s, or omit dt")], "time integration")
    notes = []
    per = shortest_mesh_period(gm, speed) / dt
    if per < MIN_STEPS_PER_MESH_PERIOD:
        notes.append(f"only {per:.0f} steps per shortest mesh period (< {MIN_STEPS_PER_MESH_PERIOD}): "
                     "near resonance the dynamic part may be inaccurate")
    return notes


def check_rk4_run(gm: GeneratedModel, backend: str, steps: float, field: str, value, lam_max: float, fix: str,
                  kind: str = "trace", keep: bool = True, repeats: float = 1.0) -> None:
    """Refuse an RK4 run whose estimated memory or time is over the limits (runtime.limits), before it starts.

    steps may be a float (inf included); `repeats` runs of `steps` steps are estimated, keeping the
    trace (states and element forces after every step) when `keep`.  backend: "compiled" or "vm"
    (the engine's), which sets the step cost.
    """
    nx, ne = 2 * gm.n, len(gm.elements)
    # run_trace's three output arrays, the copies that prepend the initial point, the DTE per mesh
    mem = steps * 8.0 * (2 * (nx + 2 * ne) + len(gm.meshes) + 1) if keep and kind == "trace" else 0.0
    sec = repeats * rk4_seconds(steps, nx, backend, kind)
    check_budget(field, value, f"{'a monodromy' if kind == 'mono' else 'an RK4'} integration of {steps * repeats:.3g} steps "
                 f"(step {STABILITY_LIMIT / lam_max:.3g} s or less: highest mode |lambda| = {lam_max:.4g} rad/s)",
                 mem, sec, fix, source="time integration")


def period_grid(gm: GeneratedModel, speed: float, p=None, chunk: int | None = None, dt: float | None = None,
                lam_max=None) -> tuple[float, float, int]:
    """(T, h, N): the common period T (s), a step h = T/N within the step rule, N steps per period.

    Automatic step: N is a multiple of the engine chunk.  A given `dt` is reduced to the
    nearest T/N (N = ceil(T/dt)), so that the grid holds whole common periods.
    """
    T = common_period(gm, speed)
    lam = lam_max if lam_max is not None else max_eigenvalue_modulus(gm, speed, p)
    hmax = max_step(gm, speed, p, lam) if dt is None else float(dt)
    # the cheapest use of a period grid, one traced period kept (compiled engine), within the limits
    check_rk4_run(gm, "compiled", T / hmax, "speed" if dt is None else "dt", speed if dt is None else dt, lam,
                  "raise the speed (one common period of the meshes lasts longer at low speed), "
                  "or check the extreme stiffness/mass ratios of the model" if dt is None else "give a larger time step")
    if dt is not None:
        N = math.ceil(T / float(dt) - 1e-9)
        return T, T / N, N
    c = chunk or CHUNK
    N = math.ceil(T / hmax / c) * c
    return T, T / N, N


def whole_common_periods(gm: GeneratedModel, speed: float, mesh_periods: float | None = None,
                         duration: float | None = None) -> tuple[int, str]:
    """The number of whole common periods covering a requested length, and a note saying so.

    Parameters
    ----------
    mesh_periods : float, optional
        Requested length in periods of the first mesh (default 200).
    duration : float, optional
        Requested length (s); overrides `mesh_periods`.
    """
    m0 = gm.meshes[0]
    cyc = common_period_mesh_cycles(gm)[m0]
    T = common_period(gm, speed)
    if duration is None:
        if mesh_periods is None:
            mesh_periods = DEFAULT_MESH_PERIODS
        if isinstance(mesh_periods, bool) or not isinstance(mesh_periods, (int, float)) or not math.isfinite(mesh_periods) \
                or mesh_periods <= 0:
            raise ModelError([Problem("mesh_periods", mesh_periods, "must be a positive number of stage-1 mesh periods",
                                      "e.g. 200")], "time integration")
        req = f"{mesh_periods:g} {m0} mesh periods"
        k = max(1, math.ceil(mesh_periods / cyc - 1e-9))
    else:
        if isinstance(duration, bool) or not isinstance(duration, (int, float)) or not (math.isfinite(duration) and duration > 0):
            raise ModelError([Problem("duration", duration, "must be a positive time (s)", "e.g. 0.1")], "time integration")
        req = f"{duration:g} s"
        k = max(1, math.ceil(duration / T - 1e-9))
    whole = abs(k * cyc - (mesh_periods if duration is None else duration / T * cyc)) < 1e-9 * k * cyc
    note = (f"length {k} common period{'s' if k > 1 else ''} of the meshes = {k * cyc} {m0} mesh periods = {k * T:.6g} s"
            + ("" if whole else f" ({req} requested, rounded up to whole common periods so that means and RMS are unbiased)"))
    return k, note
