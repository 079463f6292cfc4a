"""The ``geardyn`` command line.

    geardyn run       the main job: derive if stale, cross-check, modal analysis -> report folder
    geardyn derive    regenerate generated/<model>/ (atomic)
    geardyn check     the cross-check report (source vs derivation)
    geardyn modes     modal analysis table and figures
"""
from __future__ import annotations

import argparse
import json
import shutil
import sys
import time
from pathlib import Path

from geardyn.runtime.errors import GeardynError

DEFAULT_REPORT = "geardyn-report"


def _common(p: argparse.ArgumentParser, model=True, model_help="model file (.toml) or built-in name (default: two_stage)"):
    if model:
        p.add_argument("--model", default=None, help=model_help)
    p.add_argument("--generated", default=None, type=Path, help="generated/ root (default: the package's own for a built-in model, "
                   "./generated/ beside the model file for yours)")
    p.add_argument("--json", action="store_true", help="machine-readable JSON on stdout")


def _fig_opts(p, out_default=f"./{DEFAULT_REPORT}/<model>"):
    p.add_argument("--out", default=None, type=Path, help=f"report folder (default: {out_default})")
    p.add_argument("--no-figures", action="store_true", help="skip the matplotlib figures")


def build_cli() -> tuple[argparse.ArgumentParser, dict]:
    """The argument parser and the handlers of every sub-command (built afresh: nothing module-level is changed).

    Returns
    -------
    (argparse.ArgumentParser, dict)
        The parser and ``{sub-command: handler(args) -> exit code}``: the commands of this
        module (``COMMANDS``) and those the extension modules register.
    """
    handlers = dict(COMMANDS)
    ap = argparse.ArgumentParser(prog="geardyn", description="Spur-gear train dynamics: derive, cross-check, emit, analyse.")
    sub = ap.add_subparsers(dest="cmd", required=True)
    p = sub.add_parser("run", help="main job: derive if stale, cross-check, modal analysis; writes a report folder")
    _common(p); _fig_opts(p)
    p = sub.add_parser("derive", help="derive the equations and regenerate generated/<model>/")
    which = p.add_mutually_exclusive_group()  # --all with --model is an error, never a silently ignored --model
    which.add_argument("--model", default=None, help="model file (.toml) or built-in name (default: two_stage)")
    which.add_argument("--all", action="store_true", help="derive every built-in model (not with --model)")
    _common(p, model=False)
    p = sub.add_parser("check", help="cross-check report of the derivation against the source")
    _common(p)
    p.add_argument("--fit", action="store_true",
                   help="also fit the stiffnesses to the source's Table 2 inside the source's ranges (bounded least squares)")
    p = sub.add_parser("modes", help="natural frequencies, mode shapes, energy shares, shaft-stiffness sweep")
    _common(p); _fig_opts(p)
    for ext in _extensions():
        handlers.update(ext.register(sub, _common, _fig_opts))
    return ap, handlers


def build_parser() -> argparse.ArgumentParser:
    """The ``geardyn`` argument parser (see :func:`build_cli`)."""
    return build_cli()[0]


# Sub-command modules: each has register(sub, common, fig_opts) -> {name: handler(args) -> int}
EXTENSION_MODULES = ("geardyn.cli_dynamics", "geardyn.cli_design", "geardyn.cli_mesh")


def _extensions():
    import importlib
    import importlib.util

    for name in EXTENSION_MODULES:
        if importlib.util.find_spec(name) is not None:
            yield importlib.import_module(name)


def _emit(args, data: dict, text: str):
    from geardyn.runtime.finite import check_finite

    check_finite(data, f"geardyn {args.cmd}")
    if args.json:
        print(json.dumps(data, indent=2, default=float))
    else:
        print(text)


def cmd_derive(args) -> int:
    from geardyn.derive.pipeline import run_derive
    from geardyn.runtime.model import builtin_model_names

    models = builtin_model_names() if args.all else [args.model]
    rows = []
    for m in models:
        t0 = time.perf_counter()
        r = run_derive(m, args.generated)
        rows.append({"model": r["train"].name, "out_dir": str(r["out_dir"]), "wall_time_s": time.perf_counter() - t0,
                     "newton_s": r["timings"]["newton_s"], "lagrange_s": r["timings"]["lagrange_s"],
                     "files": sorted(r["files"]), "newton_equals_lagrange": True})
    text = "\n".join(f"derived {r['model']} in {r['wall_time_s']:.2f} s (Newton {r['newton_s']:.2f} s, Lagrange "
                     f"{r['lagrange_s']:.2f} s; Newton = Lagrange) -> {r['out_dir']}" for r in rows)
    _emit(args, {"derived": rows}, text)
    return 0


