"""Mesh-stiffness laws of a model file: parsing, and the smoothed window and Fourier fit they use."""
from __future__ import annotations

import math

import numpy as np

from . import reproducible
from .checks import _one_of
from .errors import ModelError
from .model import Harmonic, MeshLaw
from .units import accepted_units, unit_factor


class MeshLawParser:
    """Parses ``[meshes.*.stiffness]`` tables (mixed into the validator: uses its checks)."""

    def _mesh_law(self, st, w, gp=None, gg=None, eps=None, materials=None) -> MeshLaw | None:
        """Parse a stiffness law.  gp, gg, eps (pinion, gear, contact ratio) are None when the
        pair itself is invalid: then only the law's own syntax is checked."""
        if not isinstance(st, dict) or "law" not in st:
            self.add(f"{w}.law", "(missing)", "the stiffness law is missing",
                     f"set law = one of {', '.join(MESH_LAWS)}")
            return None
        law = st["law"]
        if law not in MESH_LAWS:
            self.add(f"{w}.law", law, "unknown stiffness law", f"use one of: {', '.join(MESH_LAWS)}")
            return None
        allowed = MESH_LAWS[law]
        if not self.keys(st, allowed, allowed, w):
            return None
        if law == "constant":
            mean = self.qty(st, "mean", "stiffness", w)
            out = None if mean is None else MeshLaw(law, mean, ())
        elif law == "sinusoid":
            mean = self.qty(st, "mean", "stiffness", w)
            a = self.qty(st, "amplitude", "stiffness", w, allow_zero=True)
            ph = self.qty(st, "phase", "angle", w, positive=False)
            out = None if None in (mean, a, ph) else MeshLaw(law, mean, (Harmonic(1, a, ph, "sin"),))
        elif law == "fourier":
            mean = self.qty(st, "mean", "stiffness", w)
            harm = self.harmonics(st["harmonics"], f"{w}.harmonics", "cos")
            out = None if None in (mean, harm) else MeshLaw(law, mean, harm)
        elif law == "rectangular":
            out = self._rectangular(st, w, eps)
        elif law == "tabulated":
            out = self._tabulated(st, w)
        else:
            out = self._geometry_law(st, w, gp, gg, materials)
        if out is None:
            return None
        if out.minimum_bound <= 0.0:
            self.add(f"{w}", f"mean {out.mean:.4g} N/m, lower bound {out.minimum_bound:.4g} N/m",
                     "the stiffness variation exceeds the mean: the mesh stiffness would become zero or negative",
                     "reduce the amplitudes below the mean")
            return None
        return out

    def _rectangular(self, st, w, eps):
        ks = self.qty(st, "single", "stiffness", w)
        kd = self.qty(st, "double", "stiffness", w)
        ph = self.qty(st, "phase", "angle", w, positive=False)
        width = self.number(st, "edge_width", w, lo=0.0, hi=0.25, lo_open=True, what="fraction of a mesh cycle")
        if None in (ks, kd, ph, width):
            return None
        if kd < ks:
            self.add(f"{w}.double", st["double"], f"double-contact stiffness below single-contact {st['single']}",
                     "double contact shares the load over two pairs: give double >= single")
            return None
        if eps is None:
            return None
        if not (1.0 < eps < 2.0):
            self.add(f"{w}.law", "rectangular", f"the contact ratio {eps:.3f} is outside (1, 2): no single/double alternation",
                     "use the fourier, tabulated or geometry law")
            return None
        duty = eps - 1.0
        wbar = reproducible.round_model_constant(
            np.mean(rectangular_window(np.linspace(0, 2 * math.pi, 4096, endpoint=False), duty, width)))
        return MeshLaw("rectangular", ks + (kd - ks) * wbar, (Harmonic(1, kd - ks, ph, "window"),),
                       duty=duty, edge_width=width, window_mean=wbar)

    def _tabulated(self, st, w):
        unit = st.get("unit")
        vals = st.get("values")
        nh = st.get("harmonics")
        ph = self.qty(st, "phase", "angle", w, positive=False)
        ok = True
        if unit not in accepted_units("stiffness"):
            self.add(f"{w}.unit", unit, "not a stiffness unit", f"use one of: {', '.join(accepted_units('stiffness'))}")
            ok = False
        if (not isinstance(vals, list) or len(vals) < 4
                or not all(isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) and v > 0 for v in vals)):
            self.add(f"{w}.values", vals, "must be a list of >= 4 positive numbers: k at equally spaced mesh angles over one cycle",
                     "e.g. values = [2.4e8, 2.5e8, 1.1e8, ...] with unit = \"N/m\"")
            ok = False
        if isinstance(nh, bool) or not isinstance(nh, int) or nh < 1:
            self.add(f"{w}.harmonics", nh, "must be an integer >= 1 (Fourier orders kept)", "e.g. harmonics = 8")
            ok = False
        elif isinstance(vals, list) and nh > (len(vals) - 1) // 2:
            self.add(f"{w}.harmonics", nh, f"more harmonics than {len(vals)} samples resolve below their Nyquist order",
                     f"use at most {(len(vals) - 1) // 2}")
            ok = False
        if not ok or ph is None:
            return None
        factor = unit_factor("stiffness", unit)
        mean, harm = fourier_fit(np.asarray(vals, float) * factor, nh, ph)
        return MeshLaw("tabulated", mean, harm)

    def _geometry_law(self, st, w, gp, gg, materials):
        mat = self.ref(st.get("material"), f"{w}.material")
        nh = st.get("harmonics")
        ph = self.qty(st, "phase", "angle", w, positive=False)
        ok = True
        if materials is not None and mat is not None and mat not in materials:
            if mat not in self.raw_materials:  # a defined but invalid material is reported already
                self.add(f"{w}.material", mat, "no such material",
                         f"define [materials.{mat}]" + (f" or {_one_of(materials, 'material')}" if materials else ""))
            ok = False
        elif mat is None:  # missing or not a name: reported already
            ok = False
        if isinstance(nh, bool) or not isinstance(nh, int) or not (1 <= nh <= 20):
            self.add(f"{w}.harmonics", nh, "must be an integer in [1, 20] (Fourier orders kept)", "e.g. harmonics = 8")
            ok = False
        if not ok or ph is None or gp is None:
            return None
        if (gp.addendum_coefficient, gp.dedendum_coefficient) != (gg.addendum_coefficient, gg.dedendum_coefficient):
            self.add(f"{w}.law", "geometry", "the geometry law needs the same addendum and dedendum coefficients on both gears",
                     "give both gears the same tooth form, or use a tabulated law")
            return None
        from .geometry_law import geometry_mesh_stiffness  # numeric only

        try:
            r, bores = geometry_mesh_stiffness(gp, gg, materials[mat], n_harmonics=nh)
        except ModelError as exc:
            for pr in exc.problems:
                self.add(f"{w} (geometry): {pr.field}", pr.value, pr.message, pr.fix)
            return None
        mean, harm = fourier_fit(np.asarray(r.mesh_stiffness, float), nh, ph)
        return MeshLaw("geometry", mean, harm, info={"potential_energy_mean_N_per_m": float(r.mean),
                                                     "iso6336_c_gamma_alpha_N_per_m": float(r.iso.c_gamma_alpha_N_per_m),
                                                     "material": mat,
                                                     "bore_radius_m": {b.gear: b.bore_radius for b in bores},
                                                     "bore_source": {b.gear: b.source for b in bores}})


