"""Source claims that need more than an entry-by-entry comparison (issue 10 §5).

* the coordinate ordering the printed stiffness matrix's diagonal implies, the comparison in
  that ordering, and the precise location of every misplaced coupling;
* every claimed resonance speed against every Table 2 mode and mesh harmonic;
* the bracket that the Courant-Fischer theorem puts on every natural frequency when the
  stiffnesses range over the source's stated intervals;
* "the first mode primarily involves translational motion of the second-stage pinion",
  decided by an energy bound;
* "finite element approach" against what the source actually describes.

Every computed float that goes into crosscheck.json is rounded to ``SIG`` significant digits,
so the artefact is the same on every machine.
"""
from __future__ import annotations

import itertools
import math

import numpy as np
import sympy as sp
from scipy.linalg import eigh

from . import source_transcription as S
from .system import mean_stiffness_matrix

SIG = 6  # significant digits of every computed float written to crosscheck.json


def sig(x: float, n: int = SIG) -> float:
    """``x`` rounded to ``n`` significant digits (a float that prints the same everywhere)."""
    x = float(x)
    if x == 0.0 or not math.isfinite(x):
        return x
    return float(f"{x:.{n - 1}e}")


# ----------------------------------------------------------------------------
# the ordering the printed matrix's diagonal implies
# ----------------------------------------------------------------------------
def _inversions(perm) -> int:
    return sum(1 for i in range(len(perm)) for j in range(i + 1, len(perm)) if perm[i] > perm[j])


def _coefficient_positions(K: sp.Matrix, sym) -> dict:
    """Upper-triangle off-diagonal positions (i, j) where ``sym`` appears, with its coefficient."""
    out = {}
    for i in range(K.rows):
        for j in range(i + 1, K.cols):
            c = sp.expand(K[i, j]).coeff(sym)
            if c != 0:
                out[(i, j)] = c
    return out


