"""Symbols and kinematics of a gear train: coordinates, parameters, element deflections.

This is the part both derivations share: *what* the coordinates are and how
each elastic element deforms.  How forces act on bodies (Newton, free-body
diagrams) and how energies are differentiated (Lagrange) live in
:mod:`geardyn.derive.newton` and :mod:`geardyn.derive.lagrange`.

Sign conventions
----------------
* ``y_X``: translation of gear X's centre along +Y, the common direction of
  all lines of action (m).
* ``theta_X``: vibratory rotation of gear X, positive in the sense of its
  nominal rotation, measured from the nominal rigid-body motion (rad).
  Gears on one shaft turn the same way; meshing gears turn opposite ways, and
  each one's positive sense is its own direction of travel.
* Mesh ``j`` (pinion a drives gear b), line-of-action sense ``s = +-1``:
  ``delta_j = s (y_a - y_b) + rb_a theta_a - rb_b theta_b - e_j(t)``
  is the tooth compression along the line of action (positive = pressed
  together); the nominal motion contributes nothing because
  ``rb_a Omega_a = rb_b Omega_b``.  ``e_j`` is the (unloaded) transmission
  error, positive when it relieves the compression.
* Shaft between gears a, b: lateral ``y_a - y_b``, torsional ``theta_a - theta_b``.
* Bearing on gear X: ``y_X``.
"""
from __future__ import annotations

from dataclasses import dataclass
from types import SimpleNamespace

import sympy as sp

from geardyn.core.elements import shaft as shaft_element
from geardyn.core.model import GearTrain

# what a law's expression() builds k(phi) and e(phi) with: SymPy here (the core never imports SymPy)
SYMPY_OPS = SimpleNamespace(sin=sp.sin, cos=sp.cos, tanh=sp.tanh, const=lambda x: sp.Float(x, 17), zero=sp.Integer(0))


@dataclass(frozen=True)
class Element:
    """An elastic element: deflection (linear in q and inputs), stiffness, damping."""

    name: str
    kind: str  # bearing | mesh | shaft_lateral | shaft_torsion
    deflection: sp.Expr
    stiffness: sp.Expr  # may depend on t (mesh)
    stiffness_mean: sp.Expr
    damping: sp.Expr
    unit: str  # unit of the deflection
    stiffness_unit: str
    gears: tuple[str, ...]


