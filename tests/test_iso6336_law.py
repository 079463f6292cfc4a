"""The ``iso6336`` mesh-stiffness law: mean = ISO 6336-1 method B c_gamma_alpha, optionally the PE shape.

Checked against a hand computation of ISO 6336-1:2006 clause 9 written out here (coefficients of
Table 8 typed from the standard, the contact ratio from the involute geometry), not against the
code's own ISO routine.
"""
from __future__ import annotations

import copy
import math
import tomllib

import pytest

from geardyn.core.errors import ModelError
from geardyn.core.laws.stiffness.base import STIFFNESS_LAWS
from geardyn.core.loading import builtin_model_path, load_model, model_from_dict

# ISO 6336-1:2006 Table 8 (method B): q' = C1 + C2/zn1 + C3/zn2 + C4 x1 + C5 x1/zn1 + C6 x2 + C7 x2/zn2 + C8 x1^2 + C9 x2^2
C = (0.04723, 0.15551, 0.25791, -0.00635, -0.11654, -0.00193, -0.24188, 0.00529, 0.00182)
RTOL_ROUNDING = 1e-8  # the law rounds c_gamma_alpha to 9 significant digits


def _hand_c_gamma_alpha(z1, z2, m, b, alpha_deg, ha=1.0, hf=1.25):
    """c_gamma_alpha (N/m) of an unshifted steel spur pair, by ISO 6336-1 method B, by hand."""
    a = math.radians(alpha_deg)
    r1, r2 = m * z1 / 2, m * z2 / 2
    rb1, rb2 = r1 * math.cos(a), r2 * math.cos(a)
    ra1, ra2 = r1 + ha * m, r2 + ha * m
    eps = (math.sqrt(ra1**2 - rb1**2) + math.sqrt(ra2**2 - rb2**2) - (r1 + r2) * math.sin(a)) / (math.pi * m * math.cos(a))
    q = C[0] + C[1] / z1 + C[2] / z2  # x1 = x2 = 0
    c_prime = (1 / q) * 0.8 * 1.0 * (1 + 0.5 * (1.2 - hf)) * (1 - 0.02 * (20 - alpha_deg))  # N/(mm um)
    return c_prime * (0.75 * eps + 0.25) * 1e9 * b, eps  # N/(mm um) = 1e9 N/m^2, times b (m)


def _two_stage(law_s1, law_s2=None):
    d = tomllib.loads(builtin_model_path("two_stage").read_text(encoding="utf-8"))
    d["meshes"]["S1"]["stiffness"] = copy.deepcopy(law_s1)
    if law_s2 is not None:
        d["meshes"]["S2"]["stiffness"] = copy.deepcopy(law_s2)
    return model_from_dict(d, "iso.toml")


def test_registered_as_its_own_kind():
    assert STIFFNESS_LAWS.get("iso6336").name == "iso6336"


def test_mean_is_iso_c_gamma_alpha_by_hand():
    """Stage 1 of the source's train (36/90 teeth, m = 1.5 mm, b = 21 mm, 20 deg) and stage 2 (29/100, 24 mm).

    By hand for stage 1: eps_alpha = 1.766, q' = 0.04723 + 0.15551/36 + 0.25791/90 = 0.054415 mm um/N,
    c' = 0.8 * 0.975 / q' = 14.334 N/(mm um), c_gamma_alpha = c' (0.75 eps + 0.25) = 22.57 N/(mm um),
    times 21 mm: 4.741e8 N/m."""
    law = {"law": "iso6336", "material": "steel", "harmonics": 0, "phase": "0 deg"}
    t = _two_stage(law, law)
    k1, eps1 = _hand_c_gamma_alpha(36, 90, 1.5e-3, 21e-3, 20.0)
    k2, _ = _hand_c_gamma_alpha(29, 100, 1.5e-3, 24e-3, 20.0)
    assert eps1 == pytest.approx(1.766, abs=1e-3) and k1 == pytest.approx(4.741e8, rel=2e-4)
    assert t.meshes["S1"].contact_ratio == pytest.approx(eps1, rel=1e-8)
    assert t.meshes["S1"].stiffness.mean == pytest.approx(k1, rel=RTOL_ROUNDING)
    assert t.meshes["S2"].stiffness.mean == pytest.approx(k2, rel=RTOL_ROUNDING)
    assert t.meshes["S1"].stiffness.harmonics == ()
    names = t.parameter_names(owner="S1", owner_kind="mesh")
    assert "km_S1" in names and not any(n.startswith("dk") for n in names)


