"""Newton-Euler derivation: the force and moment balance of every body.

Each gear is a rigid body with a translation along Y and a rotation about its
axis.  Every elastic element produces one force (or moment) ``F = k delta +
c d(delta)/dt`` and applies it to its two bodies with opposite signs, so
Newton's third law holds by construction.  The free-body diagrams:

* bearing on X:        Y-force on X  = -F
* mesh (pinion a, gear b, line-of-action sense s), F compressive along the
  line of action:      Y-force on a  = -s F,   moment on a = -rb_a F
                       Y-force on b  = +s F,   moment on b = +rb_b F
* shaft lateral (a,b): Y-force on a  = -F,     on b = +F
* shaft torsion (a,b): moment on a   = -T,     on b = +T
* motor / load torque on a free rotation: +T_role about the gear's positive sense.
* declared proportional damping: -alpha m y' (or -alpha J theta') on every body DOF; the
  beta part is in each element's damping coefficient (beta k_mean).

Then  m_X  y_X'' = sum of Y-forces on X,  J_X theta_X'' = sum of moments on X.
"""
from __future__ import annotations

import sympy as sp

from .system import LinearEOM, SymbolicTrain, extract_linear


def element_force(sys_: SymbolicTrain, el) -> sp.Expr:
    """F = k(t) delta + c delta_dot (N, or N*m for torsion)."""
    return el.stiffness * el.deflection + el.damping * sys_.total_rate(el.deflection)


def free_body_loads(sys_: SymbolicTrain) -> dict[tuple[str, str], list[tuple[str, sp.Expr]]]:
    """For every body DOF ('y'|'theta', gear): the list of (source, load) acting on it."""
    loads: dict[tuple[str, str], list[tuple[str, sp.Expr]]] = {}
    def put(kind, gear, src, f):
        loads.setdefault((kind, gear), []).append((src, f))

    tr = sys_.train
    for el in sys_.elements:
        F = element_force(sys_, el)
        if el.kind == "bearing":
            put("y", el.gears[0], el.name, -F)
        elif el.kind == "mesh":
            m = tr.meshes[el.name]
            a, b, s = m.pinion, m.gear, m.line_of_action
            put("y", a, el.name, -s * F)
            put("theta", a, el.name, -sys_.p[f"rb_{a}"] * F)
            put("y", b, el.name, s * F)
            put("theta", b, el.name, sys_.p[f"rb_{b}"] * F)
        elif el.kind in ("shaft_lateral", "shaft_torsion"):
            kind = "y" if el.kind == "shaft_lateral" else "theta"
            a, b = el.gears
            put(kind, a, el.name, -F)
            put(kind, b, el.name, F)
        else:  # any other element kind (a boundary's coupling): virtual work, -d(delta)/dq_i F on coordinate i
            for qi, c in zip(sys_.q, sys_.coords, strict=True):
                g = sp.diff(el.deflection, qi)
                if g != 0:
                    put(c.kind, c.gear, el.name, -g * F)
    for b in tr.boundary.values():
        for body, torque in b.torques(sys_.u):
            put("theta", body, f"{b.role} torque", torque)
    for i, c in enumerate(sys_.coords):  # mass-proportional damping: -alpha m v on every body DOF
        a = sys_.mass_damping(i)
        if a != 0:
            put(c.kind, c.gear, "proportional damping", -a * sys_.qd[i])
    return loads


def newton_equations(sys_: SymbolicTrain) -> tuple[list[sp.Expr], dict]:
    """Residual (inertia - sum of loads) for every coordinate, in coordinate order."""
    loads = free_body_loads(sys_)
    res = []
    for i, c in enumerate(sys_.coords):
        inertia = sys_.p[f"m_{c.gear}"] if c.kind == "y" else sys_.rotational_inertia(c.gear)
        total = sum((f for _, f in loads.get((c.kind, c.gear), [])), sp.Integer(0))
        res.append(inertia * sys_.qdd[i] - total)
    return res, loads


def derive_newton(sys_: SymbolicTrain) -> LinearEOM:
    res, _ = newton_equations(sys_)
    return extract_linear(sys_, res)