MESH_LAWS = {
    "constant": {"law", "mean"},
    "sinusoid": {"law", "mean", "amplitude", "phase"},
    "fourier": {"law", "mean", "harmonics"},
    # single/double tooth contact from the contact ratio, tanh-smoothed edges of stated width
    "rectangular": {"law", "single", "double", "phase", "edge_width"},
    # k at equally spaced mesh angles over one cycle, kept as its first `harmonics` Fourier orders
    "tabulated": {"law", "unit", "values", "harmonics", "phase"},
    # potential-energy method from the gear geometry (core.mesh_stiffness), as Fourier orders
    # (bores: each gear's `bore`, else the annulus of its mass and inertia, core.gear_body)
    "geometry": {"law", "material", "harmonics", "phase"},
}


def window_constants(duty: float, width: float) -> tuple[float, float]:
    """(cos(pi duty), pi width sin(pi duty)) of the smoothed rectangular window, to MODEL_DIGITS digits."""
    return (reproducible.round_model_constant(math.cos(math.pi * duty)),
            reproducible.round_model_constant(math.pi * width * math.sin(math.pi * duty)))


def rectangular_window(phi, duty: float, width: float):
    """Smoothed periodic pulse: ~1 over a fraction `duty` of each 2 pi cycle (centred on phi = 0), else ~0.

    w(phi) = (1 + tanh((cos(phi) - cos(pi duty)) / (pi width sin(pi duty)))) / 2.  The 12 %-88 %
    rise of each edge spans `width` of a mesh cycle; smooth, so fixed-step and adaptive
    integrators need no event handling (a hard switch makes CVODES loop, casadi issue 2669).
    The symbolic derivation builds the same formula from :func:`window_constants`.
    """
    c, scale = window_constants(duty, width)
    return 0.5 * (1.0 + np.tanh((np.cos(phi) - c) / scale))


def fourier_fit(values, n_harmonics: int, phase: float):
    """Mean and cos harmonics (order, amplitude, phase + order*phase shift) of equally spaced periodic samples.

    The FFT's coefficients are rounded reproducibly (:func:`core.reproducible.fourier_coefficients`).
    """
    v = np.asarray(values, float)
    if 2 * n_harmonics >= v.size:
        raise ValueError(f"{n_harmonics} harmonics need more than {2 * n_harmonics} samples (Nyquist)")
    c = np.fft.rfft(v) / v.size
    mean, pairs = reproducible.fourier_coefficients(complex(c[0]), [complex(x) for x in c[1:n_harmonics + 1]])
    harm = tuple(Harmonic(n, a, ph + n * phase, "cos") for n, (a, ph) in enumerate(pairs, start=1))
    return mean, harm
