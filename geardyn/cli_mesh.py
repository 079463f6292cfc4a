"""``geardyn mesh-stiffness``: parses its arguments and calls :mod:`runtime.report_mesh`."""
from __future__ import annotations

import sys
from pathlib import Path

DEFAULT_REPORT = "geardyn-report"


def cmd_mesh_stiffness(args) -> int:
    """``geardyn mesh-stiffness``: the mesh-stiffness report of every mesh; exit code."""
    from geardyn.core.loading import load_model
    from geardyn.runtime import jsonout
    from geardyn.runtime.report_index import ReportSection
    from geardyn.runtime.report_mesh import (
        check_bore_ratio,
        mesh_text,
        write_mesh_report,
    )

    bore_ratio = check_bore_ratio(args.bore_ratio)  # before any work
    train = load_model(args.model)
    out = args.out or Path(DEFAULT_REPORT) / train.name
    with ReportSection.for_command(args, out, train):
        summary = write_mesh_report(train, out, bore_ratio=bore_ratio, figures=not args.no_figures,
                                    generated_root=args.generated)
    if args.json:
        for n in summary["notices"]:
            print(f"geardyn mesh-stiffness: note: {n}", file=sys.stderr)
        print(jsonout.dumps(summary, "geardyn mesh-stiffness"))
    else:
        print(mesh_text(summary) + f"\nreport: {summary['report_dir']}")
    return 0


def register(sub, common, fig_opts) -> dict:
    """Add ``mesh-stiffness`` to the sub-parsers; its handler by name."""
    p = sub.add_parser("mesh-stiffness",
                       help="mesh stiffness from gear geometry (potential energy, ISO 6336-1) and its effect on the modes",
                       description="Per mesh: potential-energy time-varying mesh stiffness and the ISO 6336-1 estimate "
                                   "from the model's gear data, against the model file's stated stiffness; and the "
                                   "natural frequencies with the geometry-based mean stiffness.")
    common(p)
    fig_opts(p)
    p.add_argument("--bore-ratio", type=float, default=None, metavar="R",
                   help="override: every gear's bore (hub) radius = R x its root radius, 0 < R < 1 (default: the "
                        "model's rule, i.e. the gear's stated bore, else the annulus of its mass and inertia; the "
                        "same rule as the model's geometry law)")
    return {"mesh-stiffness": cmd_mesh_stiffness}