def implied_ordering(K_printed: sp.Matrix, K_ours: sp.Matrix, names: list[str], unit_ok) -> dict:
    """Search all orderings of the coordinates for the one the printed diagonal implies.

    Parameters
    ----------
    K_printed : sympy.Matrix
        The printed matrix, as printed.
    K_ours : sympy.Matrix
        The derived K_mean in source symbols, in the stated ordering ``names``.
    names : list of str
        The stated coordinate ordering.
    unit_ok : callable
        ``unit_ok(expr, row_name, col_name) -> bool``: the expression has the unit its position needs.

    Returns
    -------
    dict
        The best ordering with its scores, the orderings that tie with it on the diagonal, the entry-by-entry
        comparison in that ordering, and every misplaced element coupling.

    Notes
    -----
    An ordering assigns coordinate ``perm[i]`` to printed position ``i``. It is scored, in this order of
    priority, by the number of diagonal entries equal to the derived diagonal entry of that coordinate,
    the number of diagonal entries with the right unit for it, the number of all 36 entries that agree,
    and the closeness to the stated ordering (fewest inversions).
    """
    n = len(names)
    Ko = K_ours.applyfunc(sp.expand)
    Kp = K_printed.applyfunc(sp.expand)
    eq = {}
    for i, j in itertools.product(range(n), repeat=2):
        for a, b in itertools.product(range(n), repeat=2):
            eq[i, j, a, b] = sp.expand(Kp[i, j] - Ko[a, b]) == 0
    unit_diag = {(i, a): Kp[i, i] != 0 and unit_ok(Kp[i, i], names[a], names[a]) for i in range(n) for a in range(n)}
    scored = []
    for perm in itertools.permutations(range(n)):
        d_sym = sum(eq[i, i, perm[i], perm[i]] for i in range(n))
        d_unit = sum(unit_diag[i, perm[i]] for i in range(n))
        full = sum(eq[i, j, perm[i], perm[j]] for i in range(n) for j in range(n))
        scored.append(((d_sym, d_unit, full, -_inversions(perm)), perm))
    scored.sort(key=lambda t: t[0], reverse=True)
    (d_sym, d_unit, full, neg_inv), best = scored[0]
    ties = [[names[k] for k in p] for s, p in scored if s[:2] == (d_sym, d_unit)]
    order = [names[k] for k in best]
    Kr = sp.Matrix(n, n, lambda i, j: Ko[best[i], best[j]])  # ours, reordered to the implied ordering
    entries = []
    for i in range(n):
        for j in range(n):
            if Kp[i, j] == 0 and Kr[i, j] == 0:
                continue
            entries.append({"printed_row": i + 1, "printed_col": j + 1, "row": order[i], "col": order[j],
                            "source": str(Kp[i, j]), "ours": str(Kr[i, j]), "agrees": bool(eq[i, j, best[i], best[j]])})
    misplaced = []
    for sym in (S.K_s, S.K_theta, S.K_p1g1, S.K_p2g2):
        P, O = _coefficient_positions(Kp, sym), _coefficient_positions(Kr, sym)
        printed_only = [{"printed_row": i + 1, "printed_col": j + 1, "row": order[i], "col": order[j],
                         "coefficient": str(c)} for (i, j), c in P.items() if (i, j) not in O or sp.expand(O[i, j] - c) != 0]
        required = [{"printed_row": i + 1, "printed_col": j + 1, "row": order[i], "col": order[j],
                     "coefficient": str(c)} for (i, j), c in O.items() if (i, j) not in P or sp.expand(P[i, j] - c) != 0]
        if printed_only or required:
            misplaced.append({"symbol": str(sym), "printed_at": printed_only, "derivation_has_it_at": required})
    # K_s: move the printed coupling to where the shaft's lateral spring puts it, then compare the block it lives in
    repair = None
    ks = next((m for m in misplaced if m["symbol"] == str(S.K_s)), None)
    if ks and len(ks["printed_at"]) == 1 and len(ks["derivation_has_it_at"]) == 1:
        a, b = ks["printed_at"][0], ks["derivation_has_it_at"][0]
        K2 = Kp.copy()
        ia, ja, ib, jb = a["printed_row"] - 1, a["printed_col"] - 1, b["printed_row"] - 1, b["printed_col"] - 1
        c = K2[ia, ja].coeff(S.K_s) * S.K_s
        K2[ia, ja] -= c
        K2[ja, ia] -= c
        K2[ib, jb] += c
        K2[jb, ib] += c
        trans = [i for i in range(n) if order[i].startswith("y_")]
        agree = all(sp.expand(K2[i, j] - Kr[i, j]) == 0 for i in trans for j in trans)
        repair = {"moved_from": [a["row"], a["col"]], "moved_to": [b["row"], b["col"]],
                  "translational_block_agrees_after_move": bool(agree), "translational_coordinates": [order[i] for i in trans]}
    return {
        "ordering": order,
        "stated_ordering": list(names),
        "diagonal_symbolic_matches": int(d_sym),
        "diagonal_unit_matches": int(d_unit),
        "entries_agreeing": int(full),
        "entries_agreeing_in_stated_ordering": int(sum(eq[i, j, i, j] for i in range(n) for j in range(n))),
        "diagonal_symbolic_matches_in_stated_ordering": int(sum(eq[i, i, i, i] for i in range(n))),
        "inversions_from_stated": int(-neg_inv),
        "orderings_tied_on_the_diagonal": ties,
        "entries": entries,
        "misplaced_couplings": misplaced,
        "K_s_repair": repair,
    }