class SymbolicTrain:
    """Plain SymPy symbols for one model; q, qd, qdd are separate symbols."""

    def __init__(self, train: GearTrain):
        self.train = train
        self.t = sp.Symbol("t", real=True)
        self.w_in = sp.Symbol("w_in", positive=True)  # input speed, rad/s
        coords = train.coordinates()
        self.coords = coords
        self.n = len(coords)
        self.q = [sp.Symbol(c.name, real=True) for c in coords]
        self.qd = [sp.Symbol(f"{c.name}_d", real=True) for c in coords]
        self.qdd = [sp.Symbol(f"{c.name}_dd", real=True) for c in coords]
        self.index = {(c.kind, c.gear): i for i, c in enumerate(coords)}
        self.params = train.parameters()
        self.p = {pp.name: sp.Symbol(pp.name, real=True) for pp in self.params}
        self.inputs = train.inputs()
        self.u = {pp.name: sp.Symbol(pp.name, real=True) for pp in self.inputs}
        self._by_role = {(pp.owner, pp.role, pp.order): self.p[pp.name] for pp in self.params}
        self.elements = self._elements()

    # ---- coordinates or prescribed inputs -------------------------------
    def y(self, gear: str) -> sp.Expr:
        return self.q[self.index[("y", gear)]]

    def theta(self, gear: str) -> sp.Expr:
        i = self.index.get(("theta", gear))
        return self.q[i] if i is not None else self.u[f"u_{gear}"]

    def total_rate(self, expr: sp.Expr) -> sp.Expr:
        """d/dt of an expression in (q, u, t): chain rule through qd, ud, udd."""
        out = sp.diff(expr, self.t)
        for qi, qdi in zip(self.q, self.qd, strict=True):
            out += sp.diff(expr, qi) * qdi
        for g in self.train.prescribed_rotations():
            for a, b in (("u", "ud"), ("ud", "udd")):
                out += sp.diff(expr, self.u[f"{a}_{g}"]) * self.u[f"{b}_{g}"]
        return out

    def mesh_phase(self, mesh: str) -> sp.Expr:
        """Mesh phase angle (rad): mesh order x input angle; exact rational order from tooth counts."""
        order = self.train.mesh_order(mesh)
        return sp.Rational(order.numerator, order.denominator) * self.w_in * self.t

    def param(self, owner: str, role: str, order: int | None = None) -> sp.Symbol:
        """The symbol of ``owner``'s parameter of ``role`` (descriptor lookup: no name is decoded or rebuilt)."""
        return self._by_role[(owner, role, order)]

    def mesh_stiffness(self, mesh: str) -> sp.Expr:
        """k_j(t): the mesh's stiffness law, built by the law itself from the parameter symbols."""
        law = self.train.meshes[mesh].stiffness
        orders = [term.order for term in law.terms()]
        return law.expression(self.param(mesh, "mean_stiffness"),
                              [self.param(mesh, "stiffness_amplitude", n) for n in orders],
                              [self.param(mesh, "stiffness_phase", n) for n in orders],
                              self.mesh_phase(mesh), SYMPY_OPS)

    def transmission_error(self, mesh: str) -> sp.Expr:
        te = self.train.meshes[mesh].transmission_error
        orders = [h.order for h in te.harmonics]
        return te.expression([self.param(mesh, "te_amplitude", n) for n in orders],
                             [self.param(mesh, "te_phase", n) for n in orders], self.mesh_phase(mesh), SYMPY_OPS)

    def shaft_stiffness(self, shaft: str) -> tuple[sp.Expr, sp.Expr]:
        """(lateral 3EI/L^3 in N/m, torsional GJ/L in N*m/rad), each times its multiplier (geardyn.core.elements.shaft)."""
        return shaft_element.stiffness_from_parameters(self.p, shaft, pi=sp.pi)

    def _damp(self, tag: str, name: str, k_mean: sp.Expr, m_eff: sp.Expr) -> sp.Expr:
        """c = 2 zeta sqrt(k m_eff) for a ratio, else the stated coefficient; plus beta k_mean
        when the model declares proportional damping (C += alpha M + beta K_mean)."""
        if f"z{tag}_{name}" in self.p:
            c = 2 * self.p[f"z{tag}_{name}"] * sp.sqrt(k_mean * m_eff)
        else:
            c = self.p[f"c{tag}_{name}"]
        if "beta_prop" in self.p:
            c = c + self.p["beta_prop"] * k_mean
        return c

    def mass_damping(self, coord_index: int) -> sp.Expr:
        """alpha * inertia of a coordinate (mass-proportional damping), 0 if none is declared."""
        if "alpha_prop" not in self.p:
            return sp.Integer(0)
        c = self.coords[coord_index]
        inertia = self.p[f"m_{c.gear}"] if c.kind == "y" else self.rotational_inertia(c.gear)
        return self.p["alpha_prop"] * inertia

    def _elements(self) -> list[Element]:
        tr, p = self.train, self.p
        els: list[Element] = []
        for b in tr.bearings.values():
            k = p[f"kb_{b.name}"]
            c = self._damp("b", b.name, k, p[f"m_{b.gear}"])
            els.append(Element(b.name, "bearing", self.y(b.gear), k, k, c, "m", "N/m", (b.gear,)))
        for m in tr.meshes.values():
            a, g, s = m.pinion, m.gear, m.line_of_action
            delta = (s * (self.y(a) - self.y(g)) + p[f"rb_{a}"] * self.theta(a)
                     - p[f"rb_{g}"] * self.theta(g) - self.transmission_error(m.name))
            ma = p[f"J_{a}"] / p[f"rb_{a}"] ** 2
            mg = p[f"J_{g}"] / p[f"rb_{g}"] ** 2
            km = p[f"km_{m.name}"]
            c = self._damp("m", m.name, km, ma * mg / (ma + mg))
            els.append(Element(m.name, "mesh", delta, self.mesh_stiffness(m.name), km, c, "m", "N/m", (a, g)))
        for sh in tr.shafts.values():
            a, b = sh.gears
            k_lat, k_tor = self.shaft_stiffness(sh.name)
            ma, mb = p[f"m_{a}"], p[f"m_{b}"]
            ja, jb = p[f"J_{a}"], p[f"J_{b}"]
            c_lat = self._damp("lat", sh.name, k_lat, ma * mb / (ma + mb))
            c_tor = self._damp("tor", sh.name, k_tor, ja * jb / (ja + jb))
            els.append(Element(f"{sh.name}_lateral", "shaft_lateral", self.y(a) - self.y(b), k_lat, k_lat, c_lat, "m", "N/m", (a, b)))
            els.append(Element(f"{sh.name}_torsion", "shaft_torsion", self.theta(a) - self.theta(b), k_tor, k_tor, c_tor,
                               "rad", "N*m/rad", (a, b)))
        for bd in tr.boundary.values():  # elements a boundary kind brings (a coupling to its own body)
            for e in bd.elements(self.theta, p):
                c = e.damping + (p["beta_prop"] * e.stiffness if "beta_prop" in p else 0)
                els.append(Element(e.name, e.kind, e.deflection, e.stiffness, e.stiffness, c, e.unit, e.stiffness_unit,
                                   e.bodies))
        return els

    def rotational_inertia(self, body: str) -> sp.Expr:
        """Rotational inertia of a gear (plus what a boundary adds rigidly) or of a boundary's own body."""
        if body not in self.train.gears:
            for b in self.train.boundary.values():
                J = b.body_inertia(body, self.p)
                if J is not None:
                    return J
            raise KeyError(f"no body {body!r}")
        J = self.p[f"J_{body}"]
        for b in self.train.boundary.values():
            extra = b.added_inertia(self.p) if b.gear == body else None
            if extra is not None:
                J = J + extra
        return J

    def applied_torque(self, body: str) -> sp.Expr:
        tq = sp.Integer(0)
        for b in self.train.boundary.values():
            for on, torque in b.torques(self.u):
                if on == body:
                    tq += torque
        return tq


