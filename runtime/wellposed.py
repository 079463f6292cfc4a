"""Is the generated model's stiffness supported as its boundaries declare?

A strain-free motion of the train (a zero eigenvalue of K_mean, a 0 Hz mode) is
physical only when the boundaries explain it.  The only one they can declare is
the rigid rotation of the whole train: the validator has already checked that the
train is connected by meshes and shafts, so it has exactly one rigid rotation when
no rotation is prescribed (motor and load both ``rotation = "free"``) and none when
a boundary prescribes a rotation.  A gear without a bearing, for example, adds a
rigid translation that nothing explains; its static load is then undefined (a
least-squares solution is not a result) and its 0 Hz modes are artefacts.

The count of strain-free motions is structural: it is the nullity of the element
deflection matrix B (K = B^T diag(k) B with every k > 0), computed from B with its
rows and columns scaled to unit size (neither changes the nullity).  It does not depend on the stiffness or mass values,
so it is exact for any magnitudes the validator accepts.

:func:`modal_conditioning_problem` checks the numerical side: with the expected
number of rigid-body modes known, the smallest elastic eigenvalue must be clearly
resolved from zero in double precision.
"""
from __future__ import annotations

import numpy as np

from geardyn.core.errors import Problem

NULL_TOL = 1e-9  # singular value of the column-scaled B below this fraction of the largest = strain-free
# smallest elastic eigenvalue / largest: below this the smallest natural frequency is
# below 1e-5 of the largest and its eigenvalue is within ~1e-6 relative of round-off
# (eigh resolves eigenvalues to about 1e-16 of the largest)
CONDITION_LIMIT = 1e-10


def expected_rigid_modes(train) -> int:
    """Strain-free motions the boundaries declare: 1 (free rotation of the train) when no rotation is prescribed."""
    return 0 if train.prescribed_rotations() else 1


def strain_free_motions(B: np.ndarray) -> np.ndarray:
    """Orthonormal basis (columns, in the scaled coordinates) of the motions that strain no element."""
    B = np.asarray(B, float)
    rows = np.abs(B).max(axis=1)  # row scaling does not change the null space
    B = B[rows > 0] / rows[rows > 0, None]
    scale = np.abs(B).max(axis=0) if B.shape[0] else np.ones(B.shape[1])
    scale = np.where(scale > 0, scale, 1.0)
    Bs = B / scale
    if Bs.shape[0] == 0:
        return np.eye(Bs.shape[1])
    _, s, Vt = np.linalg.svd(Bs)
    sv = np.zeros(Bs.shape[1])
    sv[:s.size] = s
    null = sv <= NULL_TOL * max(sv.max(), 1e-300)
    V = Vt.T
    return V[:, null]


def rigid_body_problems(train, B: np.ndarray, coordinates: list[str]) -> list[Problem]:
    """A Problem when the strain-free motions of B are more than the boundaries declare."""
    N = strain_free_motions(B)
    got, want = N.shape[1], expected_rigid_modes(train)
    if got == want:
        return []
    held = train.prescribed_rotations()
    declared = (f"none: the rotation of {', '.join(held)} is prescribed" if held
                else "one: the free rotation of the whole train (no rotation is prescribed)")
    if got > want:
        # coordinates that take part in the unexplained motions (beyond the declared rotation)
        part = np.sqrt((N ** 2).sum(axis=1))
        involved = [c for c, v in zip(coordinates, part, strict=True) if v > 1e-6]
        unsupported = [g for g in train.gears if not any(b.gear == g for b in train.bearings.values())]
        fix = ("support every gear's translation with a bearing"
               + (f" (no bearing on {', '.join(unsupported)})" if unsupported else "")
               + ", or declare the motion free with boundary rotation = \"free\" if it is a rotation")
        return [Problem("bearings" if unsupported else "boundary", f"{got} strain-free motion(s) of {', '.join(involved)}",
                        f"the model has {got} unconstrained rigid-body mode(s) (0 Hz) but its boundaries declare {want} "
                        f"({declared}); its static load and 0 Hz modes would be meaningless", fix)]
    return [Problem("boundary", f"{got} strain-free motion(s)",
                    f"the boundaries declare {want} rigid-body mode(s) ({declared}) but the stiffness has {got}",
                    "report this: a connected train with free rotations always has its rigid rotation")]


def modal_conditioning_problem(eigenvalues: np.ndarray, n_rigid: int) -> Problem | None:
    """A Problem when the elastic eigenvalues cannot be told from zero (extreme stiffness/mass ratios)."""
    lam = np.sort(np.asarray(eigenvalues, float))
    if not np.all(np.isfinite(lam)):
        return Problem("M, K_mean", "non-finite eigenvalue", "the eigenvalue problem has no finite solution",
                       "check the masses, inertias and stiffnesses for extreme values")
    top = float(np.abs(lam).max()) if lam.size else 0.0
    if lam.size <= n_rigid or top == 0.0:
        return None
    low = float(lam[n_rigid])
    if low <= CONDITION_LIMIT * top:
        f = np.sqrt(np.maximum(lam[[n_rigid, -1]], 0.0)) / (2 * np.pi)
        return Problem("masses and stiffnesses", f"elastic frequencies {f[0]:.3g} Hz .. {f[1]:.3g} Hz",
                       f"the ratios of stiffness to mass span more than {-np.log10(CONDITION_LIMIT):.0f} decades "
                       "(natural frequencies more than 5 decades apart): the lowest modes cannot be computed "
                       "accurately in double precision and would look like false rigid-body modes",
                       "check the extreme masses, inertias and stiffnesses and their units")
    return None
