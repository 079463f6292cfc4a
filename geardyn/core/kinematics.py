"""Kinematics of a gear train from its tooth counts: speed ratios (exact) and contact ratios."""
from __future__ import annotations

import math
from fractions import Fraction

from . import reproducible
from .gear_geometry import inverse_involute, involute


def contact_ratio(g1, g2) -> float:
    """Transverse contact ratio of an external spur pair (profile shift via the working pressure angle)."""
    a = g1.pressure_angle
    inv_w = involute(a) + 2.0 * math.tan(a) * (g1.profile_shift + g2.profile_shift) / (g1.teeth + g2.teeth)
    if inv_w <= 0.0:  # shifts so negative that no working pressure angle exists
        return 0.0
    aw = inverse_involute(inv_w)
    centre = (g1.pitch_radius + g2.pitch_radius) * math.cos(a) / math.cos(aw)
    rb1, rb2 = g1.base_radius, g2.base_radius
    ra1, ra2 = g1.tip_radius, g2.tip_radius
    if ra1 <= rb1 or ra2 <= rb2:
        return 0.0
    path = math.sqrt(ra1**2 - rb1**2) + math.sqrt(ra2**2 - rb2**2) - centre * math.sin(aw)
    return reproducible.round_model_constant(path / (math.pi * g1.module * math.cos(a)))


def speed_ratios(train) -> dict[str, Fraction]:
    """Nominal speed of every gear / input speed, exact, from tooth counts (ValueError on an inconsistent loop)."""
    ratio = {train.input_gear: Fraction(1)}
    edges = []
    for m in train.meshes.values():
        zp, zg = train.gears[m.pinion].teeth, train.gears[m.gear].teeth
        edges.append((m.pinion, m.gear, Fraction(zp, zg)))  # omega_gear = omega_pinion * zp/zg
    for s in train.shafts.values():
        edges.append((s.gears[0], s.gears[1], Fraction(1)))
    changed = True
    while changed:
        changed = False
        for a, b, r in edges:
            if a in ratio and b not in ratio:
                ratio[b] = ratio[a] * r
                changed = True
            elif b in ratio and a not in ratio:
                ratio[a] = ratio[b] / r
                changed = True
            elif a in ratio and b in ratio and ratio[b] != ratio[a] * r:
                raise ValueError(f"inconsistent kinematic loop between {a} and {b}")
    return ratio