@dataclass
class LinearEOM:
    """M qdd + C qd + K(t) q = P(t, u), with everything as SymPy matrices."""

    M: sp.Matrix
    C: sp.Matrix
    K: sp.Matrix
    P: sp.Matrix
    equations: list[sp.Expr]  # residual per coordinate (== 0)


def extract_linear(sys_: SymbolicTrain, residuals: list[sp.Expr]) -> LinearEOM:
    """Split residuals r_i = (M qdd + C qd + K q - P)_i into their matrices."""
    R = sp.Matrix([sp.expand(r) for r in residuals])
    M = R.jacobian(sys_.qdd)
    C = R.jacobian(sys_.qd)
    K = R.jacobian(sys_.q)
    zero = {s: 0 for s in (*sys_.q, *sys_.qd, *sys_.qdd)}
    P = -R.subs(zero)
    def simp(A):
        return A.applyfunc(lambda e: sp.simplify(sp.factor_terms(e)) if e != 0 else e)

    # the residual must be exactly linear in (q, qd, qdd)
    rest = sp.expand(R - M * sp.Matrix(sys_.qdd) - C * sp.Matrix(sys_.qd) - K * sp.Matrix(sys_.q) + P)
    if any(e != 0 for e in rest):
        raise RuntimeError("equations of motion are not linear in the coordinates")
    return LinearEOM(simp(M), simp(C), K.applyfunc(sp.expand), P.applyfunc(sp.expand), list(R))


def element_stiffness_matrix(sys_: SymbolicTrain, eom: LinearEOM, symbols: dict | None = None):
    """K_mean = sum_e k_e b_e b_e^T with each element stiffness as a symbol, for reading and comparison.

    symbols: element name -> SymPy symbol (default ``k_<element>``).  Returns (K, contributions, symbols)
    where contributions[(i, j)] lists the elements that fill entry (i, j).  Raises if substituting
    the element stiffnesses back does not reproduce the derived K_mean (an identity check).
    """
    symbols = symbols or {el.name: sp.Symbol(f"k_{el.name}", positive=True) for el in sys_.elements}
    n = sys_.n
    K = sp.zeros(n, n)
    contrib: dict = {}
    for el in sys_.elements:
        b = sp.Matrix([sp.diff(el.deflection, q) for q in sys_.q])
        K += symbols[el.name] * (b * b.T)
        for i in range(n):
            for j in range(n):
                if b[i] * b[j] != 0:
                    contrib.setdefault((i, j), []).append(el.name)
    back = {symbols[el.name]: el.stiffness_mean for el in sys_.elements}
    Kmean = mean_stiffness_matrix(sys_, eom)
    if not (K.subs(back) - Kmean).applyfunc(sp.simplify).is_zero_matrix:
        raise RuntimeError("element assembly of K does not reproduce the Newton K")
    return K, contrib, symbols


def mean_stiffness_matrix(sys_: SymbolicTrain, eom: LinearEOM) -> sp.Matrix:
    """K_mean: K with every mesh-stiffness variation amplitude set to 0 (each law's terms have zero cycle mean)."""
    return eom.K.subs({sys_.p[n]: 0 for n in sys_.train.parameter_names(role="stiffness_amplitude")})
