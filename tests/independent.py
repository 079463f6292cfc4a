"""An integrator independent of geardyn's RK4 engine: scipy DOP853 on the generated xdot.

Used by the tests to check periodic means, extremes and dynamic factors that the
package computes with its own fixed-step RK4 / monodromy (or harmonic balance).
The right-hand side is the generated CasADi ``xdot`` (the equations under test are
the same; the time discretisation, step control and steady-state method are not),
augmented by the running integral of every mesh force so that period means are
exact quadratures, not sample averages.
"""
from __future__ import annotations

import casadi as ca
import numpy as np
from scipy.integrate import solve_ivp


def dop853_periods(gm, speed, x0, u, p=None, periods=1, rtol=1e-8, atol=1e-11, samples_per_period=20000):
    """Integrate `periods` common periods from x0 with DOP853; per mesh: mean (quadrature), min and max
    (dense output sampled at `samples_per_period` points, refined near the extremes) over the last period.

    Returns (stats {mesh: {"mean", "min", "max"}}, x at the end, number of f evaluations).
    """
    from geardyn.runtime.dynamics import common_period

    p = gm._p(p)
    n2 = 2 * gm.n
    names = [e[0] for e in gm.elements]
    im = [names.index(m) for m in gm.meshes]
    z = ca.SX.sym("z", n2 + len(im))
    t = ca.SX.sym("t")
    xs = z[:n2]
    f = gm.functions["xdot"](t, xs, p, float(speed), u)
    F = gm.functions["elements"](t, xs, p, float(speed), u)[2][im]
    rhs = ca.Function("rhs", [t, z], [ca.vertcat(f, F)])
    force = ca.Function("force", [t, xs], [F])
    buf, ev = rhs.buffer()
    tin, zin, out = np.zeros(1), np.zeros(n2 + len(im)), np.zeros(n2 + len(im))
    buf.set_arg(0, memoryview(tin))
    buf.set_arg(1, memoryview(zin))
    buf.set_res(0, memoryview(out))

    def fun(tt, zz):
        tin[0] = tt
        zin[:] = zz
        ev()
        return out.copy()

    T = common_period(gm, float(speed))
    sol = solve_ivp(fun, (0.0, periods * T), np.r_[np.asarray(x0, float), np.zeros(len(im))], method="DOP853",
                    rtol=rtol, atol=atol, dense_output=True)
    assert sol.success, sol.message
    t0 = (periods - 1) * T
    ts = t0 + np.arange(samples_per_period) * T / samples_per_period
    Z = sol.sol(ts)
    Fs = np.array(force.map(ts.size)(ts[None, :], Z[:n2])).reshape(len(im), -1)
    zend, zstart = sol.sol(periods * T), sol.sol(t0)
    stats = {}
    for j, m in enumerate(gm.meshes):
        ext = {}
        for key, sgn in (("max", 1.0), ("min", -1.0)):
            k = int(np.argmax(sgn * Fs[j]))
            # refine: dense sampling around the best sample (the dense output is 8th order)
            tt = ts[k] + np.linspace(-1, 1, 2001) * T / samples_per_period
            zz = sol.sol(tt)
            ff = np.array(force.map(tt.size)(tt[None, :], zz[:n2])).reshape(len(im), -1)[j]
            ext[key] = float(sgn * np.max(sgn * ff))
        stats[m] = {"mean": float((zend[n2 + j] - zstart[n2 + j]) / T), **ext}
    return stats, zend[:n2], sol.nfev
