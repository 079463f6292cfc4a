"""The design space (normalised variables -> model parameter vector) and the static loads."""
from __future__ import annotations

import math

import casadi as ca
import numpy as np

from .schema import DesignProblem


class DesignSpace:
    def __init__(self, gm, prob: DesignProblem):
        self.gm, self.prob = gm, prob
        self.vars = prob.variables
        self.nz = len(self.vars)
        self.lb = np.array([x.lower for x in self.vars])
        self.ub = np.array([x.upper for x in self.vars])
        sh = prob.shaft
        p0 = gm.p()
        for k, val in prob.fixed.items():
            p0[gm.index(k)] = val
        if prob.material:
            p0[gm.index(f"E_{sh}")] = prob.material["E"]
            p0[gm.index(f"G_{sh}")] = prob.material["G"]
        self.p_base = p0
        self.density = prob.material.get("density", gm.train.shafts[sh].material.density)
        self.idx = [gm.index(x.param) for x in self.vars]
        self.names = {k: gm.index(f"{k}_{sh}") for k in ("d", "db", "L", "slat", "stor", "E", "G")}
        # nominal design of the model (clipped into the box for starts)
        self.z_nominal = np.array([p0[i] for i in self.idx])

    def z_of(self, zeta):
        return self.lb + (self.ub - self.lb) * zeta

    def zeta_of(self, z):
        return (np.asarray(z) - self.lb) / (self.ub - self.lb)

    def p_of(self, z):
        """Parameter vector (casadi SX/MX if z is symbolic, numpy otherwise)."""
        if isinstance(z, (ca.SX, ca.MX)):
            entries = [ca.DM(self.p_base[i]) if i not in self.idx else None for i in range(len(self.p_base))]
            for k, i in enumerate(self.idx):
                entries[i] = z[k]
            return ca.vertcat(*entries)
        p = self.p_base.copy()
        p[self.idx] = z
        return p

    def geometry(self, p):
        g = lambda k: p[self.names[k]]
        return g("d"), g("db"), g("L")

    def mass(self, p):
        d, db, L = self.geometry(p)
        return self.density * math.pi * (d**2 - db**2) / 4.0 * L

    def stiffness(self, p):
        d, db, L = self.geometry(p)
        I = math.pi * (d**4 - db**4) / 64.0
        ks = p[self.names["slat"]] * 3.0 * p[self.names["E"]] * I / L**3
        kt = p[self.names["stor"]] * p[self.names["G"]] * 2.0 * I / L
        return ks, kt


def static_loads(gm, input_torque: float) -> dict:
    """Static (rigid) loads from the input torque by power conservation: gear torques, mesh loads, shaft torque."""
    tr = gm.train
    ratio = tr.speed_ratios()
    T = {g: input_torque / abs(float(ratio[g])) for g in tr.gears}
    W = {m.name: T[m.pinion] / tr.gears[m.pinion].base_radius for m in tr.meshes.values()}
    return {"gear_torque": T, "mesh_load": W,
            "shaft_torque": {s.name: T[s.gears[0]] for s in tr.shafts.values()}}
