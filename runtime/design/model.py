"""The design model: all symbolic and numeric evaluators of one problem."""
from __future__ import annotations

import casadi as ca
import numpy as np

from ..dynamics import LoadBasis, contact_loss
from .harmonic_balance import HarmonicBalance, refine_extremum
from .schema import DesignProblem
from .space import DesignSpace, static_loads


class DesignModel:
    """All symbolic and numeric evaluators of one problem.

    Parameters
    ----------
    gm : GeneratedModel
    prob : DesignProblem
    hb_order : int, optional
        Harmonic-balance order H (default: the problem's ``solver.hb_order``, the
        start of the adaptive choice in :func:`solve_problem`).
    """

    def __init__(self, gm, prob: DesignProblem, hb_order: int | None = None):
        self.gm, self.prob = gm, prob
        self.hb_order = int(hb_order or prob.solver["hb_order"])
        self.space = sp = DesignSpace(gm, prob)
        self.loads = static_loads(gm, prob.input_torque)
        self.mesh_names = [e[0] for e in gm.elements if e[1] == "mesh"]
        self.W = np.array([self.loads["mesh_load"][m] for m in self.mesh_names])
        self.T_shaft = self.loads["shaft_torque"][prob.shaft]
        self.F_bend = float(max(self.W))  # cantilever tip load: the larger transmitted mesh load
        self.needs_hb = prob.type in ("quiet_shaft", "lightest_shaft")
        self.needs_eig = prob.type == "frequency_placement" or prob.frequency_margin_min is not None
        self.hb = HarmonicBalance(gm, sp, prob.speeds, self.hb_order) if self.needs_hb else None
        # tightening of the dynamic limits per (speed, mesh) after a failed time-integration check (1 = none)
        self.limit_scale = np.ones((len(prob.speeds), len(self.W))) if self.needs_hb else None
        # symbolic design
        self.zeta = ca.SX.sym("zeta", sp.nz)
        z = ca.DM(sp.lb) + ca.DM(sp.ub - sp.lb) * self.zeta
        self.p_sym = sp.p_of(z)
        d, db, L = sp.geometry(self.p_sym)
        self.mass_sym = sp.density * ca.pi * (d**2 - db**2) / 4 * L
        self.tau_sym = 16 * self.T_shaft * d / (ca.pi * (d**4 - db**4))
        self.sig_sym = 32 * self.F_bend * L * d / (ca.pi * (d**4 - db**4))
        self.mass_nominal = sp.mass(self.space.p_base)
        if self.needs_eig:
            self._eig_setup()
        if self.needs_hb:
            a, _ = self.hb.wind_up(self.p_sym)
            self.u_sym = float(self.W[self.hb.input_mesh]) / a
            nts = prob.solver["time_samples"]
            self.ts = [np.arange(nts) * sd.Tc / nts for sd in self.hb.data]
            self.E = [self.hb.time_matrix(i, self.ts[i]) for i in range(len(self.hb.data))]
        self._numeric_functions()

    # ---- eigen set-up ------------------------------------------------
    def _eig_setup(self):
        prob, gm = self.prob, self.gm
        M0 = gm.M(self.space.p_base)
        K0 = gm.K_mean(self.space.p_base)
        from ..modal import generalized_eig

        lam0, _ = generalized_eig(K0, M0)
        self.eig_modes = [i for i in range(gm.n) if lam0[i] > 1e-6 * lam0.max() and np.sqrt(lam0[i]) / (2 * np.pi) > 1.0]
        self.lam_ref = lam0[self.eig_modes]
        self.Sq = 1.0 / np.sqrt(np.abs(np.diag(M0)))
        lo, hi = prob.speed_range
        self.bands = []  # (mesh, harmonic, f_lo, f_hi)
        for m in gm.train.meshes:
            for h in prob.harmonics:
                self.bands.append((m, h, h * gm.train.mesh_frequency(m, lo), h * gm.train.mesh_frequency(m, hi)))
        self.n_pairs = len(self.eig_modes) * len(self.bands)

    def margins_from_freqs(self, f):
        """(modes, bands) signed relative margins: max(1 - f/lo, f/hi - 1); negative inside the band."""
        lo = np.array([b[2] for b in self.bands]); hi = np.array([b[3] for b in self.bands])
        f = np.asarray(f)[..., :, None]
        return np.maximum(1 - f / lo, f / hi - 1)

    # ---- numeric evaluators -------------------------------------------
    def _numeric_functions(self):
        z = self.zeta
        self.f_geom = ca.Function("geom", [z], [self.mass_sym, self.tau_sym, self.sig_sym])
        d, db, _ = self.space.geometry(self.p_sym)
        self.f_wall = ca.Function("wall", [z], [d - db])
        if self.needs_hb:
            self.f_u = ca.Function("u_static", [z], [self.u_sym])
            self.f_change = ca.Function("design_change", [z], list(self.hb.design_change(self.p_sym)))
        F = self.gm.functions
        self.f_KM = ca.Function("KM", [z], [F["K_mean"](self.p_sym), F["M"](self.p_sym)])

    def eval_geometry(self, zeta):
        m, t, s = self.f_geom(zeta)
        return float(m), float(t), float(s)

    def eval_frequencies(self, zeta_batch):
        """Natural frequencies (Hz) of the mean system for a batch (B, nz) of designs."""
        zb = np.atleast_2d(zeta_batch)
        K, M = self.f_KM.map(zb.shape[0])(zb.T)
        n = self.gm.n
        K = np.array(K).reshape(n, zb.shape[0], n).transpose(1, 0, 2)
        M = np.array(M).reshape(n, zb.shape[0], n).transpose(1, 0, 2)
        L = np.linalg.cholesky(M)
        Li = np.linalg.inv(L)
        A = Li @ K @ np.swapaxes(Li, 1, 2)
        lam = np.linalg.eigvalsh(0.5 * (A + np.swapaxes(A, 1, 2)))
        return np.sqrt(np.clip(lam, 0, None)) / (2 * np.pi)

    def eval_margin(self, zeta_batch):
        f = self.eval_frequencies(zeta_batch)[:, self.eig_modes]
        return self.margins_from_freqs(f).reshape(f.shape[0], -1).min(axis=1)

    @property
    def mean_load(self) -> bool:
        """True: the wind-up is solved per speed so that the periodic mean input-mesh force is W (LoadBasis.MEAN)."""
        return self.prob.load_definition is LoadBasis.MEAN

    def p_of_zeta(self, zeta) -> np.ndarray:
        return self.space.p_of(self.space.z_of(np.asarray(zeta, float)))

    def static_wind_up(self, zeta) -> float:
        """The mean-stiffness (static-definition) wind-up u(p) = W_in / a(p) of a design (rad)."""
        a, _ = self.hb.wind_up(self.p_of_zeta(zeta))
        return float(self.W[self.hb.input_mesh]) / a

    def solve_hb_numeric(self, zeta):
        """Periodic steady state at each speed: list of (X scaled, u, force-harmonic vectors per mesh).

        One sparse LU per speed (``HarmonicBalance.system``).  Mean load (default): the response
        is affine in the wind-up u, so the solutions at the mean-stiffness wind-up u_s and at
        u = 0 combine to the u whose periodic mean input-mesh force (harmonic 0) is exactly W_in.
        """
        from scipy.sparse.linalg import splu

        p = self.p_of_zeta(zeta)
        u_s = self.static_wind_up(zeta)
        j = self.hb.input_mesh
        out = []
        for i in range(len(self.hb.data)):
            A, b_e, b_u = self.hb.system(i, p)
            lu = splu(A)
            X = lu.solve(b_e + u_s * b_u)
            F = self.hb.forces_numeric(i, X, u_s)
            u = u_s
            if self.mean_load:
                X_e = lu.solve(b_e)
                F_e = self.hb.forces_numeric(i, X_e, 0.0)
                c = (self.W[j] - F_e[j][0]) / (F[j][0] - F_e[j][0])
                X = X_e + c * (X - X_e)
                F = [fe + c * (f - fe) for f, fe in zip(F, F_e)]
                u = c * u_s
            out.append((X, u, F))
        return out

    def wind_ups(self, zeta) -> list[float]:
        """The input wind-up (rad) at each operating speed: per speed for the mean load, else the static one."""
        return [u for _, u, _ in self.solve_hb_numeric(zeta)]

    def response_metrics(self, zeta, hb=None):
        """Per speed and mesh: rms fluctuation, peak, min, dynamic factor (peak / static load), mean."""
        hb = hb if hb is not None else self.solve_hb_numeric(zeta)
        rows = []
        for i, (X, u, Fh) in enumerate(hb):
            wts = self.hb.rms_weights(i)
            r = []
            for j, v in enumerate(Fh):
                Ft = self.E[i] @ v
                tp, Fp = self._refine_extremum(i, v, self.ts[i][Ft.argmax()], +1)
                tm, Fm = self._refine_extremum(i, v, self.ts[i][Ft.argmin()], -1)
                r.append({"rms": float(np.sqrt(wts @ v**2)), "peak": Fp, "min": Fm, "t_peak": tp, "t_min": tm,
                          "mean": float(v[0]), "dynamic_factor": float(Fp / self.W[j]), "contact_loss": contact_loss(Fm)})
            rows.append(r)
        return rows

    def _refine_extremum(self, i, v, t0, sign):
        """The continuous-time peak (sign +1) or minimum (-1) of force harmonics v near the time sample t0."""
        sd = self.hb.data[i]
        return refine_extremum(v, np.array([m for m in sd.SF if m != 0], float) * sd.w0, sd.Tc, t0, sign)

    # ---- the objective value of a design (the same as the NLP's) ------
    def objective_value(self, zeta, metrics=None):
        pt = self.prob.type
        if pt == "frequency_placement":
            return float(self.eval_margin(np.atleast_2d(zeta))[0])
        if pt == "lightest_shaft":
            return self.eval_geometry(zeta)[0]
        mt = metrics if metrics is not None else self.response_metrics(zeta)
        return self._quiet_value(mt)

    def _quiet_value(self, mt):
        key = self.prob.measure
        tot = 0.0
        for r in mt:
            for j, m in enumerate(self.mesh_names):
                w = self.prob.mesh_weights.get(m, 0.0)
                val = r[j]["rms"] if key == "rms" else r[j]["peak"] - r[j]["min"]
                tot += w * val / self.W[j]
        return tot / len(mt)

    def constraint_values(self, zeta, metrics=None):
        """{constraint: (value, limit, violation >= 0 means violated by that much, relative)}."""
        prob = self.prob
        mass, tau, sig = self.eval_geometry(zeta)
        c = {"shear_stress_max": (tau, prob.shear_stress_max), "bending_stress_max": (sig, prob.bending_stress_max)}
        z = self.space.z_of(np.asarray(zeta))
        if prob.min_wall is not None and any(v.name == "bore" for v in self.space.vars):
            p = self.space.p_of(z)
            d, db, _ = self.space.geometry(p)
            c["min_wall_thickness"] = (2 * prob.min_wall - (d - db), 0.0)  # value <= 0
        if prob.frequency_margin_min is not None:
            mg = float(self.eval_margin(np.atleast_2d(zeta))[0])
            c["frequency_margin_min"] = (-mg, -prob.frequency_margin_min)
        if prob.type == "lightest_shaft":
            mt = metrics if metrics is not None else self.response_metrics(zeta)
            if prob.dynamic_factor_max is not None:
                c["dynamic_factor_max"] = (max(r[j]["dynamic_factor"] for r in mt for j in range(len(self.W))), prob.dynamic_factor_max)
            if prob.dynamic_force_max is not None:
                c["dynamic_force_max"] = (max(r[j]["peak"] for r in mt for j in range(len(self.W))), prob.dynamic_force_max)
        return {k: (v, lim, (v - lim) / (abs(lim) if lim else prob.min_wall)) for k, (v, lim) in c.items()}
