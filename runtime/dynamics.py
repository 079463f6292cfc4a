"""Dynamic response of the linear time-periodic gear model: static load, fixed-step RK4.

The equations are the generated ``M qdd + C qd + K(t) q = P(t, u)`` (first-order
form ``xdot(t, x, p, w_in, u)``); nothing here re-derives them.

Integrator (a measured choice, see docs/dynamics.md and benchmarks/bench_dynamics.py)
----------------------------------------------------------------------------------
Classical fixed-step RK4.  The whole step loop (``chunk`` steps per call) is
built as one CasADi SX ``mapaccum``, code-generated to C and compiled with the
system C compiler into a shared library kept in a user cache directory
(``$GEARDYN_CACHE`` or ``~/.cache/geardyn``; never in the repository).  When no C
compiler is found the same CasADi functions run in CasADi's virtual machine
(slower, identical arithmetic) after a one-line notice on stderr.

Step-size rule: ``h |lambda|_max <= 2.5`` (``lambda`` the eigenvalues of the
first-order system matrix over the cycle; RK4's stability limit on the
imaginary axis is 2.83) **and** at least 128 steps per shortest mesh period.

Load
----
The stated load (default: the source's 4800 N on the first mesh) means, by
default, the **mean transmitted mesh force** of the periodic steady state (the
nominal tangential force F_t of ISO 6336): ``LoadBasis.MEAN``.  For free end
rotations the load is a motor torque with the balancing load torque, and torque
balance makes the periodic mean equal the static force exactly.  For a
prescribed input rotation the load is a constant wind-up ``u_<input gear>``; the
periodic mean of ``k(t) delta(t)`` then differs from the mean-stiffness static
force (4711 N instead of 4800 N at 120 rad/s for the source's train), so the
wind-up is solved per speed: the periodic response is affine in the wind-up,
``F(t; u) = F_e(t) + (u/u_s) (F_s(t) - F_e(t))`` (``F_e`` at zero wind-up, i.e.
the transmission error alone), so one extra periodic solve gives the exact
wind-up (``steady_state.periodic_steady_state``).  ``LoadBasis.STATIC`` keeps the
older definition: the mean-stiffness, error-free static solution ``K_mean q = P(u)``
carries the stated force.

Dynamic factors are quoted against the reference force of each mesh
(``StaticLoad.reference_force``): the stated mean force on the stated mesh and
the torque-balance value (the ratio of the static forces) on the others; under
``LoadBasis.STATIC`` the static mesh forces.

"Dynamic mesh force" is the total force transmitted by the mesh along the line
of action, ``F = k(t) delta + c delta_dot`` (compression positive), with the
deflection ``delta`` measured from the unloaded, error-free contact; its mean
is the reference load and its fluctuation is the dynamic part.
The dynamic transmission error is ``DTE = delta + e(t)``: the relative
displacement of the two gears along the line of action (loaded TE).

Means and RMS are taken over whole common periods of all meshes
(``common_period_mesh_cycles``; 90 stage-1 mesh periods for the source's
train): ``simulate`` rounds its length up to whole common periods.

Modules (split by job): :mod:`runtime.load` (the load case), :mod:`runtime.timegrid` (speed check,
common period, step rule), :mod:`runtime.engine` (the compiled RK4 engine), :mod:`runtime.response`
(the time response and its reduction); this module runs a time integration (``simulate``) and
re-exports their public names.
"""
from __future__ import annotations

import numpy as np

from geardyn.core.errors import ModelError, Problem

from .engine import (
    BLOWUP_FACTOR,
    CHUNK,
    Engine,
    c_compiler,
    cache_dir,
)
from .generated_model import GeneratedModel
from .load import (
    DEFAULT_STAGE1_FORCE,
    LoadBasis,
    StaticLoad,
    mean_parameters,
    static_load,
    with_wind_up_scale,
)
from .response import (
    Response,
    contact_loss,
    contact_loss_note,
    stats,
    transmission_error,
)
from .steady_state import periodic_steady_state
from .timegrid import (
    DEFAULT_MESH_PERIODS,
    LAM_CACHE_SIZE,
    MIN_STEPS_PER_MESH_PERIOD,
    STABILITY_LIMIT,
    check_rk4_run,
    check_speed,
    check_time_step,
    common_period,
    common_period_mesh_cycles,
    max_eigenvalue_modulus,
    max_step,
    period_grid,
    shortest_mesh_period,
    system_matrix,
    whole_common_periods,
)

__all__ = [
    "BLOWUP_FACTOR", "CHUNK", "DEFAULT_MESH_PERIODS", "DEFAULT_STAGE1_FORCE", "LAM_CACHE_SIZE",
    "MIN_STEPS_PER_MESH_PERIOD", "STABILITY_LIMIT", "Engine", "LoadBasis", "Response", "StaticLoad", "c_compiler",
    "cache_dir", "check_rk4_run", "check_speed", "check_time_step", "common_period", "common_period_mesh_cycles",
    "contact_loss", "contact_loss_note", "max_eigenvalue_modulus", "max_step", "mean_parameters", "period_grid",
    "shortest_mesh_period", "simulate", "static_load", "stats", "system_matrix", "transmission_error",
    "whole_common_periods", "with_wind_up_scale",
]


