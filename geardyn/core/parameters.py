"""The parameter vector of a model: every number the equations of motion take, named and with its unit."""
from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Parameter:
    name: str
    value: float
    unit: str
    description: str


def model_parameters(t) -> list[Parameter]:
    """The parameters of a validated GearTrain ``t``, in the order of the emitted parameter vector."""
    P = []
    add = lambda n, v, u, d: P.append(Parameter(n, float(v), u, d))
    for g in t.gears.values():
        add(f"m_{g.name}", g.mass, "kg", f"mass of {g.name}")
        add(f"J_{g.name}", g.inertia, "kg*m^2", f"moment of inertia of {g.name}")
        add(f"rb_{g.name}", g.base_radius, "m", f"base radius of {g.name} = m z cos(alpha) / 2")
    for b in t.boundary.values():
        if b.rotation == "free":
            add(f"Jadd_{b.role}", b.inertia, "kg*m^2", f"{b.role} inertia rigidly added to {b.gear}")
    if t.proportional_damping is not None:
        pd = t.proportional_damping
        add("alpha_prop", pd.alpha, "1/s", f"mass-proportional damping (zeta {pd.ratios} at {pd.frequencies_hz} Hz)")
        add("beta_prop", pd.beta, "s", "stiffness-proportional damping (on the mean element stiffness)")
    for b in t.bearings.values():
        add(f"kb_{b.name}", b.stiffness, "N/m", f"stiffness of bearing {b.name}")
        _damping_param(add, b.damping, b.name, "b", "bearing")
    for m in t.meshes.values():
        add(f"km_{m.name}", m.stiffness.mean, "N/m", f"mean mesh stiffness of {m.name}")
        for h in m.stiffness.harmonics:
            what = ("double- minus single-contact stiffness" if h.trig == "window"
                    else f"mesh stiffness harmonic {h.order} amplitude ({h.trig})")
            add(f"dk{h.order}_{m.name}", h.amplitude, "N/m", f"{what} of {m.name}")
            add(f"pk{h.order}_{m.name}", h.phase, "rad", f"mesh stiffness {'wave' if h.trig == 'window' else f'harmonic {h.order}'} phase of {m.name}")
        _damping_param(add, m.damping, m.name, "m", "mesh")
        for h in m.transmission_error:
            add(f"e{h.order}_{m.name}", h.amplitude, "m", f"transmission error harmonic {h.order} amplitude of {m.name}")
            add(f"pe{h.order}_{m.name}", h.phase, "rad", f"transmission error harmonic {h.order} phase of {m.name}")
    for s in t.shafts.values():
        n = s.name
        add(f"E_{n}", s.material.youngs_modulus, "Pa", f"Young's modulus of shaft {n}")
        add(f"G_{n}", s.material.shear_modulus, "Pa", f"shear modulus of shaft {n} = E / (2 (1 + nu))")
        add(f"d_{n}", s.diameter, "m", f"outer diameter of shaft {n}")
        add(f"db_{n}", s.bore, "m", f"bore diameter of shaft {n}")
        add(f"L_{n}", s.length, "m", f"length of shaft {n}")
        add(f"slat_{n}", s.lateral_stiffness_multiplier, "1", f"lateral stiffness multiplier of shaft {n}")
        add(f"stor_{n}", s.torsional_stiffness_multiplier, "1", f"torsional stiffness multiplier of shaft {n}")
        _damping_param(add, s.lateral_damping, n, "lat", "shaft lateral")
        _damping_param(add, s.torsional_damping, n, "tor", "shaft torsional", coef_unit="N*m*s/rad")
    return P


def _damping_param(add, d, name, tag, what, coef_unit="N*s/m"):
    if d.kind == "ratio":
        add(f"z{tag}_{name}", d.value, "1", f"{what} damping ratio of {name}")
    else:
        add(f"c{tag}_{name}", d.value, coef_unit, f"{what} damping coefficient of {name}")


def model_inputs(t) -> list[Parameter]:
    """Named external inputs (prescribed rotation deviations, applied torques); value 0."""
    out = []
    for g in t.prescribed_rotations():
        out.append(Parameter(f"u_{g}", 0.0, "rad", f"prescribed rotation deviation of {g}"))
        out.append(Parameter(f"ud_{g}", 0.0, "rad/s", "its rate"))
        out.append(Parameter(f"udd_{g}", 0.0, "rad/s^2", "its second derivative"))
    for b in t.boundary.values():
        if b.rotation == "free":
            out.append(Parameter(f"T_{b.role}", 0.0, "N*m", f"{b.role} torque on {b.gear} (positive in its nominal rotation sense)"))
    return out
