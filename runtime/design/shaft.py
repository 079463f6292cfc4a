"""Closed-form quantities of a (hollow) round shaft, numeric or CasADi symbolic."""
from __future__ import annotations

import math


def shear_stress(T, d, db):
    """Torsional shear stress at the surface of a (hollow) round shaft: 16 T d / (pi (d^4 - db^4))."""
    return 16.0 * T * d / (math.pi * (d**4 - db**4))


def bending_stress(Mb, d, db):
    """Bending stress at the surface: M c / I = 32 M d / (pi (d^4 - db^4))."""
    return 32.0 * Mb * d / (math.pi * (d**4 - db**4))
