"""The rack-generated trochoid fillet of a spur-gear tooth.  Pure NumPy.

Generation (e.g. Litvin & Fuentes, *Gear Geometry and Applied Theory*, 2nd ed., ch. 10):
a rack cutter of the basic-rack profile rolls without slip on the pitch circle r = m z / 2
(the rolling line), its reference line shifted out by x m.  The corner of every tool tooth
is a circle of radius rho = rho* m, tangent to the tool tip line (depth h_f* m below the
reference line) and to the straight flank.  Its centre lies

    a = (h_f* - rho* - x) m  inside the rolling line,   e = m [pi/4 - (h_f* - rho*) tan(alpha) - rho*/cos(alpha)]

from the tool tooth's centre line (the code's ``GearGeometry`` carries rho* and theta_f =
pi/z - e/r).  **Tool tip radius assumption**: rho* = (h_f* - h_a*) / (1 - sin alpha), the
corner radius whose tangent point on the flank sits at the depth h_a* m; for the ISO 53
profile A rack (h_f* = 1.25, h_a* = 1, alpha = 20 deg) it is 0.380, the standard's
rho_fP = 0.38 m.

With the gear turned by the rolling parameter phi (the rack moved by r phi), in a frame
fixed to the rack's rolling line with the pitch point I = (0, r), the tip-circle centre is
c = (e - r phi, r - a).  The tool touches the gear where its normal passes through I
(Willis / the law of gearing), i.e. at p = c + rho (c - I) / |c - I| on the corner circle.
The gear-fixed point is R(-phi) p.  phi runs from phi_root = e / r (p straight below c:
the fillet meets the root circle r_f = r - a - rho at half angle theta_f) down to
phi_form = (e - a cot alpha) / r, where (c - I) / |c - I| is the flank normal
(cos alpha, -sin alpha): the contact moves onto the straight flank, which generates the
involute from the form radius up.  There the two curves join with one tangent.

Coordinates returned are those of the tooth beam in core.mesh_stiffness: x along the
tooth centre line from the gear centre, y the half thickness.  With the gear-fixed point
(X, Y), the tooth centre at clockwise angle pi/z from +Y, x + i y = exp(i pi/z) (Y - i X).

An undercut gear (the flank's tangent point would contact beyond the interference point)
has no tangent junction: the trochoid cuts the involute.  There the profile is the
trochoid up to its intersection with the involute (found by bisection), then the involute.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

__all__ = ["TrochoidFillet", "trochoid_fillet"]


@dataclass(frozen=True)
class TrochoidFillet:
    """Rack-generated fillet of one gear (lengths m, angles rad).

    Attributes
    ----------
    teeth : z
    pitch_radius : r, radius of the rolling circle [m]
    centre_depth : a, distance of the tool corner centre inside the rolling line [m]
    centre_offset : e, distance of the tool corner centre from the tool tooth centre line [m]
    corner_radius : rho, tool tip (corner) radius [m]
    phi_root : rolling parameter where the fillet meets the root circle [rad]
    phi_end : rolling parameter where the fillet ends on the involute [rad] (phi_end < phi_root)
    end_radius : radius of that junction point [m]
    tangent_junction : True when the junction is the tangent one at the form radius (no undercut)
    """

    teeth: int
    pitch_radius: float
    centre_depth: float
    centre_offset: float
    corner_radius: float
    phi_root: float
    phi_end: float
    end_radius: float
    tangent_junction: bool

    def gear_points(self, phi):
        """Gear-fixed fillet points (X, Y) [m] and their derivatives d/dphi [m/rad]
        (frame of the module doc: the tooth space centre on +Y)."""
        phi = np.asarray(phi, dtype=float)
        r, a, rho = self.pitch_radius, self.centre_depth, self.corner_radius
        u = self.centre_offset - r * phi
        D = np.sqrt(u * u + a * a)
        px = u + rho * u / D
        py = (r - a) - rho * a / D
        dpx = -r * (1.0 + rho * a * a / D ** 3)
        dpy = -rho * a * u * r / D ** 3
        c, s = np.cos(phi), np.sin(phi)
        X = px * c + py * s
        Y = -px * s + py * c
        dX = dpx * c + dpy * s + (-px * s + py * c)
        dY = -dpx * s + dpy * c + (-px * c - py * s)
        return X, Y, dX, dY

    def beam_points(self, phi):
        """Tooth-beam coordinates (x, y) [m] of the fillet and (dx/dphi, dy/dphi) [m/rad]."""
        X, Y, dX, dY = self.gear_points(phi)
        rot = np.exp(1j * math.pi / self.teeth)
        w = rot * (Y - 1j * X)
        dw = rot * (dY - 1j * dX)
        return w.real, w.imag, dw.real, dw.imag

    def polar(self, phi):
        """Radius [m] and half tooth angle psi from the tooth centre line [rad] of fillet points."""
        x, y, _, _ = self.beam_points(phi)
        return np.hypot(x, y), np.arctan2(y, x)


def _involute_half_angle(gear, radius):
    rb = gear.base_radius
    ra = np.arccos(np.clip(rb / np.asarray(radius, dtype=float), -1.0, 1.0))
    return gear.base_half_angle - (np.tan(ra) - ra)


def trochoid_fillet(gear) -> TrochoidFillet:
    """The fillet of a ``core.gear_geometry.GearGeometry`` (module doc).

    Raises ValueError if the tool corner centre is not inside the rolling circle
    (x >= h_f* - rho*), where this generation model does not apply.
    """
    m, z, alpha = gear.module, gear.z, gear.pressure_angle
    rho_c = gear.tool_tip_radius_coeff
    r = gear.pitch_radius
    a = (gear.dedendum_coeff - rho_c - gear.x) * m
    if not a > 0.0:
        raise ValueError(f"profile shift x = {gear.x:g} >= h_f* - rho* = {gear.dedendum_coeff - rho_c:.4f}: the tool "
                         f"corner centre is not inside the rolling circle (trochoid model does not apply)")
    e = m * (math.pi / 4.0 - (gear.dedendum_coeff - rho_c) * math.tan(alpha) - rho_c / math.cos(alpha))
    rho = rho_c * m
    phi_root = e / r
    phi_form = (e - a / math.tan(alpha)) / r
    base = TrochoidFillet(z, r, a, e, rho, phi_root, phi_form, float("nan"), True)
    if not gear.undercut:
        rad, _ = base.polar(phi_form)
        return TrochoidFillet(z, r, a, e, rho, phi_root, phi_form, float(rad), True)
    # undercut: the trochoid crosses the involute; find where (bisection on the half-angle gap)
    phis = np.linspace(phi_root, phi_form, 4001)
    rad, psi = base.polar(phis)
    gap = np.where(rad > gear.base_radius, psi - _involute_half_angle(gear, rad), np.inf)
    idx = np.nonzero(gap[:-1] * gap[1:] <= 0.0)[0]
    idx = [i for i in idx if np.isfinite(gap[i]) and np.isfinite(gap[i + 1])]
    if not idx:  # no crossing: end at the deepest point above the base circle (conservative)
        i = int(np.argmin(np.abs(np.where(np.isfinite(gap), gap, np.inf))))
        return TrochoidFillet(z, r, a, e, rho, phi_root, float(phis[i]), float(rad[i]), False)
    lo, hi = float(phis[idx[0]]), float(phis[idx[0] + 1])

    def g(p):
        rr, ps = base.polar(p)
        return float(ps - _involute_half_angle(gear, rr))

    glo = g(lo)
    for _ in range(80):
        mid = 0.5 * (lo + hi)
        gm = g(mid)
        if (gm > 0) == (glo > 0):
            lo, glo = mid, gm
        else:
            hi = mid
    rad_x, _ = base.polar(0.5 * (lo + hi))
    return TrochoidFillet(z, r, a, e, rho, phi_root, 0.5 * (lo + hi), float(rad_x), False)
