"""``geardyn optimize PROBLEM.toml``: the intermediate-shaft design NLP (Ipopt)."""
from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path


def verify_points(text: str) -> int:
    """argparse type of --verify-points: 0 (no grid verification) or an integer >= 2."""
    try:
        n = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not an integer; give 0 (no grid verification) "
                                         "or the number of grid points per design variable, at least 2") from None
    if n == 0 or n >= 2:
        return n
    raise argparse.ArgumentTypeError(f"{n} point(s) per design variable cannot span a grid; give 0 (no grid "
                                     "verification) or at least 2")


def register(sub, common, fig_opts) -> dict:
    p = sub.add_parser("optimize", help="optimal intermediate shaft (quiet / frequency placement / lightest) with Ipopt")
    p.add_argument("problem", help="problem file (.toml), e.g. geardyn/problems/quiet_shaft.toml or a shipped name")
    common(p, model_help="model file (.toml) or built-in name; only when the problem file names no model "
                         "(a different model from the problem file's is refused)")
    fig_opts(p, out_default="./geardyn-report/design/<problem name>")
    p.add_argument("--verify-points", type=verify_points, default=None, metavar="N",
                   help="points per design variable of the dense verification grid; 0 = no grid verification "
                        "(default: the problem file's solver.verify_points, 31 if it sets none)")
    p.add_argument("--no-verify", action="store_true", help="skip the dense grid-search verification (same as --verify-points 0; "
                                                             "the time-integration check of the optimum always runs)")
    return {"optimize": cmd_optimize}


FIG_DPI = 120  # figures are laid out, checked (tests/figcheck.py) and saved at this resolution