# ----------------------------------------------------------------------------
# claimed resonance speeds against Table 2
# ----------------------------------------------------------------------------
def resonance_table(train, speeds, table_hz, harmonics=(1, 2, 3), band: float = 0.03) -> dict:
    """Every claimed speed x every mesh harmonic x every Table 2 mode, with the relative mismatch.

    The meshes are the model's (f_m2 at the intermediate shaft's speed) plus the source's own f_m2
    rule, ``z_P2 * w / 2 pi`` at the input speed, which is how it computes 554 Hz at 120 rad/s.
    A match is an excitation within ``band`` of a mode: the half-power half-width of a mode with
    damping ratio ``band``.
    """
    p2 = train.meshes["S2"].pinion
    excitations = {m: float(train.mesh_order(m)) for m in train.meshes}
    excitations["S2 (source's rule, z_P2 at input speed)"] = float(train.gears[p2].teeth)
    rows, summary = [], []
    for w in speeds:
        matches, nearest = [], None
        for label, order in excitations.items():
            for h in harmonics:
                f = h * order * w / (2 * math.pi)
                for k, fn in enumerate(table_hz):
                    mis = f / fn - 1.0
                    row = {"speed_rad_s": w, "excitation": f"{h} x f_{label}", "excitation_Hz": sig(f, 5),
                           "mode": k + 1, "table2_Hz": fn, "mismatch": sig(mis, 4), "match": abs(mis) <= band}
                    rows.append(row)
                    if row["match"]:
                        matches.append(row)
                    if nearest is None or abs(mis) < abs(nearest["mismatch"]):
                        nearest = row
        summary.append({"speed_rad_s": w, "matches": matches, "nearest": nearest})
    return {"harmonics": list(harmonics), "band": band,
            "band_meaning": (f"a match is an excitation within +/-{100 * band:g} % of a Table 2 mode: the half-power "
                             f"half-width of a mode with {100 * band:g} % damping (the source: 1-5 %)"),
            "rows": rows, "summary": summary}


# ----------------------------------------------------------------------------
# Courant-Fischer bracket over the source's stated stiffness ranges
# ----------------------------------------------------------------------------
def frequency_bracket(eom, sys_, numeric: dict, ranges: dict) -> dict:
    """Bracket of every ordered natural frequency when each stiffness ranges over an interval.

    K = sum_e k_e b_e b_e^T with every b_e b_e^T positive semi-definite and M fixed, so every ordered
    eigenvalue is non-decreasing in every k_e (Courant-Fischer): over a box of stiffnesses, the i-th
    frequency lies between its values at the lower and the upper corner.

    Parameters
    ----------
    eom : LinearEOM
        The derivation (symbolic M, K).
    sys_ : SymbolicTrain
        Its parameter symbols.
    numeric : dict
        Nominal values, {parameter name: value}.
    ranges : dict
        {parameter name: (lower, upper)} for the varied stiffness parameters.
    """
    Kmean = mean_stiffness_matrix(sys_, eom)

    def freqs(over):
        vals = {sys_.p[k]: v for k, v in numeric.items()} | {sys_.p[k]: v for k, v in over.items()}
        K = np.array(Kmean.subs(vals).evalf(), dtype=float)
        M = np.array(eom.M.subs(vals).evalf(), dtype=float)
        lam, _ = eigh(K, M)
        return np.sqrt(np.clip(lam, 0, None)) / (2 * np.pi)

    lo = freqs({k: v[0] for k, v in ranges.items()})
    hi = freqs({k: v[1] for k, v in ranges.items()})
    return {"lower_Hz": [sig(f, 5) for f in lo], "upper_Hz": [sig(f, 5) for f in hi]}


