"""NLP assembly (CasADi MX graph, Ipopt), the KKT check and the derivative checks."""
from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from .model import DesignModel


class _Recorder(ca.Callback):
    """Ipopt iteration callback: records the design variables and the objective per iteration."""

    def __init__(self, nx, ng, np_, nz):
        ca.Callback.__init__(self)
        self.nx, self.ng, self.np_, self.nz = nx, ng, np_, nz
        self.path, self.f = [], []
        self.construct("recorder", {})

    def get_n_in(self):
        return ca.nlpsol_n_out()

    def get_n_out(self):
        return 1

    def get_name_in(self, i):
        return ca.nlpsol_out(i)

    def get_name_out(self, i):
        return "ret"

    def get_sparsity_in(self, i):
        n = ca.nlpsol_out(i)
        if n == "f":
            return ca.Sparsity.scalar()
        if n in ("x", "lam_x"):
            return ca.Sparsity.dense(self.nx)
        if n in ("g", "lam_g"):
            return ca.Sparsity.dense(self.ng)
        return ca.Sparsity.dense(self.np_)

    def eval(self, arg):
        self.path.append(np.array(arg[0]).ravel()[: self.nz].copy())
        self.f.append(float(arg[1]))
        return [0]


@dataclass
class NLP:
    x: ca.SX
    p: ca.SX
    f: ca.SX
    g: ca.SX
    lbx: np.ndarray
    ubx: np.ndarray
    lbg: np.ndarray
    ubg: np.ndarray
    labels: list  # per g row
    layout: dict  # name -> slice of x
    p_layout: dict
    solver: object = None
    recorder: object = None
    problem_dict: dict = None
    options: dict = None
    _warm: object = None

    def warm_solver(self):
        """A second Ipopt instance on the same NLP that starts from given primal and dual values (built on first use)."""
        if self._warm is None:
            opts = dict(self.options)
            opts.update({"ipopt.warm_start_init_point": "yes", "ipopt.warm_start_bound_push": 1e-9,
                         "ipopt.warm_start_slack_bound_push": 1e-9, "ipopt.warm_start_mult_bound_push": 1e-9,
                         "ipopt.mu_init": 1e-7})
            self._warm = ca.nlpsol("design_warm", "ipopt", self.problem_dict, opts)
        return self._warm


