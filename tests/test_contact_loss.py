"""Issue 10 §4: contact loss (minimum dynamic mesh force <= 0) is flagged in every output, never a linear result.

The flag is checked against an independent integration (scipy DOP853 on the generated xdot,
tests/independent.py): the sign of its minimum mesh force decides, not the code under test.
"""
from __future__ import annotations

import json

import numpy as np
import pytest
from independent import dop853_periods

from geardyn.cli import main
from geardyn.runtime import dynamics as D
from geardyn.runtime.generated_model import load_generated
from geardyn.runtime.plots_dynamics import CONTACT_LOSS_LABEL, plot_campbell, plot_sweep, plot_time_history
from geardyn.runtime.steady_state import periodic_steady_state
from geardyn.runtime.sweep import speed_sweep


@pytest.fixture(scope="module")
def gm():
    return load_generated("two_stage")


@pytest.mark.slow
@pytest.mark.parametrize("w, lost", [(155.5, True), (120.0, False)])
def test_flag_against_independent_integration(gm, w, lost):
    """155.5 rad/s (f_m1 at mode 1, K_v 3.3): the S1 force swings far below zero; 120 rad/s: it does not.
    The RK4 summary's flag and minimum agree with DOP853 started on the same periodic state."""
    r = D.simulate(gm, w, x0="steady")
    s = r.summary()
    f = s["meshes"]["S1"]["force_N"]
    st, _, _ = dop853_periods(gm, w, r.q[0].tolist() + r.qd[0].tolist(), r.static.u, rtol=1e-8)
    assert (st["S1"]["min"] <= 0.0) is lost
    assert f["contact_loss"] is lost
    assert f["min"] == pytest.approx(st["S1"]["min"], abs=1e-3 * np.ptp([st["S1"]["min"], st["S1"]["max"]]))
    assert (s["contact_loss"] == ["S1"]) is lost and ("S2" not in s["contact_loss"])
    assert any("CONTACT LOSS" in n for n in s["notes"]) is lost
    if lost:
        assert st["S1"]["min"] < -5000.0  # far below zero, not a marginal case


@pytest.mark.slow
def test_sweep_flags_shades_and_reports(gm):
    speeds = np.linspace(150.0, 160.0, 21)
    sw = speed_sweep(gm, speeds=speeds, workers=1)
    flag = sw.contact_loss("S1")
    i155 = int(np.argmin(np.abs(speeds - 155.5)))
    assert flag[i155] and not flag[0] and not flag[-1]
    assert not sw.contact_loss("S2").any()
    # the flag is exactly "minimum <= 0" of the reduced period
    assert np.array_equal(flag, sw.series("S1", "min") <= 0.0)
    ranges = sw.contact_loss_ranges()
    assert len(ranges) == 1 and ranges[0][0] <= 155.5 <= ranges[0][1]
    d = json.loads(json.dumps(sw.to_dict(), default=float))
    assert d["per_mesh"]["S1"]["contact_loss"][i155] is True and d["contact_loss_note"]
    crit = [c for c in sw.critical if c.get("mesh") == "S1"]
    assert crit and all(c["contact_loss"] for c in crit)
    # figures: the contact-loss speeds are shaded, and only those
    for plot in (lambda ax: plot_sweep(sw, "dynamic_factor", ax=ax), lambda ax: plot_campbell(sw, ax=ax)):
        import matplotlib.pyplot as plt

        fig, ax = plt.subplots()
        plot(ax)
        spans = [p for p in ax.patches if p.get_label() == CONTACT_LOSS_LABEL]
        assert len(spans) == 1
        x0, x1 = spans[0].get_x(), spans[0].get_x() + spans[0].get_width()
        assert x0 < 155.5 < x1 and x0 > speeds[0] and x1 < speeds[-1]
        plt.close(fig)


def test_time_history_figure_marks_contact_loss(gm):
    import matplotlib.pyplot as plt

    for w, lost in ((155.5, True), (120.0, False)):
        r = D.simulate(gm, w, mesh_periods=90, x0="steady")
        fig, ax = plt.subplots()
        plot_time_history(r, ax=ax)
        assert ("CONTACT LOSS" in ax.get_title()) is lost
        assert any("contact loss" in p.get_label() for p in ax.patches) is lost
        plt.close(fig)


@pytest.mark.slow
def test_cli_simulate_and_json_flag(tmp_path, capsys):
    assert main(["simulate", "--speed", "155.5", "--no-figures", "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["meshes"]["S1"]["force_N"]["contact_loss"] is True and d["contact_loss"] == ["S1"]
    assert main(["simulate", "--speed", "155.5", "--no-figures"]) == 0
    out = capsys.readouterr().out
    assert "CONTACT LOSS" in out and "linear model invalid" in out


def test_design_metrics_flag_contact_loss(gm):
    """The design NLP's harmonic-balance evaluator flags the same speed (nominal shaft), and not 120 rad/s."""
    import tomllib
    from pathlib import Path

    from geardyn.runtime import design as DS

    d = tomllib.loads((Path(__file__).resolve().parents[1] / "geardyn" / "problems" / "quiet_shaft.toml").read_text())
    d["operating"]["speeds"] = ["120 rad/s", "155.5 rad/s"]
    dm = DS.DesignModel(gm, DS.problem_from_dict(d, "t"))
    zeta = np.clip(dm.space.zeta_of(dm.space.z_nominal), 0, 1)
    mt = dm.response_metrics(zeta)
    assert [r[0]["contact_loss"] for r in mt] == [False, True]
    summ = DS.design_summary(dm, zeta)
    assert [(c["speed_rad_s"], c["mesh"]) for c in summ["contact_loss"]] == [(155.5, "S1")]
    ss = periodic_steady_state(gm, 155.5, D.static_load(gm, p=dm.space.p_of(dm.space.z_of(zeta))), dm.space.p_of(dm.space.z_of(zeta)))
    assert ss.response.mesh_force("S1").min() < 0.0
