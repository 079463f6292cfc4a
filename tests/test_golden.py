"""Self-regression tier: frequencies must not change unnoticed.

Regenerate with `python tests/golden/regenerate.py` after a deliberate change.
Relative tolerance 1e-9: far above round-off of the eigen-solve (~1e-13) and
far below any physical change.
"""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from golden.regenerate import golden


@pytest.mark.golden
def test_golden_modal_numbers():
    ref = json.loads((Path(__file__).parent / "golden" / "modal.json").read_text())
    now = golden()
    assert set(now) == set(ref)
    for name in ref:
        np.testing.assert_allclose(now[name]["frequencies_Hz"], ref[name]["frequencies_Hz"], rtol=1e-9, atol=1e-6)
        for s, f in ref[name].get("shaft_study_Hz", {}).items():
            np.testing.assert_allclose(now[name]["shaft_study_Hz"][s], f, rtol=1e-9)
