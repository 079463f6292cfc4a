"""``law = "geometry"``: the potential-energy method from the gear geometry, kept as Fourier orders.

The single- and double-pair stiffness over one mesh cycle comes from
:func:`geardyn.core.geometry_law.geometry_mesh_stiffness` (bores: each gear's ``bore``, else the
annulus of its mass and inertia, :mod:`geardyn.core.gear_body`); its first ``harmonics`` orders
are kept.  Both run when the law's numbers are first needed, not when the model file is loaded.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ...checks import _one_of
from ...errors import ModelError, Problem
from ...fourier import fourier_fit
from ...geometry_law import geometry_mesh_stiffness
from ...model import Gear, Material
from .base import STIFFNESS_LAWS, LawNumbers, StiffnessLaw, Term


@STIFFNESS_LAWS.register
@dataclass(frozen=True)
class Geometry(StiffnessLaw):
    pinion: Gear | None = None
    gear: Gear | None = None
    material: Material | None = None
    n_harmonics: int = 1
    phase: float = 0.0  # rad

    name = "geometry"
    keys = frozenset({"law", "material", "harmonics", "phase"})
    rank = 5

    @classmethod
    def parse(cls, v, table, where, pair, source):
        mat = v.ref(table.get("material"), f"{where}.material")
        nh = table.get("harmonics")
        ph = v.qty(table, "phase", "angle", where, positive=False)
        ok = True
        materials = None if pair is None else pair.materials
        if materials is not None and mat is not None and mat not in materials:
            if mat not in v.raw_materials:  # a defined but invalid material is reported already
                v.add(f"{where}.material", mat, "no such material",
                      f"define [materials.{mat}]" + (f" or {_one_of(materials, 'material')}" if materials else ""))
            ok = False
        elif mat is None:  # missing or not a name: reported already
            ok = False
        if isinstance(nh, bool) or not isinstance(nh, int) or not (1 <= nh <= 20):
            v.add(f"{where}.harmonics", nh, "must be an integer in [1, 20] (Fourier orders kept)", "e.g. harmonics = 8")
            ok = False
        if not ok or ph is None or pair is None:
            return None
        gp, gg = pair.pinion, pair.gear
        if (gp.addendum_coefficient, gp.dedendum_coefficient) != (gg.addendum_coefficient, gg.dedendum_coefficient):
            v.add(f"{where}.law", "geometry", "the geometry law needs the same addendum and dedendum coefficients on both gears",
                  "give both gears the same tooth form, or use a tabulated law")
            return None
        return cls(where, source, gp, gg, materials[mat], nh, ph)

    @property
    def gear_material(self) -> str:
        return self.material.name

    def terms(self):
        return tuple(Term(n, "cos") for n in range(1, self.n_harmonics + 1))

    def compute(self):
        try:
            r, bores = geometry_mesh_stiffness(self.pinion, self.gear, self.material, n_harmonics=self.n_harmonics)
        except ModelError as exc:
            raise ModelError([Problem(f"{self.where} (geometry): {pr.field}", pr.value, pr.message, pr.fix)
                              for pr in exc.problems], self.source) from None
        mean, harm = fourier_fit(np.asarray(r.mesh_stiffness, float), self.n_harmonics, self.phase)
        return LawNumbers(mean, harm, {"potential_energy_mean_N_per_m": float(r.mean),
                                       "iso6336_c_gamma_alpha_N_per_m": float(r.iso.c_gamma_alpha_N_per_m),
                                       "material": self.material.name,
                                       "bore_radius_m": {b.gear: b.bore_radius for b in bores},
                                       "bore_source": {b.gear: b.source for b in bores}})
