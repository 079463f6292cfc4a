"""Closed-form quantities of a (hollow) round shaft of outer diameter d, bore d_b and length L.

Each works on floats and on CasADi expressions alike (the NLP, the grids and the independent
check evaluate these same formulas).  The generated model derives its own shaft stiffness
(K_s = s 3EI/L^3, K_t = s GJ/L); ``tests/test_design.py`` checks that the two agree.
"""
from __future__ import annotations

import math


def second_moment(d, db):
    """Second moment of area I = pi (d^4 - d_b^4) / 64 (m^4); the polar moment is J = 2 I."""
    return math.pi * (d**4 - db**4) / 64.0


def shear_stress(T, d, db):
    """Torsional shear stress at the surface under torque T (N*m): 16 T d / (pi (d^4 - d_b^4)) (Pa)."""
    return 16.0 * T * d / (math.pi * (d**4 - db**4))


def bending_stress(Mb, d, db):
    """Bending stress at the surface under bending moment Mb (N*m): M c / I = 32 M d / (pi (d^4 - d_b^4)) (Pa)."""
    return 32.0 * Mb * d / (math.pi * (d**4 - db**4))


def mass(density, d, db, L):
    """Mass rho pi (d^2 - d_b^2) / 4 L (kg)."""
    return density * math.pi * (d**2 - db**2) / 4.0 * L


def wall(d, db):
    """Wall thickness (d - d_b) / 2 (m)."""
    return (d - db) / 2.0


def lateral_stiffness(E, d, db, L, multiplier=1.0):
    """Cantilever bending stiffness s 3 E I / L^3 (N/m)."""
    return multiplier * 3.0 * E * second_moment(d, db) / L**3


def torsional_stiffness(G, d, db, L, multiplier=1.0):
    """Torsional stiffness s G J / L, J = 2 I (N*m/rad)."""
    return multiplier * G * 2.0 * second_moment(d, db) / L
