"""Design NLP for the intermediate shaft, solved with Ipopt (issue 4).

A *problem file* (TOML) names a model, a shaft, the design variables with
bounds, the operating speeds, the transmitted torque, the allowable stresses
and one of three problem types:

* ``quiet_shaft``          minimise the dynamic mesh-force fluctuation (RMS or
                           peak-to-peak, weighted per mesh) over a speed set;
* ``frequency_placement``  maximise the smallest relative margin between the
                           natural frequencies and the mesh harmonics over a
                           speed range;
* ``lightest_shaft``       minimise the shaft mass subject to a limit on the
                           dynamic factor or on the peak dynamic mesh force.

Formulation (see docs/design.md):

* The shaft geometry (d, L, bore) or the two stiffness multipliers are the
  design variables; they enter the generated CasADi functions through the
  parameter vector, so K_s = s 3EI/L^3 and K_t = s GJ/L and every derivative
  are exact.
* Periodic steady state inside the NLP by harmonic balance over the common
  period of the meshes (fundamental w0 = 2 pi / T_c; mesh j is harmonic n_j of
  w0, e.g. 90 and 29 for the source train).  The unknown harmonics are
  X_m for m in {|sum_j a_j n_j| : |a_j| <= H}.  The Fourier coefficients of
  K(t) - K_mean, of P(t) and of the mesh-force map are taken numerically (FFT)
  from the generated functions at the nominal parameters; it is verified that
  they do not depend on the design parameters (structurally for P and the
  mesh forces, numerically for K).
* Static load: the motor's prescribed wind-up u is a function of the design,
  u(p) = W_in / a(p), with a(p) the static (mean-stiffness) input-mesh force
  per radian; so every design carries the torque of the problem file.
* Eigenpairs as decision variables: (K - lam M) phi = 0, phi^T M phi = 1,
  initialised from numpy eigh, no orthogonality constraints.  Which side of
  each mesh-harmonic band a mode lies on is fixed per start (an NLP
  parameter); the prescreen grid supplies the side patterns to start from.
* Peaks over time (dynamic factor, peak-to-peak) by an exchange method: the
  constraint F(t_k) <= limit at a fixed number of candidate times t_k (NLP
  parameters); after each solve the peak over the dense time grid is found and
  its time added; the re-solve is warm-started.
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from pathlib import Path

import casadi as ca
import numpy as np

from .dynamics import LoadBasis, contact_loss
from .errors import ModelError, Problem, SolverError
from .limits import check_budget, check_size
from .names import name_problem
from .units import UnitProblem, parse_quantity, range_text

PROBLEM_TYPES = ("quiet_shaft", "frequency_placement", "lightest_shaft")
MEASURES = ("rms", "peak_to_peak")
_TOP_KEYS = {"problem", "load", "material", "variables", "operating", "objective", "constraints", "solver"}


# ==========================================================================
# problem file
# ==========================================================================
@dataclass(frozen=True)
class Variable:
    name: str  # diameter | length | bore | lateral_multiplier | torsional_multiplier
    param: str  # generated parameter name
    lower: float  # SI
    upper: float
    unit: str  # display unit
    scale: float  # display factor: value_display = value_SI / scale


@dataclass
class DesignProblem:
    name: str
    type: str
    model: str
    shaft: str
    kind: str  # geometry | multipliers
    variables: list[Variable]
    fixed: dict[str, float]  # param -> SI value (geometry entries given as a fixed value)
    input_torque: float  # N*m
    speeds: list[float]  # rad/s (quiet / lightest)
    speed_range: tuple[float, float] | None  # rad/s (frequency placement / margin constraint)
    harmonics: list[int]  # mesh harmonics for the frequency margin
    measure: str | None
    mesh_weights: dict[str, float]
    shear_stress_max: float  # Pa
    bending_stress_max: float  # Pa
    min_wall: float | None  # m
    frequency_margin_min: float | None
    dynamic_factor_max: float | None
    dynamic_force_max: float | None
    material: dict[str, float]  # E, G, density overrides (SI); empty = the model's
    solver: dict
    source: str
    raw: dict = field(repr=False, default_factory=dict)
    load_definition: LoadBasis = LoadBasis.MEAN  # what the mesh loads W mean (dynamics.LoadBasis)


_SOLVER_DEFAULTS = {  # numerical settings, not physical values (documented in docs/design.md)
    "hb_order": 4, "prescreen_points": 9, "starts": 3, "verify_points": 31, "time_samples": 4096,
    "peak_slots": 12, "exchange_rounds": 6, "max_iter": 300, "tol": 1e-8,
    "hb_tol": 2e-4,  # a posteriori HB error estimate accepted (force / mesh load: dynamic-factor units)
    "hb_order_max": 12,  # the adaptive harmonic order stops here (not verified beyond: status says so)
    "verify_attempts": 4,  # re-solves with tightened limits / more harmonics after a failed time-integration check
}


class _V:
    def __init__(self, source):
        self.source = source
        self.problems: list[Problem] = []

    def add(self, f, v, m, fix):
        self.problems.append(Problem(f, v, m, fix))

    def qty(self, table, key, kind, where, required=True):
        fld = f"{where}.{key}"
        if key not in table:
            if required:
                self.add(fld, "(missing)", "required value is missing", f"add {key} = \"<number> <unit>\" to [{where}]")
            return None
        try:
            return parse_quantity(table[key], kind)
        except UnitProblem as exc:
            self.add(fld, table[key], exc.message, exc.fix)
            return None

    def num(self, table, key, where, lo=None, hi=None, required=True):
        fld = f"{where}.{key}"
        if key not in table:
            if required:
                self.add(fld, "(missing)", "required value is missing", f"add {key} = <number> to [{where}]")
            return None
        x = table[key]
        if isinstance(x, bool) or not isinstance(x, (int, float)) or not math.isfinite(x):
            self.add(fld, x, "must be a finite plain number", "write e.g. 1.0")
            return None
        if (lo is not None and x <= lo) or (hi is not None and x >= hi):
            rng = range_text(lo, hi, lo_open=True, hi_open=True)
            self.add(fld, x, f"must be {rng}", f"give a dimensionless value {rng}")
            return None
        return float(x)


_GEOM = {"diameter": ("d", "length", "mm", 1e-3), "length": ("L", "length", "mm", 1e-3),
         "bore": ("db", "length", "mm", 1e-3)}
_MULT = {"lateral_multiplier": ("slat", "1", 1.0), "torsional_multiplier": ("stor", "1", 1.0)}


def load_problem(path, model_override: str | None = None) -> DesignProblem:
    """Load and validate a problem file.  A relative ``model`` path in it is relative to the file's folder.

    model_override (``optimize --model``) names the model when the file names none; when the file names
    one, model_override must name the same model file, else it is refused (never a silent override).
    """
    path = Path(path)
    if not path.is_file():
        raise ModelError([Problem("PROBLEM", str(path), "no such problem file", "give the path to a problem .toml file")], "command line")
    from .tomlfile import read_toml

    return problem_from_dict(read_toml(path, "problem file"), str(path), model_override=model_override, base_dir=path.parent)


def _model_file(model: str, base_dir: Path | None) -> Path:
    """The model file a problem's ``model`` names: a built-in name, or a path relative to base_dir
    (the current folder when base_dir is None).  It may not exist; load_model reports that."""
    from .model import builtin_model_names, builtin_model_path

    if not model.endswith(".toml") and model in builtin_model_names():
        return builtin_model_path(model)
    p = Path(model)
    return p if p.is_absolute() or base_dir is None else base_dir / p


def problem_from_dict(data: dict, source: str = "problem", model_override: str | None = None,
                      base_dir: Path | None = None) -> DesignProblem:
    """Parse and validate a problem in one pass; all problems are reported together.

    base_dir: the folder a relative ``problem.model`` path is taken from (the problem file's folder;
    None: the current folder).  model_override: ``optimize --model``, taken from the current folder;
    refused when the file names a different model.
    """
    from .model import load_model

    from .structure import PROBLEM_SCHEMA, shape_problems

    shape = shape_problems(data, PROBLEM_SCHEMA)
    if shape:
        raise ModelError(shape, source)
    v = _V(source)
    for k in sorted(set(data) - _TOP_KEYS):
        v.add(k if k.strip() else repr(k), data[k], "unknown table", f"use only: {', '.join(sorted(_TOP_KEYS))}")
    pr = data.get("problem", {})
    name = pr.get("name", Path(source).stem)
    bad = name_problem(name, "problem.name" if "name" in pr else f"problem.name (taken from the file name {Path(source).name!r})",
                       example='name = "quiet_shaft"', path_name=True)
    if bad is not None:  # the name becomes the report folder geardyn-report/design/<name>
        v.problems.append(bad)
        name = None
    ptype = pr.get("type")
    if ptype not in PROBLEM_TYPES:
        v.add("problem.type", ptype if ptype is not None else "(missing)", "unknown problem type",
              f"use one of: {', '.join(PROBLEM_TYPES)}")
    file_model = pr.get("model")
    if file_model is not None and not isinstance(file_model, str):
        v.add("problem.model", file_model, "must be a model name or a model file path (a string)",
              "write model = \"two_stage\" or model = \"my_train.toml\" (relative to this file's folder)")
        file_model = None
    model, field = None, None
    if file_model is not None:
        resolved = _model_file(file_model, base_dir)
        model, field = str(resolved), "problem.model"
        if model_override is not None and resolved.resolve() != _model_file(model_override, None).resolve():
            v.add("--model", model_override,
                  f"the problem file names a different model: model = {file_model!r}"
                  + (f" ({resolved})" if str(resolved) != file_model else "") + "; --model never overrides it",
                  "drop --model (the problem file's model is used), or change model in the problem file")
            model = None
    elif model_override is not None:
        model, field = model_override, "--model"
    train = None
    if model is None and file_model is None and model_override is None:
        v.add("problem.model", "(missing)", "no model is named", "add model = \"two_stage\" (or a model file path), or pass --model")
    elif model is not None:
        try:
            train = load_model(model)
        except ModelError as exc:
            # a bad model reference is reported under the field that named it
            v.problems += [Problem(field, p.value, p.message, p.fix) if p.field == "--model" else p for p in exc.problems]
    shaft = pr.get("shaft")
    if shaft is not None and (bad := name_problem(shaft, "problem.shaft", example='shaft = "intermediate"')) is not None:
        v.problems.append(bad)
        shaft = None
    elif train is not None:
        if shaft is None or shaft not in train.shafts:
            v.add("problem.shaft", shaft if shaft is not None else "(missing)", "no such shaft in the model",
                  f"use one of: {', '.join(train.shafts) or '(the model has no shaft)'}")
            shaft = None
    sh = train.shafts[shaft] if (train is not None and shaft) else None

    # --- load and material
    ld = data.get("load", {})
    T_in = v.qty(ld, "input_torque", "torque", "load")
    if T_in is not None and T_in <= 0:
        v.add("load.input_torque", ld["input_torque"], "must be positive", "give the torque the motor delivers, > 0 N*m")
        T_in = None
    for k in sorted(set(ld) - {"input_torque", "definition"}):
        v.add(f"load.{k}", ld[k], "unknown load setting", "use input_torque and optionally definition = \"mean\" or \"static\"")
    load_def = LoadBasis.MEAN
    if "definition" in ld:
        try:
            load_def = LoadBasis.parse(ld["definition"], "load.definition")
        except ModelError as exc:
            v.problems += exc.problems
    mat = {}
    mt = data.get("material", {})
    if mt:
        E = v.qty(mt, "youngs_modulus", "modulus", "material")
        nu = v.num(mt, "poisson_ratio", "material", lo=-1.0, hi=0.5)
        rho = v.qty(mt, "density", "density", "material")
        for key, val in (("youngs_modulus", E), ("density", rho)):
            if val is not None and val <= 0:
                v.add(f"material.{key}", mt[key], "must be positive", "give a physical value > 0")
        if E is not None and nu is not None and rho is not None:
            mat = {"E": E, "G": E / (2 * (1 + nu)), "density": rho}

    # --- variables
    vt = data.get("variables", {})
    kind = vt.get("kind")
    variables, fixed = [], {}
    if kind not in ("geometry", "multipliers"):
        v.add("variables.kind", kind if kind is not None else "(missing)", "unknown design-variable kind",
              "use kind = \"geometry\" (diameter, length, bore) or \"multipliers\" (lateral_multiplier, torsional_multiplier)")
    else:
        table = _GEOM if kind == "geometry" else _MULT
        for k in sorted(set(vt) - set(table) - {"kind", "min_wall_thickness"}):
            v.add(f"variables.{k}", vt[k], f"not a {kind} design variable", f"use: {', '.join(table)}")
        for key, spec in table.items():
            if key not in vt:
                continue
            prefix = spec[0]
            param = f"{prefix}_{shaft}" if shaft else prefix
            ent = vt[key]
            where = f"variables.{key}"
            if kind == "geometry" and isinstance(ent, str):
                val = v.qty(vt, key, "length", "variables")
                if val is not None:
                    if val < 0 or (key != "bore" and val == 0):
                        v.add(where, ent, "must be positive", "give a physical length")
                    else:
                        fixed[param] = val
                continue
            if not isinstance(ent, dict) or set(ent) != {"lower", "upper"}:
                v.add(where, ent, "must be a table { lower = ..., upper = ... }" + (" or a fixed length string" if kind == "geometry" else ""),
                      f"write {key} = " + ('{ lower = "20 mm", upper = "40 mm" }' if kind == "geometry" else "{ lower = 0.5, upper = 2.0 }"))
                continue
            if kind == "geometry":
                lo = v.qty(ent, "lower", "length", where)
                hi = v.qty(ent, "upper", "length", where)
            else:
                lo = v.num(ent, "lower", where)
                hi = v.num(ent, "upper", where)
            if lo is None or hi is None:
                continue
            bad = False
            if lo < 0 or (key != "bore" and lo <= 0):
                v.add(f"{where}.lower", ent["lower"], "outside physical sense: must be positive" + (" (bore may be 0)" if key == "bore" else ""),
                      "give a positive lower bound")
                bad = True
            if hi <= lo:
                v.add(where, f"lower {ent['lower']}, upper {ent['upper']}", "bounds are inverted or empty (upper <= lower)",
                      "make upper > lower, or give a fixed value")
                bad = True
            if kind == "geometry" and hi > 1.0:
                v.add(f"{where}.upper", ent["upper"], "outside physical sense for a gear shaft (> 1 m)", "give the bound in mm, e.g. \"60 mm\"")
                bad = True
            if not bad:
                variables.append(Variable(key, param, lo, hi, spec[-2] if kind == "geometry" else "1", spec[-1]))
        if not variables and kind in ("geometry", "multipliers"):
            v.add("variables", "(none)", "no design variable has bounds", "give at least one variable as { lower = ..., upper = ... }")
    min_wall = None
    if "min_wall_thickness" in vt:
        min_wall = v.qty(vt, "min_wall_thickness", "length", "variables")
    if any(x.name == "bore" for x in variables) and min_wall is None and "min_wall_thickness" not in vt:
        v.add("variables.min_wall_thickness", "(missing)", "a variable bore needs a minimum wall thickness",
              "add min_wall_thickness = \"2 mm\" to [variables]")
    # geometric sense of the box
    if sh is not None and kind == "geometry":
        rng = {x.name: (x.lower, x.upper) for x in variables}
        d_rng = rng.get("diameter", (fixed.get(f"d_{shaft}", sh.diameter),) * 2)
        b_rng = rng.get("bore", (fixed.get(f"db_{shaft}", sh.bore),) * 2)
        wall = min_wall or 0.0
        if b_rng[0] + 2 * wall >= d_rng[1]:
            v.add("variables.bore", f"bore >= {b_rng[0] * 1e3:g} mm, diameter <= {d_rng[1] * 1e3:g} mm",
                  "outside physical sense: the bore (plus twice the wall) is never smaller than the diameter",
                  "lower the bore or raise the diameter's upper bound")

    # --- operating
    op = data.get("operating", {})
    speeds, srange = [], None
    if ptype in ("quiet_shaft", "lightest_shaft"):
        sp = op.get("speeds")
        if not isinstance(sp, list):
            v.add("operating.speeds", sp if sp is not None else "(missing)", "needs a list of operating speeds",
                  "write speeds = [\"100 rad/s\", \"120 rad/s\"]")
        elif not sp:
            v.add("operating.speeds", sp, "the speed set is empty", "give at least one speed, e.g. speeds = [\"120 rad/s\"]")
        else:
            for i, s in enumerate(sp):
                try:
                    x = parse_quantity(s, "speed")
                except UnitProblem as exc:
                    v.add(f"operating.speeds[{i}]", s, exc.message, exc.fix)
                    continue
                if x <= 0:
                    v.add(f"operating.speeds[{i}]", s, "must be positive", "give an input speed > 0")
                else:
                    speeds.append(x)
            if len(set(speeds)) != len(speeds):
                v.add("operating.speeds", sp, "contains a speed twice", "list each speed once")
    cons = data.get("constraints", {})
    need_range = ptype == "frequency_placement" or "frequency_margin_min" in cons
    if need_range:
        r = op.get("speed_range")
        if not isinstance(r, dict) or set(r) != {"lower", "upper"}:
            v.add("operating.speed_range", r if r is not None else "(missing)", "needs a speed range { lower, upper }",
                  "write speed_range = { lower = \"100 rad/s\", upper = \"140 rad/s\" }")
        else:
            lo = v.qty(r, "lower", "speed", "operating.speed_range")
            hi = v.qty(r, "upper", "speed", "operating.speed_range")
            if lo is not None and hi is not None:
                if lo <= 0 or hi <= lo:
                    v.add("operating.speed_range", f"{r['lower']} .. {r['upper']}", "the speed range is empty or inverted",
                          "give 0 < lower < upper")
                else:
                    srange = (lo, hi)
    harmonics = []
    if need_range:
        h = op.get("mesh_harmonics")
        if not isinstance(h, list) or not h or any(isinstance(x, bool) or not isinstance(x, int) or x < 1 for x in h):
            v.add("operating.mesh_harmonics", h if h is not None else "(missing)", "needs a non-empty list of integer harmonic orders >= 1",
                  "write mesh_harmonics = [1, 2, 3]")
        else:
            harmonics = sorted(set(h))

    # --- objective
    ob = data.get("objective", {})
    measure, weights = None, {}
    if ptype == "quiet_shaft":
        measure = ob.get("measure")
        if measure not in MEASURES:
            v.add("objective.measure", measure if measure is not None else "(missing)", "unknown objective",
                  f"use one of: {', '.join(MEASURES)}")
        w = ob.get("mesh_weights")
        if not isinstance(w, dict) or not w:
            v.add("objective.mesh_weights", w if w is not None else "(missing)", "needs a weight per mesh",
                  "write mesh_weights = { S1 = 1.0, S2 = 1.0 } (0 excludes a mesh)")
        else:
            for mname, wt in w.items():
                if (bad := name_problem(mname, "objective.mesh_weights (a mesh name)", example="S1")) is not None:
                    v.problems.append(bad)
                elif train is not None and mname not in train.meshes:
                    v.add(f"objective.mesh_weights.{mname}", wt, "no such mesh", f"use: {', '.join(train.meshes)}")
                elif isinstance(wt, bool) or not isinstance(wt, (int, float)) or wt < 0:
                    v.add(f"objective.mesh_weights.{mname}", wt, "must be a number >= 0", "give a weight >= 0")
                else:
                    weights[mname] = float(wt)
            if weights and sum(weights.values()) <= 0:
                v.add("objective.mesh_weights", w, "all weights are zero", "give at least one positive weight")
    elif ptype in PROBLEM_TYPES:  # an unknown type is already reported; do not pile consequences on it
        for k in sorted(ob):
            v.add(f"objective.{k}", ob[k], f"the {ptype} problem takes no objective settings (its objective is fixed)", "remove it")
        if ptype == "lightest_shaft" and kind == "multipliers":
            v.add("variables.kind", kind, "the lightest shaft needs geometry variables (mass depends on the geometry)", "use kind = \"geometry\"")

    # --- constraints
    known_c = {"shear_stress_max", "bending_stress_max", "frequency_margin_min", "dynamic_factor_max", "dynamic_force_max"}
    for k in sorted(set(cons) - known_c):
        v.add(f"constraints.{k}", cons[k], "unknown constraint", f"use: {', '.join(sorted(known_c))}")
    tau = v.qty(cons, "shear_stress_max", "modulus", "constraints")
    sig = v.qty(cons, "bending_stress_max", "modulus", "constraints")
    for key, val in (("shear_stress_max", tau), ("bending_stress_max", sig)):
        if val is not None and val <= 0:
            v.add(f"constraints.{key}", cons[key], "must be positive", "give the allowable stress, e.g. \"150 MPa\"")
    fm = v.num(cons, "frequency_margin_min", "constraints", lo=-1.0, hi=1.0, required=False)
    dfm = v.num(cons, "dynamic_factor_max", "constraints", lo=1.0, required=False)
    dfo = v.qty(cons, "dynamic_force_max", "force", "constraints", required=False)
    if dfo is not None and dfo <= 0:
        v.add("constraints.dynamic_force_max", cons["dynamic_force_max"], "must be positive", "give a force > 0 N")
    if ptype == "lightest_shaft" and dfm is None and dfo is None and "dynamic_factor_max" not in cons and "dynamic_force_max" not in cons:
        v.add("constraints.dynamic_factor_max", "(missing)", "the lightest shaft needs a dynamic limit",
              "add dynamic_factor_max = 1.3 or dynamic_force_max = \"2000 N\"")
    if ptype == "frequency_placement" and "frequency_margin_min" in cons:
        v.add("constraints.frequency_margin_min", cons["frequency_margin_min"], "the margin is the objective of frequency placement",
              "remove it")

    # --- solver settings
    st = data.get("solver", {})
    solver = dict(_SOLVER_DEFAULTS)
    for k, val in st.items():
        if k not in _SOLVER_DEFAULTS:
            v.add(f"solver.{k}", val, "unknown solver setting", f"use: {', '.join(_SOLVER_DEFAULTS)}")
        elif k == "verify_attempts" and isinstance(val, int) and not isinstance(val, bool) and val == 0:
            solver[k] = 0  # check the optimum, but do not re-solve a failing one
        elif isinstance(val, bool) or not isinstance(val, type(_SOLVER_DEFAULTS[k])) or val <= 0:
            v.add(f"solver.{k}", val, f"must be a positive {type(_SOLVER_DEFAULTS[k]).__name__}", f"e.g. {_SOLVER_DEFAULTS[k]}")
        elif k == "verify_points" and val < 2:
            v.add(f"solver.{k}", val, "a verification grid needs at least 2 points per design variable",
                  f"e.g. {_SOLVER_DEFAULTS[k]}")
        else:
            solver[k] = val
    if isinstance(solver["hb_tol"], float) and not math.isfinite(solver["hb_tol"]):
        v.add("solver.hb_tol", solver["hb_tol"], "must be a finite positive number", f"e.g. {_SOLVER_DEFAULTS['hb_tol']}")
    if not v.problems:
        v.problems += solver_budget_problems(solver, train, ptype, len(variables), len(speeds))
    if solver["hb_order_max"] < solver["hb_order"]:
        v.add("solver.hb_order_max", solver["hb_order_max"], f"is below the starting order hb_order = {solver['hb_order']}",
              "give hb_order_max >= hb_order")
    if v.problems:
        raise ModelError(v.problems, source)
    return DesignProblem(name, ptype, model, shaft, kind, variables, fixed, T_in, speeds, srange, harmonics, measure,
                         weights, tau, sig, min_wall, fm, dfm, dfo, mat, solver, source, data, load_def)


# resource bounds of the solver settings (runtime.limits); costs measured on the 2-core development
# machine under load (quiet_shaft, one start, hb_order 2..8: 7 s .. 302 s, 0.13 .. 0.59 GB)
SOLVER_RANGES = {"hb_order": (1, 10**6), "prescreen_points": (2, 1001), "starts": (1, 100), "verify_points": (2, 100_001),
                 "time_samples": (16, 2**20), "peak_slots": (1, 1000), "exchange_rounds": (1, 100), "max_iter": (1, 100_000),
                 "hb_order_max": (1, 64), "verify_attempts": (0, 20)}
HB_SECONDS_COEFF = 2.7e-4  # building and solving the harmonic-balance NLP: about this * U^1.5 s (U unknowns)
HB_BYTES_PER_UNKNOWN = 80e3  # peak memory per harmonic-balance unknown
GRID_SECONDS_PER_UNKNOWN = 2e-5  # one grid design: a sparse harmonic-balance solve, about this * U s
EIG_SECONDS_PER_DESIGN = 1e-3  # one grid design of frequency placement: an eigenvalue problem


def hb_unknowns(train, hb_order: int, n_speeds: int) -> int:
    """Upper bound of the harmonic-balance unknowns: n coordinates x (2|S| - 1) harmonics x speeds.

    S, the set of harmonics |sum_j a_j n_j| with |a_j| <= H over the meshes' orders n_j in the
    common period, has at most min((2H+1)^meshes, H sum n_j + 1) members.
    """
    cp = train.common_period_input_revolutions()
    base = [int(train.mesh_order(m) * cp) for m in train.meshes]
    H = int(hb_order)
    s_max = min((2 * H + 1) ** len(base), H * sum(base) + 1)
    return len(train.coordinates()) * (2 * s_max - 1) * max(n_speeds, 1)


def grid_seconds(train, ptype: str, solver: dict, points: int, nz: int, n_speeds: int) -> float:
    """Estimated time of evaluating a grid of points^nz designs."""
    per = (EIG_SECONDS_PER_DESIGN if ptype == "frequency_placement"
           else GRID_SECONDS_PER_UNKNOWN * hb_unknowns(train, solver["hb_order"], n_speeds))
    return float(points) ** nz * per


def solver_budget_problems(solver: dict, train, ptype, nz: int, n_speeds: int) -> list[Problem]:
    """Every solver setting within its range, and the NLP and the grids within the memory and time limits."""
    probs = []
    for key, (lo, hi) in SOLVER_RANGES.items():
        try:
            check_size(f"solver.{key}", solver[key], lo, hi, "a numerical setting; see docs/design.md", source="problem")
        except ModelError as exc:
            probs += exc.problems
    if probs or train is None or ptype not in PROBLEM_TYPES or nz == 0:
        return probs
    try:
        if ptype != "frequency_placement":
            U = hb_unknowns(train, solver["hb_order"], n_speeds)
            check_budget("solver.hb_order", solver["hb_order"],
                         f"a harmonic-balance NLP of up to {U} unknowns ({n_speeds} speed(s))",
                         memory_bytes=U * HB_BYTES_PER_UNKNOWN, seconds=HB_SECONDS_COEFF * U**1.5,
                         fix="lower hb_order (4 resolves the built-in trains) or use fewer speeds", source="problem")
        if ptype != "frequency_placement" and solver["hb_order_max"] > solver["hb_order"]:
            Umax = hb_unknowns(train, solver["hb_order_max"], n_speeds)
            check_budget("solver.hb_order_max", solver["hb_order_max"],
                         f"the adaptive harmonic order may reach a harmonic-balance NLP of up to {Umax} unknowns",
                         memory_bytes=Umax * HB_BYTES_PER_UNKNOWN,
                         fix=f"lower hb_order_max (default {_SOLVER_DEFAULTS['hb_order_max']}) or use fewer speeds",
                         source="problem")
        for key in ("prescreen_points", "verify_points"):
            n = solver[key]
            check_budget(f"solver.{key}", n, f"a grid of {n}^{nz} = {float(n) ** nz:.4g} designs",
                         seconds=grid_seconds(train, ptype, solver, n, nz, n_speeds),
                         fix=f"use fewer {key.replace('_', ' ')} (default {_SOLVER_DEFAULTS[key]})", source="problem")
    except ModelError as exc:
        probs += exc.problems
    return probs


# ==========================================================================
# closed-form shaft quantities (numeric or CasADi symbolic)
# ==========================================================================
def shear_stress(T, d, db):
    """Torsional shear stress at the surface of a (hollow) round shaft: 16 T d / (pi (d^4 - db^4))."""
    return 16.0 * T * d / (math.pi * (d**4 - db**4))


def bending_stress(Mb, d, db):
    """Bending stress at the surface: M c / I = 32 M d / (pi (d^4 - db^4))."""
    return 32.0 * Mb * d / (math.pi * (d**4 - db**4))


def shaft_mass(rho, d, db, L):
    return rho * math.pi * (d**2 - db**2) / 4.0 * L


# ==========================================================================
# the design space: z (SI) -> parameter vector
# ==========================================================================
class DesignSpace:
    def __init__(self, gm, prob: DesignProblem):
        self.gm, self.prob = gm, prob
        self.vars = prob.variables
        self.nz = len(self.vars)
        self.lb = np.array([x.lower for x in self.vars])
        self.ub = np.array([x.upper for x in self.vars])
        sh = prob.shaft
        p0 = gm.p()
        for k, val in prob.fixed.items():
            p0[gm.index(k)] = val
        if prob.material:
            p0[gm.index(f"E_{sh}")] = prob.material["E"]
            p0[gm.index(f"G_{sh}")] = prob.material["G"]
        self.p_base = p0
        self.density = prob.material.get("density", gm.train.shafts[sh].material.density)
        self.idx = [gm.index(x.param) for x in self.vars]
        self.names = {k: gm.index(f"{k}_{sh}") for k in ("d", "db", "L", "slat", "stor", "E", "G")}
        # nominal design of the model (clipped into the box for starts)
        self.z_nominal = np.array([p0[i] for i in self.idx])

    def z_of(self, zeta):
        return self.lb + (self.ub - self.lb) * zeta

    def zeta_of(self, z):
        return (np.asarray(z) - self.lb) / (self.ub - self.lb)

    def p_of(self, z):
        """Parameter vector (casadi SX/MX if z is symbolic, numpy otherwise)."""
        if isinstance(z, (ca.SX, ca.MX)):
            entries = [ca.DM(self.p_base[i]) if i not in self.idx else None for i in range(len(self.p_base))]
            for k, i in enumerate(self.idx):
                entries[i] = z[k]
            return ca.vertcat(*entries)
        p = self.p_base.copy()
        p[self.idx] = z
        return p

    def geometry(self, p):
        g = lambda k: p[self.names[k]]
        return g("d"), g("db"), g("L")

    def mass(self, p):
        d, db, L = self.geometry(p)
        return self.density * math.pi * (d**2 - db**2) / 4.0 * L

    def stiffness(self, p):
        d, db, L = self.geometry(p)
        I = math.pi * (d**4 - db**4) / 64.0
        ks = p[self.names["slat"]] * 3.0 * p[self.names["E"]] * I / L**3
        kt = p[self.names["stor"]] * p[self.names["G"]] * 2.0 * I / L
        return ks, kt


# ==========================================================================
# loads
# ==========================================================================
def static_loads(gm, input_torque: float) -> dict:
    """Static (rigid) loads from the input torque by power conservation: gear torques, mesh loads, shaft torque."""
    tr = gm.train
    ratio = tr.speed_ratios()
    T = {g: input_torque / abs(float(ratio[g])) for g in tr.gears}
    W = {m.name: T[m.pinion] / tr.gears[m.pinion].base_radius for m in tr.meshes.values()}
    return {"gear_torque": T, "mesh_load": W,
            "shaft_torque": {s.name: T[s.gears[0]] for s in tr.shafts.values()}}


# ==========================================================================
# harmonic balance: periodic steady state in the mesh harmonics
# ==========================================================================
def _fft_coeffs(vals: np.ndarray, tol_rel=1e-11):
    """vals (N, ...) over one period -> {signed harmonic: complex coefficient array}, negligible ones dropped."""
    N = vals.shape[0]
    c = np.fft.fft(vals, axis=0) / N
    scale = max(np.abs(c).max(), 1e-300)
    out = {}
    for k in range(N):
        m = k if k < N // 2 else k - N
        if np.abs(c[k]).max() > tol_rel * scale:
            if abs(m) > N // 4:
                raise RuntimeError(f"Fourier content at harmonic {m} close to Nyquist ({N} samples): increase the sample count")
            out[m] = c[k]
    return out


@dataclass
class SpeedData:
    w: float
    w0: float
    Tc: float
    S: list  # non-negative x harmonics
    Kd: dict  # d -> complex (n,n) of K(t) - K_mean
    Pe: dict  # m -> complex (n,)
    Pu: dict
    Fq: list  # per mesh: d -> complex (n,)
    Fqd: list
    F0e: list  # per mesh: m -> complex scalar
    F0u: list
    SF: list  # non-negative force harmonics
    maps: dict = field(default_factory=dict)  # the constant linear maps of the HB equations (HarmonicBalance._maps)


class HarmonicBalance:
    """Numeric Fourier structure of the model at each speed, and the HB equations (SX or numeric)."""

    def __init__(self, gm, space: DesignSpace, speeds, H: int, n_fft: int = 1024):
        self.gm, self.space, self.H = gm, space, H
        tr = gm.train
        self.n = gm.n
        self.Tc_rev = float(tr.common_period_input_revolutions())
        self.base = []
        for m in tr.meshes:
            b = float(tr.mesh_order(m)) * self.Tc_rev
            if abs(b - round(b)) > 1e-9:
                raise ModelError([Problem("meshes", m, "mesh order times the common period is not an integer",
                                          "check the tooth counts")], tr.name)
            self.base.append(int(round(b)))
        self.mesh_rows = [i for i, e in enumerate(gm.elements) if e[1] == "mesh"]
        self.mesh_names = [gm.elements[i][0] for i in self.mesh_rows]
        ug = tr.input_gear
        if f"u_{ug}" not in gm.input_names:
            raise ModelError([Problem("boundary.motor.rotation", "free", "the design NLP loads the train by the motor's prescribed wind-up",
                                      "use a model whose motor rotation is prescribed")], tr.name)
        self.iu = gm.input_names.index(f"u_{ug}")
        self.input_mesh = next(j for j, m in enumerate(self.mesh_names) if ug in (tr.meshes[m].pinion, tr.meshes[m].gear))
        p0 = space.p_base
        self._check_design_independence()
        n = self.n
        t, w, x, u = ca.SX.sym("t"), ca.SX.sym("w"), ca.SX.sym("x", 2 * n), ca.SX.sym("u", len(gm.input_names))
        F = gm.functions
        Pt = F["P"](t, p0, w, u)
        el = F["elements"](t, x, p0, w, u)[2][self.mesh_rows]
        Jx = ca.jacobian(el, x)
        F0 = ca.substitute(el, x, ca.DM.zeros(2 * n))
        u0 = ca.DM.zeros(len(gm.input_names))
        sub0 = lambda e: ca.substitute(e, u, u0)
        dU = lambda e: ca.jacobian(e, u)[:, self.iu]
        samp = ca.Function("samp", [t, w], [F["K"](t, p0, w) - F["K_mean"](p0), sub0(Pt), dU(Pt), sub0(Jx), sub0(F0), dU(F0)])
        self.data: list[SpeedData] = []
        nm = len(self.mesh_rows)
        for wv in speeds:
            Tc = 2 * math.pi * self.Tc_rev / wv
            ts = np.arange(n_fft) * Tc / n_fft
            out = samp.map(n_fft)(ts.reshape(1, -1), wv)
            arr = lambda k, r, c: np.array(out[k]).reshape(r, n_fft, c).transpose(1, 0, 2)
            Kd = _fft_coeffs(arr(0, n, n))
            Kd.pop(0, None)
            Pe = {m: c[:, 0] for m, c in _fft_coeffs(arr(1, n, 1)).items()}
            Pu = {m: c[:, 0] for m, c in _fft_coeffs(arr(2, n, 1)).items()}
            J = arr(3, nm, 2 * n)
            Fq = [{m: c for m, c in _fft_coeffs(J[:, j, :n]).items()} for j in range(nm)]
            Fqd = [{m: c for m, c in _fft_coeffs(J[:, j, n:]).items()} for j in range(nm)]
            f0e = arr(4, nm, 1)[:, :, 0]
            f0u = arr(5, nm, 1)[:, :, 0]
            F0e = [{m: c for m, c in _fft_coeffs(f0e[:, j]).items()} for j in range(nm)]
            F0u = [{m: c for m, c in _fft_coeffs(f0u[:, j]).items()} for j in range(nm)]
            S = sorted({abs(sum(a * b for a, b in zip(comb, self.base))) for comb in _combos(len(self.base), H)})
            SF = set()
            for j in range(nm):
                for d in set(Fq[j]) | set(Fqd[j]):
                    for k in S:
                        SF |= {abs(k + d), abs(-k + d)}
                SF |= {abs(m) for m in F0e[j]} | {abs(m) for m in F0u[j]}
            self.data.append(SpeedData(wv, 2 * math.pi / Tc, Tc, S, Kd, Pe, Pu, Fq, Fqd, F0e, F0u, sorted(SF)))
        # scaling: coordinates ~ W / K_ii, equations / W
        K0 = gm.K_mean(p0)
        self.W_ref = 1000.0
        self.xs = self.W_ref / np.abs(np.diag(K0))
        self.nx = [n * (2 * len(sd.S) - 1) for sd in self.data]
        for sd in self.data:
            sd.maps = self._maps(sd)

    def _maps(self, sd) -> dict:
        """The design-independent parts of the HB equations at one speed, as sparse matrices on the
        physical unknowns x = [Re X_0; Re X_m; Im X_m; ...] (m in S):

        * ``A_K``: the coupling by the harmonics of K(t) - K_mean (X_{m-d} with X_{-k} = conj X_k);
        * ``b_e``, ``b_u``: the forcing, P_m = Pe_m + u Pu_m;
        * ``G[j]``, ``g_e[j]``, ``g_u[j]``: mesh j's force harmonics [F_0, Re F_m, Im F_m, ...] (m in SF)
          = G x + g_e + u g_u (the q and qdot parts of the linearised mesh-force map);
        * ``xs``: the per-unknown scale (the NLP's unknowns are x / xs).

        The design-dependent block diagonal K_mean - (m w0)^2 M + i m w0 C is added by
        :meth:`residual` (symbolic) and :meth:`system` (numeric).
        """
        from scipy.sparse import csc_matrix

        n = self.n
        off, k = {}, 0
        for m in sd.S:
            off[m] = k
            k += n if m == 0 else 2 * n
        nx = k
        I, J, V = [], [], []

        def block(r0, c0, B):
            ii, jj = np.nonzero(B)
            I.append(r0 + ii); J.append(c0 + jj); V.append(B[ii, jj])

        for m in sd.S:
            rr, ri = off[m], off[m] + n  # rows of Re and (m > 0) Im of harmonic m
            for d, Kc in sd.Kd.items():
                kk = m - d
                if abs(kk) not in off:
                    continue
                sg = 1.0 if kk >= 0 else -1.0  # X_{-k} = conj X_k
                cr, ci = off[abs(kk)], off[abs(kk)] + n
                block(rr, cr, Kc.real)
                if kk != 0:
                    block(rr, ci, -sg * Kc.imag)
                if m != 0:
                    block(ri, cr, Kc.imag)
                    if kk != 0:
                        block(ri, ci, sg * Kc.real)
        cat = lambda L: np.concatenate(L) if L else np.zeros(0)
        A_K = csc_matrix((cat(V), (cat(I).astype(int), cat(J).astype(int))), shape=(nx, nx))
        b_e, b_u = np.zeros(nx), np.zeros(nx)
        for m in sd.S:
            for b, P in ((b_e, sd.Pe), (b_u, sd.Pu)):
                v = P.get(m, np.zeros(n)) + 0j
                b[off[m]:off[m] + n] = v.real
                if m != 0:
                    b[off[m] + n:off[m] + 2 * n] = v.imag
        offF, k = {}, 0
        for m in sd.SF:
            offF[m] = k
            k += 1 if m == 0 else 2
        nF = k
        G, g_e, g_u = [], [], []
        for j in range(len(self.mesh_rows)):
            I, J, V = [], [], []

            def row(r, c0, vec):
                nzi = np.nonzero(vec)[0]
                I.append(np.full(nzi.size, r)); J.append(c0 + nzi); V.append(vec[nzi])

            ge, gu = np.zeros(nF), np.zeros(nF)
            for m in sd.SF:
                rr, ri = offF[m], offF[m] + 1
                for d, c in sd.Fq[j].items():
                    kk = m - d
                    if abs(kk) not in off:
                        continue
                    sg, cr, ci = (1.0 if kk >= 0 else -1.0), off[abs(kk)], off[abs(kk)] + n
                    row(rr, cr, c.real)
                    if kk != 0:
                        row(rr, ci, -sg * c.imag)
                    if m != 0:
                        row(ri, cr, c.imag)
                        if kk != 0:
                            row(ri, ci, sg * c.real)
                for d, c in sd.Fqd[j].items():  # qdot harmonic = i (m - d) w0 X_{m-d}
                    kk = m - d
                    if abs(kk) not in off or kk == 0:
                        continue
                    sg, cr, ci, wk = (1.0 if kk >= 0 else -1.0), off[abs(kk)], off[abs(kk)] + n, kk * sd.w0
                    row(rr, cr, -wk * c.imag)
                    row(rr, ci, -wk * sg * c.real)
                    if m != 0:
                        row(ri, cr, wk * c.real)
                        row(ri, ci, -wk * sg * c.imag)
                for g, F0 in ((ge, sd.F0e[j]), (gu, sd.F0u[j])):
                    v = complex(F0.get(m, 0.0))
                    g[rr] = v.real
                    if m != 0:
                        g[ri] = v.imag
            G.append(csc_matrix((cat(V), (cat(I).astype(int), cat(J).astype(int))), shape=(nF, nx)))
            g_e.append(ge); g_u.append(gu)
        xs = np.concatenate([self.xs if m == 0 else np.r_[self.xs, self.xs] for m in sd.S])
        return {"A_K": A_K, "b_e": b_e, "b_u": b_u, "G": G, "g_e": g_e, "g_u": g_u, "xs": xs, "nF": nF}

    def system(self, i, p):
        """Numeric HB equations at speed i for a numeric parameter vector: A X = b_e + u b_u (scaled X, scipy CSC).

        The same equations as :meth:`residual` (a test checks A against its CasADi Jacobian).
        """
        from scipy.sparse import block_diag, diags

        sd, mp = self.data[i], self.data[i].maps
        F = self.gm.functions
        K0, M, C = (np.array(F[k](p)) for k in ("K_mean", "M", "C"))
        blocks = []
        for m in sd.S:
            wm = m * sd.w0
            Zr = K0 - wm**2 * M
            blocks.append(Zr if m == 0 else np.block([[Zr, -wm * C], [wm * C, Zr]]))
        A = ((block_diag(blocks, format="csc") + mp["A_K"]) @ diags(mp["xs"])) / self.W_ref
        return A.tocsc(), mp["b_e"] / self.W_ref, mp["b_u"] / self.W_ref

    def forces_numeric(self, i, X, u):
        """Numeric force harmonics per mesh (the same map as :meth:`force_harmonics`)."""
        mp = self.data[i].maps
        x = mp["xs"] * np.asarray(X)
        return [G @ x + ge + u * gu for G, ge, gu in zip(mp["G"], mp["g_e"], mp["g_u"])]

    def _check_design_independence(self):
        gm, sp = self.gm, self.space
        ps = ca.SX.sym("p", len(sp.p_base))
        t, w, x, u = ca.SX.sym("t"), ca.SX.sym("w"), ca.SX.sym("x", 2 * gm.n), ca.SX.sym("u", len(gm.input_names))
        el = gm.functions["elements"](t, x, ps, w, u)[2][self.mesh_rows]
        P = gm.functions["P"](t, ps, w, u)
        design_params = [sp.names[k] for k in ("d", "db", "L", "slat", "stor", "E", "G")]
        for nm, e in (("P", P), ("mesh force", el)):
            if any(ca.depends_on(ca.vec(e), ps[i]) for i in design_params):
                raise ModelError([Problem(nm, "(generated model)", "depends on the shaft design parameters",
                                          "the harmonic-balance design NLP assumes it does not")], gm.train.name)
        # K(t) - K_mean(p): numerically independent of the shaft (shaft terms cancel)
        rng = np.random.default_rng(0)
        p1 = sp.p_base.copy()
        for i in design_params:
            p1[i] *= 1.3 if i != sp.names["db"] else 1.0
        p1[sp.names["db"]] = 0.3 * p1[sp.names["d"]]
        for tt in rng.uniform(0, 0.01, 3):
            a = gm.K(tt, 100.0, sp.p_base) - gm.K_mean(sp.p_base)
            b = gm.K(tt, 100.0, p1) - gm.K_mean(p1)
            if np.abs(a - b).max() > 1e-9 * np.abs(gm.K_mean(sp.p_base)).max():
                raise ModelError([Problem("K(t)", "(generated model)", "its time-varying part depends on the shaft design",
                                          "the harmonic-balance design NLP assumes it does not")], gm.train.name)

    # ---- symbolic pieces ---------------------------------------------
    def wind_up(self, p):
        """Motor wind-up u(p) giving the static input-mesh load W_in; works for SX and numeric p."""
        sd = self.data[0]
        K0 = self.gm.functions["K_mean"](p)
        Pu0 = np.real(sd.Pu.get(0, np.zeros(self.n)))
        qs = ca.solve(K0, ca.DM(Pu0)) if isinstance(p, (ca.SX, ca.MX)) else np.linalg.solve(np.array(K0), Pu0)
        j = self.input_mesh
        a = ca.dot(ca.DM(np.real(sd.Fq[j].get(0))), qs) + float(np.real(sd.F0u[j].get(0, 0.0)))
        if not isinstance(p, (ca.SX, ca.MX)):
            a = float(a)
        return a, qs

    def _unpack(self, sd, X):
        """X (scaled real vector) -> {m: (re, im)} physical."""
        n, out, k = self.n, {}, 0
        xs = ca.DM(self.xs)
        for m in sd.S:
            if m == 0:
                out[0] = (X[k:k + n] * xs, ca.DM.zeros(n)); k += n
            else:
                out[m] = (X[k:k + n] * xs, X[k + n:k + 2 * n] * xs); k += 2 * n
        return out

    def design_change(self, p):
        """(dK, dM, dC): K_mean, M, C at p minus the same at the nominal design, sparsified (SX or numeric p).

        Only the few entries that the shaft design changes are structurally nonzero."""
        F = self.gm.functions
        return tuple(ca.sparsify(F[k](p) - ca.DM(F[k](self.space.p_base))) for k in ("K_mean", "M", "C"))

    def residual(self, i, X, p, u):
        """Scaled HB residual at speed i (SX p, SX or MX X): the numeric system at the nominal design
        (:meth:`system`) plus the design-dependent change of its block diagonal (:meth:`design_change`).
        Keeping only the changed entries symbolic keeps the NLP's expression graph small at high orders."""
        return self.residual_from_change(i, X, self.design_change(p), u)

    def residual_from_change(self, i, X, change, u):
        """:meth:`residual` with (dK, dM, dC) given (symbolic of the design variables, SX or MX)."""
        sd, n = self.data[i], self.n
        mp = sd.maps
        if "A0" not in mp:
            mp["A0"] = _dm(self.system(i, self.space.p_base)[0])
        dK, dM, dC = change
        r = ca.mtimes(mp["A0"], X) - ca.DM(mp["b_e"] / self.W_ref) - u * ca.DM(mp["b_u"] / self.W_ref)
        if dK.nnz() + dM.nnz() + dC.nnz() == 0:
            return r
        x = X * ca.DM(mp["xs"])
        res, k = [], 0
        for m in sd.S:
            wm = m * sd.w0
            dZ = dK - wm**2 * dM
            xr = x[k:k + n]
            if m == 0:
                res.append(ca.mtimes(dZ, xr)); k += n
            else:
                xi = x[k + n:k + 2 * n]
                res += [ca.mtimes(dZ, xr) - wm * ca.mtimes(dC, xi), ca.mtimes(dZ, xi) + wm * ca.mtimes(dC, xr)]
                k += 2 * n
        return r + ca.vertcat(*res) / self.W_ref

    def time_row(self, i) -> ca.Function:
        """t -> the row e(t) with F(t) = e(t) . [F_0, Re F_m, Im F_m, ...] (a CasADi function, for SX or MX t)."""
        sd = self.data[i]
        if "time_row" not in sd.maps:
            t = ca.SX.sym("t")
            row = []
            for m in sd.SF:
                row += [ca.SX(1.0)] if m == 0 else [2 * ca.cos(m * sd.w0 * t), -2 * ca.sin(m * sd.w0 * t)]
            sd.maps["time_row"] = ca.Function(f"time_row_{i}", [t], [ca.vertcat(*row)])
        return sd.maps["time_row"]

    def force_harmonics(self, i, X, u):
        """Per mesh: vector [F_0, Re F_m, Im F_m (m>0 in SF)] (N), linear in X and u."""
        mp = self.data[i].maps
        x = X * ca.DM(mp["xs"])
        return [ca.mtimes(_dm(G), x) + ca.DM(ge) + u * ca.DM(gu) for G, ge, gu in zip(mp["G"], mp["g_e"], mp["g_u"])]

    def time_matrix(self, i, ts):
        """E (len(ts), nF) with F(t) = E @ [F_0, Re F_m, Im F_m ...]."""
        sd = self.data[i]
        cols = []
        for m in sd.SF:
            if m == 0:
                cols.append(np.ones_like(ts))
            else:
                cols.append(2 * np.cos(m * sd.w0 * ts))
                cols.append(-2 * np.sin(m * sd.w0 * ts))
        return np.array(cols).T

    def rms_weights(self, i):
        sd = self.data[i]
        wts = []
        for m in sd.SF:
            wts += [0.0] if m == 0 else [2.0, 2.0]
        return np.array(wts)

    def states_time(self, i, X, ts):
        """Physical q(t) (len(ts), n) from a numeric scaled X."""
        sd = self.data[i]
        Xd = self._unpack(sd, ca.DM(X))
        q = np.zeros((len(ts), self.n)); qd = np.zeros_like(q)
        for m, (xr, xi) in Xd.items():
            Xc = np.array(xr).ravel() + 1j * np.array(xi).ravel()
            e = np.exp(1j * m * sd.w0 * ts)
            f = 1.0 if m == 0 else 2.0
            q += f * np.real(np.outer(e, Xc))
            qd += f * np.real(np.outer(1j * m * sd.w0 * e, Xc))
        return q, qd


def refine_extremum(v, omegas, period, t0, sign):
    """Newton on dF/dt = 0 from a time sample t0, for F(t) = v0 + 2 sum_k (a_k cos(w_k t) - b_k sin(w_k t)),
    v = [v0, a_1, b_1, a_2, b_2, ...], w_k = `omegas` (rad/s): the peak (sign +1) or minimum (-1) near t0.

    Returns (t, F(t)); never worse than the sample itself.
    """
    ms = np.asarray(omegas, float)
    a, b = v[1::2], v[2::2]
    F = lambda t: v[0] + 2 * np.sum(a * np.cos(ms * t) - b * np.sin(ms * t))
    t, f0 = float(t0), F(t0)
    h = (ms.max() if ms.size else 1.0)
    for _ in range(8):
        d1 = 2 * np.sum(-a * ms * np.sin(ms * t) - b * ms * np.cos(ms * t))
        d2 = 2 * np.sum(-a * ms**2 * np.cos(ms * t) + b * ms**2 * np.sin(ms * t))
        if sign * d2 >= 0:
            break
        step = float(np.clip(-d1 / d2, -1.0 / h, 1.0 / h))
        t += step
        if abs(step) < 1e-15 * max(period, 1.0):
            break
    ft = F(t)
    if sign * ft < sign * f0:
        return float(t0), float(f0)
    return float(t % period), float(ft)


def _dm(A):
    """scipy sparse matrix -> casadi DM with the same sparsity."""
    A = A.tocsc()
    A.sort_indices()
    return ca.DM(ca.Sparsity(A.shape[0], A.shape[1], A.indptr.tolist(), A.indices.tolist()), A.data)


def _combos(k, H):
    if k == 0:
        return [()]
    return [(a,) + rest for a in range(-H, H + 1) for rest in _combos(k - 1, H)]


# ==========================================================================
# the design model: all symbolic and numeric evaluators of one problem
# ==========================================================================
class DesignModel:
    """All symbolic and numeric evaluators of one problem.

    Parameters
    ----------
    gm : GeneratedModel
    prob : DesignProblem
    hb_order : int, optional
        Harmonic-balance order H (default: the problem's ``solver.hb_order``, the
        start of the adaptive choice in :func:`solve_problem`).
    """

    def __init__(self, gm, prob: DesignProblem, hb_order: int | None = None):
        self.gm, self.prob = gm, prob
        self.hb_order = int(hb_order or prob.solver["hb_order"])
        self.space = sp = DesignSpace(gm, prob)
        self.loads = static_loads(gm, prob.input_torque)
        self.mesh_names = [e[0] for e in gm.elements if e[1] == "mesh"]
        self.W = np.array([self.loads["mesh_load"][m] for m in self.mesh_names])
        self.T_shaft = self.loads["shaft_torque"][prob.shaft]
        self.F_bend = float(max(self.W))  # cantilever tip load: the larger transmitted mesh load
        self.needs_hb = prob.type in ("quiet_shaft", "lightest_shaft")
        self.needs_eig = prob.type == "frequency_placement" or prob.frequency_margin_min is not None
        self.hb = HarmonicBalance(gm, sp, prob.speeds, self.hb_order) if self.needs_hb else None
        # tightening of the dynamic limits per (speed, mesh) after a failed time-integration check (1 = none)
        self.limit_scale = np.ones((len(prob.speeds), len(self.W))) if self.needs_hb else None
        # symbolic design
        self.zeta = ca.SX.sym("zeta", sp.nz)
        z = ca.DM(sp.lb) + ca.DM(sp.ub - sp.lb) * self.zeta
        self.p_sym = sp.p_of(z)
        d, db, L = sp.geometry(self.p_sym)
        self.mass_sym = sp.density * ca.pi * (d**2 - db**2) / 4 * L
        self.tau_sym = 16 * self.T_shaft * d / (ca.pi * (d**4 - db**4))
        self.sig_sym = 32 * self.F_bend * L * d / (ca.pi * (d**4 - db**4))
        self.mass_nominal = sp.mass(self.space.p_base)
        if self.needs_eig:
            self._eig_setup()
        if self.needs_hb:
            a, _ = self.hb.wind_up(self.p_sym)
            self.u_sym = float(self.W[self.hb.input_mesh]) / a
            nts = prob.solver["time_samples"]
            self.ts = [np.arange(nts) * sd.Tc / nts for sd in self.hb.data]
            self.E = [self.hb.time_matrix(i, self.ts[i]) for i in range(len(self.hb.data))]
        self._numeric_functions()

    # ---- eigen set-up ------------------------------------------------
    def _eig_setup(self):
        prob, gm = self.prob, self.gm
        M0 = gm.M(self.space.p_base)
        K0 = gm.K_mean(self.space.p_base)
        from .modal import generalized_eig

        lam0, _ = generalized_eig(K0, M0)
        self.eig_modes = [i for i in range(gm.n) if lam0[i] > 1e-6 * lam0.max() and np.sqrt(lam0[i]) / (2 * np.pi) > 1.0]
        self.lam_ref = lam0[self.eig_modes]
        self.Sq = 1.0 / np.sqrt(np.abs(np.diag(M0)))
        lo, hi = prob.speed_range
        self.bands = []  # (mesh, harmonic, f_lo, f_hi)
        for m in gm.train.meshes:
            for h in prob.harmonics:
                self.bands.append((m, h, h * gm.train.mesh_frequency(m, lo), h * gm.train.mesh_frequency(m, hi)))
        self.n_pairs = len(self.eig_modes) * len(self.bands)

    def margins_from_freqs(self, f):
        """(modes, bands) signed relative margins: max(1 - f/lo, f/hi - 1); negative inside the band."""
        lo = np.array([b[2] for b in self.bands]); hi = np.array([b[3] for b in self.bands])
        f = np.asarray(f)[..., :, None]
        return np.maximum(1 - f / lo, f / hi - 1)

    # ---- numeric evaluators -------------------------------------------
    def _numeric_functions(self):
        z = self.zeta
        self.f_geom = ca.Function("geom", [z], [self.mass_sym, self.tau_sym, self.sig_sym])
        d, db, _ = self.space.geometry(self.p_sym)
        self.f_wall = ca.Function("wall", [z], [d - db])
        if self.needs_hb:
            self.f_u = ca.Function("u_static", [z], [self.u_sym])
            self.f_change = ca.Function("design_change", [z], list(self.hb.design_change(self.p_sym)))
        F = self.gm.functions
        self.f_KM = ca.Function("KM", [z], [F["K_mean"](self.p_sym), F["M"](self.p_sym)])

    def eval_geometry(self, zeta):
        m, t, s = self.f_geom(zeta)
        return float(m), float(t), float(s)

    def eval_frequencies(self, zeta_batch):
        """Natural frequencies (Hz) of the mean system for a batch (B, nz) of designs."""
        zb = np.atleast_2d(zeta_batch)
        K, M = self.f_KM.map(zb.shape[0])(zb.T)
        n = self.gm.n
        K = np.array(K).reshape(n, zb.shape[0], n).transpose(1, 0, 2)
        M = np.array(M).reshape(n, zb.shape[0], n).transpose(1, 0, 2)
        L = np.linalg.cholesky(M)
        Li = np.linalg.inv(L)
        A = Li @ K @ np.swapaxes(Li, 1, 2)
        lam = np.linalg.eigvalsh(0.5 * (A + np.swapaxes(A, 1, 2)))
        return np.sqrt(np.clip(lam, 0, None)) / (2 * np.pi)

    def eval_margin(self, zeta_batch):
        f = self.eval_frequencies(zeta_batch)[:, self.eig_modes]
        return self.margins_from_freqs(f).reshape(f.shape[0], -1).min(axis=1)

    @property
    def mean_load(self) -> bool:
        """True: the wind-up is solved per speed so that the periodic mean input-mesh force is W (LoadBasis.MEAN)."""
        return self.prob.load_definition is LoadBasis.MEAN

    def p_of_zeta(self, zeta) -> np.ndarray:
        return self.space.p_of(self.space.z_of(np.asarray(zeta, float)))

    def static_wind_up(self, zeta) -> float:
        """The mean-stiffness (static-definition) wind-up u(p) = W_in / a(p) of a design (rad)."""
        a, _ = self.hb.wind_up(self.p_of_zeta(zeta))
        return float(self.W[self.hb.input_mesh]) / a

    def solve_hb_numeric(self, zeta):
        """Periodic steady state at each speed: list of (X scaled, u, force-harmonic vectors per mesh).

        One sparse LU per speed (``HarmonicBalance.system``).  Mean load (default): the response
        is affine in the wind-up u, so the solutions at the mean-stiffness wind-up u_s and at
        u = 0 combine to the u whose periodic mean input-mesh force (harmonic 0) is exactly W_in.
        """
        from scipy.sparse.linalg import splu

        p = self.p_of_zeta(zeta)
        u_s = self.static_wind_up(zeta)
        j = self.hb.input_mesh
        out = []
        for i in range(len(self.hb.data)):
            A, b_e, b_u = self.hb.system(i, p)
            lu = splu(A)
            X = lu.solve(b_e + u_s * b_u)
            F = self.hb.forces_numeric(i, X, u_s)
            u = u_s
            if self.mean_load:
                X_e = lu.solve(b_e)
                F_e = self.hb.forces_numeric(i, X_e, 0.0)
                c = (self.W[j] - F_e[j][0]) / (F[j][0] - F_e[j][0])
                X = X_e + c * (X - X_e)
                F = [fe + c * (f - fe) for f, fe in zip(F, F_e)]
                u = c * u_s
            out.append((X, u, F))
        return out

    def wind_ups(self, zeta) -> list[float]:
        """The input wind-up (rad) at each operating speed: per speed for the mean load, else the static one."""
        return [u for _, u, _ in self.solve_hb_numeric(zeta)]

    def response_metrics(self, zeta, hb=None):
        """Per speed and mesh: rms fluctuation, peak, min, dynamic factor (peak / static load), mean."""
        hb = hb if hb is not None else self.solve_hb_numeric(zeta)
        rows = []
        for i, (X, u, Fh) in enumerate(hb):
            wts = self.hb.rms_weights(i)
            r = []
            for j, v in enumerate(Fh):
                Ft = self.E[i] @ v
                tp, Fp = self._refine_extremum(i, v, self.ts[i][Ft.argmax()], +1)
                tm, Fm = self._refine_extremum(i, v, self.ts[i][Ft.argmin()], -1)
                r.append({"rms": float(np.sqrt(wts @ v**2)), "peak": Fp, "min": Fm, "t_peak": tp, "t_min": tm,
                          "mean": float(v[0]), "dynamic_factor": float(Fp / self.W[j]), "contact_loss": contact_loss(Fm)})
            rows.append(r)
        return rows

    def _refine_extremum(self, i, v, t0, sign):
        """The continuous-time peak (sign +1) or minimum (-1) of force harmonics v near the time sample t0."""
        sd = self.hb.data[i]
        return refine_extremum(v, np.array([m for m in sd.SF if m != 0], float) * sd.w0, sd.Tc, t0, sign)

    # ---- the objective value of a design (the same as the NLP's) ------
    def objective_value(self, zeta, metrics=None):
        pt = self.prob.type
        if pt == "frequency_placement":
            return float(self.eval_margin(np.atleast_2d(zeta))[0])
        if pt == "lightest_shaft":
            return self.eval_geometry(zeta)[0]
        mt = metrics if metrics is not None else self.response_metrics(zeta)
        return self._quiet_value(mt)

    def _quiet_value(self, mt):
        key = self.prob.measure
        tot = 0.0
        for r in mt:
            for j, m in enumerate(self.mesh_names):
                w = self.prob.mesh_weights.get(m, 0.0)
                val = r[j]["rms"] if key == "rms" else r[j]["peak"] - r[j]["min"]
                tot += w * val / self.W[j]
        return tot / len(mt)

    def constraint_values(self, zeta, metrics=None):
        """{constraint: (value, limit, violation >= 0 means violated by that much, relative)}."""
        prob = self.prob
        mass, tau, sig = self.eval_geometry(zeta)
        c = {"shear_stress_max": (tau, prob.shear_stress_max), "bending_stress_max": (sig, prob.bending_stress_max)}
        z = self.space.z_of(np.asarray(zeta))
        if prob.min_wall is not None and any(v.name == "bore" for v in self.space.vars):
            p = self.space.p_of(z)
            d, db, _ = self.space.geometry(p)
            c["min_wall_thickness"] = (2 * prob.min_wall - (d - db), 0.0)  # value <= 0
        if prob.frequency_margin_min is not None:
            mg = float(self.eval_margin(np.atleast_2d(zeta))[0])
            c["frequency_margin_min"] = (-mg, -prob.frequency_margin_min)
        if prob.type == "lightest_shaft":
            mt = metrics if metrics is not None else self.response_metrics(zeta)
            if prob.dynamic_factor_max is not None:
                c["dynamic_factor_max"] = (max(r[j]["dynamic_factor"] for r in mt for j in range(len(self.W))), prob.dynamic_factor_max)
            if prob.dynamic_force_max is not None:
                c["dynamic_force_max"] = (max(r[j]["peak"] for r in mt for j in range(len(self.W))), prob.dynamic_force_max)
        return {k: (v, lim, (v - lim) / (abs(lim) if lim else prob.min_wall)) for k, (v, lim) in c.items()}

    def evaluate(self, zeta):
        """Objective, constraints and feasibility of one design (numeric; the grid-search evaluator)."""
        mt = self.response_metrics(zeta) if self.needs_hb else None
        obj = self.objective_value(zeta, mt) if self.prob.type != "quiet_shaft" else self._quiet_value(mt)
        cons = self.constraint_values(zeta, mt)
        return obj, cons, mt


# ==========================================================================
# the harmonic order: an a posteriori error estimate
# ==========================================================================
def estimated_quantities(prob: DesignProblem) -> tuple[str, ...]:
    """The response quantities the problem's objective and constraints use (what the HB error estimate watches)."""
    if prob.type == "lightest_shaft":
        return ("peak",)
    return ("rms",) if prob.measure == "rms" else ("peak", "min")


def hb_error_estimate(dm: DesignModel, zetas, reference: DesignModel | None = None) -> dict:
    """A posteriori error of the harmonic balance at order H: twice the largest change, from order H
    to H + 2, of the response quantities the problem uses (:func:`estimated_quantities`: the peak for
    the dynamic limits, the RMS or the peak and minimum for the quiet shaft), divided by the mesh load
    (dynamic-factor units), over the given designs, speeds and meshes.

    The factor 2 makes it a bound when going to H + 2 at least halves the error (spectral
    convergence; tests check it against time integration).  Returns {"order", "reference_order",
    "error_estimate", "worst": (design index, speed, mesh, quantity)}.
    """
    ref = reference or DesignModel(dm.gm, dm.prob, dm.hb_order + 2)
    eta, worst = 0.0, None
    for k, z in enumerate(np.atleast_2d(zetas)):
        for i, (ra, rb) in enumerate(zip(dm.response_metrics(z), ref.response_metrics(z))):
            for j, W in enumerate(dm.W):
                for key in estimated_quantities(dm.prob):
                    e = abs(ra[j][key] - rb[j][key]) / W
                    if e > eta:
                        eta, worst = e, (k, float(dm.prob.speeds[i]), dm.mesh_names[j], key)
    return {"order": dm.hb_order, "reference_order": ref.hb_order, "error_estimate": 2.0 * eta, "worst": worst,
            "quantities": list(estimated_quantities(dm.prob))}


def adapt_hb_order(dm: DesignModel, zetas, progress=None) -> tuple[DesignModel, list[dict]]:
    """The smallest order H >= dm's whose error estimate at `zetas` is <= solver.hb_tol (steps of 2,
    up to solver.hb_order_max).  Returns the design model at that order and the estimates tried."""
    say = progress or (lambda msg: None)
    tol, hmax = dm.prob.solver["hb_tol"], dm.prob.solver["hb_order_max"]
    hist = []
    while True:
        nxt = DesignModel(dm.gm, dm.prob, dm.hb_order + 2)
        nxt.limit_scale = dm.limit_scale.copy()
        est = hb_error_estimate(dm, zetas, nxt)
        est["accepted"] = est["error_estimate"] <= tol
        hist.append(est)
        say(f"harmonic order {dm.hb_order}: error estimate {est['error_estimate']:.2e} (vs order {nxt.hb_order}; "
            f"tolerance {tol:g})" + ("" if est["accepted"] else " - raising the order"))
        if est["accepted"]:
            return dm, hist
        if nxt.hb_order + 2 > hmax:
            est["note"] = f"order {nxt.hb_order} is the largest allowed (solver.hb_order_max = {hmax}); its estimate is not available"
            return nxt, hist
        dm = nxt


# ==========================================================================
# NLP assembly
# ==========================================================================
class _Recorder(ca.Callback):
    """Ipopt iteration callback: records the design variables and the objective per iteration."""

    def __init__(self, nx, ng, np_, nz):
        ca.Callback.__init__(self)
        self.nx, self.ng, self.np_, self.nz = nx, ng, np_, nz
        self.path, self.f = [], []
        self.construct("recorder", {})

    def get_n_in(self):
        return ca.nlpsol_n_out()

    def get_n_out(self):
        return 1

    def get_name_in(self, i):
        return ca.nlpsol_out(i)

    def get_name_out(self, i):
        return "ret"

    def get_sparsity_in(self, i):
        n = ca.nlpsol_out(i)
        if n == "f":
            return ca.Sparsity.scalar()
        if n in ("x", "lam_x"):
            return ca.Sparsity.dense(self.nx)
        if n in ("g", "lam_g"):
            return ca.Sparsity.dense(self.ng)
        return ca.Sparsity.dense(self.np_)

    def eval(self, arg):
        self.path.append(np.array(arg[0]).ravel()[: self.nz].copy())
        self.f.append(float(arg[1]))
        return [0]


@dataclass
class NLP:
    x: ca.SX
    p: ca.SX
    f: ca.SX
    g: ca.SX
    lbx: np.ndarray
    ubx: np.ndarray
    lbg: np.ndarray
    ubg: np.ndarray
    labels: list  # per g row
    layout: dict  # name -> slice of x
    p_layout: dict
    solver: object = None
    recorder: object = None
    problem_dict: dict = None
    options: dict = None
    _warm: object = None

    def warm_solver(self):
        """A second Ipopt instance on the same NLP that starts from given primal and dual values (built on first use)."""
        if self._warm is None:
            opts = dict(self.options)
            opts.update({"ipopt.warm_start_init_point": "yes", "ipopt.warm_start_bound_push": 1e-9,
                         "ipopt.warm_start_slack_bound_push": 1e-9, "ipopt.warm_start_mult_bound_push": 1e-9,
                         "ipopt.mu_init": 1e-7})
            self._warm = ca.nlpsol("design_warm", "ipopt", self.problem_dict, opts)
        return self._warm


def build_nlp(dm: DesignModel, ipopt_options: dict | None = None) -> NLP:
    prob = dm.prob
    xs, lbx, ubx, layout = [], [], [], {}
    ps, p_layout = [], {}
    g, lbg, ubg, labels = [], [], [], []

    def addx(name, sym, lo, hi):
        k0 = sum(int(s.numel()) for s in xs)
        xs.append(sym); lbx.extend(lo); ubx.extend(hi)
        layout[name] = slice(k0, k0 + int(sym.numel()))

    def addp(name, sym):
        k0 = sum(int(s.numel()) for s in ps)
        ps.append(sym); p_layout[name] = slice(k0, k0 + int(sym.numel()))

    def addg(expr, lo, hi, label):
        g.append(expr); lbg.extend(np.broadcast_to(lo, (int(expr.numel()),))); ubg.extend(np.broadcast_to(hi, (int(expr.numel()),)))
        labels.extend([label] * int(expr.numel()))

    # MX graph: the large linear parts of the harmonic balance stay single sparse-matrix nodes (their
    # Jacobian is the matrix itself); the small nonlinear pieces are SX functions of the design variables
    SYM = ca.MX
    nz = dm.space.nz
    zeta = SYM.sym("zeta", nz)
    addx("zeta", zeta, [0.0] * nz, [1.0] * nz)
    mass, tau, sig = dm.f_geom(zeta)
    # stresses (scaled by the allowables)
    addg(tau / prob.shear_stress_max, -np.inf, 1.0, "shear_stress_max")
    addg(sig / prob.bending_stress_max, -np.inf, 1.0, "bending_stress_max")
    if prob.min_wall is not None and any(v.name == "bore" for v in dm.space.vars):
        addg((dm.f_wall(zeta) - 2 * prob.min_wall) / prob.min_wall, 0.0, np.inf, "min_wall_thickness")
    f = 0
    # eigenpairs
    if dm.needs_eig:
        n = dm.gm.n
        nmod = len(dm.eig_modes)
        lam = SYM.sym("lam", nmod)
        phi = SYM.sym("phi", n, nmod)
        addx("lam", lam, [1e-4] * nmod, [np.inf] * nmod)
        addx("phi", ca.vec(phi), [-np.inf] * (n * nmod), [np.inf] * (n * nmod))
        side = SYM.sym("side", nmod, len(dm.bands))
        addp("side", ca.vec(side))
        Kz, Mz = dm.f_KM(zeta)
        S = ca.DM(np.diag(dm.Sq))
        Ks, Ms = S @ Kz @ S, S @ Mz @ S
        freqs = []
        for k in range(nmod):
            lk = lam[k] * dm.lam_ref[k]
            addg(ca.mtimes(Ks - lk * Ms, phi[:, k]) / dm.lam_ref[k], 0.0, 0.0, f"eigen_{k + 1}")
            addg(ca.mtimes(phi[:, k].T, ca.mtimes(Ms, phi[:, k])), 1.0, 1.0, f"eigen_norm_{k + 1}")
            freqs.append(ca.sqrt(lk) / (2 * ca.pi))
        for k in range(nmod - 1):  # ascending order: no two eigenpair variables can collapse onto one eigenpair
            addg((lam[k + 1] * dm.lam_ref[k + 1] - (1 + 1e-4) * lam[k] * dm.lam_ref[k]) / dm.lam_ref[k + 1], 0.0, np.inf,
                 f"eigen_order_{k + 1}")
        margins = []
        for k in range(nmod):
            for b, (_, _, flo, fhi) in enumerate(dm.bands):
                s = side[k, b]
                edge = (1 - s) / 2 * flo + (1 + s) / 2 * fhi
                margins.append(s * (freqs[k] / edge - 1))
        margins = ca.vertcat(*margins)
        if prob.type == "frequency_placement":
            tvar = SYM.sym("t_margin")
            addx("t_margin", tvar, [-1.0], [10.0])
            addg(margins - tvar, 0.0, np.inf, "frequency_margin")
            f = -tvar
        else:
            addg(margins, prob.frequency_margin_min, np.inf, "frequency_margin_min")
    # periodic steady state
    if dm.needs_hb:
        hb = dm.hb
        Fh_all = []
        for i, sd in enumerate(hb.data):
            X = SYM.sym(f"X{i}", hb.nx[i])
            addx(f"X{i}", X, [-np.inf] * hb.nx[i], [np.inf] * hb.nx[i])
            ui = dm.f_u(zeta)
            if dm.mean_load:  # the wind-up at this speed, as a multiple of the mean-stiffness one
                v = SYM.sym(f"windup_{i}")
                addx(f"windup_{i}", v, [0.2], [5.0])
                ui = ui * v
            addg(hb.residual_from_change(i, X, dm.f_change(zeta), ui), 0.0, 0.0, f"periodic_steady_state_{sd.w:g}")
            # lifted force harmonics (scaled by the mesh load): keeps the Lagrangian Hessian sparse
            Fl = []
            for j, Fe in enumerate(hb.force_harmonics(i, X, ui)):
                Fs = SYM.sym(f"F{i}_{j}", int(Fe.numel()))
                addx(f"F{i}_{j}", Fs, [-np.inf] * int(Fe.numel()), [np.inf] * int(Fe.numel()))
                addg(Fs - Fe / dm.W[j], 0.0, 0.0, f"force_harmonics_{sd.w:g}")
                if dm.mean_load and j == hb.input_mesh:
                    assert sd.SF[0] == 0  # the first lifted entry is the mean (harmonic 0)
                    addg(Fs[0] - 1.0, 0.0, 0.0, f"mean_load_{sd.w:g}")
                Fl.append(Fs * dm.W[j])
            Fh_all.append(Fl)
        nm = len(dm.mesh_names)
        slots = prob.solver["peak_slots"]
        need_peaks = prob.type == "lightest_shaft" or prob.measure == "peak_to_peak"
        if need_peaks:
            tp = SYM.sym("t_peak", len(hb.data) * nm * slots)
            tm = SYM.sym("t_min", len(hb.data) * nm * slots)
            addp("t_peak", tp); addp("t_min", tm)

        def F_at(i, j, tsym):
            return ca.dot(hb.time_row(i)(tsym), Fh_all[i][j])

        if prob.type == "quiet_shaft":
            tot = 0
            for i in range(len(hb.data)):
                wts = ca.DM(hb.rms_weights(i))
                for j, m in enumerate(dm.mesh_names):
                    w = prob.mesh_weights.get(m, 0.0)
                    if w == 0:
                        continue
                    if prob.measure == "rms":
                        tot += w * ca.sqrt(ca.dot(wts, Fh_all[i][j] ** 2)) / dm.W[j]
                    else:
                        fmax = SYM.sym(f"Fmax_{i}_{j}"); fmin = SYM.sym(f"Fmin_{i}_{j}")
                        addx(f"Fmax_{i}_{j}", fmax, [-np.inf], [np.inf]); addx(f"Fmin_{i}_{j}", fmin, [-np.inf], [np.inf])
                        for k in range(slots):
                            kk = (i * nm + j) * slots + k
                            addg((fmax - F_at(i, j, tp[kk])) / dm.W[j], 0.0, np.inf, f"peak_epigraph_{m}")
                            addg((F_at(i, j, tm[kk]) - fmin) / dm.W[j], 0.0, np.inf, f"min_epigraph_{m}")
                        tot += w * (fmax - fmin) / dm.W[j]
            f = tot / len(hb.data)
        else:  # lightest shaft
            f = mass / dm.mass_nominal
            # the limits times a per-(speed, mesh) scale <= 1: tightened after a failed time-integration check
            lim_s = SYM.sym("limit_scale", len(hb.data) * nm)
            addp("limit_scale", lim_s)
            for i in range(len(hb.data)):
                for j, m in enumerate(dm.mesh_names):
                    for k in range(slots):
                        kk = (i * nm + j) * slots + k
                        Fk = F_at(i, j, tp[kk])
                        if prob.dynamic_factor_max is not None:
                            addg(Fk / dm.W[j] - prob.dynamic_factor_max * lim_s[i * nm + j], -np.inf, 0.0, "dynamic_factor_max")
                        if prob.dynamic_force_max is not None:
                            addg(Fk / prob.dynamic_force_max - lim_s[i * nm + j], -np.inf, 0.0, "dynamic_force_max")
    if prob.type == "lightest_shaft" and not dm.needs_hb:
        f = mass / dm.mass_nominal
    x = ca.vertcat(*xs)
    p = ca.vertcat(*ps) if ps else SYM(0, 1)
    nlp = NLP(x, p, f, ca.vertcat(*g), np.array(lbx, float), np.array(ubx, float), np.array(lbg, float), np.array(ubg, float),
              labels, layout, p_layout)
    opts = {"print_time": False, "ipopt.sb": "yes", "ipopt.print_level": 0,
            "ipopt.max_iter": prob.solver["max_iter"], "ipopt.tol": prob.solver["tol"],
            "ipopt.mu_strategy": "adaptive"}
    rec = _Recorder(int(x.numel()), int(nlp.g.numel()), int(p.numel()), nz)
    opts["iteration_callback"] = rec
    opts.update(ipopt_options or {})
    nlp.recorder = rec
    nlp.problem_dict = {"x": x, "p": p, "f": f, "g": nlp.g}
    nlp.options = opts
    nlp.solver = ca.nlpsol("design", "ipopt", nlp.problem_dict, opts)
    return nlp


# ==========================================================================
# start points, solve, verification
# ==========================================================================
def _grid(nz, npts):
    axes = [np.linspace(0, 1, npts)] * nz
    return np.array(np.meshgrid(*axes, indexing="ij")).reshape(nz, -1).T


def grid_evaluate(dm: DesignModel, zetas, progress=None):
    """Objective and max relative constraint violation for each row of zetas (numeric, no Ipopt)."""
    obj = np.full(len(zetas), np.nan)
    viol = np.zeros(len(zetas))
    per = {}
    if dm.prob.type == "frequency_placement" or dm.needs_eig:
        margins = dm.eval_margin(zetas)
    for k, zt in enumerate(zetas):
        mass, tau, sig = dm.eval_geometry(zt)
        cons = {"shear_stress_max": (tau - dm.prob.shear_stress_max) / dm.prob.shear_stress_max,
                "bending_stress_max": (sig - dm.prob.bending_stress_max) / dm.prob.bending_stress_max}
        if dm.prob.min_wall is not None and any(v.name == "bore" for v in dm.space.vars):
            d, db, _ = dm.space.geometry(dm.space.p_of(dm.space.z_of(zt)))
            cons["min_wall_thickness"] = (2 * dm.prob.min_wall - (d - db)) / dm.prob.min_wall
        if dm.prob.frequency_margin_min is not None:
            cons["frequency_margin_min"] = dm.prob.frequency_margin_min - margins[k]
        mt = None
        if cons.get("min_wall_thickness", -1.0) > 0:  # no shaft wall: the response is not defined; infeasible anyway
            obj[k] = np.nan
            for c, v in cons.items():
                per.setdefault(c, np.zeros(len(zetas)))[k] = v
            viol[k] = max(cons.values())
            if progress:
                progress(k + 1, len(zetas))
            continue
        if dm.needs_hb:
            mt = dm.response_metrics(zt)
            if dm.prob.dynamic_factor_max is not None and dm.prob.type == "lightest_shaft":
                kv = max(r[j]["dynamic_factor"] for r in mt for j in range(len(dm.W)))
                cons["dynamic_factor_max"] = (kv - dm.prob.dynamic_factor_max) / dm.prob.dynamic_factor_max
            if dm.prob.dynamic_force_max is not None and dm.prob.type == "lightest_shaft":
                fp = max(r[j]["peak"] for r in mt for j in range(len(dm.W)))
                cons["dynamic_force_max"] = (fp - dm.prob.dynamic_force_max) / dm.prob.dynamic_force_max
        if dm.prob.type == "frequency_placement":
            obj[k] = margins[k]
        elif dm.prob.type == "lightest_shaft":
            obj[k] = mass
        else:
            obj[k] = dm._quiet_value(mt)
        for c, v in cons.items():
            per.setdefault(c, np.zeros(len(zetas)))[k] = v
        vals = np.array(list(cons.values()), float)
        viol[k] = np.inf if (not np.all(np.isfinite(vals)) or not np.isfinite(obj[k])) else max(0.0, vals.max())
        if progress:
            progress(k + 1, len(zetas))
    return obj, viol, per


def _better(dm):
    """Sign: +1 if larger objective is better (margin), -1 for minimisation."""
    return 1.0 if dm.prob.type == "frequency_placement" else -1.0


def check_feasibility(dm: DesignModel, zetas, obj, viol, per, analytic_only=False):
    """Raise ModelError naming the violated constraint when no prescreen design (nor the box's best corner) is feasible.

    With analytic_only, only the provable cases (a stress above its allowable over the whole box) raise; the
    grid-based diagnosis is returned as a list of Problems instead (the caller tries Ipopt first).
    """
    if np.any(viol <= 1e-9):
        return []
    probs = []
    prob = dm.prob
    fields = {"shear_stress_max": "constraints.shear_stress_max", "bending_stress_max": "constraints.bending_stress_max",
              "min_wall_thickness": "variables.min_wall_thickness", "frequency_margin_min": "constraints.frequency_margin_min",
              "dynamic_factor_max": "constraints.dynamic_factor_max", "dynamic_force_max": "constraints.dynamic_force_max"}
    # analytic: the stresses are smallest at the largest diameter, smallest bore and (bending) shortest length
    zbest = np.array([1.0 if v.name == "diameter" else 0.0 for v in dm.space.vars])
    m, tau, sig = dm.eval_geometry(zbest)
    desc = ", ".join(f"{v.name} {dm.space.z_of(zbest)[k] / v.scale:g} {v.unit}" for k, v in enumerate(dm.space.vars))
    if tau > prob.shear_stress_max:
        probs.append(Problem(fields["shear_stress_max"], f"{prob.shear_stress_max / 1e6:g} MPa",
                             f"infeasible: the torsional shear stress 16 T d/(pi (d^4 - db^4)) is at least {tau / 1e6:.4g} MPa "
                             f"over the whole design box (smallest at {desc}; T = {dm.T_shaft:.4g} N*m)",
                             "raise the allowable, the diameter's upper bound, or lower the torque"))
    if sig > prob.bending_stress_max:
        probs.append(Problem(fields["bending_stress_max"], f"{prob.bending_stress_max / 1e6:g} MPa",
                             f"infeasible: the bending stress 32 F L d/(pi (d^4 - db^4)) is at least {sig / 1e6:.4g} MPa "
                             f"over the whole design box (smallest at {desc}; F = {dm.F_bend:.4g} N)",
                             "raise the allowable or the diameter's upper bound, or shorten the shaft"))
    if probs:
        raise ModelError(probs, dm.prob.source)
    if not probs:
        for c, v in per.items():
            if np.all(v > 1e-9):
                k = int(np.argmin(v))
                probs.append(Problem(fields.get(c, c), "(limit)",
                                     f"infeasible on the whole prescreen grid ({len(v)} designs): best relative violation "
                                     f"{100 * v[k]:.3g} % at " + ", ".join(f"{vv.name} {dm.space.z_of(zetas[k])[i] / vv.scale:.4g} {vv.unit}"
                                                                            for i, vv in enumerate(dm.space.vars)),
                                     "relax this limit or widen the design bounds"))
    if not probs:  # the constraint that no design meeting all the others can satisfy
        for c in per:
            others = np.all([per[o] <= 1e-9 for o in per if o != c], axis=0) if len(per) > 1 else np.ones(len(viol), bool)
            if others.any() and np.all(per[c][others] > 1e-9):
                k = int(np.where(others)[0][np.argmin(per[c][others])])
                probs.append(Problem(fields.get(c, c), "(limit)",
                                     f"infeasible: every prescreen design that meets the other constraints violates it "
                                     f"(best by {100 * per[c][k]:.3g} % at "
                                     + ", ".join(f"{vv.name} {dm.space.z_of(zetas[k])[i] / vv.scale:.4g} {vv.unit}"
                                                 for i, vv in enumerate(dm.space.vars)) + ")",
                                     "relax this limit or widen the design bounds"))
    if not probs:
        k = int(np.argmin(viol))
        worst = max(per, key=lambda c: per[c][k])
        probs.append(Problem(fields.get(worst, worst), "(limit)",
                             "infeasible together: each constraint is met somewhere, but no prescreen design meets all; "
                             f"at the least-violating design {worst} is violated by {100 * per[worst][k]:.3g} %",
                             "relax one of the limits or widen the design bounds"))
    if analytic_only:
        return probs
    raise ModelError(probs, dm.prob.source)


@dataclass
class StartResult:
    start_zeta: np.ndarray
    zeta: np.ndarray | None
    objective: float | None
    status: str
    success: bool
    iterations: int
    wall_time_s: float
    exchange_rounds: int = 0
    path: list = field(default_factory=list)
    history: dict = field(default_factory=dict)
    note: str = ""


@dataclass
class DesignResult:
    problem: DesignProblem
    model: DesignModel
    zeta: np.ndarray
    z: np.ndarray
    objective: float
    objective_nominal: float | None
    starts: list
    best_start: int
    kkt: dict
    x_opt: np.ndarray
    lam_x: np.ndarray
    lam_g: np.ndarray
    p_opt: np.ndarray
    wall_time_s: float
    prescreen: dict
    nlp: NLP = field(repr=False, default=None)
    hb_history: list = field(default_factory=list)  # adaptive harmonic order: the estimates tried
    hb_estimate: dict | None = None  # a posteriori HB error estimate at this optimum
    verification: dict | None = None  # the independent check of this optimum (design_verify)
    attempts: list = field(default_factory=list)  # earlier optima that failed the check, and what was changed

    @property
    def p_design(self) -> np.ndarray:
        """The model parameter vector of the optimal design."""
        return self.model.space.p_of(self.z)

    def design_dict(self):
        return {v.name: float(self.z[k]) for k, v in enumerate(self.problem.variables)}


def _eig_start(dm: DesignModel, zeta):
    K, M = dm.f_KM(zeta)
    from .modal import generalized_eig

    lam, Phi = generalized_eig(np.array(K), np.array(M))
    lam, Phi = lam[dm.eig_modes], Phi[:, dm.eig_modes]
    Phis = Phi / dm.Sq[:, None]  # scaled coordinates, phi^T Ms phi = 1
    f = np.sqrt(lam) / (2 * np.pi)
    lo = np.array([b[2] for b in dm.bands]); hi = np.array([b[3] for b in dm.bands])
    below = (1 - f[:, None] / lo) >= (f[:, None] / hi - 1)
    side = np.where(below, -1.0, 1.0)
    return lam / dm.lam_ref, Phis, side, f


def _initial_x(dm: DesignModel, nlp: NLP, zeta):
    x0 = np.zeros(int(nlp.x.numel()))
    pv = np.zeros(int(nlp.p.numel()))
    x0[nlp.layout["zeta"]] = zeta
    if dm.needs_eig:
        lam, Phis, side, f = _eig_start(dm, zeta)
        x0[nlp.layout["lam"]] = lam
        x0[nlp.layout["phi"]] = Phis.T.ravel()  # vec (column-major) of (n, nmod)
        pv[nlp.p_layout["side"]] = side.T.ravel()  # vec of (nmod, nbands) column-major
        if "t_margin" in nlp.layout:
            x0[nlp.layout["t_margin"]] = float(dm.margins_from_freqs(f).min())
    mt = None
    if dm.needs_hb:
        hbs = dm.solve_hb_numeric(zeta)
        u_s = dm.static_wind_up(zeta) if dm.mean_load else None
        if "limit_scale" in nlp.p_layout:
            pv[nlp.p_layout["limit_scale"]] = dm.limit_scale.ravel()
        for i, (X, u, Fh) in enumerate(hbs):
            x0[nlp.layout[f"X{i}"]] = X
            if dm.mean_load:
                x0[nlp.layout[f"windup_{i}"]] = u / u_s
            for j, v in enumerate(Fh):
                x0[nlp.layout[f"F{i}_{j}"]] = v / dm.W[j]
        mt = dm.response_metrics(zeta, hbs)
        if "t_peak" in nlp.p_layout:
            _set_peak_times(dm, nlp, pv, [[[r[j]["t_peak"]] for j in range(len(dm.W))] for r in mt],
                            [[[r[j]["t_min"]] for j in range(len(dm.W))] for r in mt], hbs)
        for i, r in enumerate(mt):
            for j in range(len(dm.W)):
                if f"Fmax_{i}_{j}" in nlp.layout:
                    x0[nlp.layout[f"Fmax_{i}_{j}"]] = r[j]["peak"]
                    x0[nlp.layout[f"Fmin_{i}_{j}"]] = r[j]["min"]
    return x0, pv


def _local_extrema(F, k, largest=True):
    """Indices of the k largest local maxima (or minima) of a periodic sampled signal."""
    s = F if largest else -F
    loc = np.where((s >= np.roll(s, 1)) & (s >= np.roll(s, -1)))[0]
    loc = loc[np.argsort(-s[loc])]
    return list(loc[:k])


def _set_peak_times(dm, nlp, pv, tpk, tmn, hbs):
    """Fill the peak/min time slots: given times first, then the largest local extrema of the current response."""
    slots = dm.prob.solver["peak_slots"]
    nm = len(dm.W)
    tp = pv[nlp.p_layout["t_peak"]].copy(); tm = pv[nlp.p_layout["t_min"]].copy()
    for i, (X, u, Fh) in enumerate(hbs):
        for j in range(nm):
            Ft = dm.E[i] @ Fh[j]
            ts = dm.ts[i]
            for arr, given, largest in ((tp, tpk[i][j], True), (tm, tmn[i][j], False)):
                cand = list(given) + [ts[k] for k in _local_extrema(Ft, slots, largest)]
                uniq = []
                for c in cand:
                    if all(abs(c - q) > 1e-12 for q in uniq):
                        uniq.append(c)
                uniq = (uniq + uniq * slots)[:slots]
                base = (i * nm + j) * slots
                arr[base:base + slots] = uniq
    pv[nlp.p_layout["t_peak"]] = tp; pv[nlp.p_layout["t_min"]] = tm


def _solve_once(nlp: NLP, x0, pv, lam_x0=None, lam_g0=None, warm=False):
    args = dict(x0=x0, p=pv, lbx=nlp.lbx, ubx=nlp.ubx, lbg=nlp.lbg, ubg=nlp.ubg)
    if lam_x0 is not None:
        args.update(lam_x0=lam_x0, lam_g0=lam_g0)
    nlp.recorder.path, nlp.recorder.f = [], []
    solver = nlp.warm_solver() if warm else nlp.solver
    sol = solver(**args)
    st = solver.stats()
    return sol, st


def run_start(dm: DesignModel, nlp: NLP, zeta0, warm=None) -> tuple[StartResult, dict | None]:
    t0 = time.perf_counter()
    x0, pv = _initial_x(dm, nlp, zeta0)
    lx = lg = None
    if warm is not None:  # warm start: primal and dual values of an earlier solve
        x0, lx, lg = warm["x"], warm["lam_x"], warm["lam_g"]
        pv = np.array(warm.get("p", pv), float).copy()
        if "limit_scale" in nlp.p_layout:  # possibly tightened since
            pv[nlp.p_layout["limit_scale"]] = dm.limit_scale.ravel()
    iters, rounds, path, hist = 0, 0, [], {"obj": [], "inf_pr": [], "inf_du": []}
    need_exchange = "t_peak" in nlp.p_layout
    use_warm = warm is not None
    while True:
        sol, st = _solve_once(nlp, x0, pv, lx, lg, use_warm)
        iters += st["iter_count"]
        path += nlp.recorder.path
        for k in hist:
            hist[k] += list(st["iterations"][k])
        if not st["success"]:
            return StartResult(zeta0, None, None, st["return_status"], False, iters, time.perf_counter() - t0, rounds, path, hist), None
        x = np.array(sol["x"]).ravel()
        zeta = x[nlp.layout["zeta"]]
        if not need_exchange:
            break
        # exchange: is the dense-time peak covered by the slots?
        hbs = dm.solve_hb_numeric(zeta)
        mt = dm.response_metrics(zeta, hbs)
        worst = 0.0
        for i, r in enumerate(mt):
            for j in range(len(dm.W)):
                if dm.prob.type == "lightest_shaft":
                    lim = []
                    if dm.prob.dynamic_factor_max is not None:
                        lim.append(dm.prob.dynamic_factor_max * dm.W[j] * dm.limit_scale[i, j])
                    if dm.prob.dynamic_force_max is not None:
                        lim.append(dm.prob.dynamic_force_max * dm.limit_scale[i, j])
                    worst = max(worst, (r[j]["peak"] - min(lim)) / min(lim))
                else:
                    worst = max(worst, (r[j]["peak"] - x[nlp.layout[f"Fmax_{i}_{j}"]][0]) / dm.W[j],
                                (x[nlp.layout[f"Fmin_{i}_{j}"]][0] - r[j]["min"]) / dm.W[j])
        if worst <= 1e-6 or rounds >= dm.prob.solver["exchange_rounds"]:
            if worst > 1e-6:
                return StartResult(zeta0, None, None, f"exchange method did not converge (time-peak exceeds the slots by {worst:.2e})",
                                   False, iters, time.perf_counter() - t0, rounds, path, hist), None
            break
        rounds += 1
        _set_peak_times(dm, nlp, pv, [[[r[j]["t_peak"]] for j in range(len(dm.W))] for r in mt],
                        [[[r[j]["t_min"]] for j in range(len(dm.W))] for r in mt], hbs)
        # keep the previously active times too: prepend current slot times with active multipliers
        x0, lx, lg = x, np.array(sol["lam_x"]).ravel(), np.array(sol["lam_g"]).ravel()
        _refresh_epigraph(dm, nlp, x0, mt)
    out = {"x": x, "lam_x": np.array(sol["lam_x"]).ravel(), "lam_g": np.array(sol["lam_g"]).ravel(), "p": pv.copy(),
           "f": float(sol["f"])}
    obj = dm.objective_value(zeta)
    sr = StartResult(zeta0, zeta, obj, st["return_status"], True, iters, time.perf_counter() - t0, rounds, path, hist)
    if dm.needs_eig:
        # the eigenpair variables must be the eigenpairs of the design (no two collapsed onto one)
        f_nlp = np.sort(np.sqrt(x[nlp.layout["lam"]] * dm.lam_ref) / (2 * np.pi))
        f_eig = np.sort(dm.eval_frequencies(np.atleast_2d(zeta))[0][dm.eig_modes])
        if np.abs(f_nlp - f_eig).max() > 1e-6 * f_eig.max():
            sr.success, sr.status = False, "eigenpair variables collapsed (NLP frequencies differ from eigh)"
            sr.note = f"max |f_nlp - f_eigh| = {np.abs(f_nlp - f_eig).max():.3g} Hz"
            return sr, None
    return sr, out


def _refresh_epigraph(dm, nlp, x, mt):
    for i, r in enumerate(mt):
        for j in range(len(dm.W)):
            if f"Fmax_{i}_{j}" in nlp.layout:
                x[nlp.layout[f"Fmax_{i}_{j}"]] = max(x[nlp.layout[f"Fmax_{i}_{j}"]][0], r[j]["peak"])
                x[nlp.layout[f"Fmin_{i}_{j}"]] = min(x[nlp.layout[f"Fmin_{i}_{j}"]][0], r[j]["min"])


def kkt_check(nlp: NLP, x, lam_x, lam_g, pv) -> dict:
    """First-order optimality at the solution: stationarity grad f + J^T lam_g + lam_x = 0, feasibility, complementarity."""
    xs, ps = nlp.x, nlp.p
    gradf = ca.Function("gf", [xs, ps], [ca.gradient(nlp.f, xs)])(x, pv)
    J = ca.Function("J", [xs, ps], [ca.jacobian(nlp.g, xs)])(x, pv)
    gv = np.array(ca.Function("g", [xs, ps], [nlp.g])(x, pv)).ravel()
    gradf = np.array(gradf).ravel()
    stat = gradf + np.array(ca.mtimes(J.T, ca.DM(lam_g))).ravel() + lam_x
    scale = max(1.0, np.abs(gradf).max())
    prim = max(np.max(np.clip(nlp.lbg - gv, 0, None), initial=0), np.max(np.clip(gv - nlp.ubg, 0, None), initial=0),
               np.max(np.clip(nlp.lbx - x, 0, None), initial=0), np.max(np.clip(x - nlp.ubx, 0, None), initial=0))
    # complementarity: multiplier times distance to the bound it pushes against
    dist_g = np.where(lam_g > 0, np.abs(gv - nlp.ubg), np.where(lam_g < 0, np.abs(gv - nlp.lbg), 0.0))
    dist_x = np.where(lam_x > 0, np.abs(x - nlp.ubx), np.where(lam_x < 0, np.abs(x - nlp.lbx), 0.0))
    comp = max(np.max(np.nan_to_num(np.abs(lam_g) * dist_g), initial=0), np.max(np.nan_to_num(np.abs(lam_x) * dist_x), initial=0))
    active = sorted({nlp.labels[k] for k in np.where((np.abs(lam_g) > 1e-6) & ~np.isclose(nlp.lbg, nlp.ubg))[0]})
    return {"stationarity": float(np.abs(stat).max() / scale), "primal_infeasibility": float(prim),
            "complementarity": float(comp), "active_constraints": active,
            "active_bounds": [int(k) for k in np.where(np.abs(lam_x[nlp.layout["zeta"]]) > 1e-6)[0]]}


def solve_problem(prob: DesignProblem, gm=None, progress=None, warm: DesignResult | None = None, ipopt_options=None,
                  dm: DesignModel | None = None, verify: bool = True, start_zetas=None,
                  prescreen: dict | None = None, adapt_order: bool = True) -> DesignResult:
    """Prescreen, multistart Ipopt, best converged start, adaptive harmonic order, verification.

    The multistart runs at the starting order (``solver.hb_order``).  At the best optimum the a
    posteriori error estimate (:func:`hb_error_estimate`) decides the order: while it exceeds
    ``solver.hb_tol`` the order is raised (:func:`adapt_hb_order`) and the problem re-solved from
    that optimum, until the estimate at the new optimum is within the tolerance (or the order
    reaches ``solver.hb_order_max``).

    Parameters
    ----------
    verify : bool
        Verify the optimum with an evaluator independent of the NLP's (time integration of the
        generated xdot, ``design_verify.verify_and_resolve``): re-solve with more harmonics or
        tightened limits until it passes, or return it with ``verification["verified"]`` False.
    start_zetas : list of arrays, optional
        Start points instead of the prescreen's picks.
    prescreen : dict, optional
        An earlier result's prescreen (with `start_zetas`: no new prescreen is run).
    warm : DesignResult, optional
        Warm start from an earlier result (same NLP); the harmonic order is kept.
    adapt_order : bool
        Run the adaptive order at the optimum (False: keep dm's order).

    Raises
    ------
    SolverError
        When no start converged.
    """
    from .generated_model import load_generated

    t0 = time.perf_counter()
    if dm is None:
        gm = gm if gm is not None else load_generated(prob.model)
        dm = DesignModel(gm, prob)
    say = progress or (lambda msg: None)
    nz = dm.space.nz
    S = prob.solver
    # prescreen
    tp = time.perf_counter()
    if prescreen is not None and start_zetas is not None:
        pres, grid_infeasible = prescreen, []
        zg, obj, viol = pres["zeta"], pres["objective"], pres["violation"]
    else:
        zg = _grid(nz, S["prescreen_points"])
        obj, viol, per = grid_evaluate(dm, zg)
        grid_infeasible = check_feasibility(dm, zg, obj, viol, per, analytic_only=True)
        pres = {"points": len(zg), "wall_time_s": time.perf_counter() - tp, "zeta": zg, "objective": obj, "violation": viol}
        say(f"prescreen: {len(zg)} designs in {pres['wall_time_s']:.2f} s"
            + (" - none feasible; trying Ipopt from the least-violating designs" if grid_infeasible else ""))
    sgn = _better(dm)
    feas = np.where(viol <= 1e-9)[0]
    order = feas[np.argsort(-sgn * obj[feas])]
    if grid_infeasible:
        order = np.argsort(viol)
    starts = []
    if warm is not None:
        starts.append(("warm", warm.zeta))
    picked = []
    seen_patterns = set()
    for k in order:
        if dm.needs_eig:
            pat = tuple(_eig_start(dm, zg[k])[2].ravel())
            if pat in seen_patterns:
                continue
            seen_patterns.add(pat)
        elif any(np.abs(zg[k] - zg[q]).max() < 1.5 / max(S["prescreen_points"] - 1, 1) for q in picked):
            continue
        picked.append(k)
        if len(picked) >= S["starts"]:
            break
    starts += [("grid", zg[k]) for k in picked] if start_zetas is None else [("given", np.asarray(z, float)) for z in start_zetas]
    hb_hist = list(warm.hb_history) if warm is not None else []
    nlp = warm.nlp if (warm is not None and warm.nlp is not None and warm.model is dm) else build_nlp(dm, ipopt_options)
    results, outs = [], []
    for si, (kind, z0) in enumerate(starts):
        w = None
        if kind == "warm":
            w = {"x": warm.x_opt, "lam_x": warm.lam_x, "lam_g": warm.lam_g, "p": warm.p_opt}
        sr, out = run_start(dm, nlp, z0, w)
        results.append(sr); outs.append(out)
        say(f"start {si + 1}/{len(starts)} ({kind}): {sr.status}, {sr.iterations} iterations, "
            + (f"objective {sr.objective:.6g}" if sr.success else "no solution") + f", {sr.wall_time_s:.2f} s")
    ok = [k for k, r in enumerate(results) if r.success]
    if not ok and grid_infeasible:
        raise ModelError(grid_infeasible + [Problem("solver", "Ipopt", "no start converged either: "
                                                    + "; ".join(f"start {k + 1}: {r.status}" for k, r in enumerate(results)),
                                                    "see the constraint above")], prob.source)
    if not ok:
        raise SolverError(f"Ipopt failed from every start of problem '{prob.name}': "
                          + "; ".join(f"start {k + 1}: {r.status}" for k, r in enumerate(results)))
    best = max(ok, key=lambda k: sgn * results[k].objective)
    o = outs[best]
    kkt = kkt_check(nlp, o["x"], o["lam_x"], o["lam_g"], o["p"])
    zeta = results[best].zeta
    try:
        nom = dm.objective_value(np.clip(dm.space.zeta_of(dm.space.z_nominal), 0, 1)) if np.all(
            (dm.space.z_nominal >= dm.space.lb) & (dm.space.z_nominal <= dm.space.ub)) else None
    except Exception:  # pragma: no cover - nominal evaluation is informative only
        nom = None
    res = DesignResult(prob, dm, zeta, dm.space.z_of(zeta), results[best].objective, nom, results, best, kkt,
                       o["x"], o["lam_x"], o["lam_g"], o["p"], time.perf_counter() - t0, pres, nlp, hb_history=hb_hist)
    if dm.needs_hb:
        res = _refine_order(res, say, ipopt_options) if adapt_order else res
        if res.hb_estimate is None:
            res.hb_estimate = hb_error_estimate(res.model, [res.zeta])
    if verify:
        from .design_verify import verify_and_resolve

        res = verify_and_resolve(res, progress=say, ipopt_options=ipopt_options)
        res.wall_time_s = time.perf_counter() - t0
    return res


def _refine_order(res: DesignResult, say, ipopt_options=None) -> DesignResult:
    """Raise the harmonic order at the optimum until its a posteriori estimate is within solver.hb_tol,
    re-solving from the optimum each time (module docstring of :func:`solve_problem`)."""
    tol, hmax = res.problem.solver["hb_tol"], res.problem.solver["hb_order_max"]
    hist = list(res.hb_history)
    while True:
        dm = res.model
        if dm.hb_order + 2 > hmax:
            est = hb_error_estimate(dm, [res.zeta], DesignModel(dm.gm, dm.prob, dm.hb_order + 2))
            est["accepted"] = est["error_estimate"] <= tol
            if not est["accepted"]:
                est["note"] = f"order {dm.hb_order} is the largest allowed (solver.hb_order_max = {hmax})"
            hist.append(est)
            res.hb_estimate, res.hb_history = est, hist
            return res
        new_dm, tried = adapt_hb_order(dm, [res.zeta], say)
        hist += tried
        if new_dm is dm:  # the estimate at this optimum is within the tolerance
            res.hb_estimate, res.hb_history = tried[-1], hist
            return res
        new_dm.limit_scale = dm.limit_scale.copy()
        say(f"re-solving at harmonic order {new_dm.hb_order} from the order-{dm.hb_order} optimum")
        prev = res
        res = solve_problem(res.problem, dm.gm, say, ipopt_options=ipopt_options, dm=new_dm, verify=False,
                            start_zetas=[res.zeta], prescreen=res.prescreen, adapt_order=False)
        res.starts = prev.starts + res.starts
        res.best_start = len(prev.starts) + res.best_start
        res.hb_history = hist


def check_verify_points(prob: DesignProblem, train, points) -> int:
    """The grid verification's points per variable, within its range and the time limit (before any solve)."""
    n = check_size("verify_points", points, *SOLVER_RANGES["verify_points"], "points per design variable",
                   source="grid verification")
    nz = len(prob.variables)
    check_budget("verify_points", n, f"a grid of {n}^{nz} = {float(n) ** nz:.4g} designs",
                 seconds=grid_seconds(train, prob.type, prob.solver, n, nz, len(prob.speeds)),
                 fix=f"use fewer verify points (default {_SOLVER_DEFAULTS['verify_points']})", source="grid verification")
    return n


def verify_grid(res: DesignResult, points: int | None = None, progress=None) -> dict:
    """Dense grid search on the same objective; the optimum must be within 1 % of the grid's best or better."""
    dm = res.model
    n = dm.prob.solver["verify_points"] if points is None else points
    n = check_verify_points(dm.prob, dm.gm.train, n)
    t0 = time.perf_counter()
    zg = _grid(dm.space.nz, n)
    obj, viol, _ = grid_evaluate(dm, zg, progress)
    tg = time.perf_counter() - t0
    feas = (viol <= 1e-9) & np.isfinite(obj)
    sgn = _better(dm)
    if not feas.any():  # no grid design meets the constraints: the optimum has nothing to be compared with
        return {"points": len(zg), "grid_best": None, "grid_best_design": None, "optimum": res.objective,
                "relative_shortfall": None, "within_1_percent": True, "feasible_points": 0,
                "note": "no grid design is feasible (the feasible set is thinner than the grid spacing)",
                "grid_wall_time_s": tg, "nlp_wall_time_s": res.wall_time_s, "time_ratio_grid_over_nlp": tg / res.wall_time_s,
                "zeta": zg, "objective": obj, "feasible": feas}
    k = np.where(feas)[0][np.argmax(sgn * obj[feas])]
    gbest = float(obj[k])
    if sgn > 0:
        rel = (gbest - res.objective) / max(abs(gbest), 1e-12)  # > 0: grid better
    else:
        rel = (res.objective - gbest) / max(abs(gbest), 1e-12)
    return {"points": len(zg), "grid_best": gbest, "grid_best_design": {v.name: float(dm.space.z_of(zg[k])[i]) for i, v in enumerate(dm.space.vars)},
            "feasible_points": int(feas.sum()),
            "optimum": res.objective, "relative_shortfall": float(rel), "within_1_percent": bool(rel <= 0.01),
            "grid_wall_time_s": tg, "nlp_wall_time_s": res.wall_time_s, "time_ratio_grid_over_nlp": tg / res.wall_time_s,
            "zeta": zg, "objective": obj, "feasible": feas}


# ==========================================================================
# report
# ==========================================================================
def design_summary(dm: DesignModel, zeta) -> dict:
    """Geometry, K_s, K_t, mass, stresses, frequencies, dynamic factors of one design."""
    z = dm.space.z_of(np.asarray(zeta))
    p = dm.space.p_of(z)
    d, db, L = dm.space.geometry(p)
    ks, kt = dm.space.stiffness(p)
    mass, tau, sig = dm.eval_geometry(zeta)
    f = dm.eval_frequencies(np.atleast_2d(zeta))[0]
    out = {"diameter_mm": d * 1e3, "bore_mm": db * 1e3, "length_mm": L * 1e3,
           "lateral_multiplier": float(p[dm.space.names["slat"]]), "torsional_multiplier": float(p[dm.space.names["stor"]]),
           "K_s_N_per_m": ks, "K_t_Nm_per_rad": kt, "mass_kg": mass, "shear_stress_MPa": tau / 1e6,
           "bending_stress_MPa": sig / 1e6, "frequencies_Hz": [float(x) for x in f]}
    if dm.needs_eig:
        out["frequency_margin"] = float(dm.eval_margin(np.atleast_2d(zeta))[0])
    if dm.needs_hb:
        mt = dm.response_metrics(zeta)
        out["response"] = [{"speed_rad_s": sd.w, **{f"{m}_{k}": r[j][k] for j, m in enumerate(dm.mesh_names)
                                                     for k in ("mean", "rms", "peak", "min", "dynamic_factor", "contact_loss")},
                            "wind_up_rad": u}
                           for sd, r, u in zip(dm.hb.data, mt, dm.wind_ups(zeta))]
        out["dynamic_factor_max"] = max(r[j]["dynamic_factor"] for r in mt for j in range(len(dm.W)))
        out["contact_loss"] = [{"speed_rad_s": sd.w, "mesh": m, "min_N": r[j]["min"]} for sd, r in zip(dm.hb.data, mt)
                               for j, m in enumerate(dm.mesh_names) if r[j]["contact_loss"]]
    return out


def result_json(res: DesignResult, verification: dict | None = None) -> dict:
    dm = res.model
    nominal_zeta = dm.space.zeta_of(dm.space.z_nominal)
    inside = bool(np.all((nominal_zeta >= -1e-12) & (nominal_zeta <= 1 + 1e-12)))
    out = {"problem": res.problem.name, "type": res.problem.type, "model": dm.gm.train.name, "shaft": res.problem.shaft,
           "load_definition": res.problem.load_definition.value,
           "objective": res.objective, "objective_nominal": res.objective_nominal,
           "harmonic_balance": None if not dm.needs_hb else {"order": dm.hb_order, "estimate_at_optimum": res.hb_estimate,
                                                             "adaptive_history": res.hb_history, "tolerance": dm.prob.solver["hb_tol"]},
           "verified": None if res.verification is None else res.verification.get("verified"),
           "time_integration_check": res.verification, "failed_attempts": res.attempts,
           "design": res.design_dict(), "optimal": design_summary(dm, res.zeta),
           "nominal": design_summary(dm, np.clip(nominal_zeta, 0, 1)) if inside else None,
           "nominal_inside_bounds": inside,
           "starts": [{"start": {v.name: float(dm.space.z_of(s.start_zeta)[k]) for k, v in enumerate(dm.space.vars)},
                       "status": s.status, "success": s.success, "iterations": s.iterations, "objective": s.objective,
                       "wall_time_s": s.wall_time_s, "exchange_rounds": s.exchange_rounds} for s in res.starts],
           "best_start": res.best_start + 1, "kkt": res.kkt, "wall_time_s": res.wall_time_s,
           "prescreen_points": res.prescreen["points"], "static_loads": {"mesh_load_N": dict(zip(dm.mesh_names, dm.W.tolist())),
                                                                          "shaft_torque_Nm": dm.T_shaft},
           "mesh_loads": {"definition": res.problem.load_definition.value,
                          "W_N": dict(zip(dm.mesh_names, dm.W.tolist())),
                          "meaning": ("the periodic mean mesh forces (wind-up solved per speed)" if dm.mean_load else
                                      "the mean-stiffness static mesh forces (their periodic mean differs)")}}
    if verification:
        out["verification"] = {k: v for k, v in verification.items() if k not in ("zeta", "objective", "feasible")}
    return out


# ==========================================================================
# derivative checks
# ==========================================================================
def derivative_check(nlp: NLP, x, pv, n_dirs: int = 4, steps=(1e-3, 1e-4, 1e-5, 1e-6), seed: int = 0) -> dict:
    """Exact (CasADi AD) derivatives against central finite differences along random directions.

    Checks grad f, the constraint Jacobian and the Hessian of the Lagrangian (with random multipliers).
    Returns the largest relative errors, each the smallest over the FD steps (large steps suffer
    truncation, small ones round-off; the HB residuals have large terms that cancel).
    """
    out = None
    for h in steps:
        e = _derivative_check(nlp, x, pv, n_dirs, h, seed)
        out = e if out is None else {k: min(out[k], e[k]) for k in e}
    return out


def _derivative_check(nlp: NLP, x, pv, n_dirs, h, seed):
    xs, ps = nlp.x, nlp.p
    lg = type(nlp.x).sym("lg", int(nlp.g.numel()))
    L = nlp.f + ca.dot(lg, nlp.g)
    fun = ca.Function("chk", [xs, ps, lg], [nlp.f, nlp.g, ca.gradient(nlp.f, xs), ca.jacobian(nlp.g, xs), ca.gradient(L, xs),
                                            ca.hessian(L, xs)[0]])
    rng = np.random.default_rng(seed)
    lam = rng.standard_normal(int(nlp.g.numel()))
    f0, g0, gf, J, gL, H = fun(x, pv, lam)
    J, H = J.sparse(), H.sparse()
    err = {"gradient": 0.0, "jacobian": 0.0, "hessian": 0.0}
    for _ in range(n_dirs):
        v = rng.standard_normal(len(x))
        v /= np.linalg.norm(v)
        fp, gp, _, _, gLp, _ = fun(x + h * v, pv, lam)
        fm, gm_, _, _, gLm, _ = fun(x - h * v, pv, lam)
        fd_f = (float(fp) - float(fm)) / (2 * h)
        fd_g = (np.array(gp) - np.array(gm_)).ravel() / (2 * h)
        fd_H = (np.array(gLp) - np.array(gLm)).ravel() / (2 * h)
        ad_f = float(np.array(gf).ravel() @ v)
        ad_g = J @ v
        ad_H = H @ v
        rel = lambda a, b: float(np.abs(a - b).max() / max(np.abs(b).max(), 1e-8))
        err["gradient"] = max(err["gradient"], abs(ad_f - fd_f) / max(abs(ad_f), 1e-8))
        err["jacobian"] = max(err["jacobian"], rel(fd_g, ad_g))
        err["hessian"] = max(err["hessian"], rel(fd_H, ad_H))
    return err
