"""Benchmark of the design NLP (issue 4): wall time per problem type, Ipopt iterations, grid-search ratio.

For every shipped problem: the full solve (prescreen + multistart Ipopt, KKT check), then grid searches of
increasing density on the same objective until the grid's best reaches the NLP optimum within 0.1 % (or
the largest grid is done).  Prints a Markdown table.  Run:  python benchmarks/bench_design.py
"""
from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")

import sys
import time
from pathlib import Path

from geardyn.runtime import design as D
from geardyn.runtime.generated_model import load_generated

PROBLEMS = Path(__file__).resolve().parents[1] / "geardyn" / "problems"
GRIDS = {"frequency_placement": (11, 21, 41, 81, 161, 321, 641), "quiet_shaft": (5, 9, 17, 33, 65),
         "lightest_shaft": (9, 17, 33, 65, 129)}


def main(names=None):
    gm = load_generated("two_stage")
    rows = []
    for name in names or GRIDS:
        prob = D.load_problem(PROBLEMS / f"{name}.toml")
        t0 = time.perf_counter()
        res = D.solve_problem(prob, gm)
        t_solve = time.perf_counter() - t0
        reached = None
        for n in GRIDS[name]:
            ver = D.verify_grid(res, n)
            rel = ver["relative_shortfall"]
            last = (n, ver)
            if rel >= -1e-3:  # grid best within 0.1 % of the optimum (or better)
                reached = (n, ver)
                break
        n, ver = reached or last
        rows.append({"problem": name, "solve_s": t_solve, "iterations": sum(s.iterations for s in res.starts),
                     "starts": len(res.starts), "objective": res.objective, "nominal": res.objective_nominal,
                     "grid_n": f"{n}^{res.model.space.nz}" + ("" if reached else " (not reached)"),
                     "grid_best": ver["grid_best"], "grid_s": ver["grid_wall_time_s"],
                     "ratio": ver["grid_wall_time_s"] / t_solve, "kkt": res.kkt["stationarity"]})
        print(f"{name}: done in {t_solve:.2f} s", file=sys.stderr)
    print("| problem | NLP wall time (s) | Ipopt iterations (all starts) | starts | optimum | nominal | "
          "grid reaching optimum within 0.1 % | grid best | grid wall time (s) | grid / NLP | KKT stationarity |")
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    for r in rows:
        print(f"| {r['problem']} | {r['solve_s']:.2f} | {r['iterations']} | {r['starts']} | {r['objective']:.6g} | "
              f"{r['nominal']:.6g} | {r['grid_n']} | {r['grid_best']:.6g} | {r['grid_s']:.2f} | {r['ratio']:.2f} | {r['kkt']:.1e} |")
    return rows


if __name__ == "__main__":
    main(sys.argv[1:] or None)