def build_nlp(dm: DesignModel, ipopt_options: dict | None = None) -> NLP:
    prob = dm.prob
    xs, lbx, ubx, layout = [], [], [], {}
    ps, p_layout = [], {}
    g, lbg, ubg, labels = [], [], [], []

    def addx(name, sym, lo, hi):
        k0 = sum(int(s.numel()) for s in xs)
        xs.append(sym); lbx.extend(lo); ubx.extend(hi)
        layout[name] = slice(k0, k0 + int(sym.numel()))

    def addp(name, sym):
        k0 = sum(int(s.numel()) for s in ps)
        ps.append(sym); p_layout[name] = slice(k0, k0 + int(sym.numel()))

    def addg(expr, lo, hi, label):
        g.append(expr); lbg.extend(np.broadcast_to(lo, (int(expr.numel()),))); ubg.extend(np.broadcast_to(hi, (int(expr.numel()),)))
        labels.extend([label] * int(expr.numel()))

    # MX graph: the large linear parts of the harmonic balance stay single sparse-matrix nodes (their
    # Jacobian is the matrix itself); the small nonlinear pieces are SX functions of the design variables
    SYM = ca.MX
    nz = dm.space.nz
    zeta = SYM.sym("zeta", nz)
    addx("zeta", zeta, [0.0] * nz, [1.0] * nz)
    mass, tau, sig = dm.f_geom(zeta)
    # stresses (scaled by the allowables)
    addg(tau / prob.shear_stress_max, -np.inf, 1.0, "shear_stress_max")
    addg(sig / prob.bending_stress_max, -np.inf, 1.0, "bending_stress_max")
    if prob.min_wall is not None and any(v.name == "bore" for v in dm.space.vars):
        addg((dm.f_wall(zeta) - 2 * prob.min_wall) / prob.min_wall, 0.0, np.inf, "min_wall_thickness")
    f = 0
    # eigenpairs
    if dm.needs_eig:
        n = dm.gm.n
        nmod = len(dm.eig_modes)
        lam = SYM.sym("lam", nmod)
        phi = SYM.sym("phi", n, nmod)
        addx("lam", lam, [1e-4] * nmod, [np.inf] * nmod)
        addx("phi", ca.vec(phi), [-np.inf] * (n * nmod), [np.inf] * (n * nmod))
        side = SYM.sym("side", nmod, len(dm.bands))
        addp("side", ca.vec(side))
        Kz, Mz = dm.f_KM(zeta)
        S = ca.DM(np.diag(dm.Sq))
        Ks, Ms = S @ Kz @ S, S @ Mz @ S
        freqs = []
        for k in range(nmod):
            lk = lam[k] * dm.lam_ref[k]
            addg(ca.mtimes(Ks - lk * Ms, phi[:, k]) / dm.lam_ref[k], 0.0, 0.0, f"eigen_{k + 1}")
            addg(ca.mtimes(phi[:, k].T, ca.mtimes(Ms, phi[:, k])), 1.0, 1.0, f"eigen_norm_{k + 1}")
            freqs.append(ca.sqrt(lk) / (2 * ca.pi))
        for k in range(nmod - 1):  # ascending order: no two eigenpair variables can collapse onto one eigenpair
            addg((lam[k + 1] * dm.lam_ref[k + 1] - (1 + 1e-4) * lam[k] * dm.lam_ref[k]) / dm.lam_ref[k + 1], 0.0, np.inf,
                 f"eigen_order_{k + 1}")
        margins = []
        for k in range(nmod):
            for b, (_, _, flo, fhi) in enumerate(dm.bands):
                s = side[k, b]
                edge = (1 - s) / 2 * flo + (1 + s) / 2 * fhi
                margins.append(s * (freqs[k] / edge - 1))
        margins = ca.vertcat(*margins)
        if prob.type == "frequency_placement":
            tvar = SYM.sym("t_margin")
            addx("t_margin", tvar, [-1.0], [10.0])
            addg(margins - tvar, 0.0, np.inf, "frequency_margin")
            f = -tvar
        else:
            addg(margins, prob.frequency_margin_min, np.inf, "frequency_margin_min")
    # periodic steady state
    if dm.needs_hb:
        hb = dm.hb
        Fh_all = []
        for i, sd in enumerate(hb.data):
            X = SYM.sym(f"X{i}", hb.nx[i])
            addx(f"X{i}", X, [-np.inf] * hb.nx[i], [np.inf] * hb.nx[i])
            ui = dm.f_u(zeta)
            if dm.mean_load:  # the wind-up at this speed, as a multiple of the mean-stiffness one
                v = SYM.sym(f"windup_{i}")
                addx(f"windup_{i}", v, [0.2], [5.0])
                ui = ui * v
            addg(hb.residual_from_change(i, X, dm.f_change(zeta), ui), 0.0, 0.0, f"periodic_steady_state_{sd.w:g}")
            # lifted force harmonics (scaled by the mesh load): keeps the Lagrangian Hessian sparse
            Fl = []
            for j, Fe in enumerate(hb.force_harmonics(i, X, ui)):
                Fs = SYM.sym(f"F{i}_{j}", int(Fe.numel()))
                addx(f"F{i}_{j}", Fs, [-np.inf] * int(Fe.numel()), [np.inf] * int(Fe.numel()))
                addg(Fs - Fe / dm.W[j], 0.0, 0.0, f"force_harmonics_{sd.w:g}")
                if dm.mean_load and j == hb.input_mesh:
                    assert sd.SF[0] == 0  # the first lifted entry is the mean (harmonic 0)
                    addg(Fs[0] - 1.0, 0.0, 0.0, f"mean_load_{sd.w:g}")
                Fl.append(Fs * dm.W[j])
            Fh_all.append(Fl)
        nm = len(dm.mesh_names)
        slots = prob.solver["peak_slots"]
        need_peaks = prob.type == "lightest_shaft" or prob.measure == "peak_to_peak"
        if need_peaks:
            tp = SYM.sym("t_peak", len(hb.data) * nm * slots)
            tm = SYM.sym("t_min", len(hb.data) * nm * slots)
            addp("t_peak", tp); addp("t_min", tm)

        def F_at(i, j, tsym):
            return ca.dot(hb.time_row(i)(tsym), Fh_all[i][j])

        if prob.type == "quiet_shaft":
            tot = 0
            for i in range(len(hb.data)):
                wts = ca.DM(hb.rms_weights(i))
                for j, m in enumerate(dm.mesh_names):
                    w = prob.mesh_weights.get(m, 0.0)
                    if w == 0:
                        continue
                    if prob.measure == "rms":
                        tot += w * ca.sqrt(ca.dot(wts, Fh_all[i][j] ** 2)) / dm.W[j]
                    else:
                        fmax = SYM.sym(f"Fmax_{i}_{j}"); fmin = SYM.sym(f"Fmin_{i}_{j}")
                        addx(f"Fmax_{i}_{j}", fmax, [-np.inf], [np.inf]); addx(f"Fmin_{i}_{j}", fmin, [-np.inf], [np.inf])
                        for k in range(slots):
                            kk = (i * nm + j) * slots + k
                            addg((fmax - F_at(i, j, tp[kk])) / dm.W[j], 0.0, np.inf, f"peak_epigraph_{m}")
                            addg((F_at(i, j, tm[kk]) - fmin) / dm.W[j], 0.0, np.inf, f"min_epigraph_{m}")
                        tot += w * (fmax - fmin) / dm.W[j]
            f = tot / len(hb.data)
        else:  # lightest shaft
            f = mass / dm.mass_nominal
            # the limits times a per-(speed, mesh) scale <= 1: tightened after a failed time-integration check
            lim_s = SYM.sym("limit_scale", len(hb.data) * nm)
            addp("limit_scale", lim_s)
            for i in range(len(hb.data)):
                for j, m in enumerate(dm.mesh_names):
                    for k in range(slots):
                        kk = (i * nm + j) * slots + k
                        Fk = F_at(i, j, tp[kk])
                        if prob.dynamic_factor_max is not None:
                            addg(Fk / dm.W[j] - prob.dynamic_factor_max * lim_s[i * nm + j], -np.inf, 0.0, "dynamic_factor_max")
                        if prob.dynamic_force_max is not None:
                            addg(Fk / prob.dynamic_force_max - lim_s[i * nm + j], -np.inf, 0.0, "dynamic_force_max")
    if prob.type == "lightest_shaft" and not dm.needs_hb:
        f = mass / dm.mass_nominal
    x = ca.vertcat(*xs)
    p = ca.vertcat(*ps) if ps else SYM(0, 1)
    nlp = NLP(x, p, f, ca.vertcat(*g), np.array(lbx, float), np.array(ubx, float), np.array(lbg, float), np.array(ubg, float),
              labels, layout, p_layout)
    opts = {"print_time": False, "ipopt.sb": "yes", "ipopt.print_level": 0,
            "ipopt.max_iter": prob.solver["max_iter"], "ipopt.tol": prob.solver["tol"],
            "ipopt.mu_strategy": "adaptive"}
    rec = _Recorder(int(x.numel()), int(nlp.g.numel()), int(p.numel()), nz)
    opts["iteration_callback"] = rec
    opts.update(ipopt_options or {})
    nlp.recorder = rec
    nlp.problem_dict = {"x": x, "p": p, "f": f, "g": nlp.g}
    nlp.options = opts
    nlp.solver = ca.nlpsol("design", "ipopt", nlp.problem_dict, opts)
    return nlp