def _crosscheck(args):
    from geardyn.runtime.generated_model import load_generated

    gm = load_generated(args.model, args.generated)
    f = gm.directory / "crosscheck.json"
    rep = json.loads(f.read_text()) if f.is_file() else None
    return gm, rep


def cmd_check(args) -> int:
    gm, rep = _crosscheck(args)
    if rep is None and args.fit:
        from geardyn.runtime.errors import ModelError, Problem

        raise ModelError([Problem("--fit", gm.train.name, "fits the source's Table 2, but this model is not the source's train",
                                  "drop --fit, or use --model two_stage or two_stage_inline")], "command line")
    if rep is None:
        text = (f"model '{gm.train.name}' is not the source's train: no source cross-check applies. "
                f"Newton = Lagrange: {gm.manifest['newton_equals_lagrange']}.")
        _emit(args, {"model": gm.train.name, "newton_equals_lagrange": gm.manifest["newton_equals_lagrange"]}, text)
        return 0
    text = "\n".join([f"Cross-check of '{gm.train.name}' against the source ({gm.directory / 'crosscheck.md'}):",
                      f"  Newton = Lagrange: {rep['newton_equals_lagrange']}"] + [f"  {i + 1}. {x}" for i, x in enumerate(rep["findings"])])
    if args.fit:
        from geardyn.runtime.source_fit import fit_text, table2_fits

        fits = table2_fits(gm)
        rep = rep | {"table2_fit": [f.to_dict() for f in fits]}
        text += "\n" + fit_text(fits)
    _emit(args, rep, text)
    return 0


def _modes(args, out: Path, progress_label="shaft sweep"):
    from geardyn.runtime.generated_model import load_generated
    from geardyn.runtime.progress import Progress
    from geardyn.runtime.report import write_modal_report

    gm = load_generated(args.model, args.generated)
    src = None
    cc = gm.directory / "crosscheck.json"
    if cc.is_file():
        t3 = json.loads(cc.read_text())["table3"]
        src = {}
        for r in t3:
            src.setdefault(r["multiplier"], []).append(r["source_Hz"])
    prog = Progress(progress_label, 161, enabled=not args.json)
    rep = write_modal_report(gm, out, figures=not args.no_figures, progress=prog, source_table=src)
    return gm, rep


def _modes_text(rep) -> str:
    L = [f"{'mode':>4} {'frequency':>14}  dominant coordinate   largest strain-energy share"]
    for m in rep["modes"]:
        se = m["strain_energy_share"]
        top = max(se, key=se.get)
        L.append(f"{m['mode']:>4} {m['frequency_Hz']:>11.1f} Hz  {m['dominant_coordinate']:<20} "
                 + ("rigid body" if m["rigid_body"] else f"{top} ({100 * se[top]:.0f} %)"))
    if "shaft_study_Hz" in rep:
        st = rep["shaft_study_Hz"]
        L.append("shaft-stiffness multiplier:    0.25x          1x          4x")
        for k in range(len(st["1.0"])):
            L.append(f"  mode {k + 1}:               {st['0.25'][k]:>8.1f} Hz {st['1.0'][k]:>8.1f} Hz {st['4.0'][k]:>8.1f} Hz")
    return "\n".join(L)


def cmd_modes(args) -> int:
    from geardyn.runtime.model import load_model
    from geardyn.runtime.report_index import ReportSection

    train = load_model(args.model)
    out = args.out or Path(DEFAULT_REPORT) / train.name
    with ReportSection.for_command(args, out, train):
        gm, rep = _modes(args, out)
    rep.pop("_result", None)
    _emit(args, rep, _modes_text(rep) + f"\nreport: {out.resolve()}")
    return 0