# ----------------------------------------------------------------------------
# "the first mode primarily involves translational motion of the second-stage pinion"
# ----------------------------------------------------------------------------
def translation_share_bound(lam: float, k_link: float, m_a: float, m_b: float) -> float:
    """Largest kinetic-energy share of coordinate a in any mode with eigenvalue <= lam.

    a (mass m_a) is tied to b (mass m_b) by a spring k_link; every other element is arbitrary but
    positive semi-definite. For a mass-normalised mode, k_link (phi_a - phi_b)^2 <= phi^T K phi = lam,
    m_a phi_a^2 = s and m_b phi_b^2 <= 1 - s, so sqrt(s / m_a) <= sqrt(lam / k_link) + sqrt((1 - s) / m_b).
    The left side rises and the right side falls with s: the bound is the root, found by bisection.
    The bound grows with lam, so it holds for every mode at or below that frequency.
    """
    a = math.sqrt(lam / k_link)
    def g(s):
        return math.sqrt(s / m_a) - a - math.sqrt((1.0 - s) / m_b)

    if g(1.0) <= 0:
        return 1.0
    lo, hi = 0.0, 1.0
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        if g(mid) > 0:
            hi = mid
        else:
            lo = mid
    return hi


def mode1_translation_claim(K: np.ndarray, M: np.ndarray, names: list[str], masses: dict, k_s: float,
                            claims: dict) -> dict:
    """Decide "mode 1 is primarily translation of P2" by energy.

    Parameters
    ----------
    K, M : ndarray
        The derived K_mean and M (stated ordering ``names``) at the model's values.
    names : list of str
        Coordinate names.
    masses : dict
        m_P2 and m_G1 (kg).
    k_s : float
        The shaft's lateral stiffness between y_G1 and y_P2 (N/m), the source's K_s.
    claims : dict
        {label: frequency in Hz} of the modes the source says are P2 translation (Table 2 mode 1, Table 3 0.25x).
    """
    lam, phi = eigh(K, M)
    ip = names.index("y_P2")
    ke = (phi**2) * np.diag(M)[:, None]
    ke = ke / ke.sum(axis=0)
    rq = K[ip, ip] / M[ip, ip]  # Rayleigh quotient of a pure y_P2 translation
    out = {
        "ours_mode1_kinetic_energy_share_y_P2": sig(ke[ip, 0], 4),
        "ours_mode1_dominant": names[int(np.argmax(ke[:, 0]))],
        "ours_mode1_dominant_share": sig(ke[:, 0].max(), 4),
        "ours_mode_dominated_by_y_P2": int(np.argmax(ke[ip])) + 1,
        "ours_mode_dominated_by_y_P2_Hz": sig(math.sqrt(lam[int(np.argmax(ke[ip]))]) / (2 * math.pi), 5),
        "rayleigh_pure_y_P2_Hz": sig(math.sqrt(rq) / (2 * math.pi), 5),
        "mass_ratio_G1_P2": sig(masses["m_G1"] / masses["m_P2"], 4),
        "rayleigh_note": ("A pure y_P2 translation has the Rayleigh quotient K[y_P2,y_P2]/m_P2 = (K_p2 + K_p2g2 + K_s)/m_P2, "
                          "which bounds the lowest eigenvalue from above; it is the frequency such a motion would have."),
        "bound": {},
    }
    for label, f in claims.items():
        s = translation_share_bound((2 * math.pi * f) ** 2, k_s, masses["m_P2"], masses["m_G1"])
        out["bound"][label] = {"frequency_Hz": f, "max_kinetic_energy_share_y_P2": sig(s, 4)}
    return out


# ----------------------------------------------------------------------------
# "finite element approach"
# ----------------------------------------------------------------------------
FE_FINDING = ("The source says it computes the mesh stiffness 'using a finite element approach', but what it describes is "
              "'modeling tooth contact as a series of springs representing bending, shear, and compressive deformations', "
              "with the mesh stiffness 'the sum of individual tooth stiffnesses'. That is the analytical potential-energy "
              "method (Yang and Lin 1987, with Tian's shear term): each tooth's bending, shear and axial compliances in series, "
              "the pairs in "
              "contact in parallel. No mesh, element type or software is given, so nothing of a finite element model can "
              "be checked. geardyn's `geometry` law implements the potential-energy method; for Table 1's gears it gives "
              "a mean of about 5e8 N/m, above the source's 1.0-2.5e8 N/m range (README, mesh stiffness).")
