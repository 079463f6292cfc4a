"""Frequency margins: the modes watched, the mesh-harmonic bands, and the eigen-NLP.

The margin of mode i to band b (mesh j, harmonic h; lo, hi = h f_mj at the ends of the speed
range) is max(1 - f_i/lo, f_i/hi - 1): negative inside the band (:func:`band_margins`).  In the
NLP the eigenpairs are decision variables, (K - lam M) phi = 0 and phi^T M phi = 1 in
mass-scaled coordinates (no orthogonality constraints), ordered lam_{k+1} >= (1 + 1e-4) lam_k so
that no two collapse onto one eigenpair; which side of each band a mode lies on is fixed per
start (an NLP parameter), making each margin side (f_i/edge - 1) smooth (:meth:`EigenBands.nlp_margins`).
"""
from __future__ import annotations

import casadi as ca
import numpy as np

from ..modal import generalized_eig


def band_margins(f, lo, hi):
    """Signed relative margins of frequencies f (..., modes) to bands [lo, hi] (bands,): (..., modes, bands)."""
    f = np.asarray(f)[..., :, None]
    return np.maximum(1 - f / lo, f / hi - 1)


def sided_margin(f, lo: float, hi: float, side):
    """The margin with the side fixed: side (f / edge - 1), edge lo (side -1, below) or hi (side +1, above);
    equal to :func:`band_margins` on the side the mode lies on (numeric or symbolic)."""
    edge = (1 - side) / 2 * lo + (1 + side) / 2 * hi
    return side * (f / edge - 1)


class EigenBands:
    """The modes whose margins count and the mesh-harmonic bands of a problem's speed range.

    Parameters
    ----------
    gm : GeneratedModel
    p_base : ndarray
        Parameter vector of the nominal design (the reference eigenvalues; the mass scaling).
    speed_range : (float, float)
        Input speeds (rad/s).
    harmonics : list of int
        Mesh harmonics h.

    Attributes
    ----------
    modes : list of int
        Indices of the elastic modes (above 1 Hz) of the mean system.
    lam_ref : ndarray
        Their eigenvalues at p_base ((rad/s)^2): the NLP's eigenvalue variables are lam / lam_ref.
    bands : list of (mesh, h, f_lo, f_hi)
        Frequencies in Hz.
    """

    def __init__(self, gm, p_base, speed_range, harmonics):
        M0, K0 = gm.M(p_base), gm.K_mean(p_base)
        lam0, _ = generalized_eig(K0, M0)
        self.modes = [i for i in range(gm.n) if lam0[i] > 1e-6 * lam0.max() and np.sqrt(lam0[i]) / (2 * np.pi) > 1.0]
        self.lam_ref = lam0[self.modes]
        self.Sq = 1.0 / np.sqrt(np.abs(np.diag(M0)))
        lo, hi = speed_range
        self.bands = [(m, h, h * gm.train.mesh_frequency(m, lo), h * gm.train.mesh_frequency(m, hi))
                      for m in gm.train.meshes for h in harmonics]
        self.lo = np.array([b[2] for b in self.bands])
        self.hi = np.array([b[3] for b in self.bands])
        self.n = gm.n

    def margins(self, f) -> np.ndarray:
        """(..., modes, bands) margins of the watched modes' frequencies f (..., modes) (Hz)."""
        return band_margins(f, self.lo, self.hi)

    def start(self, K, M):
        """Eigen-NLP start from K, M of a design: (lam / lam_ref, mass-scaled shapes, side pattern, f Hz)."""
        lam, Phi = generalized_eig(np.array(K), np.array(M))
        lam, Phi = lam[self.modes], Phi[:, self.modes]
        Phis = Phi / self.Sq[:, None]  # scaled coordinates, phi^T Ms phi = 1
        f = np.sqrt(lam) / (2 * np.pi)
        below = (1 - f[:, None] / self.lo) >= (f[:, None] / self.hi - 1)
        return lam / self.lam_ref, Phis, np.where(below, -1.0, 1.0), f

    def frequencies_eigh(self, K, M) -> np.ndarray:
        """The watched modes' frequencies (Hz) by LAPACK eigh of (K, M) (the independent check)."""
        lam, _ = generalized_eig(np.array(K), np.array(M))
        return np.sqrt(np.clip(lam[self.modes], 0, None)) / (2 * np.pi)

    def nlp_margins(self, b, Kz, Mz) -> list:
        """The eigen-NLP: eigenpair variables ``lam``, ``phi`` and parameters ``side`` added to NLP builder b
        for the symbolic K, M of the design; returns the margins (mode-major, as :meth:`margins`)."""
        nmod = len(self.modes)
        lam = b.sym("lam", nmod)
        phi = b.sym("phi", self.n, nmod)
        b.addx("lam", lam, [1e-4] * nmod, [np.inf] * nmod)
        b.addx("phi", ca.vec(phi), [-np.inf] * (self.n * nmod), [np.inf] * (self.n * nmod))
        side = b.sym("side", nmod, len(self.bands))
        b.addp("side", ca.vec(side))
        S = ca.DM(np.diag(self.Sq))
        Ks, Ms = S @ Kz @ S, S @ Mz @ S
        freqs = []
        for k in range(nmod):
            lk = lam[k] * self.lam_ref[k]
            b.addg(ca.mtimes(Ks - lk * Ms, phi[:, k]) / self.lam_ref[k], 0.0, 0.0, f"eigen_{k + 1}")
            b.addg(ca.mtimes(phi[:, k].T, ca.mtimes(Ms, phi[:, k])), 1.0, 1.0, f"eigen_norm_{k + 1}")
            freqs.append(ca.sqrt(lk) / (2 * ca.pi))
        for k in range(nmod - 1):  # ascending order: no two eigenpair variables can collapse onto one eigenpair
            b.addg((lam[k + 1] * self.lam_ref[k + 1] - (1 + 1e-4) * lam[k] * self.lam_ref[k]) / self.lam_ref[k + 1], 0.0,
                   np.inf, f"eigen_order_{k + 1}")
        return [sided_margin(freqs[k], lo, hi, side[k, j]) for k in range(nmod) for j, (_, _, lo, hi) in enumerate(self.bands)]
