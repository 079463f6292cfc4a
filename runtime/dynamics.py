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
"""
from __future__ import annotations

import enum
import hashlib
import math
import os
import shutil
import subprocess
import sys
import tempfile
from dataclasses import dataclass, field
from pathlib import Path

import casadi as ca
import numpy as np

from .errors import ModelError, Problem, SolverError
from .generated_model import GeneratedModel
from .limits import check_budget, rk4_seconds
from .units import range_problem

DEFAULT_STAGE1_FORCE = 4800.0  # N, the source's stage-1 mean mesh force
STABILITY_LIMIT = 2.5  # h * |lambda|_max
MIN_STEPS_PER_MESH_PERIOD = 128
CHUNK = 1024  # RK4 steps per compiled call
DEFAULT_MESH_PERIODS = 200  # default record length (first-mesh periods), rounded up to whole common periods
BLOWUP_FACTOR = 1e6  # |x| above this times the static scale = blow-up
_CODE_VERSION = "rk4-v7"


# --------------------------------------------------------------------------
# input checks
# --------------------------------------------------------------------------
def check_speed(speed, where="speed") -> float:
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
# static load
# --------------------------------------------------------------------------
class LoadBasis(enum.Enum):
    """What a stated mesh force means."""

    MEAN = "mean"  # the periodic mean of the dynamic mesh force (ISO 6336 F_t); the default
    STATIC = "static"  # the mean-stiffness, error-free static force (the definition before issue 10)

    @classmethod
    def parse(cls, value, where="--load-definition") -> "LoadBasis":
        if isinstance(value, cls):
            return value
        for b in cls:
            if value == b.value:
                return b
        raise ModelError([Problem(where, value, "unknown load definition",
                                  "use 'mean' (the stated force is the mean transmitted mesh force) or 'static' "
                                  "(the mean-stiffness static force)")], "load")


@dataclass
class StaticLoad:
    """Constant inputs that produce a stated load, and the static solution for them.

    ``mesh_force`` is the static (mean-stiffness, error-free) force of each mesh for
    these inputs; ``reference_force`` is the force each mesh's dynamic factor is quoted
    against.  Under ``LoadBasis.MEAN`` with a prescribed input rotation the wind-up
    depends on the speed: ``speed`` is None until it is solved
    (``steady_state.periodic_steady_state``), and the
    inputs are then the mean-stiffness start value.
    """

    u: np.ndarray  # input vector (order gm.input_names)
    q: np.ndarray  # static coordinates (mean stiffness, no transmission error)
    element_force: np.ndarray  # static force of every element (order gm.elements)
    mesh_force: dict  # mesh name -> static mesh force (N)
    definition: str
    basis: LoadBasis = LoadBasis.STATIC
    stated_force: float | None = None  # N, on stated_mesh (None: a torque was stated)
    stated_mesh: str | None = None
    reference_force: dict = field(default_factory=dict)  # mesh -> N
    speed: float | None = None  # rad/s at which the mean-basis wind-up was solved
    speed_dependent: bool = False  # True: the wind-up must be solved per speed (mean basis, prescribed rotation)
    mean_error: float | None = None  # measured (mean - stated)/stated after solving
    how: str = ""  # how the load is applied (wind-up or torques)

    @property
    def unit_scale(self) -> float:
        """A displacement scale for blow-up checks and state scaling (m or rad)."""
        return max(float(np.abs(self.q).max()), 1e-9)

    def needs_solve(self, speed: float) -> bool:
        """True when the mean-basis wind-up has not been solved at this speed."""
        return self.speed_dependent and (self.speed is None or self.speed != float(speed))

    def to_dict(self) -> dict:
        return {"definition": self.basis.value, "description": self.definition, "stated_force_N": self.stated_force,
                "stated_mesh": self.stated_mesh, "reference_force_N": dict(self.reference_force),
                "static_mesh_force_N": dict(self.mesh_force), "inputs": self.u.tolist(), "solved_at_speed_rad_s": self.speed,
                "mean_relative_error": self.mean_error}


def mean_parameters(gm: GeneratedModel, p=None) -> np.ndarray:
    """p with every mesh-stiffness variation and transmission-error amplitude set to zero."""
    p = gm._p(p).copy()
    for i, nm in enumerate(gm.parameter_names):
        head = nm.split("_")[0]
        if head.startswith("dk") or (head.startswith("e") and head[1:].isdigit()):
            p[i] = 0.0
    return p


def _static_solve(gm, p, u):
    pm = mean_parameters(gm, p)
    K = np.array(gm.functions["K_mean"](pm))
    P = np.array(gm.functions["P"](0.0, pm, 1.0, u)).ravel()
    if np.linalg.matrix_rank(K) < K.shape[0]:
        q = np.linalg.lstsq(K, P, rcond=None)[0]
    else:
        q = np.linalg.solve(K, P)
    x = np.concatenate([q, np.zeros_like(q)])
    _, _, f, _ = gm.functions["elements"](0.0, x, pm, 1.0, u)
    return q, np.array(f).ravel()


def static_load(gm: GeneratedModel, mesh_force: float | None = None, mesh: str | None = None,
                torque: float | None = None, p=None, basis: LoadBasis | str = LoadBasis.MEAN) -> StaticLoad:
    """The load case.  Default: a mean force of 4800 N (the source's) on the first mesh.

    Parameters
    ----------
    gm : GeneratedModel
    mesh_force : float, optional
        Stated force (N) on `mesh` (default the first mesh).
    mesh : str, optional
    torque : float, optional
        Motor torque (N*m) instead of a mesh force (free input rotation only).
    p : array, optional
        Parameter vector.
    basis : LoadBasis or {'mean', 'static'}
        What the stated force means (module docstring).  Default: the mean transmitted force.

    Returns
    -------
    StaticLoad
        Prescribed input rotation under the mean basis: the wind-up is the
        mean-stiffness start value and ``speed_dependent`` is True; the periodic
        steady state solves it per speed.
    """
    basis = LoadBasis.parse(basis, "load definition")
    tr = gm.train
    mesh = mesh or gm.meshes[0]
    if mesh not in gm.meshes:
        raise ModelError([Problem("mesh", mesh, "no such mesh", f"use one of: {', '.join(gm.meshes)}")], "static load")
    if mesh_force is not None and torque is not None:
        raise ModelError([Problem("load", (mesh_force, torque), "give a mesh force or a torque, not both", "drop one")], "static load")
    if mesh_force is None and torque is None:
        mesh_force = DEFAULT_STAGE1_FORCE
    for nm, v in (("mesh_force", mesh_force), ("torque", torque)):
        if v is not None and (not math.isfinite(float(v)) or float(v) <= 0):  # the dynamic factor is relative to it
            raise ModelError([Problem(nm, v, "must be finite and > 0 (dynamic factors are relative to the load)",
                                      "give a positive load")], "static load")
        why = None if v is None else range_problem("force" if nm == "mesh_force" else "torque", float(v))
        if why is not None:
            raise ModelError([Problem(nm, v, f"is {why}", "give the load in N (a mesh force) or N*m (a torque)")], "static load")
    motor = tr.boundary["motor"]
    names = gm.input_names
    u1 = np.zeros(len(names) if names else 1)
    if motor.rotation == "prescribed":
        u1[names.index(f"u_{motor.gear}")] = 1.0
        how = f"constant wind-up u_{motor.gear} of the prescribed {motor.gear} rotation"
    else:
        ratios = tr.speed_ratios()
        u1[names.index("T_motor")] = 1.0
        if "load" in tr.boundary and tr.boundary["load"].rotation == "free":
            u1[names.index("T_load")] = -1.0 / float(ratios[tr.boundary["load"].gear])
        how = "motor torque T_motor with the balancing load torque T_load = -T_motor * w_in / w_out"
    _, f1 = _static_solve(gm, p, u1)
    imesh = [e[0] for e in gm.elements].index(mesh)
    if torque is not None:
        if motor.rotation == "prescribed":
            raise ModelError([Problem("torque", torque, "the input rotation is prescribed in this model: a torque cannot be applied",
                                      "give a mean mesh force instead")], "static load")
        scale = float(torque)
    else:
        if abs(f1[imesh]) < 1e-300:
            raise ModelError([Problem("mesh", mesh, "the input does not load this mesh", "choose another mesh")], "static load")
        scale = float(mesh_force) / f1[imesh]
    u = u1 * scale
    q, f = _static_solve(gm, p, u)
    mf = {m: float(f[[e[0] for e in gm.elements].index(m)]) for m in gm.meshes}
    dependent = basis is LoadBasis.MEAN and motor.rotation == "prescribed" and torque is None
    ref = dict(mf)
    if dependent:
        ref = {m: float(mesh_force) * mf[m] / mf[mesh] for m in gm.meshes}  # torque balance of the mean forces
    load = StaticLoad(u, q, f, mf, "", basis, None if torque is not None else float(mesh_force),
                      None if torque is not None else mesh, ref, None, dependent, None, how)
    load.definition = _describe(load)
    return load


def _describe(load: StaticLoad) -> str:
    """One sentence: how the load is applied and what the stated force means."""
    how, mf, mesh = load.how, load.mesh_force, load.stated_mesh
    if load.stated_force is None:
        return f"{how}; the periodic mean mesh forces equal the static ones by torque balance ({_forces(mf)})"
    if load.basis is LoadBasis.STATIC:
        return (f"{how}; scaled to a static {mesh} mesh force of {mf[mesh]:.6g} N (mean mesh stiffness, no transmission "
                f"error; load definition 'static'); dynamic factors against the static forces")
    if not load.speed_dependent:
        return (f"{how}; mean {mesh} mesh force {load.stated_force:.6g} N (load definition 'mean'; the static force equals "
                f"the periodic mean by torque balance); dynamic factors against the mean forces")
    if load.speed is None:
        return (f"{how}; solved at each speed so that the periodic mean {mesh} mesh force is {load.stated_force:.6g} N "
                f"(load definition 'mean': the mean transmitted load); dynamic factors against the mean forces "
                f"({_forces(load.reference_force)})")
    k = int(np.argmax(np.abs(load.u)))
    return (f"{how}; wind-up {load.u[k]:.9g} rad solved at {load.speed:g} rad/s so that the periodic mean {mesh} mesh "
            f"force is {load.stated_force:.6g} N (load definition 'mean': the mean transmitted load; the mean-stiffness "
            f"static force is {mf[mesh]:.6g} N); dynamic factors against the mean forces ({_forces(load.reference_force)})")


def _forces(d: dict) -> str:
    return ", ".join(f"{m} {v:.6g} N" for m, v in d.items())


def with_wind_up_scale(gm: GeneratedModel, load: StaticLoad, s: float, speed: float, p=None,
                       mean_error: float | None = None) -> StaticLoad:
    """The load with its inputs scaled by s, marked as solved at `speed` (the static solution recomputed)."""
    u = load.u * s
    q, f = _static_solve(gm, p, u)
    mf = {m: float(f[[e[0] for e in gm.elements].index(m)]) for m in gm.meshes}
    out = StaticLoad(u, q, f, mf, "", load.basis, load.stated_force, load.stated_mesh, dict(load.reference_force),
                     float(speed), load.speed_dependent, mean_error, load.how)
    out.definition = _describe(out)
    return out


# --------------------------------------------------------------------------
# spectral radius and step size
# --------------------------------------------------------------------------
def system_matrix(gm: GeneratedModel, t: float, speed: float, p=None) -> np.ndarray:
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
    return min(1.0 / gm.train.mesh_frequency(m, speed) for m in gm.meshes)


def max_step(gm, speed, p=None, lam_max=None) -> float:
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


# --------------------------------------------------------------------------
# compiled RK4 engine
# --------------------------------------------------------------------------
def c_compiler() -> str | None:
    """Path of a C compiler ($CC, gcc or cc), or None.  GEARDYN_NO_COMPILER=1 forces None."""
    if os.environ.get("GEARDYN_NO_COMPILER", "") not in ("", "0"):
        return None
    for c in (os.environ.get("CC"), "gcc", "cc"):
        if c and shutil.which(c):
            return shutil.which(c)
    return None


def cache_dir() -> Path:
    d = os.environ.get("GEARDYN_CACHE")
    if d:
        return Path(d)
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return Path(base) / "geardyn"


def _notice(msg):
    """One line on stderr (an Engine is built once per model object, so this prints once per model)."""
    print(f"geardyn: {msg}", file=sys.stderr)


class Engine:
    """RK4 chunk functions for one generated model: compiled C (default) or CasADi VM.

    Functions (each advances ``chunk`` steps from t0 with step h):
      trace(x0, t0, h, p, w, u) -> (x_end, X[2n x c], D[ne x c], F[ne x c])   states and element
                                     deflections/forces after every step
      mono(X0[2n x (2n+1)], t0, h, p, w, u) -> X_end   the state-transition matrix and the
                                     particular solution of the affine system (monodromy)
    """

    def __init__(self, gm: GeneratedModel, backend: str = "auto", chunk: int = CHUNK):
        self.gm, self.chunk = gm, int(chunk)
        n, ne = gm.n, len(gm.elements)
        self.nx, self.ne = 2 * n, ne
        self.np_, self.nu = len(gm.parameter_names), max(len(gm.input_names), 1)
        fx, fel = gm.functions["xdot"], gm.functions["elements"]
        x = ca.SX.sym("x", self.nx)
        t, h, w = ca.SX.sym("t"), ca.SX.sym("h"), ca.SX.sym("w")
        p, u = ca.SX.sym("p", self.np_), ca.SX.sym("u", self.nu)
        f = lambda tt, xx: fx(tt, xx, p, w, u)
        k1 = f(t, x); k2 = f(t + h / 2, x + h / 2 * k1); k3 = f(t + h / 2, x + h / 2 * k2); k4 = f(t + h, x + h * k3)
        xn = x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        d_, _, F_, _ = fel(t + h, xn, p, w, u)
        # affine system xdot = A(t) x + b(t): the monodromy step on [Phi | x_p]
        X = ca.SX.sym("X", self.nx, self.nx + 1)
        xs = ca.SX.sym("xs", self.nx)
        ex = fx(t, xs, p, w, u)
        A = ca.jacobian(ex, xs)
        b = ca.substitute(ex, xs, ca.DM.zeros(self.nx))
        fa = ca.Function("fa", [t, X, p, w, u], [ca.mtimes(A, X) + ca.horzcat(ca.SX.zeros(self.nx, self.nx), b)])
        g = lambda tt, XX: fa(tt, XX, p, w, u)
        K1 = g(t, X); K2 = g(t + h / 2, X + h / 2 * K1); K3 = g(t + h / 2, X + h / 2 * K2); K4 = g(t + h, X + h * K3)
        Xn = X + h / 6 * (K1 + 2 * K2 + 2 * K3 + K4)
        # hoist what depends only on the per-run constants (p, w, u, h) out of the step loop,
        # after common-subexpression elimination (RK4 stages share their trig terms)
        par = ca.vertcat(p, w, u, h)
        e1, s1_, v1 = ca.extract_parametric(ca.cse(ca.vertcat(xn, d_, F_)), par)
        e2, s2_, v2 = ca.extract_parametric(ca.cse(ca.vec(Xn)), par)
        S1, S2 = ca.vcat(s1_), ca.vcat(s2_)
        pre1 = ca.Function("pre1", [p, w, u, h], [ca.vcat(v1)])
        pre2 = ca.Function("pre2", [p, w, u, h], [ca.vcat(v2)])
        nx, ne = self.nx, self.ne
        step = ca.Function("step", [x, t, S1, p, w, u, h], [e1[:nx], e1[nx:nx + ne], e1[nx + ne:]], {"cse": True})
        mstep = ca.Function("mstep", [X, t, S2, p, w, u, h], [ca.reshape(e2, nx, nx + 1)], {"cse": True})
        c = self.chunk
        # the chunk wrappers are MX so that mapaccum/fold stay loops (an SX wrapper would unroll them)
        xM, tM, hM, wM = ca.MX.sym("x", self.nx), ca.MX.sym("t"), ca.MX.sym("h"), ca.MX.sym("w")
        pM, uM, XM = ca.MX.sym("p", self.np_), ca.MX.sym("u", self.nu), ca.MX.sym("X", self.nx, self.nx + 1)
        tk = tM + hM * ca.DM(np.arange(c)).T  # 1 x c
        R = lambda v, k=c: ca.repmat(v, 1, k)
        P1, P2 = pre1(pM, wM, uM, hM), pre2(pM, wM, uM, hM)
        acc = step.mapaccum("acc", c)
        xe, dd, FF = acc(xM, tk, R(P1), R(pM), R(wM), R(uM), R(hM))
        ins, inn = [xM, tM, hM, pM, wM, uM], ["x0", "t0", "h", "p", "w", "u"]
        trace = ca.Function(f"trace{c}", ins, [xe[:, -1], xe, dd, FF], inn, ["x_end", "X", "D", "F"])
        macc = mstep.fold(c)
        mono = ca.Function(f"mono{c}", [XM] + ins[1:], [macc(XM, tk, R(P2), R(pM), R(wM), R(uM), R(hM))], ["X0"] + inn[1:], ["X_end"])
        o1 = step(xM, tM, P1, pM, wM, uM, hM)
        s1 = ca.Function("trace1", ins, [o1[0], o1[0], o1[1], o1[2]])
        m1 = ca.Function("mono1", [XM] + ins[1:], [mstep(XM, tM, P2, pM, wM, uM, hM)])
        self.backend = "vm"
        funs = {"trace": trace, "mono": mono, "trace1": s1, "mono1": m1}
        if backend not in ("auto", "compiled", "vm"):
            raise ModelError([Problem("backend", backend, "unknown integrator backend", "use auto, compiled or vm")], "integrator")
        cc = c_compiler() if backend in ("auto", "compiled") else None
        if backend in ("auto", "compiled") and cc is None:
            _notice("no C compiler found (gcc/cc): using the slower CasADi virtual-machine integrator")
        if cc is not None:
            try:
                funs = self._compile(funs, cc)
                self.backend = "compiled"
            except (OSError, subprocess.SubprocessError, RuntimeError) as exc:
                _notice(f"compiling the integrator failed ({str(exc).splitlines()[0][:120]}): using the CasADi VM")
        self.funs = funs

    @classmethod
    def get(cls, gm: GeneratedModel, backend: str = "auto") -> "Engine":
        # cached on the model object itself: no module-level state
        cache = gm.__dict__.setdefault("_engines", {})
        key = (backend, c_compiler() is not None)
        if key not in cache:
            cache[key] = cls(gm, backend)
        return cache[key]

    def _compile(self, funs, cc):
        h = hashlib.sha256((self.gm.manifest.get("input_hash", "") + self.gm.train.name + _CODE_VERSION
                            + ca.__version__ + str(self.chunk)).encode()).hexdigest()[:16]
        name = f"geardyn_{self.gm.train.name}_{h}"
        d = cache_dir() / "rk4"
        so = d / f"{name}.so"
        if not so.is_file():
            d.mkdir(parents=True, exist_ok=True)
            with tempfile.TemporaryDirectory(prefix="geardyn-cg-") as td:
                cg = ca.CodeGenerator(f"{name}.c", {"with_header": False})
                for f in funs.values():
                    cg.add(f)
                cg.generate(td + os.sep)
                tmp_so = Path(td) / f"{name}.so"
                subprocess.run([cc, "-O2", "-fPIC", "-shared", "-o", str(tmp_so), str(Path(td) / f"{name}.c"), "-lm"],
                               check=True, capture_output=True, timeout=300)
                part = d / f"{name}.so.{os.getpid()}.part"
                shutil.copy2(tmp_so, part)
                os.replace(part, so)
        return {k: ca.external(f.name(), str(so)) for k, f in funs.items()}

    # ---- drivers ---------------------------------------------------------
    def _buffers(self, key):
        """Zero-copy call of a chunk function: numpy arrays bound as its input/output memory."""
        cache = self.__dict__.setdefault("_bufs", {})
        if key not in cache:
            f = self.funs[key]
            buf, ev = f.buffer()
            args = [np.zeros(f.size1_in(i) * f.size2_in(i)) for i in range(f.n_in())]
            for i, a in enumerate(args):
                buf.set_arg(i, memoryview(a))
            cache[key] = (buf, ev, args)
        return cache[key]

    def run_trace(self, x0, t0, h, nsteps, p, w, u, scale=1.0, keep=True, outputs=("X", "D", "F")):
        """nsteps RK4 steps.  Returns (x_end, X[nsteps x 2n], D[nsteps x ne], F[nsteps x ne]) after every step."""
        c = self.chunk
        nsteps = int(nsteps)
        out = {"X": np.empty((nsteps, self.nx)), "D": np.empty((nsteps, self.ne)), "F": np.empty((nsteps, self.ne))}
        scratch = {k: (np.empty((c, v.shape[1])), np.empty((1, v.shape[1]))) for k, v in out.items()}
        xend = np.empty(self.nx)
        lim = BLOWUP_FACTOR * max(scale, 1e-30)
        k = 0
        for key in ("trace", "trace1"):
            buf, ev, args = self._buffers(key)
            args[0][:] = x0 if k == 0 else xend
            args[2][0] = h; args[3][:] = p; args[4][0] = w; args[5][:len(u)] = u
            step = c if key == "trace" else 1
            buf.set_res(0, memoryview(xend))
            while nsteps - k >= step:
                for i, nm in enumerate(("X", "D", "F")):
                    dst = out[nm][k:k + step] if (keep and nm in outputs) else scratch[nm][0 if step == c else 1]
                    buf.set_res(i + 1, memoryview(dst))
                args[1][0] = t0 + k * h
                ev()
                k += step
                args[0][:] = xend
                if not np.all(np.isfinite(xend)) or np.abs(xend).max() > lim:
                    raise SolverError(f"the integration blew up at t = {t0 + k * h:.6g} s "
                                      f"({'NaN/Inf' if not np.all(np.isfinite(xend)) else f'|x| = {np.abs(xend).max():.3g}'}): "
                                      "the response is unbounded (parametric instability) or the step is too large; "
                                      "it is not a result")
        if not keep:
            return xend.copy(), None, None, None
        return xend.copy(), out["X"], out["D"], out["F"]

    def run_mono(self, t0, h, nsteps, p, w, u):
        """State-transition matrix Phi and particular solution x_p (from x=0) over nsteps."""
        c = self.chunk
        nx = self.nx
        X = np.zeros((nx + 1, nx))  # C-order (nx+1, nx) == column-major (nx, nx+1)
        X[:nx, :] = np.eye(nx)
        k = 0
        for key in ("mono", "mono1"):
            buf, ev, args = self._buffers(key)
            res = np.empty_like(X)
            buf.set_res(0, memoryview(res))
            args[2][0] = h; args[3][:] = p; args[4][0] = w; args[5][:len(u)] = u
            step = c if key == "mono" else 1
            while nsteps - k >= step:
                args[0][:] = X.ravel()
                args[1][0] = t0 + k * h
                ev()
                X[:] = res
                k += step
        if not np.all(np.isfinite(X)):
            raise SolverError("the monodromy integration returned NaN/Inf")
        return X[:nx, :].T.copy(), X[nx, :].copy()


# --------------------------------------------------------------------------
# results
# --------------------------------------------------------------------------
def contact_loss(min_force: float) -> bool:
    """True when the dynamic mesh force reaches zero or below: the teeth separate (issue 10 §4).

    The linear model (a mesh spring that also pulls) is then invalid: the result is not a
    prediction of the gearbox, and every output marks it.  A nonlinear contact model is a
    later issue.
    """
    return bool(min_force <= 0.0)


def contact_loss_note(meshes, minima: dict) -> str:
    return ("CONTACT LOSS on mesh " + ", ".join(f"{m} (min dynamic mesh force {minima[m]:.0f} N <= 0)" for m in meshes)
            + ": the teeth separate and the linear model is invalid here; this is not a result for the gearbox")


def stats(a: np.ndarray) -> dict:
    a = np.asarray(a, float)
    m = float(a.mean())
    return {"mean": m, "min": float(a.min()), "max": float(a.max()), "peak_to_peak": float(a.max() - a.min()),
            "rms_fluctuation": float(np.sqrt(np.mean((a - m) ** 2))), "amplitude": float(0.5 * (a.max() - a.min()))}


@dataclass
class Response:
    """A time history on a uniform grid t[0..N] (the initial point included)."""

    model: str
    speed: float
    t: np.ndarray
    q: np.ndarray  # (N+1, n)
    qd: np.ndarray
    coordinates: list
    element_names: list
    element_kinds: list
    element_units: list
    deflection: np.ndarray  # (N+1, ne)
    force: np.ndarray  # (N+1, ne): N for translational elements and meshes, N*m for torsion
    meshes: list
    dte: dict  # mesh -> (N+1,) dynamic transmission error (m)
    static: StaticLoad
    h: float
    backend: str
    notes: list = field(default_factory=list)
    steady: bool = False
    period_steps: int | None = None  # steps per common period of the meshes on this grid (None: not whole)

    def element(self, name) -> np.ndarray:
        return self.force[:, self.element_names.index(name)]

    def mesh_force(self, mesh) -> np.ndarray:
        return self.element(mesh)

    def whole_period_window(self) -> slice:
        """The last whole common periods of the record (the start, where a transient decays, dropped)."""
        n = len(self.t) - 1
        if not self.period_steps or n < self.period_steps:
            raise ModelError([Problem("duration", f"{n} steps of {self.h:.4g} s",
                                      "the record does not hold a whole common period of the meshes on its grid, so means "
                                      "and RMS would be biased", "use simulate(), which rounds the length up to whole "
                                      "common periods")], "time response")
        k = n // self.period_steps
        return slice(n + 1 - k * self.period_steps, None)

    def summary(self, window: slice | None = None) -> dict:
        """Mean and fluctuation of every output over whole common periods.

        Parameters
        ----------
        window : slice, optional
            Samples to reduce; its length must be a whole number of common periods
            (else ModelError).  Default: the last whole common periods of the record.
        """
        if window is None:
            w = self.whole_period_window()
        else:
            w = window
            nw = len(range(*w.indices(len(self.t))))
            if not self.period_steps or nw % self.period_steps:
                raise ModelError([Problem("window", f"{nw} samples", "not a whole number of common periods "
                                          f"({self.period_steps} steps each): means and RMS would be biased",
                                          "use the default window or a multiple of the common period")], "time response")
        nper = len(range(*w.indices(len(self.t)))) // self.period_steps
        out = {"model": self.model, "speed_rad_s": self.speed, "duration_s": float(self.t[-1] - self.t[0]),
               "steps": int(len(self.t) - 1), "time_step_s": self.h, "backend": self.backend,
               "steady_state_start": self.steady, "static_load": self.static.definition,
               "load": self.static.to_dict(), "window_common_periods": nper,
               "mesh_frequency_Hz": {m: None for m in self.meshes}, "meshes": {}, "bearings": {}, "shafts": {},
               "coordinates": {}, "notes": list(self.notes)}
        for m in self.meshes:
            F = self.mesh_force(m)[w]
            st = stats(F)
            st["static"] = self.static.mesh_force[m]
            st["reference"] = ref = self.static.reference_force.get(m, self.static.mesh_force[m])
            st["dynamic_factor"] = st["max"] / ref if ref else None  # an unloaded mesh has none
            st["mean_relative_error"] = (st["mean"] - ref) / ref if ref else None
            st["contact_loss"] = contact_loss(st["min"])
            out["meshes"][m] = {"force_N": st, "dte_m": stats(self.dte[m][w])}
        out["contact_loss"] = [m for m in self.meshes if out["meshes"][m]["force_N"]["contact_loss"]]
        if out["contact_loss"]:
            out["notes"].append(contact_loss_note(out["contact_loss"], {m: out["meshes"][m]["force_N"]["min"]
                                                                        for m in out["contact_loss"]}))
        for i, (nm, kd, un) in enumerate(zip(self.element_names, self.element_kinds, self.element_units)):
            if kd == "bearing":
                out["bearings"][nm] = {"force_N": stats(self.force[w, i])}
            elif kd == "shaft_lateral":
                out["shafts"][nm] = {"shear_force_N": stats(self.force[w, i])}
            elif kd == "shaft_torsion":
                out["shafts"][nm] = {"torque_Nm": stats(self.force[w, i])}
        for j, c in enumerate(self.coordinates):
            out["coordinates"][c] = stats(self.q[w, j])
        return out


def transmission_error(gm: GeneratedModel, mesh: str, t: np.ndarray, speed: float, p=None) -> np.ndarray:
    """e_j(t) = sum_k e_k sin(k * order * w_in * t + pe_k)  (m), from the parameter vector."""
    p = gm._p(p)
    order = float(gm.train.mesh_order(mesh))
    e = np.zeros_like(np.asarray(t, float))
    for h in gm.train.meshes[mesh].transmission_error:
        a = p[gm.index(f"e{h.order}_{mesh}")]
        ph = p[gm.index(f"pe{h.order}_{mesh}")]
        e = e + a * np.sin(h.order * order * speed * np.asarray(t) + ph)
    return e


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
        N = int(math.ceil(T / float(dt) - 1e-9))
        return T, T / N, N
    c = chunk or CHUNK
    N = int(math.ceil(T / hmax / c)) * c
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
        k = max(1, int(math.ceil(mesh_periods / cyc - 1e-9)))
    else:
        if isinstance(duration, bool) or not isinstance(duration, (int, float)) or not (math.isfinite(duration) and duration > 0):
            raise ModelError([Problem("duration", duration, "must be a positive time (s)", "e.g. 0.1")], "time integration")
        req = f"{duration:g} s"
        k = max(1, int(math.ceil(duration / T - 1e-9)))
    whole = abs(k * cyc - (mesh_periods if duration is None else duration / T * cyc)) < 1e-9 * k * cyc
    note = (f"length {k} common period{'s' if k > 1 else ''} of the meshes = {k * cyc} {m0} mesh periods = {k * T:.6g} s"
            + ("" if whole else f" ({req} requested, rounded up to whole common periods so that means and RMS are unbiased)"))
    return k, note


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
    T, h, N = period_grid(gm, w, p, eng.chunk, dt, lam)
    # the record (states, element outputs after every step) within the memory and time limits, before any solve
    check_rk4_run(gm, eng.backend, float(k) * N, "mesh_periods" if duration is None else "duration",
                  mesh_periods if duration is None else duration, lam, "ask for fewer mesh periods or a higher speed")
    if dt is not None and abs(h - dt) > 1e-9 * dt:
        notes.append(f"time step reduced from {dt:.6g} s to {h:.6g} s = T/{N} so that the grid holds whole common periods")
    steady = False
    if (isinstance(x0, str) and x0 == "steady") or load.needs_solve(w):
        from .steady_state import periodic_steady_state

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
    xe, X, D, F = eng.run_trace(xs, t0, h, nsteps, p, w, u, scale=load.unit_scale)
    pe = np.array(gm.functions["elements"](t0, xs, p, w, u)[0]).ravel()
    fe = np.array(gm.functions["elements"](t0, xs, p, w, u)[2]).ravel()
    X = np.vstack([xs, X]); D = np.vstack([pe, D]); F = np.vstack([fe, F])
    t = t0 + h * np.arange(nsteps + 1)
    n = gm.n
    names = [e[0] for e in gm.elements]
    dte = {m: D[:, names.index(m)] + transmission_error(gm, m, t, w, p) for m in gm.meshes}
    return Response(gm.train.name, w, t, X[:, :n], X[:, n:], list(gm.coordinates), names, [e[1] for e in gm.elements],
                    [e[2] for e in gm.elements], D, F, list(gm.meshes), dte, load, h, eng.backend, notes, steady, N)
