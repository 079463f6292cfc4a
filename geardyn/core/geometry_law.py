"""One rule for the mesh stiffness "from gear geometry": used by the model's ``geometry``
law (core/model.py) and by ``geardyn mesh-stiffness`` (geardyn/cli_mesh.py), so one
model gets one geometry-based stiffness.  Pure NumPy (no SymPy, no CasADi).

Inputs come from the model itself: both gears' tooth data (z, module, pressure angle,
profile shift, h_a*, h_f*), the face width min(b1, b2), the material's E and nu, and each
gear's bore from :func:`core.gear_body.gear_bore` (the gear's stated ``bore``, else the
annulus carrying its mass and inertia with the material's density).  The mesh cycle is
sampled at ``GEOMETRY_LAW_POINTS`` equally spaced fractions (converged: tests compare it
with four times as many).  A caller may override the bores, and only the bores; the
override is reported as such.
"""
from __future__ import annotations

import warnings

from .errors import ModelError, Problem
from .gear_body import gear_bore

__all__ = ["GEOMETRY_LAW_POINTS", "geometry_mesh_stiffness"]

#: Samples of one mesh cycle used by the geometry law and by ``geardyn mesh-stiffness``.
GEOMETRY_LAW_POINTS = 360


def geometry_mesh_stiffness(pinion, gear, material, *, bore_radii=None, n_harmonics: int = 5,
                            n_points: int = GEOMETRY_LAW_POINTS):
    """Potential-energy mesh stiffness of a model mesh from its gears' own data.

    Parameters
    ----------
    pinion, gear : core.model.Gear
        Driver and driven gear of the mesh (same module, pressure angle, h_a*, h_f*).
    material : core.model.Material
        E [Pa] and nu [-] of both gears, and the density [kg/m^3] of the bore annulus.
    bore_radii : (float, float) or None
        Explicit override of the two bore radii [m] (pinion, gear); None uses the model's rule.
    n_harmonics : int
        Fourier orders reported in the result (the law keeps its own count).
    n_points : int
        Samples per mesh cycle; the law and the CLI use the default.

    Returns
    -------
    (MeshStiffnessResult, (BoreEstimate, BoreEstimate))
        The result of :func:`core.mesh_stiffness.mesh_stiffness_from_geometry` and the
        bores used.  A gear whose mass and inertia fit no annulus emits a UserWarning.
    """
    from .mesh_stiffness import mesh_stiffness_from_geometry

    if bore_radii is None:
        bores = (gear_bore(pinion, material.density), gear_bore(gear, material.density))
    else:
        bores = (gear_bore(pinion, None, override=bore_radii[0]), gear_bore(gear, None, override=bore_radii[1]))
    for b in bores:
        if b.warning:
            warnings.warn(b.warning, UserWarning, stacklevel=2)
    probs = [Problem(f"{attr}", f"{pinion.name}: {getattr(pinion, attr):g}, {gear.name}: {getattr(gear, attr):g}",
                     "the two gears of a mesh must have the same " + attr.replace("_", " "),
                     f"give {pinion.name} and {gear.name} the same {attr}")
             for attr in ("module", "pressure_angle", "addendum_coefficient", "dedendum_coefficient")
             if getattr(pinion, attr) != getattr(gear, attr)]
    if probs:
        raise ModelError(probs, "geometry mesh stiffness")
    r = mesh_stiffness_from_geometry(
        pinion.teeth, gear.teeth, pinion.module, min(pinion.face_width, gear.face_width), pinion.pressure_angle,
        material.youngs_modulus, material.poisson_ratio, bores[0].bore_radius, bores[1].bore_radius,
        pinion.profile_shift, gear.profile_shift, n_points=n_points, addendum_coeff=pinion.addendum_coefficient,
        dedendum_coeff=pinion.dedendum_coefficient, n_harmonics=n_harmonics)
    return r, bores