def cmd_run(args) -> int:
    from geardyn.runtime.generated_model import model_dir, staleness
    from geardyn.runtime.model import load_model
    from geardyn.runtime.report_index import ReportSection

    t0 = time.perf_counter()
    train = load_model(args.model)
    d = model_dir(train, args.generated)
    reasons = staleness(train, d)
    derived = False
    if reasons:
        from geardyn.derive.pipeline import run_derive

        if not args.json:
            print(f"generated model is stale ({'; '.join(reasons)}): deriving ...", file=sys.stderr)
        run_derive(args.model, args.generated)
        derived = True
    out = args.out or Path(DEFAULT_REPORT) / train.name
    with ReportSection.for_command(args, out, train) as section:
        gm, rep = _modes(args, out)
        rep.pop("_result", None)
        cc = None
        for f in ("crosscheck.md", "crosscheck.json", "equations.md", "manifest.json"):
            if (gm.directory / f).is_file():
                shutil.copy2(gm.directory / f, out / f)
        if (gm.directory / "crosscheck.json").is_file():
            cc = json.loads((gm.directory / "crosscheck.json").read_text())
        # the later capabilities add their parts to the same report
        from geardyn.cli_dynamics import fmt_factor, write_dynamics_report
        from geardyn.cli_mesh import write_mesh_report

        dyn = write_dynamics_report(gm, out, progress=not args.json)
        parts = {"dynamics_at_120_rad_s": dyn["simulation_120_rad_s"]["meshes"],
                 "critical_speeds": dyn["sweep"].get("critical_speeds"),
                 "contact_loss_speed_ranges_rad_s": dyn["sweep"].get("contact_loss_speed_ranges_rad_s")}
        mesh = write_mesh_report(train, out, figures=not args.no_figures, generated_root=args.generated)
        parts["mesh_stiffness_from_geometry"] = {m: {"mean": d["mean"], "contact_ratio": d["contact_ratio"],
                                                     "iso_to_pe_mean_ratio": d["iso_to_pe_mean_ratio"]}
                                                 for m, d in mesh["meshes"].items()}
        summary = {"model": train.name, "report_dir": str(out.resolve()), "derived_now": derived,
                   "wall_time_s": time.perf_counter() - t0, "modes": rep["modes"],
                   "shaft_study_Hz": rep.get("shaft_study_Hz"), "crosscheck_findings": cc["findings"] if cc else None,
                   **parts}
        if cc and cc.get("findings"):
            section.notes = ["Cross-check findings:", ""] + [f"{i + 1}. {x}" for i, x in enumerate(cc["findings"])]
    text = "\n".join([f"geardyn: model '{train.name}' ({'derived now' if derived else 'generated model up to date'})",
                      _modes_text(rep)]
                     + ([f"cross-check: {len(cc['findings'])} findings (see crosscheck.md)"] if cc else [])
                     + [f"dynamics at 120 rad/s (mean {m} load {dyn['simulation_120_rad_s']['meshes'][m]['force_N']['reference']:.0f} N): "
                        f"dynamic factor {fmt_factor(dyn['simulation_120_rad_s']['meshes'][m]['force_N']['dynamic_factor'])}"
                        for m in list(gm.meshes)[:1]]
                     + [f"CONTACT LOSS at {a:.1f}-{b:.1f} rad/s (min dynamic mesh force <= 0): the linear model is invalid there"
                        for a, b in dyn["sweep"]["contact_loss_speed_ranges_rad_s"]]
                     + [f"report written to: {out.resolve()}"])
    _emit(args, summary, text)
    return 0


# the commands of this module (read-only: the extension modules' handlers join them in build_cli)
COMMANDS = {"run": cmd_run, "derive": cmd_derive, "check": cmd_check, "modes": cmd_modes}


EXIT_INPUT = 2  # bad input: a model or problem file, an argument (GeardynError)
EXIT_IO = 74  # the file system refused a read or a write (EX_IOERR)
EXIT_INTERNAL = 70  # a bug: an exception geardyn did not expect (EX_SOFTWARE)
EXIT_INTERRUPTED = 130


def main(argv=None) -> int:
    parser, handlers = build_cli()
    args = parser.parse_args(argv)
    args.argv = list(sys.argv[1:] if argv is None else argv)  # for the report index: which command wrote what
    try:
        from geardyn.runtime.outdir import check_out_dir

        if getattr(args, "out", None) is not None:
            check_out_dir(args.out, "--out")
        if args.cmd in ("derive", "run") and getattr(args, "generated", None) is not None:
            check_out_dir(args.generated, "--generated")
        return handlers[args.cmd](args)
    except GeardynError as exc:
        print(f"geardyn {args.cmd}: error: {exc}", file=sys.stderr)
        return EXIT_INPUT
    except OSError as exc:  # a write or read the checks above could not foresee (disk full, closed pipe, ...)
        where = f" ({exc.filename})" if getattr(exc, "filename", None) else ""
        print(f"geardyn {args.cmd}: error: file system: {exc.strerror or exc}{where}", file=sys.stderr)
        return EXIT_IO
    except KeyboardInterrupt:
        print(f"geardyn {args.cmd}: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    except Exception as exc:  # last resort: a bug, never a traceback (GEARDYN_TRACEBACK=1 shows it)
        import os

        if os.environ.get("GEARDYN_TRACEBACK", "") not in ("", "0"):
            raise
        msg = (str(exc).strip().splitlines() or [""])[0][:300]
        print(f"geardyn {args.cmd}: internal error: {type(exc).__name__}: {msg} -- this is a bug in geardyn; "
              "please report it with the command line and the input files (GEARDYN_TRACEBACK=1 shows the traceback)",
              file=sys.stderr)
        return EXIT_INTERNAL


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