def kkt_check(nlp: NLP, x, lam_x, lam_g, pv) -> dict:
    """First-order optimality at the solution: stationarity grad f + J^T lam_g + lam_x = 0, feasibility, complementarity."""
    xs, ps = nlp.x, nlp.p
    gradf = ca.Function("gf", [xs, ps], [ca.gradient(nlp.f, xs)])(x, pv)
    J = ca.Function("J", [xs, ps], [ca.jacobian(nlp.g, xs)])(x, pv)
    gv = np.array(ca.Function("g", [xs, ps], [nlp.g])(x, pv)).ravel()
    gradf = np.array(gradf).ravel()
    stat = gradf + np.array(ca.mtimes(J.T, ca.DM(lam_g))).ravel() + lam_x
    scale = max(1.0, np.abs(gradf).max())
    prim = max(np.max(np.clip(nlp.lbg - gv, 0, None), initial=0), np.max(np.clip(gv - nlp.ubg, 0, None), initial=0),
               np.max(np.clip(nlp.lbx - x, 0, None), initial=0), np.max(np.clip(x - nlp.ubx, 0, None), initial=0))
    # complementarity: multiplier times distance to the bound it pushes against
    dist_g = np.where(lam_g > 0, np.abs(gv - nlp.ubg), np.where(lam_g < 0, np.abs(gv - nlp.lbg), 0.0))
    dist_x = np.where(lam_x > 0, np.abs(x - nlp.ubx), np.where(lam_x < 0, np.abs(x - nlp.lbx), 0.0))
    comp = max(np.max(np.nan_to_num(np.abs(lam_g) * dist_g), initial=0), np.max(np.nan_to_num(np.abs(lam_x) * dist_x), initial=0))
    active = sorted({nlp.labels[k] for k in np.where((np.abs(lam_g) > 1e-6) & ~np.isclose(nlp.lbg, nlp.ubg))[0]})
    return {"stationarity": float(np.abs(stat).max() / scale), "primal_infeasibility": float(prim),
            "complementarity": float(comp), "active_constraints": active,
            "active_bounds": [int(k) for k in np.where(np.abs(lam_x[nlp.layout["zeta"]]) > 1e-6)[0]]}


