"""The parameter vector of a model: every number the equations of motion take, as descriptors.

A parameter's name (``dk1_S1``, ``slat_intermediate``, ...) is built here and nowhere else, and
nobody needs to decode it: each parameter carries its descriptor - unit, the element that owns it
(``owner``, ``owner_kind``: gear | boundary | model | bearing | mesh | shaft), its ``role`` and, for
a harmonic term, its ``order``.  Look parameters up by descriptor with
:meth:`GearTrain.parameter_name <geardyn.core.model.GearTrain.parameter_name>` and
:meth:`GearTrain.parameter_names <geardyn.core.model.GearTrain.parameter_names>` instead of
matching name prefixes.

Roles
-----
gear: ``mass``, ``inertia``, ``base_radius``; boundary: ``added_inertia`` (inputs: ``torque``);
prescribed gear inputs: ``rotation``, ``rotation_rate``, ``rotation_acceleration``; model:
``mass_proportional_damping``, ``stiffness_proportional_damping``; bearing: ``stiffness``;
mesh: ``mean_stiffness``, ``stiffness_amplitude``, ``stiffness_phase``, ``te_amplitude``,
``te_phase``; shaft: ``youngs_modulus``, ``shear_modulus``, ``diameter``, ``bore``, ``length``,
``lateral_multiplier``, ``torsional_multiplier``; damping of bearing, mesh, shaft:
``damping_ratio`` / ``damping_coefficient`` (shafts: ``lateral_`` / ``torsional_`` prefixed).

The descriptors need no numerics (:func:`model_parameter_descriptors`); the values do for some
mesh-stiffness laws (:func:`model_parameters` computes them).
"""
from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass


@dataclass(frozen=True)
class ParameterDescriptor:
    """What a parameter is, without its value."""

    name: str
    unit: str
    description: str
    owner: str = ""
    owner_kind: str = ""
    role: str = ""
    order: int | None = None


@dataclass(frozen=True)
class Parameter:
    """A parameter with its value (SI) and its descriptor fields."""

    name: str
    value: float
    unit: str
    description: str
    owner: str = ""
    owner_kind: str = ""
    role: str = ""
    order: int | None = None

    @property
    def descriptor(self) -> ParameterDescriptor:
        return ParameterDescriptor(self.name, self.unit, self.description, self.owner, self.owner_kind, self.role, self.order)


Entry = tuple[ParameterDescriptor, Callable[[], float]]


def _known(p: Parameter) -> Entry:
    return p.descriptor, (lambda v=p.value: v)


def damping_entries(d, owner: str, owner_kind: str, tag: str, what: str, coef_unit: str = "N*s/m",
                    prefix: str = "") -> list[Entry]:
    """The damping parameter of an element: ratio ``z<tag>_<owner>`` or coefficient ``c<tag>_<owner>``."""
    if d.kind == "ratio":
        return [_known(Parameter(f"z{tag}_{owner}", float(d.value), "1", f"{what} damping ratio of {owner}",
                                 owner, owner_kind, f"{prefix}damping_ratio"))]
    return [_known(Parameter(f"c{tag}_{owner}", float(d.value), coef_unit, f"{what} damping coefficient of {owner}",
                             owner, owner_kind, f"{prefix}damping_coefficient"))]


def _entries(t) -> list[Entry]:
    E: list[Entry] = []
    known = lambda *a: E.append(_known(Parameter(a[0], float(a[1]), *a[2:])))  # noqa: E731
    for g in t.gears.values():
        known(f"m_{g.name}", g.mass, "kg", f"mass of {g.name}", g.name, "gear", "mass")
        known(f"J_{g.name}", g.inertia, "kg*m^2", f"moment of inertia of {g.name}", g.name, "gear", "inertia")
        known(f"rb_{g.name}", g.base_radius, "m", f"base radius of {g.name} = m z cos(alpha) / 2", g.name, "gear", "base_radius")
    for b in t.boundary.values():
        E.extend(_known(p) for p in b.parameters())
    if t.proportional_damping is not None:
        pd = t.proportional_damping
        known("alpha_prop", pd.alpha, "1/s", f"mass-proportional damping (zeta {pd.ratios} at {pd.frequencies_hz} Hz)",
              "damping", "model", "mass_proportional_damping")
        known("beta_prop", pd.beta, "s", "stiffness-proportional damping (on the mean element stiffness)",
              "damping", "model", "stiffness_proportional_damping")
    for b in t.bearings.values():
        known(f"kb_{b.name}", b.stiffness, "N/m", f"stiffness of bearing {b.name}", b.name, "bearing", "stiffness")
        E.extend(damping_entries(b.damping, b.name, "bearing", "b", "bearing"))
    for m in t.meshes.values():
        E.extend(_mesh_entries(m))
    for s in t.shafts.values():
        E.extend(s.parameter_entries())
    return E


def _mesh_entries(m) -> list[Entry]:
    law, n = m.stiffness, m.name
    out: list[Entry] = [(ParameterDescriptor(f"km_{n}", "N/m", f"mean mesh stiffness of {n}", n, "mesh", "mean_stiffness"),
                         lambda: float(law.mean))]
    for i, term in enumerate(law.terms()):
        amp, ph = law.describe(term, n)
        out.append((ParameterDescriptor(f"dk{term.order}_{n}", "N/m", amp, n, "mesh", "stiffness_amplitude", term.order),
                    lambda i=i: float(law.harmonics[i].amplitude)))
        out.append((ParameterDescriptor(f"pk{term.order}_{n}", "rad", ph, n, "mesh", "stiffness_phase", term.order),
                    lambda i=i: float(law.harmonics[i].phase)))
    out += damping_entries(m.damping, n, "mesh", "m", "mesh")
    te = m.transmission_error
    for h in te.harmonics:
        amp, ph = te.describe(h, n)
        out.append(_known(Parameter(f"e{h.order}_{n}", float(h.amplitude), "m", amp, n, "mesh", "te_amplitude", h.order)))
        out.append(_known(Parameter(f"pe{h.order}_{n}", float(h.phase), "rad", ph, n, "mesh", "te_phase", h.order)))
    return out


def model_parameter_descriptors(t) -> list[ParameterDescriptor]:
    """The parameters of a validated GearTrain ``t`` without their values (no numerics), in vector order."""
    return [d for d, _ in _entries(t)]


def model_parameters(t) -> list[Parameter]:
    """The parameters of a validated GearTrain ``t``, in the order of the emitted parameter vector.

    Computes the numbers of every mesh-stiffness law (the first call may run the FFT or the
    potential-energy method; a problem it finds is a ModelError naming the law's field).
    """
    return [Parameter(d.name, float(value()), d.unit, d.description, d.owner, d.owner_kind, d.role, d.order)
            for d, value in _entries(t)]


def model_inputs(t) -> list[Parameter]:
    """Named external inputs (prescribed rotation deviations, applied torques); value 0."""
    out = []
    for g in t.prescribed_rotations():
        out.append(Parameter(f"u_{g}", 0.0, "rad", f"prescribed rotation deviation of {g}", g, "gear", "rotation"))
        out.append(Parameter(f"ud_{g}", 0.0, "rad/s", "its rate", g, "gear", "rotation_rate"))
        out.append(Parameter(f"udd_{g}", 0.0, "rad/s^2", "its second derivative", g, "gear", "rotation_acceleration"))
    for b in t.boundary.values():
        out.extend(b.inputs())
    return out
