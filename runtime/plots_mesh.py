"""Figures of the mesh-stiffness computation.  Every function takes ``ax=None``, returns the axes, never calls show()."""
from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from geardyn.core.mesh_stiffness import MeshStiffnessResult


def plot_mesh_stiffness(result: MeshStiffnessResult, ax=None):
    """Plot the mesh stiffness over one mesh cycle and the single-pair stiffness along the path; returns the Axes.

    Two quantities, two x axes tied by the kinematics of one pair (s = fraction * p_b,
    ``MeshGeometry.pair_positions``): the mesh stiffness k against the mesh-cycle
    fraction in [0, 1) (bottom axis; one cycle, no wrap-around segment back to the
    start), the single-pair stiffness against its contact position s from A in mm
    (top axis), over the whole path of contact [0, eps_alpha p_b].  Stiffness in N/µm
    (1 N/µm = 1e6 N/m).
    """
    import matplotlib.pyplot as plt  # lazy: keeps the module import light and backend-agnostic

    if ax is None:
        _, ax = plt.subplots(figsize=(9, 4.2))
    pb_mm = result.geometry.base_pitch * 1e3
    u = 1e-6  # N/m -> N/um, the unit gear stiffness is usually quoted in
    ax.plot(result.cycle_fraction, u * result.mesh_stiffness, label="mesh stiffness k (bottom axis, one cycle)")
    ax.plot(result.path_position * 1e3 / pb_mm, u * result.pair_stiffness, "--",
            label="single-pair stiffness k_pair (top axis)")
    ax.axvline(1.0, color="0.6", lw=0.6, ls=":")
    ax.axhline(u * result.mean, color="k", lw=0.8, ls=":", label=f"PE mean {u * result.mean:.4g} N/µm")
    ax.axhline(u * result.iso.c_gamma_alpha_N_per_m, color="r", lw=0.8, ls="-.",
               label=f"ISO 6336 c_gamma_alpha {u * result.iso.c_gamma_alpha_N_per_m:.4g} N/µm")
    ax.set_xlim(0.0, result.path_position[-1] * 1e3 / pb_mm)
    ax.set_xlabel("mesh cycle fraction (-)")
    top = ax.secondary_xaxis("top", functions=(lambda f: f * pb_mm, lambda s: s / pb_mm))
    top.set_xlabel("contact position of one tooth pair along the path from A, s (mm)", fontsize=9)
    ax.set_ylabel("stiffness along line of action [N/µm]")
    ax.set_ylim(bottom=0.0)
    ax.legend(fontsize="small", loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0.0)
    return ax


def plot_compliance_terms(result: MeshStiffnessResult, ax=None):
    """Stacked per-term single-pair compliances along the path of contact; returns the Axes.

    Compliance in µm/kN (1 µm/kN = 1e-9 m/N); terms ending in 1 belong to the pinion,
    in 2 to the gear.
    """
    import matplotlib.pyplot as plt

    if ax is None:
        _, ax = plt.subplots(figsize=(7, 4))
    s_mm = result.path_position * 1e3
    u = 1e9  # m/N -> um/kN
    keys = [k for k in result.pair_compliance if k != "total"]
    side = {"1": " (pinion)", "2": " (gear)"}
    labels = [k[:-1] + side[k[-1]] if k[-1:] in side else k for k in keys]
    ax.stackplot(s_mm, *[u * np.asarray(result.pair_compliance[k]) for k in keys], labels=labels)
    ax.plot(s_mm, u * np.asarray(result.pair_compliance["total"]), "k", lw=1.0, label="total")
    ax.set_xlabel("contact position along line of action from A [mm]")
    ax.set_ylabel("compliance [µm/kN]")
    ax.legend(fontsize="x-small", loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0.0)
    return ax


def plot_tooth_profile(gear, ax=None, n: int = 200):
    """Draw one tooth of ``gear`` (GearGeometry) as generated: involute, trochoid fillet, root
    and tip arcs, both flanks, in tooth-beam coordinates [mm]; returns the Axes."""
    import matplotlib.pyplot as plt  # lazy: keeps the module import light

    from geardyn.core.fillet import trochoid_fillet

    if ax is None:
        _, ax = plt.subplots(figsize=(5, 5))
    f = trochoid_fillet(gear)
    xf, yf, _, _ = f.beam_points(np.linspace(f.phi_root, f.phi_end, n))
    rb = gear.base_radius
    t0 = math.sqrt(max((f.end_radius / rb) ** 2 - 1.0, 0.0))
    t = np.linspace(t0, gear.tip_roll, n)
    wi = rb * (1 + 1j * t) * np.exp(1j * (gear.base_half_angle - t))
    psi_a = float(gear.half_angle_at(gear.tip_radius))
    wa = gear.tip_radius * np.exp(1j * np.linspace(psi_a, -psi_a, 50))
    wr = gear.root_radius * np.exp(1j * np.linspace(gear.root_half_angle, math.pi / gear.z, 20))
    for sign, lab in ((1, True), (-1, False)):
        ax.plot(wi.real * 1e3, sign * wi.imag * 1e3, "C0", label="involute" if lab else None)
        ax.plot(xf * 1e3, sign * yf * 1e3, "C1", lw=2, label="trochoid fillet (rack-generated)" if lab else None)
        ax.plot(wr.real * 1e3, sign * wr.imag * 1e3, "C2", label="root circle" if lab else None)
    ax.plot(wa.real * 1e3, wa.imag * 1e3, "C0")
    ax.plot([f.end_radius * math.cos(float(f.polar(f.phi_end)[1])) * 1e3],
            [f.end_radius * math.sin(float(f.polar(f.phi_end)[1])) * 1e3], "ko", ms=4,
            label=f"junction r = {f.end_radius * 1e3:.3f} mm")
    ax.set_aspect("equal")
    ax.set_xlabel("along the tooth centre line x [mm]")
    ax.set_ylabel("half thickness y [mm]")
    ax.legend(fontsize="small", loc="center")  # the tooth's inside is empty
    return ax