def design_figures(res, ver=None) -> dict:
    """The design figures of ``geardyn optimize``, {file name: Figure}, laid out at FIG_DPI and not saved.

    Parameters
    ----------
    res : DesignResult
    ver : dict, optional
        ``verify_grid`` output; adds the objective landscape.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from geardyn.runtime import plots_design as pd

    figs = {}
    makers = {}
    if ver is not None:
        makers["landscape.png"] = ((7, 5.5), lambda ax: pd.plot_landscape(res, ver, ax=ax))
    makers["history.png"] = ((7, 5.5), lambda ax: pd.plot_history(res, ax=ax))
    makers["response.png"] = ((8, 4.5), lambda ax: pd.plot_response(res, ax=ax))
    makers["frequencies.png"] = ((8, 4.5), lambda ax: pd.plot_frequencies(res, ax=ax))
    for name, (size, fn) in makers.items():
        _, ax = plt.subplots(figsize=size, dpi=FIG_DPI)
        fn(ax)
        ax.figure.tight_layout()
        figs[name] = ax.figure
    return figs


def _problem_path(s: str) -> Path:
    from importlib import resources

    p = Path(s)
    if p.is_file():
        return p
    q = Path(str(resources.files("geardyn") / "problems" / (s if s.endswith(".toml") else f"{s}.toml")))
    return q if q.is_file() else p


def cmd_optimize(args) -> int:
    import matplotlib

    matplotlib.use("Agg")
    from geardyn.runtime.design import check_verify_points, load_problem, result_json, solve_problem, verify_grid
    from geardyn.runtime.errors import SolverError
    from geardyn.runtime.generated_model import load_generated
    from geardyn.runtime.progress import Progress
    from geardyn.runtime.report_index import ReportSection

    path = _problem_path(args.problem)
    prob = load_problem(path, model_override=args.model)  # --model never silently replaces the file's model
    gm = load_generated(prob.model, args.generated)
    if not args.no_verify and args.verify_points:  # refuse an over-large grid before the solve
        check_verify_points(prob, gm.train, args.verify_points)
    say = (lambda m: print(f"optimize {prob.name}: {m}", file=sys.stderr)) if not args.json else (lambda m: None)
    try:
        res = solve_problem(prob, gm, progress=say)
    except SolverError as exc:
        print(f"geardyn optimize: error: no solution: {exc}", file=sys.stderr)
        return 3
    ver = None
    n = prob.solver["verify_points"] if args.verify_points is None else args.verify_points
    if args.no_verify or n == 0:
        say("dense grid verification: skipped (" + ("--no-verify" if args.no_verify else "--verify-points 0") + ")")
    else:
        nz = len(prob.variables)
        say(f"dense grid verification: {n} points per variable ^ {nz} variable(s) = {n ** nz} designs ...")
        ver = verify_grid(res, n, progress=Progress("grid verification", n ** nz, enabled=not args.json))
    from geardyn.runtime.finite import check_finite

    data = check_finite(result_json(res, ver), f"optimize {prob.name}")
    out = args.out or Path("geardyn-report") / "design" / prob.name
    out.mkdir(parents=True, exist_ok=True)
    with ReportSection.for_command(args, out, gm.train):
        (out / "result.json").write_text(json.dumps(data, indent=2, default=float))
        if not args.no_figures:
            import matplotlib.pyplot as plt

            for name, fig in design_figures(res, ver).items():
                fig.savefig(out / name, dpi="figure")
                plt.close(fig)
        (out / "design.md").write_text(table_md(data))
    if args.json:
        print(json.dumps(data, indent=2, default=float))
    else:
        print(table_md(data))
        if ver is not None and ver["grid_best"] is None:
            print(f"grid check: none of the {ver['points']} grid designs is feasible; grid/NLP wall time "
                  f"{ver['time_ratio_grid_over_nlp']:.2f}")
        elif ver is not None:
            print(f"grid check: optimum {ver['optimum']:.6g} vs best of {ver['points']} grid designs {ver['grid_best']:.6g} "
                  f"({'within 1 %' if ver['within_1_percent'] else 'NOT within 1 %'}); grid/NLP wall time "
                  f"{ver['time_ratio_grid_over_nlp']:.2f}")
        print(f"report: {out.resolve()}")
    if data["verified"] is False:
        print(f"geardyn optimize: error: {data['time_integration_check']['status']}", file=sys.stderr)
        return 5
    if ver is not None and not ver["within_1_percent"]:
        print("geardyn optimize: error: the optimum is more than 1 % worse than the dense grid's best", file=sys.stderr)
        return 4
    return 0


def table_md(data: dict) -> str:
    o, n = data["optimal"], data["nominal"]
    rows = [("diameter", "mm", "diameter_mm"), ("bore", "mm", "bore_mm"), ("length", "mm", "length_mm"),
            ("lateral multiplier", "1", "lateral_multiplier"), ("torsional multiplier", "1", "torsional_multiplier"),
            ("K_s", "N/m", "K_s_N_per_m"), ("K_t", "N*m/rad", "K_t_Nm_per_rad"), ("mass", "kg", "mass_kg"),
            ("shear stress", "MPa", "shear_stress_MPa"), ("bending stress", "MPa", "bending_stress_MPa"),
            ("frequency margin", "1", "frequency_margin"), ("max dynamic factor", "1", "dynamic_factor_max")]
    L = [f"## {data['problem']} ({data['type']}), model {data['model']}, shaft {data['shaft']}", "",
         f"mesh loads W: {', '.join(f'{m} {v:.6g} N' for m, v in data['mesh_loads']['W_N'].items())} "
         f"(load definition '{data['mesh_loads']['definition']}': {data['mesh_loads']['meaning']})", ""]
    hb = data.get("harmonic_balance")
    if hb:
        est = hb["estimate_at_optimum"] or {}
        L += [f"harmonic balance: order H = {hb['order']} (adaptive: "
              + ", ".join(f"H {h['order']}: {h['error_estimate']:.2e}" for h in hb["adaptive_history"])
              + f"; tolerance {hb['tolerance']:g}); a posteriori error estimate at the optimum "
              f"{est.get('error_estimate', float('nan')):.2e} (force / mesh load, from order {est.get('reference_order')})", ""]
    L += [
         f"objective: optimum {data['objective']:.6g}" + (f", nominal {data['objective_nominal']:.6g}" if data["objective_nominal"] is not None else ""),
         f"Ipopt: best of {len(data['starts'])} starts = start {data['best_start']}, "
         f"{sum(s['iterations'] for s in data['starts'])} iterations in total, {data['wall_time_s']:.2f} s; "
         f"KKT stationarity {data['kkt']['stationarity']:.2e}, active: {', '.join(data['kkt']['active_constraints']) or 'none'}",
         "", "| quantity | unit | nominal | optimal |", "|---|---|---|---|"]
    fmt = lambda v: "-" if v is None else (f"{v:.5g}" if isinstance(v, float) else str(v))
    for lab, unit, key in rows:
        if key in o:
            L.append(f"| {lab} | {unit} | {fmt(n.get(key) if n else None)} | {fmt(o.get(key))} |")
    for k in range(len(o["frequencies_Hz"])):
        L.append(f"| f{k + 1} | Hz | {fmt(n['frequencies_Hz'][k] if n else None)} | {fmt(o['frequencies_Hz'][k])} |")
    for k, r in enumerate(o.get("response", [])):
        for key in r:
            if key.endswith("dynamic_factor") or key.endswith("_rms") or key.endswith("_min"):
                L.append(f"| {key} at {r['speed_rad_s']:g} rad/s | {'1' if key.endswith('factor') else 'N'} | "
                         f"{fmt(n['response'][k][key] if n else None)} | {fmt(r[key])} |")
    for lab, d in (("optimal", o), ("nominal", n)):
        for c in (d or {}).get("contact_loss", []):
            L.append(f"\n**CONTACT LOSS** ({lab} design) on mesh {c['mesh']} at {c['speed_rad_s']:g} rad/s: min dynamic mesh "
                     f"force {c['min_N']:.0f} N <= 0; the teeth separate and the linear model is invalid there.")
    L += _verification_md(data)
    return "\n".join(L) + "\n"


def _verification_md(data: dict) -> list[str]:
    v = data.get("time_integration_check")
    if not v:
        return []
    L = ["", f"### Independent check of the optimum: {v['status']}", "",
         "| constraint | measured | error estimate | limit | method | satisfied |", "|---|---|---|---|---|---|"]
    for k, c in v["constraints"].items():
        where = f" ({c['mesh']} at {c['speed_rad_s']:g} rad/s)" if "speed_rad_s" in c else ""
        L.append(f"| {k}{where} | {c['value']:.6g} {c['unit']} | {c['error']:.2g} | {c['limit']:.6g} | {c['method']} | "
                 f"{'yes' if c['satisfied'] else '**NO**'} |")
    if "objective" in v:
        L.append(f"\nobjective by {v['objective_method']}: {v['objective']:.6g}"
                 + (f" (NLP's harmonic balance differs by {100 * v['objective_relative_difference_to_nlp']:+.3f} %)"
                    if "objective_relative_difference_to_nlp" in v else ""))
    ti = v.get("time_integration")
    if ti:
        L += ["", "| speed (rad/s) | mesh | K_v | min force (N) | RMS (N) | wind-up (rad) | contact loss |", "|---|---|---|---|---|---|---|"]
        for r in ti["speeds"]:
            for m, q in r["meshes"].items():
                L.append(f"| {r['speed_rad_s']:g} | {m} | {q['dynamic_factor']:.6f} | {q['min']:.1f} | {q['rms']:.1f} | "
                         f"{r['wind_up_rad']:.7f} | {'**yes**' if q['contact_loss'] else 'no'} |")
        L.append(f"\n({ti['method']}; {ti['wall_time_s']:.2f} s)")
    for a in data.get("failed_attempts") or []:
        L.append(f"\nrejected optimum {a['design']} (objective {a['objective']:.6g}, H = {a['harmonic_order']}): "
                 f"violated {', '.join(a['violated'])} under time integration; {a.get('action', '')}")
    return L
