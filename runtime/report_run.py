"""The ``geardyn run`` report: the modal, dynamics and mesh-stiffness parts in one folder, and its summary."""
from __future__ import annotations

import json
import shutil
import time
from pathlib import Path

from .report import modes_text
from .report_dynamics import fmt_factor, write_dynamics_report
from .report_mesh import write_mesh_report


def run_report(gm, train, rep: dict, out: Path, derived: bool, figures: bool = True, generated_root=None,
               progress: bool = True, t0: float | None = None) -> tuple[dict, str, list[str]]:
    """Add the cross-check copies, the dynamics and the mesh-stiffness parts to a report folder holding the modal part.

    Parameters
    ----------
    gm : GeneratedModel
    train : GearTrain
        The model (``gm.train``, as loaded by the command).
    rep : dict
        The modal report (``report.write_modal_report``), already written to `out`.
    out : pathlib.Path
        The report folder.
    derived : bool
        Whether the generated model was derived by this run.
    figures : bool
        Write the figures.
    generated_root : path, optional
        The generated/ root (for the mesh-stiffness frequency comparison).
    progress : bool
        Show progress on stderr.
    t0 : float, optional
        ``time.perf_counter()`` at the start of the run (for ``wall_time_s``).

    Returns
    -------
    (dict, str, list of str)
        The summary (printed by ``--json``), its text, and the report index notes (the cross-check findings).
    """
    t0 = time.perf_counter() if t0 is None else t0
    notes = []
    rep.pop("_result", None)
    cc = None
    for f in ("crosscheck.md", "crosscheck.json", "equations.md", "manifest.json"):
        if (gm.directory / f).is_file():
            shutil.copy2(gm.directory / f, out / f)
    if (gm.directory / "crosscheck.json").is_file():
        cc = json.loads((gm.directory / "crosscheck.json").read_text())
    dyn = write_dynamics_report(gm, out, progress=progress, figures=figures)
    parts = {"dynamics_at_120_rad_s": dyn["simulation_120_rad_s"]["meshes"],
             "critical_speeds": dyn["sweep"].get("critical_speeds"),
             "contact_loss_speed_ranges_rad_s": dyn["sweep"].get("contact_loss_speed_ranges_rad_s")}
    mesh = write_mesh_report(train, out, figures=figures, generated_root=generated_root)
    parts["mesh_stiffness_from_geometry"] = {m: {"mean": d["mean"], "contact_ratio": d["contact_ratio"],
                                                 "iso_to_pe_mean_ratio": d["iso_to_pe_mean_ratio"]}
                                             for m, d in mesh["meshes"].items()}
    summary = {"model": train.name, "report_dir": str(out.resolve()), "derived_now": derived,
               "wall_time_s": time.perf_counter() - t0, "modes": rep["modes"],
               "shaft_study_Hz": rep.get("shaft_study_Hz"), "crosscheck_findings": cc["findings"] if cc else None,
               **parts}
    if cc and cc.get("findings"):
        notes = ["Cross-check findings:", ""] + [f"{i + 1}. {x}" for i, x in enumerate(cc["findings"])]
    text = "\n".join([f"geardyn: model '{train.name}' ({'derived now' if derived else 'generated model up to date'})",
                      modes_text(rep)]
                     + ([f"cross-check: {len(cc['findings'])} findings (see crosscheck.md)"] if cc else [])
                     + [f"dynamics at 120 rad/s (mean {m} load {dyn['simulation_120_rad_s']['meshes'][m]['force_N']['reference']:.0f} N): "
                        f"dynamic factor {fmt_factor(dyn['simulation_120_rad_s']['meshes'][m]['force_N']['dynamic_factor'])}"
                        for m in list(gm.meshes)[:1]]
                     + [f"CONTACT LOSS at {a:.1f}-{b:.1f} rad/s (min dynamic mesh force <= 0): the linear model is invalid there"
                        for a, b in dyn["sweep"]["contact_loss_speed_ranges_rad_s"]]
                     + [f"report written to: {out.resolve()}"])
    return summary, text, notes