def derivative_check(nlp: NLP, x, pv, n_dirs: int = 4, steps=(1e-3, 1e-4, 1e-5, 1e-6), seed: int = 0) -> dict:
    """Exact (CasADi AD) derivatives against central finite differences along random directions.

    Checks grad f, the constraint Jacobian and the Hessian of the Lagrangian (with random multipliers).
    Returns the largest relative errors, each the smallest over the FD steps (large steps suffer
    truncation, small ones round-off; the HB residuals have large terms that cancel).
    """
    out = None
    for h in steps:
        e = _derivative_check(nlp, x, pv, n_dirs, h, seed)
        out = e if out is None else {k: min(out[k], e[k]) for k in e}
    return out


def _derivative_check(nlp: NLP, x, pv, n_dirs, h, seed):
    xs, ps = nlp.x, nlp.p
    lg = type(nlp.x).sym("lg", int(nlp.g.numel()))
    L = nlp.f + ca.dot(lg, nlp.g)
    fun = ca.Function("chk", [xs, ps, lg], [nlp.f, nlp.g, ca.gradient(nlp.f, xs), ca.jacobian(nlp.g, xs), ca.gradient(L, xs),
                                            ca.hessian(L, xs)[0]])
    rng = np.random.default_rng(seed)
    lam = rng.standard_normal(int(nlp.g.numel()))
    f0, g0, gf, J, gL, H = fun(x, pv, lam)
    J, H = J.sparse(), H.sparse()
    err = {"gradient": 0.0, "jacobian": 0.0, "hessian": 0.0}
    for _ in range(n_dirs):
        v = rng.standard_normal(len(x))
        v /= np.linalg.norm(v)
        fp, gp, _, _, gLp, _ = fun(x + h * v, pv, lam)
        fm, gm_, _, _, gLm, _ = fun(x - h * v, pv, lam)
        fd_f = (float(fp) - float(fm)) / (2 * h)
        fd_g = (np.array(gp) - np.array(gm_)).ravel() / (2 * h)
        fd_H = (np.array(gLp) - np.array(gLm)).ravel() / (2 * h)
        ad_f = float(np.array(gf).ravel() @ v)
        ad_g = J @ v
        ad_H = H @ v
        rel = lambda a, b: float(np.abs(a - b).max() / max(np.abs(b).max(), 1e-8))
        err["gradient"] = max(err["gradient"], abs(ad_f - fd_f) / max(abs(ad_f), 1e-8))
        err["jacobian"] = max(err["jacobian"], rel(fd_g, ad_g))
        err["hessian"] = max(err["hessian"], rel(fd_H, ad_H))
    return err