def _initial_state(gm, x0, load):
    if x0 is None or (isinstance(x0, str) and x0 == "static"):
        return np.concatenate([load.q, np.zeros(gm.n)])
    if isinstance(x0, str) and x0 == "rest":
        return np.zeros(2 * gm.n)
    x = np.asarray(x0, float).ravel()
    if x.shape != (2 * gm.n,):
        raise ModelError([Problem("x0", f"shape {x.shape}", f"the initial state needs {2 * gm.n} entries [q; qd]",
                                  "pass 'static', 'rest', 'steady' or an array")], "time integration")
    return x


def simulate(gm: GeneratedModel, speed: float, mesh_periods: float | None = None, duration: float | None = None,
             load: StaticLoad | None = None, x0="static", dt: float | None = None, p=None, backend: str = "auto",
             t0: float = 0.0) -> Response:
    """Time response at a constant input speed (rad/s).

    Parameters
    ----------
    gm : GeneratedModel
    speed : float
        Input speed (rad/s).
    mesh_periods : float, optional
        Length in periods of the first mesh (default 200), rounded up to whole common
        periods of the meshes (``whole_common_periods``; a note says so).
    duration : float, optional
        Length (s) instead of `mesh_periods`, rounded up the same way.
    load : StaticLoad, optional
        Default ``static_load(gm)``: a mean S1 force of 4800 N; a mean-basis wind-up is
        solved at this speed first (``steady_state.periodic_steady_state``).
    x0 : {'static', 'rest', 'steady'} or array
        Start: static equilibrium (default), rest, the periodic steady state (no
        transient) or a state vector [q; qd].
    dt : float, optional
        Time step (s); reduced to the nearest whole fraction of the common period.

    Returns
    -------
    Response
        Holds a whole number of common periods (``period_steps`` steps each).
    """
    w = check_speed(speed)
    p = gm._p(p)
    load = load or static_load(gm, p=p)
    k, note = whole_common_periods(gm, w, mesh_periods, duration)
    notes = [note]
    lam = max_eigenvalue_modulus(gm, w, p)
    eng = Engine.get(gm, backend)
    if dt is not None:
        notes += check_time_step(gm, w, dt, p, lam)
    _T, h, N = period_grid(gm, w, p, eng.chunk, dt, lam)
    # the record (states, element outputs after every step) within the memory and time limits, before any solve
    check_rk4_run(gm, eng.backend, float(k) * N, "mesh_periods" if duration is None else "duration",
                  mesh_periods if duration is None else duration, lam, "ask for fewer mesh periods or a higher speed")
    if dt is not None and abs(h - dt) > 1e-9 * dt:
        notes.append(f"time step reduced from {dt:.6g} s to {h:.6g} s = T/{N} so that the grid holds whole common periods")
    steady = False
    if (isinstance(x0, str) and x0 == "steady") or load.needs_solve(w):
        ss = periodic_steady_state(gm, w, load=load, p=p, backend=backend, with_response=False)
        load = ss.load
        if load.needs_solve(w):
            notes.append(f"the mean-load wind-up could not be solved at {w:g} rad/s (no bounded periodic solution; max "
                         f"|Floquet multiplier| = {ss.max_multiplier:.4g}): the mean-stiffness wind-up is used")
        if isinstance(x0, str) and x0 == "steady":
            if not ss.stable:
                notes.append(f"the periodic solution is parametrically unstable (max |Floquet multiplier| = "
                             f"{ss.max_multiplier:.4g}); started on it anyway")
            if dt is not None and abs(ss.h - h) > 1e-12 * h:
                notes.append("the steady start state was computed on the automatic grid; with this dt it is periodic "
                             "only to the difference of the two discretisations")
            xs = ss.x0
            steady = True
    if not steady:
        xs = _initial_state(gm, x0, load)
    nsteps = k * N
    u = load.u
    _xe, X, D, F = eng.run_trace(xs, t0, h, nsteps, p, w, u, scale=load.unit_scale)
    pe = np.array(gm.functions["elements"](t0, xs, p, w, u)[0]).ravel()
    fe = np.array(gm.functions["elements"](t0, xs, p, w, u)[2]).ravel()
    X = np.vstack([xs, X])
    D = np.vstack([pe, D])
    F = np.vstack([fe, F])
    t = t0 + h * np.arange(nsteps + 1)
    n = gm.n
    names = [e[0] for e in gm.elements]
    dte = {m: D[:, names.index(m)] + transmission_error(gm, m, t, w, p) for m in gm.meshes}
    return Response(gm.train.name, w, t, X[:, :n], X[:, n:], list(gm.coordinates), names, [e[1] for e in gm.elements],
                    [e[2] for e in gm.elements], D, F, list(gm.meshes), dte, load, h, eng.backend, notes, steady, N)
