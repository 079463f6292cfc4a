"""The main job and the sub-commands, as a user runs them."""
from __future__ import annotations

import json
import subprocess
import sys

import pytest


@pytest.mark.slow
def test_main_job_writes_report(tmp_path):
    out = tmp_path / "report"
    r = subprocess.run([sys.executable, "-m", "geardyn.cli", "run", "--out", str(out), "--json"],
                       capture_output=True, text=True, check=True)
    s = json.loads(r.stdout)
    assert s["report_dir"] == str(out.resolve())
    for f in ("index.md", "modes.md", "modes.json", "crosscheck.md", "crosscheck.json", "mode_shapes.png",
              "frequency_vs_shaft_stiffness.png", "strain_energy.png"):
        assert (out / f).is_file(), f
    assert len(s["modes"]) == 6 and len(s["crosscheck_findings"]) > 5


def test_modes_json_units_and_check(tmp_path, capsys):
    from geardyn.cli import main

    assert main(["modes", "--json", "--no-figures", "--out", str(tmp_path)]) == 0
    rep = json.loads(capsys.readouterr().out)
    assert all("frequency_Hz" in m for m in rep["modes"])
    assert main(["check"]) == 0
    assert "Newton = Lagrange: True" in capsys.readouterr().out
