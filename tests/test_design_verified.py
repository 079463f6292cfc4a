"""Issue 10 §3: the harmonic order is chosen with an a posteriori error estimate, and every optimum is
verified by time integration; §2 in the design NLP: the mesh loads are the periodic means.

Independent references: scipy DOP853 on the generated xdot (tests/independent.py), started on the
RK4 periodic state and run two common periods (the start error decays by about 7e-3 per period at
160 rad/s); the CasADi Jacobian of the symbolic HB residual; torque balance of the mean forces.
"""
from __future__ import annotations

import tomllib
from pathlib import Path

import casadi as ca
import numpy as np
import pytest
from independent import dop853_periods

from geardyn.runtime import design as D
from geardyn.runtime.design.verify import verify_design
from geardyn.runtime.dynamics import static_load
from geardyn.runtime.generated_model import load_generated
from geardyn.runtime.steady_state import periodic_steady_state

PROBLEMS = Path(__file__).resolve().parents[1] / "geardyn" / "problems"
ISSUE_DESIGN = np.array([29.2e-3, 24.0e-3])  # the H = 4 lightest shaft of the issue (hollow d 29.2 / bore 24.0 mm)


@pytest.fixture(scope="module")
def gm():
    return load_generated("two_stage")


def _problem(definition="mean", **solver):
    d = tomllib.loads((PROBLEMS / "lightest_shaft.toml").read_text())
    d["load"]["definition"] = definition
    d["solver"].update(solver)
    return D.problem_from_dict(d, "lightest_shaft")


def _dop853(gm, dm, zeta):
    """Per speed: {mesh: {mean, min, max}} by DOP853 from the RK4 periodic state with the problem's load."""
    p = dm.p_of_zeta(zeta)
    j = dm.hb.input_mesh
    load = static_load(gm, mesh_force=float(dm.W[j]), mesh=dm.mesh_names[j], p=p, basis=dm.prob.load_definition)
    out = []
    for w in dm.prob.speeds:
        ss = periodic_steady_state(gm, w, load, p, with_response=False)
        out.append(dop853_periods(gm, w, ss.x0, ss.load.u, p, periods=2, rtol=1e-9, atol=1e-12)[0])
    return out


@pytest.mark.slow
def test_numeric_harmonic_balance_is_the_symbolic_one(gm):
    """The sparse numeric HB system (used by the prescreen, the grid and the error estimates) equals the
    CasADi Jacobian of the NLP's symbolic residual, and its force map the symbolic force harmonics."""
    dm = D.DesignModel(gm, _problem(), hb_order=6)
    zeta = np.array([0.37, 0.21])
    p = dm.p_of_zeta(zeta)
    for i in range(len(dm.hb.data)):
        X, u = ca.SX.sym("X", dm.hb.nx[i]), ca.SX.sym("u")
        r = dm.hb.residual(i, X, ca.DM(p), u)
        Fs = ca.vertcat(*dm.hb.force_harmonics(i, X, u))
        f = ca.Function("f", [X, u], [ca.jacobian(r, X), -ca.substitute(r, X, ca.DM.zeros(dm.hb.nx[i])), Fs])
        Xr = np.random.default_rng(i).standard_normal(dm.hb.nx[i])
        A_sx, b_sx, F_sx = f(Xr, 0.05)
        A, b_e, b_u = dm.hb.system(i, p)
        assert abs(A_sx.sparse() - A).max() <= 1e-13 * abs(A).max()
        assert np.abs(np.array(b_sx).ravel() - (b_e + 0.05 * b_u)).max() <= 1e-13 * np.abs(b_e + 0.05 * b_u).max()
        F_np = np.concatenate(dm.hb.forces_numeric(i, Xr, 0.05))
        assert np.abs(np.array(F_sx).ravel() - F_np).max() <= 1e-12 * np.abs(F_np).max()


