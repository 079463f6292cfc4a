"""The shaft element's formulas (geardyn.core.elements.shaft): one implementation for floats, SymPy and CasADi.

Checked against an independent method - the section properties and the deflections integrated
numerically (unit-load method for the cantilever, twist integral for torsion, area integrals for
the section) - not against the same closed forms.
"""
from __future__ import annotations

import math

import casadi as ca
import numpy as np
import pytest
import sympy as sp
from scipy import integrate

from geardyn.core.elements import shaft
from geardyn.core.loading import load_model

E, NU, RHO = 210e9, 0.3, 7850.0
G = E / (2 * (1 + NU))
CASES = [(0.030, 0.0, 0.100), (0.029893, 0.0, 0.027252), (0.040, 0.022, 0.250)]  # d, bore, L (m)


def _section(d, db):
    """Area, second moment about a diameter and polar moment of an annulus, by 2-D quadrature."""
    ro, ri = d / 2, db / 2
    area = integrate.dblquad(lambda r, t: r, 0, 2 * math.pi, ri, ro, epsabs=0, epsrel=1e-12)[0]
    Ix = integrate.dblquad(lambda r, t: (r * math.sin(t)) ** 2 * r, 0, 2 * math.pi, ri, ro, epsabs=0, epsrel=1e-12)[0]
    Jp = integrate.dblquad(lambda r, t: r**2 * r, 0, 2 * math.pi, ri, ro, epsabs=0, epsrel=1e-12)[0]
    return area, Ix, Jp


@pytest.mark.parametrize("d,db,L", CASES)
def test_formulas_against_integrated_section_and_deflections(d, db, L):
    area, Ix, Jp = _section(d, db)
    assert shaft.area_moment(d, db) == pytest.approx(Ix, rel=1e-10)
    assert shaft.polar_moment(d, db) == pytest.approx(Jp, rel=1e-10)
    # cantilever tip deflection under a unit tip load, unit-load method: delta = int_0^L x^2 / (E I) dx
    delta = integrate.quad(lambda x: x**2 / (E * Ix), 0, L, epsabs=0, epsrel=1e-13)[0]
    assert shaft.lateral_stiffness(E, d, db, L) == pytest.approx(1 / delta, rel=1e-10)
    assert shaft.lateral_stiffness(E, d, db, L, 0.7) == pytest.approx(0.7 / delta, rel=1e-10)
    # twist under a unit torque: theta = int_0^L 1 / (G J) dx
    twist = integrate.quad(lambda x: 1 / (G * Jp), 0, L, epsabs=0, epsrel=1e-13)[0]
    assert shaft.torsional_stiffness(G, d, db, L, 1.3) == pytest.approx(1.3 / twist, rel=1e-10)
    assert shaft.mass(RHO, d, db, L) == pytest.approx(RHO * area * L, rel=1e-10)
    # surface stresses: tau = T r_o / J, sigma = M r_o / I
    assert shaft.shear_stress(50.0, d, db) == pytest.approx(50.0 * (d / 2) / Jp, rel=1e-10)
    assert shaft.bending_stress(20.0, d, db) == pytest.approx(20.0 * (d / 2) / Ix, rel=1e-10)


def test_one_implementation_for_floats_sympy_and_casadi():
    """The same function evaluated on floats, on SymPy symbols (pi = sympy.pi) and on CasADi symbols
    (pi = casadi.pi) gives the same numbers."""
    d, db, L, T = 0.031, 0.012, 0.2, 75.0
    names = ("k_lat", "k_tor", "mass", "tau", "sigma")

    def all_of(dd, bb, LL, TT, pi):
        return (shaft.lateral_stiffness(E, dd, bb, LL, 1, pi), shaft.torsional_stiffness(G, dd, bb, LL, 1, pi),
                shaft.mass(RHO, dd, bb, LL, pi), shaft.shear_stress(TT, dd, bb, pi), shaft.bending_stress(TT, dd, bb, pi))

    num = all_of(d, db, L, T, math.pi)
    s = sp.symbols("d db L T", positive=True)
    sym = [float(e.subs(dict(zip(s, (d, db, L, T), strict=True)))) for e in all_of(*s, sp.pi)]
    x = ca.SX.sym("x", 4)
    f = ca.Function("f", [x], list(all_of(x[0], x[1], x[2], x[3], ca.pi)))
    cas = [float(v) for v in f(ca.DM([d, db, L, T]))]
    for n, a, b, c in zip(names, num, sym, cas, strict=True):
        assert b == pytest.approx(a, rel=1e-14), n
        assert c == pytest.approx(a, rel=1e-14), n


def test_model_shaft_properties_are_the_element_formulas_bit_for_bit():
    """The model's Shaft properties call the element; the old inline forms (runtime/model.py before issue 11)
    give the very same floats, so no golden number moves."""
    for name in ("two_stage", "two_stage_inline"):
        for s in load_model(name).shafts.values():
            I = math.pi * (s.diameter**4 - s.bore**4) / 64.0
            assert s.lateral_stiffness == s.lateral_stiffness_multiplier * 3.0 * s.material.youngs_modulus * I / s.length**3
            assert s.torsional_stiffness == s.torsional_stiffness_multiplier * s.material.shear_modulus * 2.0 * I / s.length
            assert s.mass == s.material.density * math.pi * (s.diameter**2 - s.bore**2) / 4.0 * s.length


def test_vectorised_on_arrays():
    d = np.array([0.02, 0.03, 0.04])
    k = shaft.lateral_stiffness(E, d, 0.0, 0.1)
    assert k.shape == (3,) and np.all(np.diff(k) > 0)
    assert k[1] / k[0] == pytest.approx(1.5**4, rel=1e-12)  # k ~ d^4 for a solid shaft