def test_shape_is_the_potential_energy_curve_scaled_to_the_iso_mean():
    """harmonics = n: the same Fourier orders as the geometry law (same gears, material, bores), every
    amplitude scaled by c_gamma_alpha / PE mean, the phases unchanged."""
    iso = {"law": "iso6336", "material": "steel", "harmonics": 6, "phase": "0 deg"}
    geo = {"law": "geometry", "material": "steel", "harmonics": 6, "phase": "0 deg"}
    a, g = _two_stage(iso).meshes["S1"].stiffness, _two_stage(geo).meshes["S1"].stiffness
    k_iso, _ = _hand_c_gamma_alpha(36, 90, 1.5e-3, 21e-3, 20.0)
    assert a.mean == pytest.approx(k_iso, rel=RTOL_ROUNDING)
    scale = a.mean / g.mean
    assert scale == pytest.approx(k_iso / g.info["potential_energy_mean_N_per_m"], rel=1e-8)
    for ha, hg in zip(a.harmonics, g.harmonics, strict=True):
        assert ha.order == hg.order
        assert ha.amplitude == pytest.approx(scale * hg.amplitude, rel=1e-6, abs=1e-9 * a.mean)
        if hg.amplitude > 1e-4 * g.mean:
            assert ha.phase == pytest.approx(hg.phase, abs=1e-6)


def test_loading_runs_no_numerics_and_bad_tables_name_the_field(monkeypatch):
    import geardyn.core.laws.stiffness.iso6336 as mod

    monkeypatch.setattr(mod, "iso6336_stiffness", lambda *a, **k: pytest.fail("ISO evaluated on load"))
    _two_stage({"law": "iso6336", "material": "steel", "harmonics": 0, "phase": "0 deg"})
    for bad, fld in (({"law": "iso6336", "material": "brass", "harmonics": 0, "phase": "0 deg"}, "material"),
                     ({"law": "iso6336", "material": "steel", "harmonics": -1, "phase": "0 deg"}, "harmonics"),
                     ({"law": "iso6336", "material": "steel", "harmonics": 0}, "phase")):
        with pytest.raises(ModelError) as e:
            _two_stage(bad)
        assert any(p.field == f"meshes.S1.stiffness.{fld}" for p in e.value.problems)


def test_geometry_model_stage_means_agree_with_the_pe_method_within_the_known_gap():
    """Plausibility, not a fit: ISO's c_gamma_alpha and the PE mean of the geometry model's stages differ
    by the few per cent reported by geardyn mesh-stiffness (iso_to_pe_mean_ratio)."""
    t = load_model("two_stage_geometry")
    for m in t.meshes.values():
        ratio = m.stiffness.info["iso6336_c_gamma_alpha_N_per_m"] / m.stiffness.info["potential_energy_mean_N_per_m"]
        assert 0.8 < ratio < 1.25


def test_a_non_steel_material_is_refused_not_silently_treated_as_steel():
    """Method B's coefficients are steel's: a 1 GPa material must not give the steel value."""
    d = tomllib.loads(builtin_model_path("two_stage").read_text(encoding="utf-8"))
    d["materials"]["soft"] = dict(d["materials"]["steel"], youngs_modulus="1 GPa")
    d["meshes"]["S1"]["stiffness"] = {"law": "iso6336", "material": "soft", "harmonics": 0, "phase": "0 deg"}
    with pytest.raises(ModelError) as e:
        model_from_dict(d, "iso.toml")
    p = next(p for p in e.value.problems if p.field == "meshes.S1.stiffness.material")
    assert "steel" in p.message and "geometry" in p.fix


def test_shifts_outside_the_regression_range_warn_that_the_value_is_extrapolated():
    law = {"law": "iso6336", "material": "steel", "harmonics": 0, "phase": "0 deg"}
    d = tomllib.loads(builtin_model_path("two_stage").read_text(encoding="utf-8"))
    d["meshes"]["S1"]["stiffness"] = law
    d["gears"]["P1"]["profile_shift"] = -0.4
    d["gears"]["G1"]["profile_shift"] = -0.4
    t = model_from_dict(d, "iso.toml")
    with pytest.warns(UserWarning, match="extrapolated"):
        assert t.meshes["S1"].stiffness.mean > 0


def test_the_low_line_load_reduction_is_isos_fourth_root():
    """ISO 6336-1: below F_t K_A / b = 100 N/mm, c' scales by (F_t K_A / b / 100 N/mm)^0.25."""
    from geardyn.core.mesh_stiffness import iso6336_stiffness

    a = iso6336_stiffness(36, 90, 0.0, 0.0, 0.021, 1.766, pressure_angle=math.radians(20.0))
    b = iso6336_stiffness(36, 90, 0.0, 0.0, 0.021, 1.766, pressure_angle=math.radians(20.0), line_load=25e3)
    assert b.c_prime / a.c_prime == pytest.approx(0.25**0.25, rel=1e-12)