@pytest.mark.slow
@pytest.mark.parametrize("definition", ["static", "mean"])
def test_error_estimate_bounds_the_true_error(gm, definition):
    """At the issue's design (160 rad/s is near the 155 rad/s mode-1 resonance): the a posteriori estimate
    2 |Q_H - Q_{H+2}| / W of the quantity the lightest shaft uses (the peak) bounds |Q_H - Q_DOP853| / W,
    at H = 4, 8 and 10, every speed and mesh.
    Under the old (static) load definition this is the issue's case: H = 4 puts K_v below 1.44, the
    time integration above it."""
    ref = _dop853(gm, D.DesignModel(gm, _problem(definition), hb_order=4),
                  D.DesignModel(gm, _problem(definition)).space.zeta_of(ISSUE_DESIGN))
    for H in (4, 8, 10):
        dm = D.DesignModel(gm, _problem(definition), hb_order=H)
        zeta = dm.space.zeta_of(ISSUE_DESIGN)
        est = D.hb_error_estimate(dm, [zeta])["error_estimate"]
        for r_hb, r_ti in zip(dm.response_metrics(zeta), ref, strict=True):
            for j, m in enumerate(dm.mesh_names):
                W = dm.W[j]
                assert abs(r_hb[j]["peak"] - r_ti[m]["max"]) / W <= est
        if H == 4:
            assert est > 1e-3  # H = 4 is not accurate enough near the resonance ...
            if definition == "static":
                kv_hb = dm.response_metrics(zeta)[1][0]["dynamic_factor"]
                kv_ti = ref[1]["S1"]["max"] / dm.W[0]
                assert kv_hb < 1.44 < kv_ti  # ... and the issue's optimum violates its own limit
        elif H == 10:
            assert est < 2e-4  # ... H = 10 is (the default tolerance)


@pytest.mark.slow
def test_design_mean_load_is_the_periodic_mean(gm):
    """Mean definition: the HB mean of the input mesh is W1 exactly, the other mesh carries W2 by torque
    balance, and the independent integration with the same design and load gives the same means."""
    dm = D.DesignModel(gm, _problem(), hb_order=4)
    zeta = np.array([0.5, 0.3])
    mt = dm.response_metrics(zeta)
    ti = _dop853(gm, dm, zeta)
    for r_hb, r_ti in zip(mt, ti, strict=True):
        assert r_hb[0]["mean"] == pytest.approx(dm.W[0], rel=1e-12)
        assert r_hb[1]["mean"] == pytest.approx(dm.W[1], rel=1e-6)
        for j, m in enumerate(dm.mesh_names):
            assert r_ti[m]["mean"] == pytest.approx(dm.W[j], rel=1e-6)
    # and the wind-up differs from the mean-stiffness one, by the ~2 % the periodic mean needs
    u_s = dm.static_wind_up(zeta)
    assert all(1.005 < u / u_s < 1.05 for u in dm.wind_ups(zeta))


def test_verify_design_flags_the_issue_optimum(gm):
    """Old load definition, H = 4: the issue's optimum is rejected by the time-integration check."""
    dm = D.DesignModel(gm, _problem("static"), hb_order=4)
    ver = verify_design(dm, dm.space.zeta_of(ISSUE_DESIGN))
    assert not ver["verified"] and "dynamic_factor_max" in ver["violated"]  # (rounded to 0.1 mm it also exceeds the bending limit)
    c = ver["constraints"]["dynamic_factor_max"]
    assert c["speed_rad_s"] == 160.0 and c["mesh"] == "S1" and c["value"] > 1.44


@pytest.mark.slow
def test_failed_check_is_resolved_with_tightened_limits(gm):
    """The harmonic order pinned at 4 (hb_order_max = 4): the first optimum fails the time-integration
    check and is re-solved with a tightened limit until it passes; the result really meets K_v <= 1.44
    (DOP853) and is heavier than the rejected one.  With no re-solve allowed it is reported as not verified."""
    prob = _problem("static", hb_order_max=4, starts=1, prescreen_points=9, verify_attempts=3)
    res = D.solve_problem(prob, gm)
    assert res.model.hb_order == 4
    assert res.attempts and "tightened" in res.attempts[0]["action"]
    assert res.verification["verified"], res.verification
    assert res.objective > res.attempts[0]["objective"]
    for r in _dop853(gm, res.model, res.zeta):
        assert r["S1"]["max"] / res.model.W[0] <= 1.44 * (1 + 1e-6)
    prob0 = _problem("static", hb_order_max=4, starts=1, prescreen_points=9, verify_attempts=0)
    res0 = D.solve_problem(prob0, gm)
    assert res0.verification["verified"] is False and "NOT verified" in res0.verification["status"]
    assert D.result_json(res0)["verified"] is False
